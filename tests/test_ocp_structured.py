"""The OCP's NLP from per-interval derivative blocks: exact derivatives, rows, errors."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from support import model_of

from symfd.errors import OcpSpecError
from symfd.ocp import Collocation, Condition, MultipleShooting, OptimalControlProblem
from symfd.trim import point_mass_trim, trim

CASES = {  # aircraft, model options, transcription
    "bizjet euler radau": ("bizjet", {}, lambda: Collocation(5)),
    "bizjet quaternion rk4": ("bizjet", {"attitude": "quaternion"},
                              lambda: MultipleShooting(5, substeps=2)),
    "linear_example dcm legendre": ("linear_example", {"attitude": "dcm"},
                                    lambda: Collocation([1, 2, 1, 1], degree=2,
                                                        scheme="legendre")),
    "linear_example rotating radau": ("linear_example", {"earth": "rotating"},
                                      lambda: Collocation(4, degree=2)),
    "linear_example point mass rk4": ("linear_example", {"earth": "point_mass"},
                                      lambda: MultipleShooting(5)),
}
LEVEL = {"altitude": 1000.0, "airspeed": 55.0}


def every_feature_problem(model) -> OptimalControlProblem:
    """Free final time, Mayer + Lagrange terms, initial and final conditions (states,
    an output, the attitude as a rotation for quaternions), the envelope as path
    constraints, an input-rate bound: every kind of block of the NLP."""
    point_mass = "gamma" in model.states
    start = (point_mass_trim if point_mass else trim)(model, **LEVEL)
    first = model.inputs.names[-1]
    return OptimalControlProblem(
        model, horizon=(5.0, 20.0, 10.0),
        objective=[("final", "t_final + (airspeed - 55)**2 / 100"),
                   ("integral", f"{first}**2 + airspeed / 1000")],
        initial=Condition.of(start).merged({"airspeed": 55.0}), final=start,
        input_rate_bounds={first: 1.0})


@pytest.fixture(scope="module", params=list(CASES))
def pair(request):
    """The NLP with block derivatives and the same NLP differentiated by CasADi."""
    aircraft, options, make = CASES[request.param]
    problem = every_feature_problem(model_of(aircraft, **options))
    tr = make()
    return tr.build(problem), tr.build(problem, derivatives="casadi")


def test_block_derivatives_are_casadis_derivatives_of_the_whole_nlp(pair):
    blocks, whole = pair
    assert blocks.size == whole.size and blocks.rows == whole.rows
    assert {r.kind for r in blocks.rows} >= {"dynamics", "initial", "final", "path", "rate"}
    rng = np.random.default_rng(1)
    w = np.clip(blocks.initial_vector(), -1e3, 1e3) + 1e-3 * rng.standard_normal(
        blocks.size[0])
    lam = rng.standard_normal(blocks.size[1])
    args = {"nlp_grad_f": [w, []], "nlp_jac_g": [w, []], "nlp_hess_l": [w, [], 0.7, lam]}
    for name, arg in args.items():
        mine = blocks.solver.get_function(name)
        reference = whole.solver.get_function(name)
        assert mine.name() != reference.name()  # Ipopt does call the block functions
        got, want = mine.call(arg), reference.call(arg)
        for a, b in zip(got, want, strict=True):
            a, b = np.array(ca.densify(a)), np.array(ca.densify(b))
            assert np.all(np.isfinite(b)) and np.max(np.abs(b)) > 0
            assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), name


def test_constraint_rows_keep_their_order_and_names(pair):
    blocks, whole = pair
    g_blocks, f_blocks = blocks.g_function(blocks.initial_vector())
    g_whole, f_whole = whole.g_function(whole.initial_vector())
    assert np.array_equal(np.array(g_blocks), np.array(g_whole))
    assert float(f_blocks) == float(f_whole)
    assert np.array_equal(blocks.lbg, whole.lbg) and np.array_equal(blocks.ubg, whole.ubg)


def test_unknown_derivative_source_is_one_line():
    from test_ocp import min_time_problem

    with pytest.raises(OcpSpecError, match="derivatives = 'exact': expected one of blocks, "
                                           "casadi"):
        Collocation(4).build(min_time_problem(), derivatives="exact")


def _block(variables, rows, n_z=2):
    from symfd.ocp.structured import Block

    z, c = ca.SX.sym("z", n_z), ca.SX.sym("c", 0)
    fun = ca.Function("pair", [z, c], [ca.vertcat(z[0] * z[1]), z[0] ** 2], ["z", "c"],
                      ["g", "f"])
    m = np.asarray(variables).shape[1]
    return Block(fun, np.asarray(variables), np.zeros((0, m)), np.asarray(rows), True)


def test_shared_variables_sum_their_hessian_blocks():
    """f = sum_k w_k^2 + ..., g_k = w_k w_{k+1}: the chain's Hessian, by hand."""
    from symfd.ocp.structured import StructuredNlp

    w = ca.MX.sym("w", 3)
    nlp = StructuredNlp("chain", w, 2, [_block([[0, 1], [1, 2]], [[0, 1]])])
    lam = np.array([0.5, -2.0])
    (hess,) = nlp.hessian_function().call([[1.0, 2.0, 3.0], [], 3.0, lam])
    # L = 3 (w0^2 + w1^2) + 0.5 w0 w1 - 2 w1 w2
    expected = np.array([[6.0, 0.5, 0.0], [0.0, 6.0, -2.0], [0.0, 0.0, 0.0]])
    assert np.array_equal(np.array(ca.densify(hess)), expected)
    g, jac = nlp.jacobian_function().call([[1.0, 2.0, 3.0], []])
    assert np.array_equal(np.array(g).ravel(), [2.0, 6.0])
    assert np.array_equal(np.array(ca.densify(jac)), [[2.0, 1.0, 0.0], [0.0, 3.0, 2.0]])
    f, grad = nlp.gradient_function().call([[1.0, 2.0, 3.0], []])
    assert float(f) == 5.0 and np.array_equal(np.array(grad).ravel(), [2.0, 4.0, 0.0])


@pytest.mark.parametrize(("variables", "rows", "match"), [
    ([[0], [0]], [[0]], "instance 0 reads an NLP variable twice: expected distinct"),
    ([[0], [5]], [[0]], "variable index outside 0..2"),
    ([[0, 1], [1, 2]], [[0, 0]], "expected the blocks' constraint rows to cover rows 0..1 "
                                 "exactly once, got 2 rows of which 1 distinct"),
    ([[0], [1], [2]], [[0]], r"variables of shape \(3, 1\): expected \(2, 1\)"),
])
def test_malformed_blocks_are_refused(variables, rows, match):
    from symfd.ocp.structured import StructuredNlp

    n_g = 2 if len(rows[0]) == 2 else 1
    with pytest.raises(OcpSpecError, match=match):
        StructuredNlp("bad", ca.MX.sym("w", 3), n_g, [_block(variables, rows)])



@pytest.mark.parametrize(("aircraft", "attitude"), [("bizjet", "euler"),
                                                    ("linear_example", "quaternion")])
def test_holding_a_trim_is_optimal_and_returns_the_trim(aircraft, attitude):
    """From a steady trim to the same state, min integral |u - u_trim|^2: the trim's own
    controls are feasible at zero cost, so the optimum is the trim (from the trim solver).
    Controls the trim leaves on a limit (the jet's flap) are held there, as an interior
    point would only approach them to within its barrier parameter."""
    model = model_of(aircraft, attitude=attitude)
    start = trim(model, **LEVEL)
    lower, upper = model.input_bounds()
    on_limit = {n: v for (n, v), lo, hi in zip(start.inputs.items(), lower, upper, strict=True)
                if v in (lo, hi)}
    cost = " + ".join(f"({n} - {v!r})**2" for n, v in start.inputs.items())
    problem = OptimalControlProblem(model, 4.0, ("integral", cost), initial=start,
                                    final=start, envelope=False, input_bounds=on_limit)
    result = problem.solve(Collocation(4))
    assert result.success and abs(result.objective) < 1e-15
    for name, value in start.inputs.items():
        assert np.allclose(result.controls[name], value, rtol=0, atol=1e-7), name
    for name, value in start.states.items():
        if name not in ("x", "y"):
            assert np.allclose(result.states[name], value, rtol=0, atol=1e-7), name
