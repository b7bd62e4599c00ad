"""Tests of symfd.atmosphere against published US76 values and independent physics."""

from __future__ import annotations

import math
import warnings

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symfd.atmosphere import (
    GAMMA,
    M0,
    R_AIR,
    R_STAR,
    Atmosphere,
    AtmosphereState,
    ConstantAtmosphere,
    OverriddenAtmosphere,
    StandardAtmosphere1976,
    TableAtmosphere,
    geometric_altitude,
    geopotential_altitude,
    get_atmosphere,
    override,
)
from symfd.errors import AtmosphereError

G0 = 9.80665
US76 = StandardAtmosphere1976()
# Interior layer boundaries of US76 Table 4, geopotential [m'].
BOUNDARIES_H = (11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0)
FIELDS = ("temperature", "pressure", "density", "speed_of_sound")


def unit_of_last_digit(value: float, significant: int) -> float:
    """One unit in the last of ``significant`` printed digits of ``value``."""
    return 10.0 ** (math.floor(math.log10(abs(value))) - significant + 1)


def us76_function() -> ca.Function:
    h = ca.SX.sym("h")
    s = US76.properties(h)
    return ca.Function(
        "us76_test", [h], [s.temperature, s.pressure, s.density, s.speed_of_sound],
        ["h"], list(FIELDS),
    )


def away_from_boundaries(n: int, margin: float) -> np.ndarray:
    """``n`` geometric altitudes in (0, 86 km) at least ``margin`` [m'] from layer bases."""
    H = np.linspace(100.0, geopotential_altitude(86000.0) - 100.0, n)
    keep = np.all(np.abs(H[:, None] - np.array(BOUNDARIES_H)[None, :]) > margin, axis=1)
    return geometric_altitude(H[keep])


# --- published values ----------------------------------------------------------------------
def test_sea_level_values():
    s = US76.properties(0.0)
    assert s.temperature == pytest.approx(288.15, abs=1e-12)
    assert s.pressure == pytest.approx(101325.0, abs=1e-9)
    assert round(s.density, 4) == 1.2250
    assert s.speed_of_sound == pytest.approx(340.294, abs=1e-3)


def test_tropopause_at_11km_geopotential():
    h = geometric_altitude(11000.0)
    assert h == pytest.approx(11019.0, abs=0.1)  # US76 Table I
    assert US76.properties(h).temperature == pytest.approx(216.65, abs=1e-9)


# Layer bases, geopotential altitude (US76 Table 4 and Table I): T [K] printed exactly,
# P [Pa] with 5 significant digits -> tolerance half a unit in the last digit.
@pytest.mark.parametrize(
    ("H", "T", "P"),
    [
        (11000.0, 216.65, 2.2632e4),
        (20000.0, 216.65, 5.4749e3),
        (32000.0, 228.65, 8.6802e2),
        (47000.0, 270.65, 1.1091e2),
        (51000.0, 270.65, 6.6939e1),
        (71000.0, 214.65, 3.9564e0),
    ],
)
def test_layer_base_values(H, T, P):
    s = US76.properties(geometric_altitude(H))
    assert s.temperature == pytest.approx(T, abs=1e-9)
    assert s.pressure == pytest.approx(P, abs=0.5 * unit_of_last_digit(P, 5))


def test_density_at_11km_geopotential():
    # US76 Table I: rho = 3.6392E-01 kg/m^3 at H = 11 km'.
    assert US76.properties(geometric_altitude(11000.0)).density == pytest.approx(
        0.36392, abs=0.5e-5)


# Geometric altitude table (US76 Table I), printed to 6 digits for T and 5 for P, rho, a
# (4 for rho at 86 km). Tolerance: one unit in the last printed digit (rounding plus the
# last-digit arithmetic of the 1976 tabulation; a few entries sit 0.5-1 unit from the
# defining equations).
US76_TABLE = [
    # z [m], T [K], P [Pa], rho [kg/m^3], a [m/s]
    (5000.0, 255.676, 5.4048e4, 7.3643e-1, 320.55),
    (15000.0, 216.650, 1.2111e4, 1.9476e-1, 295.07),
    (25000.0, 221.552, 2.5492e3, 4.0084e-2, 298.39),
    (40000.0, 250.350, 2.8714e2, 3.9957e-3, 317.19),
    (50000.0, 270.650, 7.9779e1, 1.0269e-3, 329.80),
    (60000.0, 247.021, 2.1958e1, 3.0968e-4, 315.07),
    (75000.0, 208.399, 2.3881e0, 3.9921e-5, 289.40),
    (86000.0, 186.87, 3.7338e-1, 6.958e-6, 274.10),
]


@pytest.mark.parametrize(("z", "T", "P", "rho", "a"), US76_TABLE)
def test_geometric_table_values(z, T, P, rho, a):
    s = US76.properties(z)
    t_digits, rho_digits = (5, 4) if z == 86000.0 else (6, 5)
    assert s.temperature == pytest.approx(T, abs=unit_of_last_digit(T, t_digits))
    assert s.pressure == pytest.approx(P, abs=unit_of_last_digit(P, 5))
    assert s.density == pytest.approx(rho, abs=unit_of_last_digit(rho, rho_digits))
    assert s.speed_of_sound == pytest.approx(a, abs=unit_of_last_digit(a, 5))


def test_geopotential_conversion_round_trip():
    h = np.linspace(-5000.0, 86000.0, 50)
    np.testing.assert_allclose(geometric_altitude(geopotential_altitude(h)), h, atol=1e-8)
    assert geopotential_altitude(86000.0) == pytest.approx(84852.0, abs=0.5)


# --- independent physics -------------------------------------------------------------------
# Table 8 of US76: M/M0 at 0.5 km steps from 80 to 86 km.
M_RATIO_TABLE = dict(zip(
    np.arange(80000.0, 86001.0, 500.0),
    (1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
     0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579),
    strict=True,
))


def test_ideal_gas_law_below_80km():
    h = np.linspace(0.0, 80000.0, 401)
    s = US76.properties(h)
    np.testing.assert_allclose(s.pressure, s.density * R_AIR * s.temperature, rtol=1e-13)


@pytest.mark.parametrize(("z", "ratio"), sorted(M_RATIO_TABLE.items()))
def test_ideal_gas_law_and_sound_speed_80_to_86km(z, ratio):
    s = US76.properties(z)
    molar_mass = M0 * ratio
    assert s.pressure == pytest.approx(s.density * R_STAR * s.temperature / molar_mass, rel=1e-12)
    assert s.speed_of_sound == pytest.approx(
        math.sqrt(GAMMA * R_STAR * s.temperature / molar_mass), rel=1e-12)


def test_speed_of_sound_below_80km():
    h = np.linspace(0.0, 80000.0, 401)
    s = US76.properties(h)
    np.testing.assert_allclose(s.speed_of_sound, np.sqrt(GAMMA * R_AIR * s.temperature),
                               rtol=1e-13)


def test_hydrostatic_equilibrium_by_finite_differences():
    # dP/dH = -rho g0 in geopotential altitude; central differences of the model itself.
    dH = 1.0
    H = geopotential_altitude(away_from_boundaries(300, margin=5.0))
    p_up = US76.properties(geometric_altitude(H + dH)).pressure
    p_dn = US76.properties(geometric_altitude(H - dH)).pressure
    rho = US76.properties(geometric_altitude(H)).density
    np.testing.assert_allclose((p_up - p_dn) / (2 * dH), -rho * G0, rtol=1e-7)


def test_hydrostatic_equilibrium_by_automatic_differentiation():
    # dP/dh = -rho g0 (r0/(r0+h))^2 in geometric altitude, everywhere incl. layer bases.
    h = ca.SX.sym("h")
    s = US76.properties(h)
    f = ca.Function("us76_dp_dh", [h], [ca.jacobian(s.pressure, h), s.density], ["h"],
                    ["dp_dh", "density"])
    z = np.concatenate([np.linspace(0.0, 86000.0, 173), geometric_altitude(np.array(BOUNDARIES_H))])
    dp, rho = (np.asarray(v).ravel() for v in f(z))
    r0 = 6356766.0
    np.testing.assert_allclose(dp, -rho * G0 * (r0 / (r0 + z)) ** 2, rtol=1e-10)


@pytest.mark.parametrize("H", BOUNDARIES_H)
def test_continuity_across_layer_boundaries(H):
    h = geometric_altitude(H)
    below, above = US76.properties(h - 1e-6), US76.properties(h + 1e-6)
    for field in FIELDS:
        assert getattr(above, field) == pytest.approx(getattr(below, field), rel=1e-9), field


def test_pressure_and_density_decrease_monotonically():
    s = US76.properties(np.linspace(0.0, 86000.0, 2000))
    assert np.all(np.diff(s.pressure) < 0.0)
    assert np.all(np.diff(s.density) < 0.0)


# --- symbolic evaluation -------------------------------------------------------------------
def test_symbolic_matches_numeric():
    f = us76_function()
    z = np.linspace(0.0, 86000.0, 517)
    numeric = US76.properties(z)
    symbolic = f(z)
    for field, value in zip(FIELDS, symbolic, strict=True):
        np.testing.assert_allclose(np.asarray(value).ravel(), getattr(numeric, field),
                                   rtol=1e-12, err_msg=field)


def test_mx_and_dm_match_numeric():
    h = ca.MX.sym("h")
    s = US76.properties(h)
    f = ca.Function("us76_mx", [h], [s.density, s.temperature], ["h"], ["density", "temperature"])
    z = np.linspace(0.0, 86000.0, 41)
    numeric = US76.properties(z)
    rho_mx, t_mx = (np.asarray(v).ravel() for v in f(z))
    np.testing.assert_allclose(rho_mx, numeric.density, rtol=1e-12)
    np.testing.assert_allclose(t_mx, numeric.temperature, rtol=1e-12)
    dm = US76.properties(ca.DM(z))
    assert isinstance(dm.density, ca.DM)
    np.testing.assert_allclose(np.asarray(dm.density).ravel(), numeric.density, rtol=1e-12)


def test_density_derivative_finite_and_matches_finite_differences():
    h = ca.SX.sym("h")
    rho = US76.properties(h).density
    f = ca.Function("us76_drho_dh", [h], [ca.jacobian(rho, h)], ["h"], ["drho_dh"])
    z = away_from_boundaries(400, margin=10.0)
    analytic = np.asarray(f(z)).ravel()
    dz = 0.5
    fd = (US76.properties(z + dz).density - US76.properties(z - dz).density) / (2 * dz)
    np.testing.assert_allclose(analytic, fd, rtol=1e-6)


def test_derivatives_finite_everywhere_including_outside_range():
    # Symbolic inputs are unchecked: value, gradient and Hessian must stay finite even far
    # outside the range, at layer boundaries, and at the range ends.
    h = ca.SX.sym("h")
    s = US76.properties(h)
    out = ca.vertcat(s.temperature, s.pressure, s.density, s.speed_of_sound)
    hess = ca.vertcat(*[ca.hessian(out[i], h)[0] for i in range(4)])
    f = ca.Function("us76_derivatives", [h], [out, ca.jacobian(out, h), hess], ["h"],
                    ["value", "jacobian", "hessian"])
    z = np.concatenate([
        np.linspace(-1e7, 1e7, 41), np.linspace(-6e3, 1.1e5, 300),
        geometric_altitude(np.array(BOUNDARIES_H)), [0.0, 86000.0, -6356766.0, 80000.0],
    ])
    for zi in z:
        for value in f(zi):
            assert np.all(np.isfinite(np.asarray(value))), zi


def test_numeric_evaluation_has_no_floating_point_warnings():
    # Every altitude evaluates its own layer's formula only (the layer's constants are
    # selected first): no invalid powers, overflow or division by zero anywhere.
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        s = US76.properties(np.linspace(0.0, 86000.0, 2001))
    assert all(np.all(np.isfinite(getattr(s, field))) for field in FIELDS)


def test_symbolic_continuation_below_zero_uses_troposphere():
    f = us76_function()
    t_below = float(f(-1000.0)[0])
    assert t_below == pytest.approx(288.15 - 6.5e-3 * geopotential_altitude(-1000.0), rel=1e-12)
    assert float(f(-1e6)[0]) == pytest.approx(float(f(-5000.0)[0]), rel=1e-15)  # held


def test_numpy_arrays_elementwise():
    z = np.array([[0.0, 11000.0], [47000.0, 86000.0]])
    s = US76.properties(z)
    for field in FIELDS:
        arr = getattr(s, field)
        assert isinstance(arr, np.ndarray) and arr.shape == z.shape
        for idx in np.ndindex(z.shape):
            assert arr[idx] == getattr(US76.properties(float(z[idx])), field)
    assert isinstance(US76.properties(1000.0).density, float)
    assert US76.properties([0.0, 1.0]).density.shape == (2,)


def test_atmosphere_function_is_named():
    f = US76.function()
    assert f.name() == "atmosphere_us_standard_atmosphere_1976"
    assert f.name_in() == ["h"]
    assert f.name_out() == list(FIELDS)
    assert float(f(0.0)[2]) == pytest.approx(US76.properties(0.0).density, rel=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.floats(min_value=0.0, max_value=86000.0), st.floats(min_value=0.0, max_value=86000.0))
def test_property_physical_and_monotone(z1, z2):
    s1, s2 = US76.properties(z1), US76.properties(z2)
    for s in (s1, s2):
        assert 180.0 < s.temperature < 290.0
        assert 0.0 < s.density <= 1.2250
        assert s.pressure == pytest.approx(s.density * R_AIR * s.temperature, rel=5e-4)
    if z1 < z2:
        assert s1.pressure >= s2.pressure and s1.density >= s2.density
    if z1 + 1.0 < z2:
        assert s1.pressure > s2.pressure and s1.density > s2.density


# --- range checks --------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("h", "match"),
    [
        (-500.0, r"altitude -500\.0 m is outside the range of US Standard Atmosphere 1976 "
                 r"\(0 to 86000 m\)"),
        (86000.5, r"altitude 86000\.5 m is outside .*0 to 86000 m"),
        (float("nan"), r"altitude nan m is not a finite number.*0 to 86000 m"),
        (float("inf"), r"altitude inf m"),
        (np.array([10.0, 90000.0, 5.0]), r"altitude 90000\.0 m is outside"),
        (ca.DM([100.0, -1.0]), r"altitude -1\.0 m is outside"),
        ("high", r"altitude must be a number.*'high'"),
    ],
)
def test_out_of_range_raises(h, match):
    with pytest.raises(AtmosphereError, match=match):
        US76.properties(h)


def test_range_ends_and_symbolic_are_accepted():
    assert US76.h_min == 0.0 and US76.h_max == 86000.0
    US76.properties(0.0)
    US76.properties(86000.0)
    US76.properties(ca.SX.sym("h"))
    assert isinstance(AtmosphereError("x"), ValueError)


# --- constant atmosphere -------------------------------------------------------------------
def test_constant_atmosphere_derives_temperature_and_pressure():
    atm = ConstantAtmosphere(density=1.225, speed_of_sound=340.294)
    s = atm.properties(12345.0)
    assert s.temperature == pytest.approx(288.15, rel=1e-5)
    assert s.pressure == pytest.approx(101325.0, rel=1e-4)
    assert s.speed_of_sound == pytest.approx(math.sqrt(GAMMA * R_AIR * s.temperature), rel=1e-14)
    assert s.pressure == pytest.approx(1.225 * R_AIR * s.temperature, rel=1e-14)


def test_constant_atmosphere_same_everywhere_all_kinds():
    atm = ConstantAtmosphere(0.9, 330.0, temperature=280.0, pressure=80000.0)
    z = np.linspace(-1e5, 1e5, 7)
    s = atm.properties(z)
    np.testing.assert_array_equal(s.density, np.full(7, 0.9))
    np.testing.assert_array_equal(s.pressure, np.full(7, 80000.0))
    np.testing.assert_array_equal(s.temperature, np.full(7, 280.0))
    h = ca.SX.sym("h")
    f = ca.Function("constant_test", [h], [atm.properties(h).speed_of_sound], ["h"], ["a"])
    assert float(f(123.0)) == 330.0
    assert float(atm.function()(5.0)[1]) == 80000.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"density": -1.0, "speed_of_sound": 340.0}, r"density .*-1\.0"),
        ({"density": 0.0, "speed_of_sound": 340.0}, r"density .*0\.0"),
        ({"density": float("nan"), "speed_of_sound": 340.0}, r"density .*nan"),
        ({"density": 1.0, "speed_of_sound": 0.0}, r"speed_of_sound .*0\.0"),
        ({"density": 1.0, "speed_of_sound": 340.0, "temperature": -5.0}, r"temperature .*-5\.0"),
        ({"density": 1.0, "speed_of_sound": 340.0, "pressure": float("inf")}, r"pressure .*inf"),
        ({"density": "x", "speed_of_sound": 340.0}, r"density .*'x'"),
        ({"density": 1.0, "speed_of_sound": 340.0, "h_min": 10.0, "h_max": 0.0}, r"10\.0"),
    ],
)
def test_constant_atmosphere_rejects_bad_values(kwargs, match):
    with pytest.raises(AtmosphereError, match=match):
        ConstantAtmosphere(**kwargs)


def test_constant_atmosphere_range_and_nan():
    atm = ConstantAtmosphere(1.0, 340.0, h_min=0.0, h_max=100.0, name="tunnel")
    with pytest.raises(AtmosphereError, match=r"altitude 150\.0 m is outside the range of tunnel"):
        atm.properties(150.0)
    with pytest.raises(AtmosphereError, match="nan"):
        ConstantAtmosphere(1.0, 340.0).properties(float("nan"))


# --- table atmosphere ----------------------------------------------------------------------
def us76_table(step: float = 1000.0) -> TableAtmosphere:
    """US76 sampled every ``step`` metres and at the layer bases (where its slopes jump)."""
    z = np.arange(0.0, 86000.0 + step / 2, step)
    z = np.union1d(z, geometric_altitude(np.array(BOUNDARIES_H)))
    s = US76.properties(z)
    return TableAtmosphere(z, s.density, s.speed_of_sound, s.temperature, name="us76 table")


def test_table_reproduces_nodes_and_interpolates():
    atm = TableAtmosphere([0.0, 1000.0, 3000.0], [1.2, 1.0, 0.8], [340.0, 336.0, 330.0])
    assert (atm.h_min, atm.h_max) == (0.0, 3000.0)
    s = atm.properties(np.array([0.0, 1000.0, 3000.0]))
    np.testing.assert_allclose(s.density, [1.2, 1.0, 0.8], rtol=1e-14)
    np.testing.assert_allclose(s.speed_of_sound, [340.0, 336.0, 330.0], rtol=1e-14)
    mid = atm.properties(2000.0)
    assert mid.density == pytest.approx(math.sqrt(1.0 * 0.8), rel=1e-14)  # log-linear
    assert mid.speed_of_sound == pytest.approx(333.0, rel=1e-14)
    assert mid.temperature == pytest.approx(333.0**2 / (GAMMA * R_AIR), rel=1e-14)
    assert mid.pressure == pytest.approx(mid.density * R_AIR * mid.temperature, rel=1e-14)


def test_table_from_us76_approximates_us76():
    atm = us76_table(1000.0)
    z = np.linspace(0.0, 86000.0, 863)
    table, model = atm.properties(z), US76.properties(z)
    # Interpolation error step^2/8 |f''|: ln(rho) has |f''| = n (L/T)^2 <= 3.9e-9 /m^2
    # (troposphere top: n = g0/(R |L|) - 1 = 4.26, |L|/T = 6.5e-3/216.65) -> 4.8e-4; T and a
    # are linear in H up to the h -> H curvature and the 80-86 km M/M0 table -> below 1e-4.
    np.testing.assert_allclose(table.density, model.density, rtol=5e-4)
    np.testing.assert_allclose(table.temperature, model.temperature, rtol=1e-4)
    np.testing.assert_allclose(table.speed_of_sound, model.speed_of_sound, rtol=1e-4)


def test_table_symbolic_sx_mx_dm_match_numeric():
    atm = us76_table(2000.0)
    z = np.linspace(0.0, 86000.0, 211)
    numeric = atm.properties(z)
    for sym in (ca.SX.sym("h"), ca.MX.sym("h")):
        s = atm.properties(sym)
        f = ca.Function("table_test", [sym], [s.density, s.pressure, ca.jacobian(s.density, sym)],
                        ["h"], ["density", "pressure", "drho_dh"])
        rho, p, drho = (np.asarray(v).ravel() for v in f(z))
        np.testing.assert_allclose(rho, numeric.density, rtol=1e-12)
        np.testing.assert_allclose(p, numeric.pressure, rtol=1e-12)
        assert np.all(np.isfinite(drho)) and np.all(drho < 0.0)
    dm = atm.properties(ca.DM(z))
    np.testing.assert_allclose(np.asarray(dm.density).ravel(), numeric.density, rtol=1e-12)
    assert atm.function().name() == "atmosphere_us76_table"
    assert atm._log_density.name() == "us76_table_log_density"
    assert atm._log_density.name_in() == ["h"]


def test_table_symbolic_outside_range_is_held():
    atm = us76_table(2000.0)
    f = atm.function()
    assert float(f(-1000.0)[2]) == pytest.approx(float(f(0.0)[2]), rel=1e-15)
    assert float(f(1e6)[2]) == pytest.approx(float(f(86000.0)[2]), rel=1e-15)
    with pytest.raises(AtmosphereError, match=r"altitude 86001\.0 m is outside the range of "
                                              r"us76 table \(0 to 86000 m\)"):
        atm.properties(86001.0)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (([0.0, 100.0, 100.0], [1, 1, 1], [340, 340, 340]), r"strictly increasing.*altitude\[2\]"),
        (([0.0, 100.0, 50.0], [1, 1, 1], [340, 340, 340]), r"strictly increasing"),
        (([0.0, 100.0], [1.0], [340, 340]), r"density has 1 values but altitude has 2"),
        (([0.0, 100.0], [1.0, 1.0], [340.0]), r"speed_of_sound has 1 values"),
        (([0.0, 100.0], [1.0, -0.5], [340, 340]), r"density\[1\] = -0\.5"),
        (([0.0, 100.0], [1.0, 1.0], [340, 0.0]), r"speed_of_sound\[1\] = 0\.0"),
        (([0.0, 100.0], [1.0, 1.0], [340, 340], [288.0, float("nan")]), r"temperature\[1\] = nan"),
        (([0.0, float("inf")], [1.0, 1.0], [340, 340]), r"altitude\[1\] = inf"),
        (([0.0], [1.0], [340]), r"at least 2"),
    ],
)
def test_table_rejects_bad_tables(args, match):
    with pytest.raises(AtmosphereError, match=match):
        TableAtmosphere(*args)


# --- overridden atmosphere -----------------------------------------------------------------
def test_override_density():
    atm = override(US76, density=1.0)
    assert isinstance(atm, OverriddenAtmosphere)
    z = np.linspace(0.0, 80000.0, 50)
    s, base = atm.properties(z), US76.properties(z)
    np.testing.assert_array_equal(s.density, np.ones_like(z))
    np.testing.assert_allclose(s.temperature, base.temperature, rtol=1e-15)
    np.testing.assert_allclose(s.speed_of_sound, base.speed_of_sound, rtol=1e-15)
    np.testing.assert_allclose(s.pressure, 1.0 * R_AIR * base.temperature, rtol=1e-12)


def test_override_speed_of_sound_moves_temperature():
    atm = OverriddenAtmosphere(US76, speed_of_sound=300.0)
    s, base = atm.properties(5000.0), US76.properties(5000.0)
    assert s.speed_of_sound == 300.0
    assert s.temperature == pytest.approx(300.0**2 / (GAMMA * R_AIR), rel=1e-12)
    assert s.density == base.density
    assert s.pressure == pytest.approx(base.density * R_AIR * s.temperature, rel=1e-12)
    h = ca.SX.sym("h")
    f = ca.Function("override_test", [h], [atm.properties(h).temperature], ["h"], ["T"])
    assert float(f(5000.0)) == pytest.approx(s.temperature, rel=1e-13)


def test_override_keeps_range_and_validates():
    atm = override(US76, density=1.2, speed_of_sound=340.0)
    assert (atm.h_min, atm.h_max) == (US76.h_min, US76.h_max)
    with pytest.raises(AtmosphereError, match=r"altitude -1\.0 m is outside"):
        atm.properties(-1.0)
    with pytest.raises(AtmosphereError, match=r"density .*-2\.0"):
        override(US76, density=-2.0)
    with pytest.raises(AtmosphereError, match=r"speed_of_sound .*nan"):
        override(US76, speed_of_sound=float("nan"))
    same = override(US76)
    assert same.properties(1000.0) == US76.properties(1000.0)


# --- registry ------------------------------------------------------------------------------
def test_get_atmosphere():
    atm = get_atmosphere()
    assert isinstance(atm, StandardAtmosphere1976) and isinstance(atm, Atmosphere)
    assert isinstance(get_atmosphere(" US76 "), StandardAtmosphere1976)
    assert isinstance(atm.properties(0.0), AtmosphereState)
    with pytest.raises(AtmosphereError, match=r"unknown atmosphere 'mars'.*us76"):
        get_atmosphere("mars")
