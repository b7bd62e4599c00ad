"""The rigid-body rates solved with one division per unknown, the same solution."""

from __future__ import annotations

from collections import Counter

import casadi as ca
import numpy as np

from symfd.eom.rigid_body import solve_affine


def _affine_system():
    """A general 3x3 affine residual ``J z + r0`` in symbols, and its Function."""
    jac, r0, z = ca.SX.sym("J", 3, 3), ca.SX.sym("r0", 3), ca.SX.sym("z", 3)
    solution = solve_affine(jac @ z + r0, z)
    return ca.Function("solve_affine_test", [jac, r0], [solution], ["J", "r0"], ["z"])


def test_a_full_3x3_system_divides_once_per_unknown():
    # -adj(J) r0 / det(J): three divisions by the one determinant (the inverse's nine
    # entries each divided by it cost nine on main)
    fun = _affine_system()
    ops = Counter(fun.instruction_id(k) for k in range(fun.n_instructions()))
    assert ops[ca.OP_DIV] == 3


def test_the_solution_equals_lapack_and_satisfies_the_equations():
    fun = _affine_system()
    rng = np.random.default_rng(7)
    for _ in range(20):
        jac = rng.normal(size=(3, 3)) + 3 * np.eye(3)
        r0 = rng.normal(size=3)
        z = np.asarray(fun(jac, r0)).ravel()
        np.testing.assert_allclose(z, np.linalg.solve(jac, -r0), rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(jac @ z + r0, 0.0, atol=1e-13)
