"""The fast paths of trim: compiled guess and post-processing, the compiled-C cache.

References: the trim residuals themselves (every scaled equation residual at
most 1e-12) and Ipopt's solution of the same problem (the fast paths agree to
1e-9); the closed forms of the turn kinematics, tan(phi) = V Omega / g and
|V| = V; the CasADi virtual machine's evaluation of the same Function (the
compiled C agrees to rounding).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from symfd import compiled as cc
from symfd.aircraft import load_aircraft
from symfd.constants import STANDARD_GRAVITY
from symfd.eom import build_model
from symfd.ocp import Collocation, MultipleShooting
from symfd.trim import TrimSpec, problem_for, trim
from symfd.trim import problem as trim_problem

CONDITIONS = {"bizjet": (3050.0, 102.0), "linear_example": (1500.0, 60.0)}
FORMS = {"euler": {}, "quaternion": {"attitude": "quaternion"}, "rotating": {"earth": "rotating"}}
TURN_RATE = math.radians(3.0)


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    """A fresh compiled-function cache per test, nothing loaded from earlier tests."""
    monkeypatch.setenv("SYMFD_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(cc, "_LOADED", {})


@pytest.fixture(scope="module")
def models():
    return {(a, f): build_model(load_aircraft(a), **kw) for a in CONDITIONS
            for f, kw in FORMS.items()}


def _spec(aircraft: str, **kw) -> TrimSpec:
    h, v = CONDITIONS[aircraft]
    return TrimSpec(altitude=h, airspeed=v, **kw)


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("aircraft", CONDITIONS)
@pytest.mark.parametrize("maneuver", [{}, {"maneuver": "turn", "turn_rate": TURN_RATE}])
def test_fast_paths_match_ipopt_and_trim_to_1e_12(models, aircraft, form, maneuver):
    model = models[aircraft, form]
    spec = _spec(aircraft, **maneuver)
    reference = trim(model, spec, solver="ipopt")
    for solver in ("newton", "auto"):
        r = trim(model, spec, solver=solver)
        assert r.success and r.solver == "newton"
        assert max(abs(v) for v in r.residuals.values()) <= 1e-12 * STANDARD_GRAVITY
        assert np.allclose(r.x, reference.x, rtol=0, atol=1e-9 * np.maximum(1, abs(r.x)))
        assert np.allclose(r.u, reference.u, rtol=0, atol=1e-9)


@pytest.mark.parametrize("aircraft", CONDITIONS)
def test_guess_function_is_compiled_sx_with_the_turn_kinematics(models, aircraft):
    model = models[aircraft, "euler"]
    spec = _spec(aircraft, maneuver="turn", turn_rate=TURN_RATE)
    problem = problem_for(model, spec)
    x, u = problem.guess_vectors(spec, problem.parameter_vector(spec))
    states = dict(zip(model.states.names, x, strict=True))
    speed = CONDITIONS[aircraft][1]
    assert math.isclose(math.tan(states["phi"]), speed * TURN_RATE / STANDARD_GRAVITY,
                        rel_tol=1e-12)
    assert math.isclose(math.hypot(states["u"], states["v"], states["w"]), speed, rel_tol=1e-12)
    assert states["z"] == -CONDITIONS[aircraft][0]
    fun = problem._guesses["turn"].fun
    assert fun.class_name() == "SXFunction"
    assert (fun.name_in(), fun.name_out()) == (["c", "p"], ["x", "u"])


def _probe(model) -> tuple[ca.Function, list[np.ndarray]]:
    args = [np.linspace(0.1, 0.9, model.nx), np.full(model.nu, 0.2), model.default_parameters]
    return model.f, args


def test_compiled_function_equals_the_virtual_machine_and_is_cached_on_disk(models, tmp_path):
    fun, args = _probe(models["linear_example", "euler"])
    model_hash = models["linear_example", "euler"].hash()
    first = cc.compiled(fun, model_hash)
    assert first.class_name() == "External"
    assert np.allclose(np.array(first(*args)), np.array(fun(*args)), rtol=1e-14, atol=1e-14)
    assert len(list((tmp_path / "cache").glob("*.so"))) == 1
    cc._LOADED.clear()  # a second run: loads the library without compiling
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cc, "_compile", lambda *a: pytest.fail("compiled twice"))
        assert cc.compiled(fun, model_hash).class_name() == "External"


def test_a_cache_entry_that_does_not_match_its_digest_is_rebuilt(models, tmp_path):
    fun, args = _probe(models["bizjet", "euler"])
    model_hash = models["bizjet", "euler"].hash()
    cc.compiled(fun, model_hash)
    (library,) = (tmp_path / "cache").glob("*.so")
    forged = library.with_name("forged")
    forged.write_bytes(b"not a library")
    forged.replace(library)  # a new file: the loaded library's mapping stays intact
    cc._LOADED.clear()
    assert cc.compiled(fun, model_hash, build=False) is fun
    again = cc.compiled(fun, model_hash)
    assert np.allclose(np.array(again(*args)), np.array(fun(*args)), rtol=1e-14, atol=1e-14)


def test_a_library_others_may_write_is_not_loaded(models, tmp_path):
    fun, _ = _probe(models["linear_example", "euler"])
    cc.compiled(fun, "c" * 64)
    (library,) = (tmp_path / "cache").glob("*.so")
    library.chmod(0o766)
    cc._LOADED.clear()
    assert cc.compiled(fun, "c" * 64, build=False) is fun
    assert cc.compiled(fun, "c" * 64).class_name() == "External"  # rebuilt, ours alone
    assert library.stat().st_mode & 0o777 == 0o700


def test_a_different_model_hash_is_a_different_entry(models, tmp_path):
    fun, _ = _probe(models["linear_example", "euler"])
    cc.compiled(fun, "a" * 64)
    cc._LOADED.clear()
    assert cc.compiled(fun, "b" * 64, build=False) is fun


@pytest.mark.parametrize("env", [{"CC": "/nonexistent/cc"}, {"SYMFD_COMPILE": "0"}])
def test_without_a_compiler_trim_falls_back_to_the_virtual_machine(models, monkeypatch, env,
                                                                   tmp_path):
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    model = models["linear_example", "quaternion"]
    fun, _ = _probe(model)
    assert cc.compiled(fun, model.hash()) is fun
    spec = _spec("linear_example", gamma=0.03)
    problem = trim_problem.TrimProblem(model, spec)
    results = [problem.solve(spec, solver="newton") for _ in range(cc.COMPILE_AFTER)]
    assert problem._post.evaluated is problem._post.fun
    assert np.array_equal(results[0].x, results[-1].x)
    assert not (tmp_path / "cache").exists() or not list((tmp_path / "cache").glob("*.so"))


def test_trim_functions_switch_to_compiled_c_after_repeated_calls(models):
    model = models["linear_example", "euler"]
    spec = _spec("linear_example", gamma=0.02)
    problem = trim_problem.TrimProblem(model, spec)
    first = problem.solve(spec, solver="newton")
    assert problem._post.evaluated.class_name() == "SXFunction"
    for _ in range(cc.COMPILE_AFTER):
        problem.solve(spec, solver="newton")
    cc.wait_for_compilations()  # the compiler ran in the background
    last = problem.solve(spec, solver="newton")
    assert problem._post.evaluated.class_name() == "External"
    assert problem._guesses["level"].evaluated.class_name() == "External"
    assert np.allclose(last.x, first.x, rtol=0, atol=1e-14 * np.maximum(1, abs(first.x)))


@pytest.mark.parametrize("make", [MultipleShooting, Collocation], ids=["shooting", "radau"])
def test_an_objective_without_a_lagrange_term_does_not_evaluate_the_intervals(make):
    from test_ocp import lq_problem, min_time_problem

    def interval_calls(nlp) -> list[str]:
        f = ca.Function("objective", [nlp.w], [nlp.objective], ["w"], ["f"])
        return [g.name() for g in f.find_functions() if g.name().endswith("_interval")]

    min_time = make(8).build(min_time_problem())
    assert interval_calls(min_time) == []
    assert interval_calls(make(8).build(lq_problem()))  # the integral needs them
    result = min_time.solve()  # rest to rest over 1 m, |acc| <= 1: T* = 2 s (Ipopt tol)
    assert result.success and abs(result.t_final - 2.0) <= 1e-6


@pytest.mark.parametrize("aircraft", CONDITIONS)
def test_newton_steps_reach_the_casadi_rootfinder_root(models, aircraft):
    model = models[aircraft, "quaternion"]
    spec = _spec(aircraft, gamma=0.02)
    problem = problem_for(model, spec)
    params = problem.parameter_vector(spec)
    z0 = problem._guess_vector(spec, None, params)
    reference = ca.rootfinder("reference", "newton", problem._g_eq, {"abstol": 1e-13})
    newton = problem._solver("newton")
    (z,) = newton(z0, params)
    assert newton.stats()["success"]
    assert np.allclose(z, np.array(reference(z0, params)).ravel(), rtol=0, atol=1e-12)
    assert np.max(np.abs(np.array(problem._g_eq(z, params)))) <= trim_problem.NEWTON_TOL
    (z_bad,) = newton(np.full_like(z0, np.nan), params)
    assert newton.stats() == {"success": False, "return_status": "non-finite residual",
                              "iter_count": 0}


@pytest.mark.parametrize(("aircraft", "form"), [("bizjet", "euler"), ("bizjet", "quaternion"),
                                                ("linear_example", "rotating")])
def test_modes_without_svd_refinement_are_the_refined_modes(models, aircraft, form,
                                                            monkeypatch):
    from symfd import modes
    from symfd.linearize import linearize

    model = models[aircraft, form]
    lm = linearize(model, trim(model, _spec(aircraft)))
    fast = modes.modes_of(lm)
    monkeypatch.setattr(modes, "EIGENVECTOR_TOL", -1.0)  # the SVD null vector for every root
    refined = modes.modes_of(lm)
    assert [m.name for m in fast] == [m.name for m in refined]
    for f, r in zip(fast, refined, strict=True):
        assert f.eigenvalues == r.eigenvalues
        assert f.dominant_states == r.dominant_states
        assert all(abs(f.content[k] - r.content[k]) <= 1e-9 for k in r.content)
        if np.linalg.norm(r.vector) == 0:  # a neutral root of positions only
            assert np.linalg.norm(f.vector) == 0
        else:  # the same unit vector up to a phase
            assert abs(abs(np.vdot(f.vector, r.vector)) - 1.0) <= 1e-9


@pytest.mark.parametrize("aircraft", CONDITIONS)
def test_a_mach_trim_flies_mach_times_the_atmospheres_speed_of_sound(models, aircraft):
    model = models[aircraft, "euler"]
    atmosphere = model.form.atmosphere
    ceiling = {"bizjet": 11500.0, "linear_example": 4000.0}[aircraft]  # bizjet: isothermal
    for altitude in (500.0, 3000.0, ceiling):
        sound = float(atmosphere.properties(altitude).speed_of_sound)
        spec = TrimSpec(altitude=altitude, mach=CONDITIONS[aircraft][1] / 300.0)
        r = trim(model, spec, solver="auto")
        assert math.isclose(r.outputs["airspeed"], spec.mach * sound, rel_tol=1e-12)
