"""Frames: the seed's closed forms reproduced from the chain machinery.

The closed forms typed in this file are the test oracle (equation numbers of
the summary seed 001); the library builds the same quantities from rotation
sequences only.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symfd import backend as bk
from symfd.errors import FrameError
from symfd.frames import (
    Coordinate,
    Frame,
    FrameTree,
    OriginMotion,
    Rotation,
    T_x,
    T_y,
    T_z,
    point_acceleration,
    standard_frames,
    transform,
)

TREE = standard_frames()
SYMBOLS = TREE.symbols()
NAMES = list(SYMBOLS)
RNG = np.random.default_rng(20261213)
N_POINTS = 200


def evaluate(expr, values):
    """Evaluate an SX expression of tree symbols; missing symbols get random values."""
    f = ca.Function("evaluate", [SYMBOLS[n] for n in NAMES], [ca.SX(expr)], NAMES, ["out"])
    return np.array(f(**{n: values.get(n, 0.0) for n in NAMES})["out"].full())


def random_values():
    vals = {n: RNG.uniform(-3.0, 3.0) for n in NAMES}
    vals["theta"] = RNG.uniform(-1.5, 1.5)
    vals["R"] = RNG.uniform(6.3e6, 6.5e6)
    vals["Omega_t"] = 7.2921159e-5 * RNG.uniform(0.5, 2)
    return vals


def assert_close_everywhere(built, oracle, atol=1e-12, n=N_POINTS):
    """``built`` (SX) equals ``oracle(values)`` at ``n`` random points."""
    f = ca.Function("built", [SYMBOLS[k] for k in NAMES], [ca.SX(built)], NAMES, ["out"])
    for _ in range(n):
        vals = random_values()
        got = np.array(f(**vals)["out"].full())
        want = np.asarray(oracle(vals), dtype=float).reshape(got.shape)
        np.testing.assert_allclose(got, want, rtol=0, atol=atol * max(1.0, np.max(np.abs(want))))


# ---------------------------------------------------------------- elementary

@pytest.mark.parametrize("fun, oracle", [
    (T_x, lambda c, s: [[1, 0, 0], [0, c, s], [0, -s, c]]),  # eq. 3.1
    (T_y, lambda c, s: [[c, 0, -s], [0, 1, 0], [s, 0, c]]),  # eq. 3.2
    (T_z, lambda c, s: [[c, s, 0], [-s, c, 0], [0, 0, 1]]),  # eq. 3.3
])
def test_elementary_rotations_match_eq_3_1_to_3_3_for_every_input_type(fun, oracle):
    a = 0.7
    want = np.array(oracle(math.cos(a), math.sin(a)))
    np.testing.assert_allclose(fun(a), want, atol=1e-15)
    x = ca.SX.sym("x")
    sx = fun(x)
    assert isinstance(sx, ca.SX)
    np.testing.assert_allclose(ca.Function("f", [x], [sx])(a).full(), want, atol=1e-15)
    mx_sym = ca.MX.sym("y")
    mx = fun(mx_sym)
    assert isinstance(mx, ca.MX)
    np.testing.assert_allclose(ca.Function("g", [mx_sym], [mx])(a).full(), want, atol=1e-15)
    dm = fun(ca.DM(a))
    assert isinstance(dm, ca.DM)
    np.testing.assert_allclose(dm.full(), want, atol=1e-15)
    angles = np.array([0.1, a, -2.0])
    stack = fun(angles)
    assert stack.shape == (3, 3, 3)
    np.testing.assert_allclose(stack[1], want, atol=1e-15)


def test_passive_rotation_gives_components_in_the_new_frame():
    # A vector along x_i, frame rotated +90 deg about z: in the new frame it points along -y_j.
    np.testing.assert_allclose(T_z(math.pi / 2) @ [1.0, 0, 0], [0, -1.0, 0], atol=1e-15)


# ---------------------------------------------------------- closed forms (3.x)

def test_T_bE_matches_eq_3_14_entry_by_entry():
    def oracle(v):
        ph, th, ps = v["phi"], v["theta"], v["psi"]
        c, s = math.cos, math.sin
        return [[c(th) * c(ps), c(th) * s(ps), -s(th)],
                [s(ph) * s(th) * c(ps) - c(ph) * s(ps), s(ph) * s(th) * s(ps) + c(ph) * c(ps),
                 s(ph) * c(th)],
                [c(ph) * s(th) * c(ps) + s(ph) * s(ps), c(ph) * s(th) * s(ps) - s(ph) * c(ps),
                 c(ph) * c(th)]]
    assert_close_everywhere(TREE.transform("b", "E"), oracle)


def test_T_EC_matches_eq_3_11():
    def oracle(v):
        d, t = v["delta"], v["tau"]
        c, s = math.cos, math.sin
        return [[-s(d) * c(t), -s(d) * s(t), c(d)],
                [-s(t), c(t), 0.0],
                [-c(d) * c(t), -c(d) * s(t), -s(d)]]
    assert_close_everywhere(TREE.transform("E", "C"), oracle)


def test_T_CI_matches_eq_3_9():
    def oracle(v):
        w = v["Omega_t"] * v["t"]
        return [[math.cos(w), math.sin(w), 0], [-math.sin(w), math.cos(w), 0], [0, 0, 1]]
    assert_close_everywhere(TREE.transform("C", "I"), oracle)


def test_T_aE_matches_eq_3_17():
    def oracle(v):
        m, g, x = v["mu_a"], v["gamma_a"], v["chi_a"]
        c, s = math.cos, math.sin
        return [[c(g) * c(x), c(g) * s(x), -s(g)],
                [-s(m) * s(g) * c(x) - c(m) * s(x), -s(m) * s(g) * s(x) + c(m) * c(x),
                 -s(m) * c(g)],
                [c(m) * s(g) * c(x) - s(m) * s(x), c(m) * s(g) * s(x) + s(m) * c(x), c(m) * c(g)]]
    assert_close_everywhere(TREE.transform("a_E", "E"), oracle)


def test_T_ab_matches_eq_3_19():
    def oracle(v):
        a, b = v["alpha"], v["beta"]
        c, s = math.cos, math.sin
        return [[c(b) * c(a), s(b), c(b) * s(a)],
                [-s(b) * c(a), c(b), -s(b) * s(a)],
                [-s(a), 0.0, c(a)]]
    assert_close_everywhere(TREE.transform("a", "b"), oracle)


def test_T_Sb_is_minus_alpha_about_y():
    assert_close_everywhere(TREE.transform("S", "b"), lambda v: T_y(-v["alpha"]))


def test_trajectory_frame_matches_exam_T_ET():
    # Section 3.2.6: T_ET = T_z(-chi) T_y(-gamma)
    def oracle(v):
        return T_z(-v["chi"]) @ T_y(-v["gamma"])
    assert_close_everywhere(TREE.transform("E", "T"), oracle)


def test_unit_vectors_of_section_5_2_2():
    y_e_b = TREE.transform("b", "E") @ ca.DM([0, 1, 0])
    z_i_b = TREE.transform("b", "I") @ ca.DM([0, 0, 1])

    def y_oracle(v):
        ph, th, ps = v["phi"], v["theta"], v["psi"]
        c, s = math.cos, math.sin
        return [c(th) * s(ps), s(ps) * s(th) * s(ph) + c(ps) * c(ph),
                s(ps) * c(ph) * s(th) - c(ps) * s(ph)]

    def z_oracle(v):
        ph, th, ps, d = v["phi"], v["theta"], v["psi"], v["delta"]
        c, s = math.cos, math.sin
        return [c(d) * c(ps) * c(th) + s(d) * s(th),
                c(d) * (c(ps) * s(th) * s(ph) - s(ps) * c(ph)) - s(d) * c(th) * s(ph),
                c(d) * (s(ps) * s(ph) + c(ps) * s(th) * c(ph)) - s(d) * c(th) * c(ph)]
    assert_close_everywhere(y_e_b, y_oracle)
    assert_close_everywhere(z_i_b, z_oracle)


# --------------------------------------------------------- angular velocities

def test_Omega_EC_matches_eq_5_9():
    def oracle(v):
        return [v["tau_dot"] * math.cos(v["delta"]), -v["delta_dot"],
                -v["tau_dot"] * math.sin(v["delta"])]
    assert_close_everywhere(TREE.angular_velocity("E", "C", expressed_in="E"), oracle)


def test_Omega_CI_in_E_matches_eq_5_6():
    def oracle(v):
        return [v["Omega_t"] * math.cos(v["delta"]), 0.0, -v["Omega_t"] * math.sin(v["delta"])]
    assert_close_everywhere(TREE.angular_velocity("C", "I", expressed_in="E"), oracle)


def test_Omega_bE_is_L_times_euler_rates_eq_5_39():
    def oracle(v):
        ph, th = v["phi"], v["theta"]
        c, s = math.cos, math.sin
        L = np.array([[1, 0, -s(th)], [0, c(ph), s(ph) * c(th)], [0, -s(ph), c(ph) * c(th)]])
        return L @ [v["phi_dot"], v["theta_dot"], v["psi_dot"]]
    assert_close_everywhere(TREE.angular_velocity("b", "E"), oracle)


def test_earth_rotation_removed_from_body_rates_eq_5_38():
    # p~ = p - Omega_EI^b (eq. 5.37); Omega_EI^b from the chain vs the seed's closed form.
    def oracle(v):
        ph, th, ps, d = v["phi"], v["theta"], v["psi"], v["delta"]
        c, s = math.cos, math.sin
        w = v["tau_dot"] + v["Omega_t"]
        dd = v["delta_dot"]
        p_corr = c(th) * s(ps) * dd - (c(d) * c(ps) * c(th) + s(d) * s(th)) * w
        q_corr = ((s(ps) * s(th) * s(ph) + c(ps) * c(ph)) * dd
                  - (c(d) * (c(ps) * s(th) * s(ph) - s(ps) * c(ph)) - s(d) * c(th) * s(ph)) * w)
        r_corr = ((s(ps) * c(ph) * s(th) - c(ps) * s(ph)) * dd
                  - (c(d) * (s(ps) * s(ph) + c(ps) * s(th) * c(ph)) - s(d) * c(th) * c(ph)) * w)
        return [-p_corr, -q_corr, -r_corr]  # Omega_EI^b = p - p~
    assert_close_everywhere(TREE.angular_velocity("E", "I", expressed_in="b"), oracle)


def test_angular_velocities_add_along_the_chain():
    total = TREE.angular_velocity("a", "I", expressed_in="E")
    parts = (TREE.angular_velocity("a", "b", expressed_in="E")
             + TREE.angular_velocity("b", "E", expressed_in="E")
             + TREE.angular_velocity("E", "I", expressed_in="E"))
    assert_close_everywhere(total - parts, lambda v: [0.0, 0.0, 0.0])
    assert_close_everywhere(TREE.angular_velocity("b", "a", expressed_in="a")
                            + TREE.angular_velocity("a", "b"),
                            lambda v: [0.0, 0.0, 0.0])


PAIRS = [("b", "E"), ("a", "E"), ("E", "I"), ("a_E", "b"), ("K", "S"), ("b", "I"), ("C", "T")]


@pytest.mark.parametrize("a, b", PAIRS)
def test_angular_velocity_is_vee_of_minus_Tdot_Tt(a, b):
    """Omega_ab^a = vee(-dT_ab/dt T_ab^T), dT/dt by CasADi's own differentiation."""
    T = TREE.transform(a, b)
    coords = TREE.coordinates
    q = ca.vertcat(*[c.symbol for c in coords])
    qdot = ca.vertcat(*[c.rate for c in coords])
    tdot = ca.reshape(ca.jtimes(ca.reshape(T, 9, 1), q, qdot), 3, 3)
    w_skew = -tdot @ T.T
    vee = ca.vertcat(w_skew[2, 1], w_skew[0, 2], w_skew[1, 0])
    assert_close_everywhere(TREE.angular_velocity(a, b) - vee, lambda v: [0.0, 0.0, 0.0],
                            n=50)


# ------------------------------------------------------------- transport theorem

def test_pilot_velocity_worked_example_of_section_3_3():
    theta = Coordinate.create("theta")
    earth = Frame("E")
    body = Frame("b", earth, (Rotation("y", theta.symbol),), (theta,),
                 origin=OriginMotion(position=ca.DM([5e3, 0, -11e3]),
                                     velocity=ca.DM([200.0, 0, 0]), acceleration=ca.DM.zeros(3)))
    terms = FrameTree.of([earth, body]).velocity("b", "E", r=[10.0, 0.0, -5.0])
    f = ca.Function("pilot", [theta.symbol, theta.rate], [terms.total, terms.rotation],
                    ["theta", "theta_dot"], ["v", "rotation"])
    out = f(theta=math.radians(10), theta_dot=math.radians(5))
    v = np.array(out["v"]).ravel()
    np.testing.assert_allclose(v, [199.4188, 0.0, -0.78364], atol=5e-5)
    np.testing.assert_allclose(np.array(out["rotation"]).ravel()[0], -0.5812, atol=5e-5)


def test_velocity_of_E_origin_in_C_is_eq_5_16():
    terms = TREE.velocity("E", "C", r=[0.0, 0.0, 0.0], expressed_in="E")

    def oracle(v):
        return [v["R"] * v["delta_dot"], v["R"] * v["tau_dot"] * math.cos(v["delta"]),
                -v["R_dot"]]
    assert_close_everywhere(terms.total, oracle, atol=1e-10)


def test_coriolis_and_centripetal_terms_of_the_exam_in_section_4_1():
    """2 Omega x V and Omega x (Omega x r) in E components, from the chain (eq. 5.12-5.13)."""
    vn, ve, vd = (ca.SX.sym(n) for n in ("V_N", "V_E", "V_D"))
    t_ce = TREE.transform("C", "E")
    r_c = t_ce @ ca.vertcat(0, 0, -SYMBOLS["R"])
    v_c = t_ce @ ca.vertcat(vn, ve, vd)
    terms = TREE.acceleration("C", "I", r=r_c, r_dot=v_c, expressed_in="E")
    f = ca.Function("terms", [SYMBOLS["Omega_t"], SYMBOLS["delta"], SYMBOLS["tau"], SYMBOLS["R"],
                              SYMBOLS["t"], vn, ve, vd],
                    [terms.coriolis, terms.centripetal, terms.tangential])
    for _ in range(100):
        w, d, tau, R, t = 7.29e-5, RNG.uniform(-1.5, 1.5), RNG.uniform(-3, 3), 6.4e6, 1e3
        n, e, dn = RNG.uniform(-300, 300, 3)
        cor, cen, tan = (np.array(x).ravel() for x in f(w, d, tau, R, t, n, e, dn))
        want_cor = 2 * w * np.array([e * math.sin(d), -(dn * math.cos(d) + n * math.sin(d)),
                                     e * math.cos(d)])
        want_cen = w**2 * R * math.cos(d) * np.array([math.sin(d), 0, math.cos(d)])
        np.testing.assert_allclose(cor, want_cor, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(cen, want_cen, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(tan, 0.0, atol=1e-15)  # constant Earth rate


def test_point_acceleration_terms_for_a_carousel():
    # Point moving radially outward at 1 m/s on a disc spinning at 2 rad/s about z.
    omega, r, r_dot = np.array([0, 0, 2.0]), np.array([3.0, 0, 0]), np.array([1.0, 0, 0])
    terms = point_acceleration(r, r_dot, np.zeros(3), np.zeros(3), omega, np.zeros(3))
    np.testing.assert_allclose(terms.centripetal, [-12.0, 0, 0])  # -w^2 r
    np.testing.assert_allclose(terms.coriolis, [0, 4.0, 0])  # 2 w v
    np.testing.assert_allclose(terms.total, [-12.0, 4.0, 0])


# ---------------------------------------------------------------- properties

ALL_NAMES = TREE.names
_T_FUNCS = {}


def _numeric_transform(a, b):
    key = (a, b)
    if key not in _T_FUNCS:
        _T_FUNCS[key] = ca.Function(f"T_{a}{b}", [SYMBOLS[n] for n in NAMES],
                                    [TREE.transform(a, b)], NAMES, ["T"])
    return _T_FUNCS[key]


angles = st.floats(-math.pi, math.pi, allow_nan=False)
frame_names = st.sampled_from(ALL_NAMES)


@settings(max_examples=60, deadline=None)
@given(frame_names, frame_names, frame_names, st.lists(angles, min_size=len(NAMES),
                                                      max_size=len(NAMES)))
def test_transforms_are_rotations_and_compose(a, b, c, values):
    vals = dict(zip(NAMES, values, strict=True))
    ev = lambda x, y: np.array(_numeric_transform(x, y)(**vals)["T"].full())  # noqa: E731
    t_ab, t_bc, t_ac, t_ba = ev(a, b), ev(b, c), ev(a, c), ev(b, a)
    np.testing.assert_allclose(t_ab @ t_ab.T, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(t_ab) - 1.0) < 1e-12
    np.testing.assert_allclose(t_ab @ t_bc, t_ac, atol=1e-12)
    np.testing.assert_allclose(t_ab, t_ba.T, atol=1e-12)


# ---------------------------------------------------------------- bad input

def test_unknown_frame_names_both_frames():
    with pytest.raises(FrameError, match=r"'body'.*'E'.*unknown frame 'body'"):
        TREE.transform("body", "E")
    with pytest.raises(FrameError, match="expected one of I, C, E, b"):
        TREE["x"]


def test_disconnected_frames_name_both_frames_and_roots():
    other = Frame("F")
    moon = Frame("M", other, (Rotation("z", 0.3),))
    with pytest.raises(FrameError, match=r"'b' and 'M' are not connected.*rooted at 'I'.*'F'"):
        transform(TREE["b"], moon)


def test_undeclared_symbol_in_a_rotation_is_rejected():
    x = ca.SX.sym("mystery")
    with pytest.raises(FrameError, match="'mystery' is neither a coordinate nor a declared"):
        Frame("Z", TREE["b"], (Rotation("x", x),))


def test_bad_rotation_axis_and_sign():
    with pytest.raises(FrameError, match="unknown rotation axis 'w'"):
        Rotation("w", 1.0)
    with pytest.raises(FrameError, match=r"sign must be \+1 or -1, got 2"):
        Rotation("x", 1.0, 2)


def test_duplicate_names_in_a_chain_are_rejected():
    with pytest.raises(FrameError, match="already used by an ancestor"):
        Frame("E", TREE["b"], (Rotation("x", 0.1),))


def test_velocity_requires_an_ancestor_reference():
    with pytest.raises(FrameError, match="'a_E' is not an ancestor of 'b'"):
        TREE.velocity("b", "a_E", r=[0, 0, 0])


def test_numeric_frames_work_without_symbols():
    root = Frame("N")
    sensor = Frame("s", root, (Rotation("z", 0.25), Rotation("y", -0.1)))
    np.testing.assert_allclose(FrameTree.of([root, sensor]).transform("s", "N"),
                               T_y(-0.1) @ T_z(0.25), atol=1e-15)
    assert bk.to_numpy(sensor.angular_velocity_from_parent()).tolist() == [0.0, 0.0, 0.0]
