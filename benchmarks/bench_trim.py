"""Trim: cold/warm solves, sweep throughput, and a SciPy finite-difference baseline.

The ``public call`` rows time ``trim(model, altitude=h, airspeed=V)`` itself over a
5 x 5 envelope grid (Ipopt, the default, and ``solver="auto"``), after warm-up
calls that build the problem and compile its hot Functions; the ``first call``
row is that compilation alone, into an empty cache.

All symfd rows are the business jet, Euler attitude, flat Earth, straight and
level at 3050 m and 102 m/s (11 unknowns: u v w p q r theta aileron rudder
throttle stabilator; 11 equations). Warm starts come from the trim at 100 m/s.
The trim problem is built once before any timing; the rows time solves only,
wall clock of the whole public call (``trim(...)`` / ``TrimProblem.solve``),
and ``solver_s`` in the notes is the solver's own time (``TrimResult.time_s``),
so ``wall - solver_s`` is symfd's per-solve Python overhead.

The baseline is what PyFME / python-control style trimmers do: a plain NumPy
12-state Euler model of the same aircraft (FLIGHT's ``AeroModel.m``,
transcribed here from ``symfd/aircraft/bizjet.py`` and ``symfd/data/bizjet.toml``)
and ``scipy.optimize.least_squares`` with finite-difference Jacobians on the
3-unknown straight-and-level problem (alpha, stabilator, throttle; theta =
alpha, q = 0, V fixed; residuals u_dot, w_dot, q_dot).
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from typing import Any

import numpy as np
from common import Result, measure, measure_each

TITLE = "cold/warm trim solves, envelope sweep, SciPy least_squares baseline"

ALTITUDE = 3050.0
AIRSPEED = 102.0
WARM_FROM = 100.0
G0 = 9.80665
DEG = math.pi / 180.0


# ------------------------------------------------------------- plain NumPy baseline
class NumpyBizjet:
    """The FLIGHT business jet, 12-state Euler flat-Earth EOM, plain NumPy.

    Clean configuration (gear up, symmetric spoiler closed, flap below the 0.65
    rad threshold), constant gravity, no wind, atmosphere frozen at the given
    density and speed of sound (the trim altitude). States and inputs in
    symfd's order: u v w x y z p q r phi theta psi; elevator aileron rudder
    throttle spoiler flap stabilator. Numbers from symfd/data/bizjet.toml.
    """

    # mass and geometry
    m, Ixx, Iyy, Izz, Ixz = 4536.0, 35926.5, 33940.7, 67085.5, 3418.17
    S, b, cbar = 21.5, 10.4, 2.14
    AR_w, taper_w, sweep_w = 5.02, 0.507, 13.0 * DEG
    AR_h, sweep_h, AR_v, sweep_v, l_vt = 4.0, 25.0 * DEG, 0.64, 40.0 * DEG, 4.72
    # thrust
    T_max, n_rho, rho_ref = 26243.2, 0.7, 1.225
    # Mach-factor normalisations
    k_prandtl, k_wing, k_htail, k_vtail = 1.015, 0.268249, 0.294539, 0.480338
    # coefficients (clean configuration)
    CL0, CLa, CLq, CLdS, CLdE = 0.1095, 5.6575, 4.231, 1.08, 0.5774
    CD0, eps = 0.0255, 0.0718
    Cm0, Cma, Cmq, CmdS, CmdE = 0.0, -1.231, -18.8, -2.291, -1.398
    CYb, CYdR, CYdA, CYdAS = -0.7162, 0.1574, -0.00699, 0.0264
    Cnb, CndR, CndA, CndAS, Cnr_CL2 = 0.1194, -0.0713, 0.0, -0.0088, -0.1
    Clb, CldR, CldA, CldAS = -0.0918, 0.01208, 0.07686, -0.01496

    def __init__(self, rho: float, sound_speed: float, g: float = G0) -> None:
        self.rho, self.a, self.g = float(rho), float(sound_speed), float(g)
        self.I = np.array([[self.Ixx, 0.0, -self.Ixz], [0.0, self.Iyy, 0.0],
                           [-self.Ixz, 0.0, self.Izz]])
        self.I_inv = np.linalg.inv(self.I)
        self.thrust_full = self.T_max * (self.rho / self.rho_ref) ** self.n_rho
        self.taper_term = (1 + 3 * self.taper_w) / (12 * (1 + self.taper_w))

    @staticmethod
    def _helmbold(mach: float, ar: float, sweep: float, k: float) -> float:
        c = math.cos(sweep)
        return 1.0 / ((1.0 + np.sqrt(1.0 + (ar / (2 * c)) ** 2 * (1.0 - mach**2 * c))) * k)

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State derivative [u v w x y z p q r phi theta psi]_dot."""
        vel = x[0:3]
        omega = x[6:9]
        p, q, r = omega
        phi, theta, psi = x[9:12]
        dE, dA, dR, dT, dAS, _dF, dS = u
        V = np.sqrt(vel @ vel)
        alpha = np.arctan2(vel[2], vel[0])
        beta = np.arcsin(vel[1] / V)
        mach = V / self.a
        qbar = 0.5 * self.rho * V * V

        PrFac = 1.0 / (np.sqrt(1.0 - mach**2) * self.k_prandtl)
        WM = self._helmbold(mach, self.AR_w, self.sweep_w, self.k_wing)
        HTM = self._helmbold(mach, self.AR_h, self.sweep_h, self.k_htail)
        VTM = self._helmbold(mach, self.AR_v, self.sweep_v, self.k_vtail)
        q_hat = q * self.cbar / (2 * V)
        b2v = self.b / (2 * V)

        CL = self.CL0 + (self.CLa * alpha + self.CLq * q_hat + self.CLdS * dS
                         + self.CLdE * dE) * WM
        CD = self.CD0 * PrFac + self.eps * CL**2
        Cm = self.Cm0 + (self.Cma * alpha + self.Cmq * q_hat + self.CmdS * dS
                         + self.CmdE * dE) * HTM
        CY = (self.CYb * beta + self.CYdR * dR) * VTM + (self.CYdA * dA
                                                         + self.CYdAS * dAS) * WM
        Cnp = CL * self.taper_term * b2v
        Cnr = (-2 * (self.l_vt / self.b) * self.Cnb * VTM + self.Cnr_CL2 * CL**2) * b2v
        Cn = ((self.Cnb * beta + self.CndR * dR) * VTM + Cnr * r + Cnp * p
              + (self.CndA * dA + self.CndAS * dAS) * WM)
        mc2 = (mach * math.cos(self.sweep_w)) ** 2
        Clp = -self.CLa * self.taper_term * b2v
        Clr = CL * self.taper_term * (mc2 - 2) / (mc2 - 1) * b2v
        Cl = ((self.Clb * beta + self.CldR * dR) * VTM + Clr * r + Clp * p
              + (self.CldA * dA + self.CldAS * dAS) * WM)
        ca_, sa_ = np.cos(alpha), np.sin(alpha)
        CX = -CD * ca_ + CL * sa_
        CZ = -CD * sa_ - CL * ca_

        qs = qbar * self.S
        force = np.array([qs * CX + dT * self.thrust_full, qs * CY, qs * CZ])
        moment = np.array([qs * self.b * Cl, qs * self.cbar * Cm, qs * self.b * Cn])

        sp, cp = np.sin(phi), np.cos(phi)
        st, ct = np.sin(theta), np.cos(theta)
        ss, cs = np.sin(psi), np.cos(psi)
        gravity = self.g * np.array([-st, sp * ct, cp * ct])
        vel_dot = force / self.m + gravity - np.cross(omega, vel)
        omega_dot = self.I_inv @ (moment - np.cross(omega, self.I @ omega))
        t_be = np.array([  # T_bE = T_x(phi) T_y(theta) T_z(psi)
            [ct * cs, ct * ss, -st],
            [sp * st * cs - cp * ss, sp * st * ss + cp * cs, sp * ct],
            [cp * st * cs + sp * ss, cp * st * ss - sp * cs, cp * ct]])
        pos_dot = t_be.T @ vel
        euler_dot = np.array([p + (q * sp + r * cp) * st / ct, q * cp - r * sp,
                              (q * sp + r * cp) / ct])
        return np.concatenate([vel_dot, pos_dot, omega_dot, euler_dot])

    # -- the 3-unknown straight-and-level trim
    def level_point(self, z: np.ndarray, V: float, altitude: float
                    ) -> tuple[np.ndarray, np.ndarray]:
        alpha, d_s, d_t = z
        x = np.zeros(12)
        x[0], x[2], x[5], x[10] = V * np.cos(alpha), V * np.sin(alpha), -altitude, alpha
        u = np.zeros(7)
        u[6], u[3] = d_s, d_t
        return x, u

    def level_residual(self, z: np.ndarray, V: float, altitude: float) -> np.ndarray:
        """u_dot, w_dot, q_dot at alpha, stabilator, throttle = z."""
        xd = self.f(*self.level_point(z, V, altitude))
        return xd[[0, 2, 7]]


BASELINE_BOUNDS = ([-5 * DEG, -15 * DEG, 0.0], [15 * DEG, 10 * DEG, 1.0])
BASELINE_GUESS = np.array([0.05, 0.0, 0.5])  # PyFME-like generic start: alpha 0.05 rad
TIGHT = {"xtol": 1e-14, "ftol": 1e-14, "gtol": 1e-14}


def baseline_solve(model: NumpyBizjet, V: float, z0: np.ndarray, tight: bool = True) -> Any:
    from scipy.optimize import least_squares

    return least_squares(model.level_residual, z0, args=(V, ALTITUDE), bounds=BASELINE_BOUNDS,
                         jac="2-point", **(TIGHT if tight else {}))


def _dynamic_residual(xdot: np.ndarray) -> float:
    """max |x_dot| over the states that must be steady (all but the position x, y, z)."""
    return float(np.max(np.abs(np.delete(xdot, [3, 4, 5]))))


# ----------------------------------------------------------------------------- rows
def _summary(results: list[Any]) -> dict[str, Any]:
    """Notes of a timed symfd trim: solver time, iterations, residual, success."""
    last = results[-1]
    solver_s = float(np.median([r.time_s for r in results]))
    xdot = np.asarray(last.model.dynamics(last.x, last.u, last.p))
    return {"solver_s": solver_s, "overhead_s": math.nan, "iterations": last.iterations,
            "max_xdot": _dynamic_residual(xdot), "success": last.success,
            "max_scaled_residual": last.max_residual}


def _timed_solves(name: str, call: Any, repeats: int, number: int, **kw: Any) -> Result:
    got: list[Any] = []
    times = measure(lambda: got.append(call()), repeats=repeats, number=number)
    extra = _summary(got[-number:])
    res = Result(name, times, unit="solve", number=number, extra=extra, **kw)
    res.extra["overhead_s"] = res.median_s - extra["solver_s"]
    return res


def run(quick: bool) -> list[Result]:
    from symfd.atmosphere import StandardAtmosphere1976
    from symfd.eom import build_model
    from symfd.trim import TrimProblem, TrimSpec, problem_for, trim

    repeats, number = (1, 1) if quick else (9, 10)
    rows: list[Result] = []

    model = build_model("bizjet", attitude="euler")
    spec = TrimSpec(altitude=ALTITUDE, airspeed=AIRSPEED)
    spec_warm = TrimSpec(altitude=ALTITUDE, airspeed=WARM_FROM)

    # problem construction (not part of any solve row)
    def fresh_problem() -> Any:
        prob = TrimProblem(model, spec)
        prob._solver("ipopt")  # solver creation is part of the first solve
        return prob

    times, _ = measure_each(fresh_problem, 1 if quick else 5, warmup=0 if quick else 1)
    rows.append(Result("trim: build TrimProblem + Ipopt", times, unit="build",
                       note="NLP expressions, casadi Functions, nlpsol('ipopt'); once per "
                            "model and structure"))

    problem = problem_for(model, spec)
    warm = problem.solve(spec_warm, solver="ipopt")
    for kind in ("ipopt", "newton", "sqp"):  # create every solver before timing
        problem.solve(spec, guess=warm, solver=kind)

    rows.append(_timed_solves(
        "trim: ipopt cold", lambda: trim(model, altitude=ALTITUDE, airspeed=AIRSPEED),
        repeats, number, note="trim(model, altitude=3050, airspeed=102): physical guess + "
                              "Ipopt, 11 unknowns"))
    rows.append(_timed_solves(
        "trim: newton cold", lambda: problem.solve(spec, solver="newton"), repeats, number,
        note="physical guess + Newton rootfinder"))
    for kind in ("newton", "sqp", "ipopt"):
        rows.append(_timed_solves(
            f"trim: {kind} warm", lambda k=kind: problem.solve(spec, guess=warm, solver=k),
            repeats, number, note="from the 100 m/s trim",
            baseline=("trim: ipopt cold",) if kind != "ipopt" else ()))

    # the same condition given as a Mach number (as sweeps over Mach give it)
    sound_speed = float(StandardAtmosphere1976().properties(ALTITUDE).speed_of_sound)
    mach_spec = TrimSpec(altitude=ALTITUDE, mach=AIRSPEED / sound_speed)
    mach_problem = problem_for(model, mach_spec)
    mach_problem.solve(mach_spec, guess=warm, solver="newton")
    rows.append(_timed_solves(
        "trim: newton warm, Mach spec", lambda: mach_problem.solve(mach_spec, guess=warm,
                                                                   solver="newton"),
        repeats, number, note=f"same point as mach={mach_spec.mach:.6f} (Mach equation "
                              "instead of airspeed)", baseline=("trim: newton warm",)))

    # symfd reduced formulation: as close to the 3-unknown baseline as TrimProblem goes
    reduced_spec = TrimSpec(altitude=ALTITUDE, airspeed=AIRSPEED,
                            fix={"v": 0.0, "p": 0.0, "q": 0.0, "r": 0.0, "aileron": 0.0,
                                 "rudder": 0.0},
                            free=["v_dot", "p_dot", "r_dot", "phi_dot", "theta_dot",
                                  "psi_dot"])
    reduced = TrimProblem(model, reduced_spec)
    reduced_warm = reduced.solve(reduced_spec.with_condition(airspeed=WARM_FROM))
    red_note = (f"{len(reduced.structure.free)} unknowns ({', '.join(reduced.structure.free)}); "
                f"eqs {', '.join(reduced.structure.equation_names)}; TrimProblem cannot take alpha "
                "as an unknown, so not the baseline's 3")
    for kind in ("newton", "ipopt"):
        reduced.solve(reduced_spec, guess=reduced_warm, solver=kind)
        rows.append(_timed_solves(
            f"trim: reduced {kind} warm",
            lambda k=kind: reduced.solve(reduced_spec, guess=reduced_warm, solver=k),
            repeats, number, note=red_note if kind == "newton" else "",
            baseline=(f"trim: {kind} warm",)))
    red_cold = _timed_solves("trim: reduced ipopt cold",
                             lambda: reduced.solve(reduced_spec, solver="ipopt"), repeats,
                             number, baseline=("trim: ipopt cold",))
    rows.append(red_cold)

    # the reference symfd point for the agreement check
    ref = problem.solve(spec, guess=warm, solver="newton")
    rows.extend(_baseline_rows(model, ref, repeats, number, StandardAtmosphere1976()))
    rows.extend(_envelope_rows(model, quick))
    rows.append(_compile_row(problem, spec, quick))
    rows.extend(_sweep_rows(model, quick))
    rows.append(_trimmable_sweep_row(model, quick))
    return rows


def _trimmable_sweep_row(model: Any, quick: bool) -> Result:
    """Sweep wall clock per point over a grid where every point trims (no Ipopt fallback)."""
    from symfd.trim import TrimSpec
    from symfd.trim.sweep import sweep

    n = 3 if quick else 40
    grid = {"altitude": np.linspace(1000.0, 9000.0, n), "airspeed": np.linspace(110.0, 190.0, n)}
    base = TrimSpec(altitude=1000.0, airspeed=110.0)
    sweep(model, base, grid, workers=1)  # problem build and compilation, not timed
    times, tables = measure_each(lambda: sweep(model, base, grid, workers=1), 1 if quick else 3)
    tab = tables[-1]
    return Result(f"trim: sweep {n}x{n} trimmable grid, per point", [t / len(tab) for t in times],
                  unit="point", note="altitude 1000..9000 m x airspeed 110..190 m/s, serial, "
                                     "solver 'auto' (warm-started Newton)",
                  baseline=("trim: baseline scipy warm",),
                  extra={"trims_per_s": len(tab) / float(np.median(times)),
                         "failed": f"{len(tab.failures)}/{len(tab)}"})


def _envelope_rows(model: Any, quick: bool) -> list[Result]:
    """Wall clock of the public ``trim(model, altitude=h, airspeed=V)`` over an envelope grid.

    Every point is trimmed once untimed first (problem build, solver creation,
    compilation of the hot-path functions: reported by :func:`_compile_row`).
    """
    from symfd.compiled import wait_for_compilations
    from symfd.trim import trim

    n = 2 if quick else 5
    points = [(float(h), float(v)) for h in np.linspace(1000.0, 9000.0, n)
              for v in np.linspace(110.0, 190.0, n)]
    rows = []
    for solver in ("ipopt", "auto"):
        def call(h: float, v: float, s: str = solver) -> Any:
            return trim(model, altitude=h, airspeed=v, solver=s, raise_on_failure=False)

        for _ in range(1 if quick else 25):  # past the compile threshold
            for h, v in points:
                call(h, v)
        wait_for_compilations()  # the compiler runs in the background
        times, results = [], []
        for _ in range(1 if quick else 5):
            for h, v in points:
                start = time.perf_counter()
                results.append(call(h, v))
                times.append(time.perf_counter() - start)
        worst = max(max(abs(x) for x in r.residuals.values()) for r in results)
        rows.append(Result(
            f"trim: public call, {len(points)} points, solver={solver}", times, unit="solve",
            note=f"trim(model, altitude=h, airspeed=V, solver={solver!r}), h 1000..9000 m x "
                 "V 110..190 m/s, median over the points",
            baseline=("trim: baseline scipy cold",),
            extra={"failed": sum(not r.success for r in results), "max_residual": worst,
                   "solvers": sorted({r.solver for r in results})}))
    return rows


def _compile_row(problem: Any, spec: Any, quick: bool) -> Result:
    """First-call cost: compiling the trim's hot Functions (guess, Newton step, trim point)
    into a fresh cache."""

    from symfd import compiled
    from symfd.trim.guess import guess_function

    functions = [guess_function(problem, spec.maneuver), problem._solver("newton").step.fun,
                 problem._post.fun]

    def compile_fresh() -> Any:
        with tempfile.TemporaryDirectory(prefix="symfd-bench-cache-") as tmp:
            saved = (os.environ.get("SYMFD_CACHE"), dict(compiled._LOADED))
            os.environ["SYMFD_CACHE"] = tmp
            compiled._LOADED.clear()
            try:
                return [compiled.compiled(f, problem.model.hash()).class_name()
                        for f in functions]
            finally:
                compiled._LOADED.update(saved[1])
                if saved[0] is None:
                    os.environ.pop("SYMFD_CACHE")
                else:
                    os.environ["SYMFD_CACHE"] = saved[0]

    times, kinds = measure_each(compile_fresh, 1 if quick else 3)
    return Result("trim: first call, compile guess + Newton step + trim point to C", times,
                  unit="build",
                  note="once per model and structure; later runs load the cached library",
                  extra={"compiler": compiled.compiler() or "none", "loaded": kinds[-1]})


def _baseline_rows(model: Any, ref: Any, repeats: int, number: int, atmosphere: Any
                   ) -> list[Result]:
    props = atmosphere.properties(ALTITUDE)
    npm = NumpyBizjet(float(props.density), float(props.speed_of_sound),
                      g=float(model.default_parameters[model.parameters.index("g")]))

    # 1. transcription check: the NumPy f against symfd's f at the trim and off it
    rng = np.random.default_rng(0)
    x_off = ref.x + np.r_[rng.normal(0, 3, 3), 0, 0, 0, rng.normal(0, 0.1, 3),
                          rng.normal(0, 0.1, 3)]
    x_off[5] = -ALTITUDE  # the NumPy model's atmosphere is frozen at this altitude
    u_off = ref.u + rng.normal(0, 0.05, 7) * np.array([1, 1, 1, 0, 1, 0, 1])
    f_diff = 0.0
    for x, u in ((ref.x, ref.u), (x_off, u_off)):
        xs = np.asarray(model.f(x, u, ref.p)).ravel()
        xn = npm.f(x, u)
        f_diff = max(f_diff, float(np.max(np.abs(xn - xs) / np.maximum(1.0, np.abs(xs)))))

    # 2. the symfd reference values of the 3 baseline unknowns
    alpha_ref = math.atan2(ref.states["w"], ref.states["u"])
    z_ref = np.array([alpha_ref, ref.inputs["stabilator"], ref.inputs["throttle"]])

    warm0 = baseline_solve(npm, WARM_FROM, BASELINE_GUESS).x
    rows = []
    for label, z0, tight, versus in (
            ("cold", BASELINE_GUESS, True, ("trim: newton cold", "trim: ipopt cold")),
            ("warm", warm0, True, ("trim: newton warm", "trim: ipopt warm")),
            ("cold default tol", BASELINE_GUESS, False, ("trim: newton cold",
                                                         "trim: ipopt cold"))):
        sols: list[Any] = []
        times = measure(lambda z0=z0, tight=tight, sols=sols: sols.append(
            baseline_solve(npm, AIRSPEED, z0, tight)), repeats=repeats, number=number)
        sol = sols[-1]
        diff = sol.x - z_ref
        xdot = npm.f(*npm.level_point(sol.x, AIRSPEED, ALTITUDE))
        note = ("scipy least_squares(2-point FD jac, trf, bounds), NumPy model, 3 unknowns"
                + (", xtol=ftol=gtol=1e-14" if tight else ", default tolerances (1e-8)"))
        rows.append(Result(
            f"trim: baseline scipy {label}", times, unit="solve", number=number,
            note=note if label != "warm" else "from its own 100 m/s solution",
            baseline=versus,
            extra={"max_xdot": _dynamic_residual(xdot),
                   "d_alpha,d_stab,d_throttle": [float(d) for d in diff],
                   "nfev": int(sol.nfev), "success": bool(sol.success),
                   "agrees_1e-6": bool(np.max(np.abs(diff)) < 1e-6),
                   "numpy_f_vs_symfd_f_max_rel": f_diff,
                   "_solution": [float(v) for v in sol.x], "_symfd": z_ref.tolist(),
                   "_status": int(sol.status)}))

    times = measure(lambda: npm.f(ref.x, ref.u), repeats=repeats, number=200)
    rows.append(Result("trim: baseline numpy f eval", times, unit="call", number=200,
                       note="one evaluation of the NumPy model (the baseline's unit of work)",
                       extra={"numpy_f_vs_symfd_f_max_rel": f_diff}))
    return rows


def _sweep_rows(model: Any, quick: bool) -> list[Result]:
    from symfd.trim import TrimSpec
    from symfd.trim.sweep import sweep

    n = 3 if quick else 13
    grid = {"altitude": np.linspace(0.0, 12000.0, n), "mach": np.linspace(0.2, 0.8, n)}
    base = TrimSpec(altitude=0.0, mach=0.3)
    rows = []
    for workers in (1, 2):
        times, tables = measure_each(lambda w=workers: sweep(model, base, grid, workers=w),
                                     1 if quick else 3)
        tab = tables[-1]
        failed = tab.failures
        solvers: dict[str, int] = {}
        for r in tab.rows:
            solvers[r["solver"]] = solvers.get(r["solver"], 0) + 1
        med = float(np.median(times))
        rows.append(Result(
            f"trim: sweep {n}x{n} workers={workers}", times, unit="sweep",
            note=(f"altitude 0..12000 m x Mach 0.2..0.8, solver 'auto' (warm-started "
                  f"Newton, Ipopt fallback); {'serial' if workers == 1 else 'process pool'}"),
            baseline=(f"trim: sweep {n}x{n} workers=1",) if workers > 1 else (),
            extra={"trims_per_s": len(tab) / med, "failed": f"{len(failed)}/{len(tab)}",
                   "failed_at": _failure_region(failed), "final_solver": solvers,
                   "_failed_points": [(r["altitude"], r["mach"]) for r in failed],
                   "solver_time_s": float(sum(r["time_s"] for r in tab.rows))}))
    return rows


def _failure_region(failed: list[dict]) -> str:
    if not failed:
        return "none"
    by_alt: dict[float, list[float]] = {}
    for r in failed:
        by_alt.setdefault(r["altitude"], []).append(r["mach"])
    parts = [f"h={h:g} m: M " + ",".join(f"{v:.2f}" for v in sorted(m))
             for h, m in sorted(by_alt.items())]
    return "; ".join(parts)

