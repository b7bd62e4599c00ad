"""Imported JSBSim aircraft against JSBSim itself: turn trims and linear models.

JSBSim runs on stripped temporary copies (:mod:`jsbsim_support`: no sockets, no
files written) on a non-rotating spherical planet 1e4 times the Earth's radius with
point-mass gravity and the standard g at the surface: its transport-rate and
gravity-gradient terms (V/r, g/r, below 1e-9 of the terms kept) vanish, so its
equations of motion are symfd's flat-Earth ones with JSBSim's local gravity and air.

Two changes to both copies, so that both tools fly the same aircraft:

- ``aero/alphadot-rad_sec`` and ``aero/betadot-rad_sec`` read as 0 (symfd's
  declared steady-flight assumption; JSBSim takes them from the previous frame's
  accelerations, which would mix the perturbations of a finite difference);
- the f16's F100 is read with ``<augmented>0``: symfd imports no afterburning turbine
  on this branch, and with its ``augmethod`` 2 the afterburner adds thrust only for a
  throttle above 1, so up to full military throttle JSBSim's thrust is unchanged.

Trims: JSBSim's ``do_trim`` (tFull = 1 level, tTurn = 5 turn: FGTrim.cpp sets
``psidot = g tan(phi) / V``, the body rates ``psidot (-sin theta, cos theta sin phi,
cos theta cos phi)``, and solves udot, vdot, wdot, pdot, qdot, rdot = 0 with alpha,
throttle, pitch trim, beta, aileron and rudder at the given phi and gamma) against
symfd's trim of the same conditions (turn rate given, phi held, the coordination
equation n_y = 0 dropped so that beta is free as in JSBSim). The differences, explained:
JSBSim's tolerance (bounded through symfd's trim Jacobian); JSBSim's slug against
symfd's (1.4e-8); inputs symfd holds that JSBSim's FCS sets (the f16's
fcs/flaperon-mix-rad follows its aileron: the exact effect is added to the bound). The
surface positions are compared, not the pilot commands, so JSBSim's FCS in between
(the 737's yaw damper adds r to the rudder in a turn, the f16's roll-rate PID) does not
enter.

Linear models: central differences of JSBSim's accelerations and Euler-angle rates
about symfd's exact trim, on a copy without its flight control system (the surface
positions are plain properties, set from outside: no actuator, no yaw damper, no
feedback) against symfd's exact Jacobian, then eigenvalues and mode names. The figures
of all tests are printed as one table at the end of the module.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from jsbsim_support import _sandbox, _symfd_input  # noqa: E402

from symfd.aircraft.aero import AeroInput  # noqa: E402
from symfd.atmosphere import GAMMA, R_AIR, Atmosphere, AtmosphereState  # noqa: E402
from symfd.eom import build_model  # noqa: E402
from symfd.jsbsim import import_jsbsim  # noqa: E402
from symfd.jsbsim.aero import FT, SLUG  # noqa: E402
from symfd.linearize import change_states, linearize  # noqa: E402
from symfd.modes import classify_modes  # noqa: E402
from symfd.trim import trim  # noqa: E402

RADIUS_FT = 1e4 * 20925646.32546
"""The planet's radius, 1e4 times JSBSim's Earth's [ft]."""
G0_FT = 9.80665 / FT
"""Standard gravity [ft/s^2]: the planet's GM is G0 R^2."""
LBF = 4.4482216152605
ACCELERATIONS = ("udot-ft_sec2", "vdot-ft_sec2", "wdot-ft_sec2", "pdot-rad_sec2",
                 "qdot-rad_sec2", "rdot-rad_sec2")
JSBSIM_TOLERANCE = np.array([1e-3 * FT] * 3 + [1e-4] * 3)
"""FGTrim's tolerance per axis, udot, vdot, wdot [m/s^2] and pdot, qdot, rdot [rad/s^2]."""
MASS_UNIT_GAP = abs(0.45359237 * 32.174049 / SLUG - 1.0)
"""JSBSim's slug (1 lbf s^2/ft with its g = 32.174049 ft/s^2) against symfd's: 1.4e-8
relative, so forces over mass differ by that much (1.6e-7 m/s^2 for lift at 1.15 g)."""
STATES = ("u", "v", "w", "z", "p", "q", "r", "phi", "theta", "psi")
"""The states compared (x and y are ignorable: nothing depends on them)."""

AIRCRAFT = {
    # name: engines read with their afterburner, conditions (h [ft], Mach, phi [deg];
    # the linear models' level condition off the tables' breakpoints)
    "737": dict(afterburner=True, level=(21000.0, 0.62),
                turns=[(20000.0, 0.6, 30.0), (30000.0, 0.78, 25.0)]),
    "f16": dict(afterburner=False, level=(10000.0, 0.5),
                turns=[(10000.0, 0.5, 30.0), (20000.0, 0.7, 30.0)]),
}


class _LocalAtmosphere(Atmosphere):
    """JSBSim's air about one altitude: density and speed of sound and their slopes."""

    def __init__(self, h0: float, rho: tuple[float, float], a: tuple[float, float]) -> None:
        super().__init__("jsbsim_local", -math.inf, math.inf)
        self.h0, self.rho, self.a = h0, rho, a

    def _evaluate(self, h):
        rho = self.rho[0] + self.rho[1] * (h - self.h0)
        a = self.a[0] + self.a[1] * (h - self.h0)
        t = a**2 / (GAMMA * R_AIR)
        return AtmosphereState(t, rho * R_AIR * t, rho, a)


_FCS = r"<flight_control\b.*?</flight_control>"
_ENGINE_FILES = r"<engine\s+file=\"([^\"]+)\""
_RATES_OF_AIR_ANGLES = r"<property>\s*aero/(?:alpha|beta)dot-(?:rad|deg)_sec\s*</property>"


def _copy(name: str, tmp: Path, afterburner: bool, fcs: bool) -> Path:
    """The sandbox copy (:func:`jsbsim_support._sandbox`), edited: every read of
    ``aero/alphadot-*`` and ``aero/betadot-*`` is the value 0 (symfd's steady-flight
    assumption); ``fcs=False`` removes ``<flight_control>`` (the surface positions are
    then plain properties set from outside: no actuator, no feedback);
    ``afterburner=False`` puts copies of the engine files with ``<augmented>0`` in the
    aircraft's ``Engines`` folder, which JSBSim and symfd search before the shared one
    (for an engine with ``augmethod`` 2, whose afterburner adds thrust only for a throttle
    above 1, FGTurbine's thrust up to full military throttle is the same)."""
    xml = _sandbox(name, tmp)
    text = re.sub(_RATES_OF_AIR_ANGLES, "<value>0</value>", xml.read_text())
    if not fcs:
        text = re.sub(_FCS, "", text, flags=re.S)
    if not afterburner:
        (xml.parent / "Engines").mkdir(exist_ok=True)
        for engine in set(re.findall(_ENGINE_FILES, text)):
            spec = (tmp / "engine" / f"{engine}.xml").read_text()
            assert re.search(r"<augmethod>\s*2\s*</augmethod>", spec)
            (xml.parent / "Engines" / f"{engine}.xml").write_text(
                re.sub(r"<augmented>[^<]*</augmented>", "<augmented>0</augmented>", spec))
    xml.write_text(text)
    return xml


def _planet(fdm, tmp: Path) -> None:
    """A non-rotating spherical planet of radius RADIUS_FT, point-mass gravity G0 at the
    surface (gravity model 0)."""
    planet = tmp / "sphere.xml"
    planet.write_text('<?xml version="1.0"?><planet name="sphere">'
                      f'<equatorial_radius unit="FT">{RADIUS_FT!r}</equatorial_radius>'
                      f'<polar_radius unit="FT">{RADIUS_FT!r}</polar_radius>'
                      '<rotation_rate unit="RAD/SEC">0</rotation_rate>'
                      f'<GM unit="FT3/SEC2">{G0_FT * RADIUS_FT**2!r}</GM><J2>0</J2></planet>')
    assert fdm.load_planet(str(planet), False)
    fdm["simulation/gravity-model"] = 0


def _surface_import(xml: Path):
    """symfd's import of ``xml`` with the surface positions the aerodynamics read as its
    controls (not the pilot commands of the flight-control chain, where the import can
    take the chain): the comparisons here are of the surfaces."""
    return import_jsbsim(xml, fcs=False).aircraft


def _fdm(name: str, tmp: Path, surfaces=(), afterburner: bool = True, fcs: bool = True):
    """JSBSim on an edited copy (:func:`_copy`); ``surfaces``: properties to create (at 0)
    before the first frame, which without the FCS nothing else writes."""
    xml = _copy(name, tmp, afterburner, fcs)
    fdm = jsbsim.FGFDMExec(str(tmp), None)
    fdm.set_debug_level(0)
    assert fdm.load_model(name)
    for prop in surfaces:
        fdm[prop] = 0.0
    _planet(fdm, tmp)
    fdm["gear/gear-cmd-norm"] = 0.0
    fdm["gear/gear-pos-norm"] = 0.0
    fdm["propulsion/set-running"] = -1
    return fdm, xml


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """name -> (name, JSBSim with its FCS, JSBSim without FCS, symfd import), each built
    once per module."""
    built: dict[str, tuple] = {}

    def case(name: str) -> tuple:
        if name not in built:
            built[name] = _case(name, tmp_path_factory)
        return built[name]

    return case


@pytest.fixture(scope="module")
def figures(request):
    """Agreement figures of the module's tests, printed as one table at its end."""
    table: dict[str, dict[str, list]] = {}
    yield table
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled():
        print(_table(table))


TRIM_COLUMNS = ("alpha", "beta", "theta", "surfaces", "throttle", "thrust")


def _table(table: dict[str, dict[str, list]]) -> str:
    """The per-aircraft table: aerodynamic forces and moments at the trims, the trims per
    quantity (largest |symfd - JSBSim|, and its largest share of the bound), the linear
    models and their eigenvalues (largest relative difference), the mode names."""
    lines = ["", "JSBSim validation, symfd - JSBSim (trims: largest |difference| and, in "
             "brackets, its largest share of the bound from JSBSim's tolerance)",
             f"{'aircraft':9s}{'F, M':>9s}{'trims':>6s}" + "".join(
                 f"{c:>17s}" for c in TRIM_COLUMNS) + f"{'A, B':>9s}{'eig':>9s}  modes"]
    for name, rows in table.items():
        trims = rows.get("trim", [])
        cells = []
        for column in TRIM_COLUMNS:
            pairs = [v for row in trims for k, v in row.items()
                     if k == column or (column == "surfaces" and k.endswith("_rad"))]
            share = max((abs(d) / b for d, b in pairs), default=0.0)
            cells.append(f"{max(abs(d) for d, _ in pairs):.1e} ({share:.2f})" if pairs else "-")
        linear = rows.get("linear", [])
        lines.append(f"{name:9s}{max(rows.get('loads', [0.0])):9.1e}{len(trims):6d}"
                     + "".join(f"{c:>17s}" for c in cells)
                     + f"{max((r[0] for r in linear), default=0.0):9.1e}"
                     + f"{max((r[1] for r in linear), default=0.0):9.1e}  "
                     + "; ".join(sorted({r[2] for r in linear})))
    return "\n".join(lines)


def _case(name: str, tmp_path_factory) -> tuple:
    afterburner = AIRCRAFT[name]["afterburner"]
    trim_fdm, xml = _fdm(name, tmp_path_factory.mktemp(f"trim_{name}"),
                         afterburner=afterburner)
    aircraft = _surface_import(xml)
    plain_fdm, _ = _fdm(name, tmp_path_factory.mktemp(f"plain_{name}"),
                        aircraft.aero.control_properties, afterburner=afterburner,
                        fcs=False)
    return name, trim_fdm, plain_fdm, aircraft


def _air(fdm, h_ft: float) -> _LocalAtmosphere:
    """JSBSim's atmosphere at h and its slopes: central differences over +-50 ft, inside
    a layer of the standard atmosphere (truncation (50 ft / 9 km)^2 / 6 ~ 3e-7 relative;
    the altitude's resolution 6e10 m from the planet's centre, 3e-5 ft, is 3e-7 of 100 ft)."""
    g = fdm.get_property_value
    values = []
    for dh in (-50.0, 50.0, 0.0):  # ending at h itself
        fdm["ic/h-sl-ft"] = h_ft + dh
        fdm.run_ic()
        values.append((g("atmosphere/rho-slugs_ft3") * SLUG / FT**3, g("atmosphere/a-fps") * FT))
    (r0, a0), (r2, a2), (r1, a1) = values
    return _LocalAtmosphere(h_ft * FT, (r1, (r2 - r0) / (100 * FT)),
                            (a1, (a2 - a0) / (100 * FT)))


def _symfd_model(fdm, aircraft, h_ft: float, attitude: str = "euler"):
    air = _air(fdm, h_ft)
    grav = fdm.get_property_value("accelerations/gravity-ft_sec2") * FT
    return build_model(aircraft, attitude=attitude, atmosphere=air, parameters={"g": grav})


def _free_controls(aircraft) -> list[str]:
    """The controls trim adjusts: the pitch, roll, yaw and thrust effectors."""
    roles = aircraft.roles
    return [*roles.pitch, *roles.roll, *roles.yaw, *roles.thrust]


def _symfd_trim(model, h_ft: float, speed: float, phi: float, grav: float):
    """symfd's trim of JSBSim's conditions: level flight, or JSBSim's turn (turn rate
    g tan(phi)/V, phi held, beta free)."""
    if phi == 0.0:
        return trim(model, altitude=h_ft * FT, airspeed=speed)
    return trim(model, altitude=h_ft * FT, airspeed=speed, maneuver="turn",
                turn_rate=grav * math.tan(phi) / speed, fix={"phi": phi},
                free=["n_y"])


# ------------------------------------------------------------------------------ trims
def _jsbsim_trim(fdm, h_ft: float, mach: float, phi: float) -> bool:
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/mach"] = mach
    fdm["ic/gamma-rad"] = 0.0
    fdm["ic/phi-rad"] = phi
    for key in ("beta-rad", "psi-true-rad", "p-rad_sec", "q-rad_sec", "r-rad_sec"):
        fdm[f"ic/{key}"] = 0.0
    fdm.run_ic()
    try:
        fdm.do_trim(5 if phi else 1)
    except jsbsim.TrimFailureError:
        return False
    return True


def _jsbsim_point(fdm, model, aircraft) -> dict[str, float]:
    """JSBSim's state and surface positions and throttle, by symfd name (SI)."""
    g = fdm.get_property_value
    x = {k: g(f"velocities/{k}-fps") * FT for k in "uvw"}
    x.update({k: g(f"velocities/{k}-rad_sec") for k in "pqr"})
    x.update({k: g(f"attitude/{k}-rad") for k in ("phi", "theta", "psi")})
    x.update(x=0.0, y=0.0, z=-g("position/h-sl-ft") * FT)
    for prop, (c, scale, magnitude) in aircraft.aero.control_properties.items():
        if not magnitude:
            x[c] = g(prop) / scale
    if "throttle" in model.inputs.names:
        x["throttle"] = g("fcs/throttle-pos-norm[0]")
    return x


def _thrust(aircraft, model, values: dict[str, float]) -> float:
    """symfd's total thrust [lbf] at a point (its thrust model at the point's air data)."""
    x = _vector(model.states.names, values)
    u = _vector(model.inputs.names, values)
    y = model.output_dict(x, u, model.default_parameters)
    inp = AeroInput(airspeed=y["airspeed"], alpha=y["alpha"], beta=y["beta"], p=values["p"],
                    q=values["q"], r=values["r"], mach=y["mach"], density=y["rho"],
                    speed_of_sound=y["sound_speed"], qbar=y["qbar"], altitude=y["h"],
                    controls={c: values[c] for c in aircraft.control_names},
                    cg=aircraft.aero.cg)
    return float(np.linalg.norm(np.ravel(aircraft.evaluate(aircraft.complete_input(inp))
                                         .thrust))) / LBF


def _vector(names, values: dict[str, float]) -> np.ndarray:
    return np.array([values.get(n, 0.0) for n in names], dtype=float)


class _Sensitivity:
    """symfd's trim equations g(z) = 0 about JSBSim's trimmed point z_j: their residual
    there, the Newton step -J^-1 g(z_j), and the bound sum_k |dy/dz J^-1|_k tol_k on any
    quantity y given JSBSim's per-axis tolerance tol on the six body accelerations."""

    def __init__(self, result, point: dict[str, float]) -> None:
        from symfd.trim.problem import problem_for

        model, spec = result.model, result.spec
        problem = problem_for(model, spec)
        self.free = list(problem.structure.free)
        self.scale = problem.var_scale
        params = problem.parameter_vector(spec)
        held = problem.structure.fixed
        # JSBSim's values of what symfd holds (an input its FCS sets, such as the f16's
        # flaperon mixed from the aileron; symfd holds it at 0)
        self.held = {n: (params[i], point[n]) for i, n in enumerate(held)
                     if n in point and point[n] != params[i]}
        params_j = params.copy()
        for i, n in enumerate(held):
            params_j[i] = point.get(n, params[i])
        z, pv = ca.SX.sym("z", len(self.free)), ca.SX.sym("p", len(params))
        g = problem._g_eq(z, pv)
        jacobian = ca.Function("trim_jacobian", [z, pv], [g, ca.jacobian(g, z)], ["z", "p"],
                               ["g", "J"])
        self.z_j = np.array([point[n] for n in self.free]) / self.scale
        g_j, jac = (m.full() for m in jacobian(self.z_j, params))
        self.residual = g_j.ravel()
        self.held_effect = self.residual - jacobian(self.z_j, params_j)[0].full().ravel()
        self.inverse = np.linalg.inv(jac)
        names, scales = problem._equation_names
        self.equations = names
        tol = np.zeros(len(names))
        for i, name in enumerate(names):
            if name in ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot"):
                tol[i] = JSBSIM_TOLERANCE["uvwpqr".index(name[0])] / scales[i]
        self.tolerance = tol
        self.step = -(self.inverse @ self.residual) * self.scale
        x = ca.SX.sym("x", model.nx)
        u = ca.SX.sym("u", model.nu)
        self._y = (model, ca.Function("outputs", [x, u], [model.h(x, u, result.p)],
                                      ["x", "u"], ["y"]))

    def bound(self, gradient: np.ndarray) -> float:
        """The bound on a quantity of gradient ``gradient`` over the free variables (SI):
        JSBSim's tolerance, plus the exact effect of the held inputs' difference."""
        row = (gradient * self.scale) @ self.inverse
        return float(np.abs(row) @ self.tolerance + abs(row @ self.held_effect))

    def variable_bound(self, name: str) -> float:
        gradient = np.zeros(len(self.free))
        gradient[self.free.index(name)] = 1.0
        return self.bound(gradient)

    def output_gradient(self, name: str, values: dict[str, float]) -> np.ndarray:
        """d(output)/d(free variables) at ``values`` (SI)."""
        model, fun = self._y
        x = ca.SX.sym("x", model.nx)
        u = ca.SX.sym("u", model.nu)
        y = fun(x, u)[model.outputs.names.index(name)]
        xu = ca.vertcat(x, u)
        grad = ca.Function("grad", [x, u], [ca.jacobian(y, xu)], ["x", "u"], ["dy"])
        full = grad(_vector(model.states.names, values), _vector(model.inputs.names, values))
        names = [*model.states.names, *model.inputs.names]
        return np.array([float(full[0, names.index(n)]) for n in self.free])


def _trim_cases():
    """Turns (phi held: a state of the Euler model) and level flight in two forms."""
    return [((name, *c), "euler") for name, spec in AIRCRAFT.items() for c in spec["turns"]] + [
        ((name, *spec["level"], 0.0), form) for name, spec in AIRCRAFT.items()
        for form in ("euler", "quaternion")]


@pytest.mark.parametrize("condition, attitude", _trim_cases(),
                         ids=lambda c: "-".join(map(str, c)) if isinstance(c, tuple) else c)
def test_turn_trim_agrees_with_jsbsim_trim(cases, figures, condition, attitude):
    """symfd's exact trim of the imported aircraft against JSBSim's do_trim in the same
    coordinated turn (and level flight), Euler and quaternion models.

    (1) At JSBSim's trimmed state symfd's body accelerations equal JSBSim's reported
    udot ... rdot to twice the gap between the two tools' slug times the load factor
    (the dynamics agree); (2) JSBSim's residuals
    are within its tolerance; (3) symfd's trim differs from JSBSim's by the Newton step
    -J^-1 r of symfd's trim equations at JSBSim's point (to 5 %, the step's second-order
    term); (4) every quantity (alpha, beta, theta, surfaces, throttle, thrust) differs by
    at most the bound |dy/dz J^-1| tol that JSBSim's tolerance allows, plus the exact
    first-order effect |dy/dz J^-1 dg| of the inputs symfd holds where JSBSim's FCS moves
    them (dg: the change of symfd's trim equations from JSBSim's values to symfd's). Where
    JSBSim's trim does not converge the case is skipped, saying so."""
    name, h_ft, mach, phi_deg = condition
    _, fdm, _, aircraft = cases(name)
    phi = math.radians(phi_deg)
    model = _symfd_model(fdm, aircraft, h_ft, attitude)
    g = fdm.get_property_value
    fdm["ic/mach"] = mach
    fdm.run_ic()
    speed = g("velocities/vt-fps") * FT
    grav = g("accelerations/gravity-ft_sec2") * FT
    result = _symfd_trim(model, h_ft, speed, phi, grav)
    assert result.max_residual < 1e-9
    euler = model if attitude == "euler" else _symfd_model(fdm, aircraft, h_ft)
    if not _jsbsim_trim(fdm, h_ft, mach, phi):
        pytest.skip(f"JSBSim's trim of the {name} does not converge at {h_ft:g} ft, Mach "
                    f"{mach:g}, phi {phi_deg:g} deg")
    point = _jsbsim_point(fdm, euler, aircraft)
    x_j, u_j = _vector(euler.states.names, point), _vector(euler.inputs.names, point)
    xdot = np.array(euler.f(x_j, u_j, euler.default_parameters)).ravel()
    r_j = np.array([xdot[euler.states.names.index(k)] for k in "uvwpqr"])
    reported = np.array([g(f"accelerations/{k}") for k in ACCELERATIONS])
    reported[:3] *= FT
    np.testing.assert_allclose(r_j, reported, rtol=0,
                               atol=2 * MASS_UNIT_GAP * grav / math.cos(phi) + 1e-9)
    assert np.all(np.abs(r_j) <= JSBSIM_TOLERANCE)
    symfd_euler = result if attitude == "euler" else _symfd_trim(euler, h_ft, speed,
                                                                 phi, grav)
    sens = _Sensitivity(symfd_euler, point)
    solution = {**symfd_euler.states, **symfd_euler.inputs}
    z_s = np.array([solution[n] for n in sens.free])
    np.testing.assert_allclose(z_s - sens.z_j * sens.scale, sens.step, rtol=0.05, atol=1e-9)
    rows = []
    quantities = [("alpha", "rad"), ("beta", "rad")]
    for q, unit in quantities:
        diff = result.outputs[q] - g(f"aero/{q}-rad")
        bound = sens.bound(sens.output_gradient(q, point))
        rows.append((q, diff, bound, unit))
    for n in sens.free:
        if n in aircraft.control_names or n == "theta":
            rows.append((n, solution[n] - point[n], sens.variable_bound(n),
                         "-" if n == "throttle" else "rad"))
    if "throttle" in sens.free:
        thrust_j = sum(g(f"propulsion/engine[{i}]/thrust-lbs")
                       for i in range(len(aircraft.propulsion.engines)))
        thrust_s = _thrust(aircraft, euler, solution)
        slope = (_thrust(aircraft, euler, {**solution, "throttle": solution["throttle"] + 1e-4})
                 - thrust_s) / 1e-4
        rows.append(("thrust", thrust_s - thrust_j, abs(slope) * sens.variable_bound(
            "throttle") + 1e-9 * thrust_j, "lbf"))
    # JSBSim holds phi in a turn; its level trim (tFull) finds it (vdot), within 1e-9
    assert symfd_euler.states["phi"] == pytest.approx(g("attitude/phi-rad"), abs=1e-9)
    # the details (shown with pytest -s or on failure); the table is printed at the end
    print(f"\n{name} {attitude} trim at {h_ft:g} ft, Mach {mach:g}, phi {phi_deg:g} deg "
          f"(symfd - JSBSim, bound from JSBSim's tolerance):")
    for q, diff, bound, unit in rows:
        print(f"  {q:22s} {diff: .3e} {unit:4s} (bound {bound:.2e})")
    for n, (held, jsbsim_value) in sens.held.items():
        if n in aircraft.control_names and abs(held - jsbsim_value) > 1e-9:
            print(f"  {n} held at {held:g} (JSBSim's FCS: {jsbsim_value:.3e})")
    figures.setdefault(name, {}).setdefault("trim", []).append(
        {q: (diff, bound) for q, diff, bound, _ in rows})
    for q, diff, bound, _ in rows:
        assert abs(diff) <= 1.05 * bound + 1e-12, q


# ----------------------------------------------------------------------- linear models
STEPS = {"u": 1e-3, "v": 1e-3, "w": 1e-3, "z": 3.0}
"""Central-difference steps [SI]; 1e-5 for the angles, rates and surfaces. Small enough
that no table breakpoint lies within 2 steps of the conditions chosen (off the Mach and
altitude breakpoints), large enough that rounding (~1e-15 of the terms, and the 1e-5 m
resolution of a position 6e10 m from the planet's centre) stays below 1e-9 of the
derivatives."""


def _jsbsim_derivatives(fdm, aircraft, values: dict[str, float]) -> np.ndarray:
    """JSBSim's (udot, vdot, wdot, pdot, qdot, rdot, phidot, thetadot, psidot, zdot) [SI]
    at a state and surface positions, without stepping (run_ic suspends integration; the
    second call lets aero/cl-squared see this state's lift)."""
    for k in ("phi", "theta"):
        fdm[f"ic/{k}-rad"] = values[k]
    fdm["ic/psi-true-rad"] = values["psi"]
    fdm["ic/h-sl-ft"] = -values["z"] / FT
    for k in "uvw":
        fdm[f"ic/{k}-fps"] = values[k] / FT
    for k in "pqr":
        fdm[f"ic/{k}-rad_sec"] = values[k]
    for prop, (c, scale, magnitude) in aircraft.aero.control_properties.items():
        if not magnitude:
            fdm[prop] = values[c] * scale
    for i in range(len(aircraft.propulsion.engines) if aircraft.propulsion else 0):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = values["throttle"]
    fdm.run_ic()
    fdm.run_ic()
    g = fdm.get_property_value
    d = [g(f"accelerations/{k}") for k in ACCELERATIONS]
    d += [g(f"velocities/{k}dot-rad_sec") for k in ("phi", "theta", "psi")]
    d += [-g("velocities/h-dot-fps")]
    return np.array(d) * np.array([FT] * 3 + [1.0] * 6 + [FT])


def _loads_gap(fdm, aircraft) -> float:
    """Largest difference of symfd's aerodynamic force and moment about the c.g. (the model
    the EOM use) from JSBSim's at JSBSim's current state, relative to the largest force
    component (the moment: to it times the chord; at a trim the moments are near 0)."""
    inp, _ = _symfd_input(fdm, aircraft)
    out = aircraft.evaluate(inp)
    g = fdm.get_property_value
    force = np.array([g(f"forces/fb{a}-aero-lbs") for a in "xyz"]) * LBF
    moment = np.array([g(f"moments/{a}-aero-lbsft") for a in "lmn"]) * LBF * FT
    return max(float(np.max(np.abs(np.ravel(out.force) - force)) / np.abs(force).max()),
               float(np.max(np.abs(np.ravel(out.moment) - moment)) / np.abs(force).max()
                     / aircraft.geometry.cbar))


def _central_differences(fdm, aircraft, point: dict[str, float], columns: list[str]
                         ) -> tuple[np.ndarray, np.ndarray]:
    """The Jacobian by central differences with steps h and 2h, and the estimate of its
    error |D(h) - D(2h)| (three times the truncation error of D(h))."""
    d = []
    for k in (1.0, 2.0):
        cols = []
        for c in columns:
            step = k * STEPS.get(c, 1e-5)
            hi = _jsbsim_derivatives(fdm, aircraft, {**point, c: point[c] + step})
            lo = _jsbsim_derivatives(fdm, aircraft, {**point, c: point[c] - step})
            cols.append((hi - lo) / (2 * step))
        d.append(np.array(cols).T)
    return d[0], np.abs(d[0] - d[1])


def _eigenvalue_bounds(a: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``a`` and the first-order bound on their change for |dA| <= tol
    elementwise: |y^H| tol |x| / |y^H x| (left and right eigenvectors y, x)."""
    from scipy.linalg import eig

    lam, left, right = eig(a, left=True, right=True)
    bound = np.array([np.abs(left[:, i]) @ tol @ np.abs(right[:, i])
                      / abs(left[:, i].conj() @ right[:, i]) for i in range(len(lam))])
    return lam, bound


LINEAR_CASES = [("737", 0.0, "euler"), ("737", 30.0, "euler"), ("f16", 0.0, "euler"),
                ("f16", 30.0, "quaternion")]


def _linear_point(fdm, aircraft, h_ft: float, speed: float, phi: float,
                  grav: float, attitude: str):
    """symfd's exact trim and its linear model in the states u, v, w, x, y, z, p, q, r,
    phi, theta, psi: level, or JSBSim's turn (Euler), or a turn at bank phi with zero
    lateral force (quaternion: phi is not a state). Both turns keep beta off 0, where
    the lateral tables have a breakpoint (a kink central differences would straddle)."""
    model = _symfd_model(fdm, aircraft, h_ft, attitude)
    result = (trim(model, altitude=h_ft * FT, airspeed=speed, maneuver="turn", bank=phi)
              if phi and attitude != "euler" else
              _symfd_trim(model, h_ft, speed, phi, grav))
    assert phi == 0.0 or abs(result.outputs["beta"]) > 1e-4
    lm = linearize(model, result)
    if attitude == "quaternion":
        lm = change_states(lm, model, result, [(("phi", "theta", "psi"),
                                                ("e0", "e1", "e2", "e3"))])
    return result, lm


@pytest.mark.parametrize("name, phi_deg, attitude", LINEAR_CASES)
def test_linear_model_agrees_with_jsbsim_differences(cases, figures, name, phi_deg, attitude):
    """symfd's exact A and B (body u, v, w, p, q, r, Euler angles, z; the trim's free
    surfaces and throttle) of the imported aircraft at its exact trim equal central
    differences of JSBSim (without its FCS) about the same state, entry by entry within
    10 times the differences' own error estimate, plus twice the tools' slug gap (force
    over mass), plus 1e-9 of the row's and the column's largest entry (rounding of the
    state through JSBSim's initial-condition conversions: ~1e-16 of V per evaluation,
    over the step), plus JSBSim's gravity gradient 2 g/r in the height column; then the
    eigenvalues agree within twice their first-order bound from that tolerance, and the
    mode names (symfd's classify_modes of either matrix) are the same. The quaternion
    model's linear model is taken to the Euler angles by symfd's exact change of states."""
    from scipy.optimize import linear_sum_assignment

    _, fdm, plain, aircraft = cases(name)
    h_ft, mach = AIRCRAFT[name]["level"]
    fdm["ic/h-sl-ft"] = h_ft
    fdm["ic/mach"] = mach
    fdm.run_ic()
    g = fdm.get_property_value
    speed = g("velocities/vt-fps") * FT
    grav = g("accelerations/gravity-ft_sec2") * FT
    result, lm = _linear_point(fdm, aircraft, h_ft, speed, math.radians(phi_deg),
                               grav, attitude)
    point = {**lm.x0, **result.inputs}
    at_trim = _jsbsim_derivatives(plain, aircraft, point)
    np.testing.assert_allclose(at_trim[:6], 0.0, rtol=0, atol=2 * MASS_UNIT_GAP * grav
                               / math.cos(math.radians(phi_deg)) + 1e-9)
    loads = _loads_gap(plain, aircraft)
    assert loads < 1e-9
    columns = [*STATES, *_free_controls(aircraft)]
    rows = [lm.states.index(s) for s in STATES]
    exact = np.hstack([lm.A[np.ix_(rows, rows)], lm.B[np.ix_(rows, [
        lm.inputs.index(c) for c in columns[len(STATES):]])]])
    rows_order = ["u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "z"]
    exact = exact[[STATES.index(s) for s in rows_order]]
    fd, error = _central_differences(plain, aircraft, point, columns)
    size = np.abs(fd)
    tol = (10 * error + 2 * MASS_UNIT_GAP * size
           + 1e-9 * (size.max(axis=0)[None, :] + size.max(axis=1)[:, None]))
    # JSBSim's gravity GM/r^2 falls by 2 g/r per metre of height (symfd's flat Earth: 0)
    tol[:3, columns.index("z")] += 2 * grav / (RADIUS_FT * FT)
    ratio = np.abs(exact - fd) / tol
    worst = float(ratio.max())
    k_row, k_col = np.unravel_index(np.argmax(ratio), ratio.shape)
    order = [rows_order.index(s) for s in STATES]
    a_s, a_j = exact[np.ix_(order, range(len(STATES)))], fd[np.ix_(order, range(len(STATES)))]
    lam_s, bound = _eigenvalue_bounds(a_s, tol[np.ix_(order, range(len(STATES)))])
    lam_j = np.linalg.eigvals(a_j)
    i, j = linear_sum_assignment(np.abs(lam_s[:, None] - lam_j[None, :]))
    gaps = np.abs(lam_s[i] - lam_j[j])
    angles = (lm.x0["phi"], lm.x0["theta"])
    names = [sorted(m.name for m in classify_modes(a, list(STATES), reference_speed=speed,
                                                   attitude=angles)) for a in (a_s, a_j)]
    # the details (shown with pytest -s or on failure); the table is printed at the end
    print(f"\n{name} {attitude} linear model at {h_ft:g} ft, Mach {mach:g}, phi "
          f"{phi_deg:g} deg: "
          f"A, B within {worst:.2f} of the tolerance (worst d{rows_order[k_row]}/d"
          f"{columns[k_col]}: {exact[k_row, k_col]:.9g} vs {fd[k_row, k_col]:.9g}); "
          f"max |dA| / max |A| {np.max(np.abs(exact - fd)) / np.abs(fd).max():.1e}")
    for k in np.argsort(lam_s[i].real):
        print(f"  symfd {lam_s[i][k]: .6f}  JSBSim {lam_j[j][k]: .6f}  "
              f"|d| {gaps[k]:.1e} (bound {bound[i][k]:.1e})")
    print(f"  modes: {', '.join(names[0])}")
    figures.setdefault(name, {}).setdefault("loads", []).append(loads)
    moving = np.abs(lam_j[j]) > 1e-9 * np.abs(lam_j).max()
    figures[name].setdefault("linear", []).append((
        float(np.max(np.abs(exact - fd)) / np.abs(fd).max()),
        float(np.max(gaps[moving] / np.abs(lam_j[j][moving]))), ", ".join(names[0])))
    assert worst <= 1.0
    assert np.all(gaps <= 2 * bound[i] + 1e-12)
    assert names[0] == names[1]


# ------------------------------------------------- importer: FGFCS surfaces in two units
def test_f16_speedbrake_limits_are_jsbsim_travel(tmp_path):
    """The f16's aerodynamics read fcs/speedbrake-pos-rad; its FCS writes
    fcs/speedbrake-pos-deg (a kinematic, 0 to 60 deg), which FGFCS ties to the same
    quantity. The imported control's limits are JSBSim's own travel (flown to rest with
    the speedbrake command at 1, then at 0), so the control deploys one way and trim holds
    it (it was a +-30 deg 'pitch' effector that trim moved)."""
    fdm, xml = _fdm("f16", tmp_path)
    aircraft = _surface_import(xml)
    fdm["ic/h-sl-ft"] = 10000.0
    fdm["ic/vt-fps"] = 500.0
    fdm.run_ic()
    travel = []
    for command in (1.0, 0.0):
        fdm["fcs/speedbrake-cmd-norm"] = command
        for _ in range(round(2.0 / fdm.get_delta_t())):  # the kinematic takes 1 s
            fdm.run()
        travel.append(fdm["fcs/speedbrake-pos-rad"])
    control = aircraft.controls[aircraft.control_names.index("speedbrake_pos_rad")]
    assert (control.min, control.max) == pytest.approx((travel[1], travel[0]), abs=1e-12)
    assert control.role == "none"


_KINEMATIC_DEG = """<?xml version="1.0"?>
<fdm_config name="deg">
 <metrics><wingarea unit="FT2">100</wingarea><wingspan unit="FT">20</wingspan>
  <chord unit="FT">5</chord><location name="AERORP" unit="IN"><x>100</x><y>0</y><z>0</z>
  </location></metrics>
 <mass_balance><ixx unit="SLUG*FT2">1000</ixx><iyy unit="SLUG*FT2">1500</iyy>
  <izz unit="SLUG*FT2">2200</izz><emptywt unit="LBS">3000</emptywt>
  <location name="CG" unit="IN"><x>100</x><y>0</y><z>0</z></location></mass_balance>
 <flight_control name="fcs"><channel name="pitch">
  <kinematic name="fcs/elevator-control"><input>fcs/elevator-cmd-norm</input>
   <traverse><setting><position>-25</position><time>0</time></setting>
    <setting><position>15</position><time>1</time></setting></traverse>
   <output>fcs/elevator-pos-deg</output></kinematic>
 </channel></flight_control>
 <aerodynamics>
  <axis name="LIFT"><function name="aero/l"><product><property>aero/qbar-area</property>
   <property>aero/alpha-rad</property><value>5</value></product></function></axis>
  <axis name="PITCH"><function name="aero/m"><product><property>aero/qbar-area</property>
   <property>fcs/elevator-pos-rad</property><value>-0.5</value></product></function></axis>
 </aerodynamics>
</fdm_config>
"""


def test_surface_read_in_radians_takes_the_limits_written_in_degrees(tmp_path):
    """A small aircraft whose FCS writes fcs/elevator-pos-deg (-25 to 15 deg) and whose
    aerodynamics read fcs/elevator-pos-rad: the control's limits are those positions in
    radians (FGFCS::SetDePos: one quantity in two units)."""
    xml = tmp_path / "deg.xml"
    xml.write_text(_KINEMATIC_DEG)
    control = _surface_import(xml).controls[0]
    assert control.name == "elevator_pos_rad"
    assert (control.min, control.max) == pytest.approx((math.radians(-25), math.radians(15)),
                                                       rel=1e-15)
