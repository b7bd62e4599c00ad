"""Physical constants shared across symfd (SI units)."""

STANDARD_GRAVITY = 9.80665
"""g0, standard acceleration of gravity [m/s^2] (also US76's g0' in m'/s^2)."""

EARTH_RATE = 7.2921159e-5
"""Omega_t, the Earth's rotation rate [rad/s]."""

EARTH_RADIUS = 6371000.0
"""Mean Earth radius [m]."""

EARTH_MU = STANDARD_GRAVITY * EARTH_RADIUS**2
"""Gravitational parameter [m^3/s^2] giving g0 at the mean radius (so the round-Earth
models and the flat-Earth model agree at the surface)."""
