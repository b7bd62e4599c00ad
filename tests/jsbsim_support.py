"""JSBSim helpers shared by the JSBSim test files: stripped sandbox copies of the
shipped aircraft (no sockets, no files written), the symfd input of JSBSim's state and
JSBSim's trim on a non-rotating spherical planet."""

from __future__ import annotations

from pathlib import Path

import pytest

from symfd.aircraft.aero import AeroInput
from symfd.jsbsim import offline_copy
from symfd.jsbsim.aero import FT, PSF, SLUG

jsbsim = pytest.importorskip("jsbsim")

_IN = 0.0254


def _sandbox(name: str, tmp: Path) -> Path:
    """A copy of the JSBSim root with aircraft ``name`` stripped of sockets and outputs."""
    return offline_copy(name, tmp)


def _symfd_input(fdm, aircraft) -> tuple[AeroInput, dict]:
    """The AeroInput of JSBSim's current state (air data, surfaces, c.g.), and the
    properties symfd fixes by assumption (alphadot, h/b), taken from JSBSim."""
    g = fdm.get_property_value
    controls = {c: g(p) / s for p, (c, s, mag) in aircraft.aero.control_properties.items()
                if not mag}
    if "throttle" in aircraft.control_names:
        controls["throttle"] = g("fcs/throttle-pos-norm[0]")
    if "propeller_rpm_reduction" in aircraft.control_names:  # 1 - JSBSim's advance
        controls["propeller_rpm_reduction"] = 1.0 - g("fcs/advance-pos-norm[0]")
    settings = {s: g(p) for p, s in aircraft.aero.setting_properties.items()}
    cg = [(g("metrics/aero-rp-x-in") - g("inertia/cg-x-in")) * _IN,
          (g("inertia/cg-y-in") - g("metrics/aero-rp-y-in")) * _IN,
          (g("metrics/aero-rp-z-in") - g("inertia/cg-z-in")) * _IN]
    inp = AeroInput(
        airspeed=g("velocities/vt-fps") * FT, alpha=g("aero/alpha-rad"),
        beta=g("aero/beta-rad"), p=g("velocities/p-aero-rad_sec"),
        q=g("velocities/q-aero-rad_sec"), r=g("velocities/r-aero-rad_sec"),
        mach=g("velocities/mach"), density=g("atmosphere/rho-slugs_ft3") * SLUG / FT**3,
        speed_of_sound=g("atmosphere/a-fps") * FT, qbar=g("aero/qbar-psf") * PSF,
        altitude=g("position/h-sl-ft") * FT, controls=controls, settings=settings, cg=cg)
    fixed = ("aero/alphadot-rad_sec", "aero/betadot-rad_sec", "aero/h_b-mac-ft",
             "aero/h_b-cg-ft", "velocities/p-rad_sec", "velocities/q-rad_sec",
             "velocities/r-rad_sec")
    return aircraft.complete_input(inp), {p: g(p) for p in fixed}


_G_FT = "accelerations/gravity-ft_sec2"


def _jsbsim_level_trim(fdm, tmp: Path, h_ft: float, mach: float) -> None:
    """JSBSim's full trim on a non-rotating spherical planet, point-mass gravity."""
    planet = tmp / "sphere.xml"
    planet.write_text('<?xml version="1.0"?><planet name="sphere">'
                      '<equatorial_radius unit="FT">20925646.32546</equatorial_radius>'
                      '<polar_radius unit="FT">20925646.32546</polar_radius>'
                      '<rotation_rate unit="RAD/SEC">0</rotation_rate>'
                      '<GM unit="FT3/SEC2">14.0764417572E15</GM><J2>0</J2></planet>')
    assert fdm.load_planet(str(planet), False)
    fdm["simulation/gravity-model"] = 0
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/mach"] = mach
    fdm["ic/gamma-deg"] = 0.0
    fdm["gear/gear-cmd-norm"] = 0.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm["gear/gear-pos-norm"] = 0.0
    fdm.do_trim(1)


def small_aircraft_xml(name: str, sections: str, *, wing: tuple[float, float, float] = (100,
                       20, 5), cg_in: tuple[float, float, float] = (100, 0, 0),
                       metrics: str = "", version: str = ' version="2.0"') -> str:
    """A small JSBSim aircraft file: ``<metrics>`` (wing area [ft^2], span and chord [ft]
    ``wing``, the aero reference point at x = 100 in, extra ``metrics`` elements), an
    empty mass of 3000 lb with Ixx, Iyy, Izz = 1000, 1500, 2200 slug ft^2 at ``cg_in``
    [in], then ``sections`` (the elements under test, up to ``</fdm_config>``)."""
    area, span, chord = wing
    x, y, z = cg_in
    return f"""<?xml version="1.0"?>
<fdm_config name="{name}"{version}>
 <metrics>
  <wingarea unit="FT2">{area:g}</wingarea><wingspan unit="FT">{span:g}</wingspan>
  <chord unit="FT">{chord:g}</chord>{metrics}
  <location name="AERORP" unit="IN"><x>100</x><y>0</y><z>0</z></location>
 </metrics>
 <mass_balance>
  <ixx unit="SLUG*FT2">1000</ixx><iyy unit="SLUG*FT2">1500</iyy><izz unit="SLUG*FT2">2200</izz>
  <emptywt unit="LBS">3000</emptywt>
  <location name="CG" unit="IN"><x>{x:g}</x><y>{y:g}</y><z>{z:g}</z></location>
 </mass_balance>
{sections}"""


def jsbsim_trim_model(fdm, aircraft):
    """symfd's Euler model of ``aircraft`` in JSBSim's air and local gravity at its current
    state (after :func:`_jsbsim_level_trim`), and JSBSim's true airspeed [m/s]."""
    from symfd.atmosphere import ConstantAtmosphere
    from symfd.eom import build_model

    g = fdm.get_property_value
    air = ConstantAtmosphere(density=g("atmosphere/rho-slugs_ft3") * SLUG / FT**3,
                             speed_of_sound=g("atmosphere/a-fps") * FT)
    model = build_model(aircraft, atmosphere=air, parameters={"g": g(_G_FT) * FT})
    return model, g("velocities/vt-fps") * FT


def level_residual(model, result, speed: float, pitch: str, throttle: str = "throttle"):
    """(u_dot, w_dot, q_dot) of ``model`` in level flight at ``speed`` [m/s] over z =
    (alpha, the ``pitch`` control, the ``throttle`` control), every other state and input
    at the trim ``result``'s, as a named Function, and its exact Jacobian."""
    import casadi as ca

    states, inputs = list(model.states.names), list(model.inputs.names)
    z = ca.SX.sym("z", 3)
    x = ca.SX(ca.DM(result.x))
    for name, value in (("u", speed * ca.cos(z[0])), ("w", speed * ca.sin(z[0])),
                        ("theta", z[0])):
        x[states.index(name)] = value
    u = ca.SX(ca.DM(result.u))
    u[inputs.index(pitch)] = z[1]
    u[inputs.index(throttle)] = z[2]
    xdot = model.f(x, u, result.p)
    r = ca.vertcat(*(xdot[states.index(k)] for k in ("u", "w", "q")))
    return (ca.Function("trim_residual", [z], [r], ["z"], ["r"]),
            ca.Function("trim_jacobian", [z], [ca.jacobian(r, z)], ["z"], ["J"]))


def assert_newton_step_from_jsbsim(fdm, residual, jacobian, z_j, z_s) -> None:
    """At JSBSim's trimmed point ``z_j`` symfd's residual equals JSBSim's reported
    accelerations (to 1e-6 m/s^2, rad/s^2: JSBSim's leftover alphadot ~1e-7 rad/s in its
    Cm_alphadot term) and lies inside JSBSim's trim tolerance (1e-3 ft/s^2, 1e-4
    rad/s^2); symfd's trim ``z_s`` differs from ``z_j`` by the Newton step -J^-1 r (5 %)."""
    import numpy as np

    g = fdm.get_property_value
    r_j = residual(z_j).full().ravel()
    reported = [g("accelerations/udot-ft_sec2") * FT, g("accelerations/wdot-ft_sec2") * FT,
                g("accelerations/qdot-rad_sec2")]
    np.testing.assert_allclose(r_j, reported, rtol=0, atol=1e-6)
    assert abs(r_j[0]) < 1e-3 * FT and abs(r_j[1]) < 1e-3 * FT and abs(r_j[2]) < 1e-4
    step = -np.linalg.solve(jacobian(z_j).full(), r_j)
    np.testing.assert_allclose(np.subtract(z_s, z_j), step, rtol=0.05, atol=1e-8)


def assert_aero_loads_equal_jsbsim(fdm, aircraft, inp, fixed=None):
    """symfd's aerodynamic force and its moment about the c.g. (from the aero reference
    point's) at ``inp`` equal JSBSim's ``forces/fb*-aero-lbs`` and ``moments/*-aero-lbsft``
    to 1e-9 relative; returns symfd's ``(f_rp, f_cg, m_rp)``."""
    import numpy as np

    g = fdm.get_property_value
    f_rp, f_cg, m_rp = aircraft.aero.body_loads(inp, fixed)
    moment = np.asarray(m_rp) - np.cross(np.asarray(inp.cg) / FT, f_rp)
    ref_force = np.array([g(f"forces/fb{a}-aero-lbs") for a in "xyz"])
    ref_moment = np.array([g(f"moments/{a}-aero-lbsft") for a in "lmn"])
    np.testing.assert_allclose(np.add(f_rp, f_cg), ref_force, rtol=1e-9,
                               atol=1e-9 * np.max(np.abs(ref_force)))
    np.testing.assert_allclose(moment, ref_moment, rtol=1e-9,
                               atol=1e-9 * np.max(np.abs(ref_moment)))
    return f_rp, f_cg, m_rp


def run_engines_at(fdm, h_ft: float, mach: float, command: float, engines: int) -> None:
    """JSBSim at ``h_ft``, Mach ``mach``, alpha 2 deg with every engine running at the
    throttle command ``command`` (``run_ic``: its engines at steady state, ``FGTurbine::Trim``)."""
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/mach"] = mach
    fdm["ic/alpha-deg"] = 2.0
    for i in range(engines):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = command
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
