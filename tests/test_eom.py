"""Equations of motion: the generated equations against the seeds' closed forms.

The closed forms typed here are the oracle (summary seed 001 equation numbers,
Stengel's slides in seed 000); the library derives the same equations from the
frame machinery only.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from support import direct_load_aircraft

from symfd.aircraft import load_aircraft
from symfd.eom import flat_earth_model
from symfd.eom.point_mass import point_mass_model
from symfd.eom.rotating_earth import rotating_earth_model
from symfd.errors import AirDataError, AtmosphereError, ModelError, SingularityError

RNG = np.random.default_rng(11)
G = 9.80665
sin, cos, tan = math.sin, math.cos, math.tan


def random_flat_state(model):
    x = {"u": RNG.uniform(50, 200), "v": RNG.uniform(-20, 20), "w": RNG.uniform(-20, 20),
         "x": RNG.uniform(-1e4, 1e4), "y": RNG.uniform(-1e4, 1e4), "z": -RNG.uniform(100, 1e4),
         "p": RNG.uniform(-1, 1), "q": RNG.uniform(-1, 1), "r": RNG.uniform(-1, 1),
         "phi": RNG.uniform(-3, 3), "theta": RNG.uniform(-1.4, 1.4), "psi": RNG.uniform(-3, 3)}
    return x, model.state_vector(x)


def random_loads(model):
    loads = dict(zip(("X", "Y", "Z", "L", "M", "N"), RNG.uniform(-5e4, 5e4, 6), strict=True))
    return loads, model.input_vector(loads)


def inertia_oracle_5_43(Ixx, Iyy, Izz, Ixz, L, M, N, p, q, r):
    """eq. 5.43-5.45 (symmetric aircraft, I_xz only).

    The boxed eq. 5.45 swaps M_x and M_z in its first two terms; the derivation
    just before it (section 5.2.1) has I_xz M_x + I_xx M_z, used here.
    """
    d = Ixx * Izz - Ixz**2
    pdot = (Izz / d * L + Ixz / d * N + (Ixx - Iyy + Izz) * Ixz / d * p * q
            + ((Iyy - Izz) * Izz - Ixz**2) / d * q * r)
    qdot = M / Iyy + Ixz / Iyy * (r**2 - p**2) + (Izz - Ixx) / Iyy * p * r
    rdot = (Ixz / d * L + Ixx / d * N + ((Ixx - Iyy) * Ixx + Ixz**2) / d * p * q
            + (-Ixx + Iyy - Izz) * Ixz / d * q * r)
    return np.array([pdot, qdot, rdot])


def inertia_oracle_slide(Ixx, Iyy, Izz, Ixz, L, M, N, p, q, r):
    """Stengel's slide 'Rigid-Body Equations of Motion: Rate' (seed 000).

    The slide's r_dot carries '- {...} q'; solving Euler's equations (and
    FLIGHT's EOM.m) gives '+ {...} q', used here: the p_dot line, whose sign is
    right, and eq. 5.45 agree with that.
    """
    d = Ixx * Izz - Ixz**2
    pdot = (Izz * L + Ixz * N - (Ixz * (Iyy - Ixx - Izz) * p + (Ixz**2 + Izz * (Izz - Iyy)) * r)
            * q) / d
    qdot = (M - (Ixx - Izz) * p * r - Ixz * (p**2 - r**2)) / Iyy
    rdot = (Ixz * L + Ixx * N + (Ixz * (Iyy - Ixx - Izz) * r + (Ixz**2 + Ixx * (Ixx - Iyy)) * p)
            * q) / d
    return np.array([pdot, qdot, rdot])


def flat_oracle(s, loads, m):
    """Stengel's 'Position' and 'Rate' slides; eq. 5.53-5.58 with 5.55's last term fixed."""
    u, v, w, p, q, r = (s[k] for k in ("u", "v", "w", "p", "q", "r"))
    ph, th, ps = s["phi"], s["theta"], s["psi"]
    X, Y, Z = loads["X"], loads["Y"], loads["Z"]
    udot = X / m - G * sin(th) + r * v - q * w
    vdot = Y / m + G * sin(ph) * cos(th) - r * u + p * w
    wdot = Z / m + G * cos(ph) * cos(th) + q * u - p * v
    xdot = (cos(th) * cos(ps) * u + (-cos(ph) * sin(ps) + sin(ph) * sin(th) * cos(ps)) * v
            + (sin(ph) * sin(ps) + cos(ph) * sin(th) * cos(ps)) * w)
    ydot = (cos(th) * sin(ps) * u + (cos(ph) * cos(ps) + sin(ph) * sin(th) * sin(ps)) * v
            + (-sin(ph) * cos(ps) + cos(ph) * sin(th) * sin(ps)) * w)
    zdot = -sin(th) * u + sin(ph) * cos(th) * v + cos(ph) * cos(th) * w
    # eq. 5.56-5.58 give the same north/east/down rates in the summary's form:
    vn = (u * cos(th) + (v * sin(ph) + w * cos(ph)) * sin(th)) * cos(ps) - (
        v * cos(ph) - w * sin(ph)) * sin(ps)
    vdn = -(u * sin(th) - (v * sin(ph) + w * cos(ph)) * cos(th))
    assert vn == pytest.approx(xdot, rel=1e-12, abs=1e-9)
    assert vdn == pytest.approx(zdot, rel=1e-12, abs=1e-9)
    phidot = p + (q * sin(ph) + r * cos(ph)) * tan(th)
    thetadot = q * cos(ph) - r * sin(ph)
    psidot = (q * sin(ph) + r * cos(ph)) / cos(th)
    return [udot, vdot, wdot, xdot, ydot, zdot], [phidot, thetadot, psidot]


def test_flat_earth_euler_equations_match_the_closed_forms():
    model = flat_earth_model(direct_load_aircraft())
    par = model.default_parameters
    mass = par[model.parameters.index("mass")]
    Ixx, Iyy, Izz, Ixz = (par[model.parameters.index(n)] for n in ("Ixx", "Iyy", "Izz", "Ixz"))
    assert model.states.names == ["u", "v", "w", "x", "y", "z", "p", "q", "r", "phi", "theta",
                                  "psi"]  # FLIGHT's state vector
    for _ in range(300):
        s, x = random_flat_state(model)
        loads, u = random_loads(model)
        got = model.dynamics(x, u)
        trans, euler = flat_oracle(s, loads, mass)
        lmn = [loads[k] for k in ("L", "M", "N")]
        pqr = [s[k] for k in ("p", "q", "r")]
        rot = inertia_oracle_5_43(Ixx, Iyy, Izz, Ixz, *lmn, *pqr)
        np.testing.assert_allclose(rot, inertia_oracle_slide(Ixx, Iyy, Izz, Ixz, *lmn, *pqr),
                                   rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(got, np.concatenate([trans, rot, euler]), rtol=1e-11,
                                   atol=1e-11)


def test_general_inertia_tensor_obeys_eulers_equation():
    """With I_xy, I_yz != 0: I omega_dot + omega x (I omega) = M (eq. 5.29) exactly."""
    inertia = (3000.0, 5000.0, 7000.0, 300.0, -150.0, 80.0)
    model = flat_earth_model(direct_load_aircraft(inertia=inertia))
    Ixx, Iyy, Izz, Ixz, Ixy, Iyz = inertia
    tensor = np.array([[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]])
    for _ in range(100):
        _, x = random_flat_state(model)
        loads, u = random_loads(model)
        w = x[6:9]
        wdot = model.dynamics(x, u)[6:9]
        moment = [loads[k] for k in ("L", "M", "N")]
        np.testing.assert_allclose(tensor @ wdot + np.cross(w, tensor @ w), moment,
                                   rtol=1e-10, atol=1e-8)


@pytest.mark.parametrize("frame", ["stability", "aero"])
def test_forces_given_in_stability_and_aerodynamic_axes(frame):
    """Lift/drag/side force [-D, C, -L] carried into body axes (eq. 3.18-3.19)."""
    body = flat_earth_model(direct_load_aircraft("body"))
    other = flat_earth_model(direct_load_aircraft(frame))
    for _ in range(50):
        s, x = random_flat_state(body)
        loads, u = random_loads(body)
        out = body.output_dict(x, u)
        a, b = out["alpha"], out["beta"] if frame == "aero" else 0.0
        d, c, lift = -loads["X"], loads["Y"], -loads["Z"]
        # textbook body components of drag, side force and lift
        if frame == "stability":
            fb = [-d * cos(a) + lift * sin(a), c, -d * sin(a) - lift * cos(a)]
        else:
            fb = [-d * cos(a) * cos(b) - c * cos(a) * sin(b) + lift * sin(a),
                  -d * sin(b) + c * cos(b),
                  -d * sin(a) * cos(b) - c * sin(a) * sin(b) - lift * cos(a)]
        u_body = body.input_vector({**loads, "X": fb[0], "Y": fb[1], "Z": fb[2]})
        np.testing.assert_allclose(other.dynamics(x, u), body.dynamics(x, u_body), rtol=1e-10,
                                   atol=1e-9)


def test_constant_wind_changes_only_the_kinematics():
    """Same air-relative velocity, same aerodynamic state: only x_dot differs by the wind."""
    ac = load_aircraft("bizjet")
    model = flat_earth_model(ac)
    x_calm = model.state_vector(u=100.0, w=5.0, z=-3000.0, theta=0.05)
    x_wind = model.state_vector(u=100.0 + 10.0 * cos(0.05), w=5.0 + 10.0 * sin(0.05),
                                z=-3000.0, theta=0.05)
    u = model.input_vector(throttle=0.3, stabilator=-0.03)
    p_wind = model.parameter_vector(wind_N=10.0)
    calm, windy = model.dynamics(x_calm, u), model.dynamics(x_wind, u, p_wind)
    np.testing.assert_allclose(model.output(x_wind, u, p_wind)[:8], model.output(x_calm, u)[:8],
                               rtol=1e-12)
    np.testing.assert_allclose(windy[3], calm[3] + 10.0, rtol=1e-12)
    for i in (6, 7, 8, 9, 10, 11):  # rates and attitude rates unchanged
        assert windy[i] == pytest.approx(calm[i], rel=1e-10, abs=1e-12)


def test_rotating_earth_translational_equations_match_eq_5_21_to_5_26():
    ac = direct_load_aircraft()
    model = rotating_earth_model(ac)
    par = model.default_parameters
    m, w_t, mu = (par[model.parameters.index(n)] for n in ("mass", "Omega_t", "mu"))
    for _ in range(200):
        s = {"V_N": RNG.uniform(-200, 200), "V_E": RNG.uniform(-200, 200),
             "V_D": RNG.uniform(-50, 50), "delta": RNG.uniform(-1.4, 1.4),
             "tau": RNG.uniform(-3, 3), "R": 6371000 + RNG.uniform(100, 1e4),
             "p": RNG.uniform(-1, 1), "q": RNG.uniform(-1, 1), "r": RNG.uniform(-1, 1),
             "phi": RNG.uniform(-3, 3), "theta": RNG.uniform(-1.4, 1.4),
             "psi": RNG.uniform(-3, 3)}
        x = model.state_vector(s)
        loads, u = random_loads(model)
        got = model.dynamics(x, u)
        vn, ve, vd, d, R = s["V_N"], s["V_E"], s["V_D"], s["delta"], s["R"]
        from symfd.attitude import dcm_from_euler
        f_e = dcm_from_euler(s["phi"], s["theta"], s["psi"]).T @ [loads["X"], loads["Y"],
                                                                     loads["Z"]]
        f_e = f_e + [0, 0, m * mu / R**2]  # eq. 4.4
        want = [
            f_e[0] / m - 2 * w_t * ve * sin(d) - w_t**2 * R * sin(d) * cos(d)
            - (ve**2 * tan(d) - vn * vd) / R,  # eq. 5.21
            f_e[1] / m + 2 * w_t * (vd * cos(d) + vn * sin(d)) + ve / R * (vn * tan(d) + vd),
            f_e[2] / m - 2 * w_t * ve * cos(d) - w_t**2 * R * cos(d) ** 2
            - (ve**2 + vn**2) / R,  # eq. 5.23
            vn / R, ve / (R * cos(d)), -vd,  # eq. 5.24-5.26
        ]
        np.testing.assert_allclose(got[:6], want, rtol=1e-10, atol=1e-10)


def test_rotating_earth_attitude_kinematics_match_eq_5_46_to_5_51():
    model = rotating_earth_model(direct_load_aircraft())
    w_t = model.default_parameters[model.parameters.index("Omega_t")]
    for _ in range(200):
        vals = dict(V_N=RNG.uniform(-200, 200), V_E=RNG.uniform(-200, 200), V_D=0.0,
                    delta=RNG.uniform(-1.4, 1.4), tau=RNG.uniform(-3, 3), R=6.4e6,
                    p=RNG.uniform(-1, 1), q=RNG.uniform(-1, 1), r=RNG.uniform(-1, 1),
                    phi=RNG.uniform(-3, 3), theta=RNG.uniform(-1.4, 1.4), psi=RNG.uniform(-3, 3))
        x = model.state_vector(vals)
        _, u = random_loads(model)
        got = model.dynamics(x, u)[9:12]
        d, ph, th, ps = vals["delta"], vals["phi"], vals["theta"], vals["psi"]
        dd, taud = vals["V_N"] / vals["R"], vals["V_E"] / (vals["R"] * cos(d))
        w = taud + w_t
        pt = (vals["p"] + cos(th) * sin(ps) * dd
              - (cos(d) * cos(ps) * cos(th) + sin(d) * sin(th)) * w)
        qt = (vals["q"] + (sin(ps) * sin(th) * sin(ph) + cos(ps) * cos(ph)) * dd
              - (cos(d) * (cos(ps) * sin(th) * sin(ph) - sin(ps) * cos(ph))
                 - sin(d) * cos(th) * sin(ph)) * w)
        rt = (vals["r"] + (sin(ps) * cos(ph) * sin(th) - cos(ps) * sin(ph)) * dd
              - (cos(d) * (sin(ps) * sin(ph) + cos(ps) * sin(th) * cos(ph))
                 - sin(d) * cos(th) * cos(ph)) * w)
        want = [pt + sin(ph) * tan(th) * qt + cos(ph) * tan(th) * rt,
                cos(ph) * qt - sin(ph) * rt,
                sin(ph) / cos(th) * qt + cos(ph) / cos(th) * rt]
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


def test_point_mass_model_matches_eq_4_18_to_4_20():
    model = point_mass_model(load_aircraft("bizjet"))
    par = model.default_parameters
    m, mu = par[0], par[2]
    for _ in range(100):
        V, gam, R = RNG.uniform(60, 250), RNG.uniform(-0.5, 0.5), 6371000 + RNG.uniform(0, 1e4)
        u = model.input_vector(alpha=RNG.uniform(-0.05, 0.15), throttle=0.0,
                               stabilator=RNG.uniform(-0.05, 0.05))
        x = [V, gam, R]
        out = model.output_dict(x, u)
        g = mu / R**2
        want = [(-out["drag"] - m * g * sin(gam)) / m,  # eq. 4.19
                (out["lift"] - m * g * cos(gam) * (1 - V**2 / (g * R))) / (m * V),  # eq. 4.20
                V * sin(gam)]  # eq. 4.18
        np.testing.assert_allclose(model.dynamics(x, u), want, rtol=1e-11, atol=1e-12)


def test_quaternion_and_dcm_models_equal_the_euler_model_pointwise():
    ac = load_aircraft("bizjet")
    euler = flat_earth_model(ac)
    from symfd.attitude import dcm_from_euler, quat_derivative, quat_from_euler
    quat = flat_earth_model(ac, attitude="quaternion")
    dcm = flat_earth_model(ac, attitude="dcm")
    for _ in range(50):
        s, x = random_flat_state(euler)
        u = euler.input_vector(throttle=RNG.uniform(0, 1), stabilator=RNG.uniform(-0.1, 0.1),
                               aileron=RNG.uniform(-0.1, 0.1), rudder=RNG.uniform(-0.1, 0.1))
        q0 = quat_from_euler(s["phi"], s["theta"], s["psi"])
        xq = np.concatenate([x[:9], q0])
        xd = np.concatenate([x[:9], dcm_from_euler(s["phi"], s["theta"], s["psi"]).ravel()])
        fe, fq, fd = euler.dynamics(x, u), quat.dynamics(xq, u), dcm.dynamics(xd, u)
        np.testing.assert_allclose(fq[:9], fe[:9], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(fd[:9], fe[:9], rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(fq[9:], quat_derivative(q0, *x[6:9]), atol=1e-14)


def test_models_are_named_casadi_functions_usable_symbolically():
    model = flat_earth_model(load_aircraft("bizjet"))
    assert model.f.name() == "bizjet_dynamics"
    assert model.f.name_in() == ["x", "u", "p"] and model.f.name_out() == ["xdot"]
    assert model.h.name() == "bizjet_outputs"
    xs = ca.SX.sym("x", 12)
    out = model.dynamics(xs, model.input_vector(throttle=0.5))
    assert isinstance(out, ca.SX) and out.shape == (12, 1)
    for name in ("airspeed", "alpha", "beta", "mach", "qbar", "h", "gamma", "chi", "n_x", "n_y",
                 "n_z"):
        assert name in model.outputs
    for att, extra in (("quaternion", ("e0", "e3")), ("dcm", ("h11", "h33"))):
        m = flat_earth_model(load_aircraft("bizjet"), attitude=att)
        assert all(e in m.states for e in extra)
        assert all(e in m.outputs for e in ("phi", "theta", "psi"))


def test_level_flight_load_factor_is_minus_one():
    """n = specific force / g0: with thrust and aero balancing weight, n_z = -cos(theta)."""
    model = flat_earth_model(direct_load_aircraft())
    m = model.default_parameters[0]
    theta = 0.0
    x = model.state_vector(u=100.0, z=-1000.0, theta=theta)
    u = model.input_vector(Z=-m * G)
    out = model.output_dict(x, u)
    assert out["n_z"] == pytest.approx(-1.0, rel=1e-12)
    assert out["load_factor"] == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(model.dynamics(x, u)[:3], 0.0, atol=1e-12)


# ------------------------------------------------------------------ bad input

def test_bad_model_input_gives_clear_errors():
    model = flat_earth_model(load_aircraft("bizjet"))
    u = model.input_vector(throttle=0.5)
    with pytest.raises(AtmosphereError, match=r"altitude -500.0 m is outside"):
        model.dynamics(model.state_vector(u=100.0, z=500.0), u)
    with pytest.raises(AirDataError, match="airspeed is 0 m/s"):
        model.dynamics(model.state_vector(z=-1000.0), u)
    with pytest.raises(SingularityError, match="theta = .*90.000000 deg"):
        model.dynamics(model.state_vector(u=100.0, z=-1000.0, theta=math.pi / 2), u)
    with pytest.raises(ModelError, match="parameter mass = -1 kg"):
        model.dynamics(model.state_vector(u=100.0, z=-1000.0), u, model.parameter_vector(mass=-1))
    with pytest.raises(ModelError, match="positive definite"):
        model.dynamics(model.state_vector(u=100.0, z=-1000.0), u,
                       model.parameter_vector(Ixz=1e6))
    with pytest.raises(ModelError, match=r"expected a state vector of 12 entries \(u, v, w"):
        model.dynamics(np.zeros(13), u)
    with pytest.raises(ModelError, match="unknown state 'alpha': expected one of u, v, w"):
        model.state_vector(alpha=0.1)
    with pytest.raises(ModelError, match="non-finite state value"):
        model.dynamics(model.state_vector(u=np.nan, z=-1000.0), u)
    with pytest.raises(ModelError, match="unknown attitude form 'euler321'"):
        flat_earth_model(load_aircraft("bizjet"), attitude="euler321")
    with pytest.raises(ModelError, match="unknown setting"):
        flat_earth_model(load_aircraft("bizjet"), settings={"landing_gear": 1})
