"""Rigid-body dynamics from the transport theorem, solved exactly for the rates.

The dynamic equations are not typed in: each is written as a residual of
Newton's or Euler's law in which the time derivative in the inertial frame
comes from :func:`symfd.frames.vector_derivative` (eq. 3.23 applied to the
velocity and to the angular momentum), and the residual, affine in the unknown
rates, is solved symbolically (:func:`solve_affine`).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from symfd import backend as bk
from symfd.errors import ModelError
from symfd.frames import vector_derivative


def solve_affine(residual: Any, unknowns: Any) -> Any:
    """Exact symbolic solution of ``residual(unknowns) = 0`` for an affine residual.

    ``residual = J unknowns + r0`` with ``J`` independent of the unknowns; the
    solution is ``-J^{-1} r0``, by division where ``J`` is diagonal and by the
    adjugate for a 3x3 ``J``, ``-adj(J) r0 / det(J)`` (one division per unknown, not one
    per entry of the inverse; symbolic zeros stay structural).
    """
    residual, unknowns = ca.SX(residual), ca.SX(unknowns)
    jac = ca.jacobian(residual, unknowns)
    if ca.depends_on(jac, unknowns):
        raise ModelError("the residual is not affine in the unknown rates")
    r0 = ca.substitute(residual, unknowns, ca.SX.zeros(unknowns.shape))
    n = unknowns.numel()
    if jac.shape != (n, n):
        raise ModelError(f"expected {n} equations for {n} unknowns, got {residual.numel()}")
    if all(not jac.has_nz(i, j) for i in range(n) for j in range(n) if i != j):
        return ca.vertcat(*[-r0[i] / jac[i, i] for i in range(n)])
    if n == 3:
        return bk.matvec(bk.adjugate3(jac), -r0) / bk.det3(jac)
    return ca.solve(jac, -r0)


def translational_dynamics(mass: Any, velocity: Any, omega: Any, force: Any) -> Any:
    """Rate of the velocity components in a rotating frame (Newton's law).

    Parameters
    ----------
    mass : m [kg]
    velocity : velocity relative to an inertial frame, components in the rotating frame [m/s]
    omega : angular velocity of the rotating frame relative to the inertial one [rad/s]
    force : total external force, components in the rotating frame [N]

    Returns
    -------
    d(velocity components)/dt [m/s^2] solving ``m (dV/dt|_B + omega x V) = F``.
    """
    rate = ca.SX.sym("velocity_rate", 3)
    residual = mass * vector_derivative(velocity, rate, omega) - force
    return solve_affine(residual, rate)


def rotational_dynamics(inertia: Any, omega: Any, moment: Any) -> Any:
    """Rate of the body angular velocity (Euler's law, eq. 5.29).

    ``M = dB/dt|_I = I domega/dt + omega x (I omega)`` with the angular momentum
    ``B = I omega`` (eq. 5.28) and its inertial derivative from the transport
    theorem; solved for ``domega/dt`` [rad/s^2].
    """
    rate = ca.SX.sym("omega_rate", 3)
    momentum = bk.matvec(inertia, omega)
    residual = vector_derivative(momentum, bk.matvec(inertia, rate), omega) - moment
    return solve_affine(residual, rate)


def inertia_matrix(Ixx: Any, Iyy: Any, Izz: Any, Ixz: Any = 0.0, Ixy: Any = 0.0,
                   Iyz: Any = 0.0) -> Any:
    """Inertia tensor with the usual sign: products of inertia enter negated (eq. 5.28)."""
    return bk.matrix([[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]])
