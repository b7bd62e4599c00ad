"""Air-path and flight-path angles (eq. 3.19, 3.24-3.25, 3.27)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symfd import airpath, attitude
from symfd.errors import AirDataError
from symfd.frames import T_y, T_z

RNG = np.random.default_rng(3)


def test_air_data_inverts_body_velocity():
    for _ in range(200):
        speed, alpha, beta = RNG.uniform(1, 300), RNG.uniform(-1.5, 1.5), RNG.uniform(-1.5, 1.5)
        u, v, w = airpath.body_velocity(speed, alpha, beta)
        np.testing.assert_allclose(airpath.air_data(u, v, w), [speed, alpha, beta], rtol=1e-12,
                                   atol=1e-12)


def test_body_velocity_is_the_textbook_form():
    speed, alpha, beta = 100.0, 0.1, 0.05
    want = speed * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                             math.sin(alpha) * math.cos(beta)])
    np.testing.assert_allclose(airpath.body_velocity(speed, alpha, beta), want, rtol=1e-14)


def test_flight_path_angles_eq_3_24_3_25():
    speed, chi, gamma = airpath.flight_path(100.0, 100.0, -50.0)
    assert speed == pytest.approx(150.0)
    assert chi == pytest.approx(math.pi / 4)
    assert gamma == pytest.approx(math.asin(50.0 / 150.0))  # climbing: V_D < 0
    assert airpath.flight_path(-10.0, -10.0, 0.0)[1] == pytest.approx(-3 * math.pi / 4)


def test_aerodynamic_angles_from_the_frame_identity_eq_3_27():
    """Pick attitude and alpha, beta, mu; build T_aE; recover alpha, beta, mu from eq. 3.27."""
    for _ in range(200):
        phi, theta, psi = RNG.uniform(-3, 3), RNG.uniform(-1.4, 1.4), RNG.uniform(-3, 3)
        alpha, beta = RNG.uniform(-1.2, 1.2), RNG.uniform(-1.2, 1.2)
        t_ab = T_z(beta) @ T_y(-alpha)  # eq. 3.18
        t_ae = t_ab @ attitude.dcm_from_euler(phi, theta, psi)
        # T_aE = T_x(-mu) T_y(gamma) T_z(chi) (eq. 3.15): a 3-2-1 sequence with roll -mu
        neg_mu, gamma_a, chi_a = attitude.euler_from_dcm(t_ae)
        got = airpath.aerodynamic_angles(phi, theta, psi, chi_a, gamma_a)
        np.testing.assert_allclose(got, [alpha, beta, -neg_mu], atol=1e-10)


def test_zero_airspeed_is_a_clear_error():
    with pytest.raises(AirDataError, match="airspeed is 0 m/s"):
        airpath.air_data(0.0, 0.0, 0.0)
    with pytest.raises(AirDataError, match="speed is 0 m/s"):
        airpath.flight_path(0.0, 0.0, 0.0)
