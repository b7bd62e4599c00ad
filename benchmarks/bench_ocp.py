"""Optimal control: solve time, Ipopt iterations and time per iteration of the examples.

The three examples of ``examples/`` (point-mass minimum-time climb, 6-DOF
minimum-time heading reversal, quaternion 6-DOF pull-up), solved as the examples
solve them: direct collocation (Radau, degree 3) from the default guess, then
direct multiple shooting (RK4) started from the collocation solution
(``Guess.from_result``), on the examples' own meshes (``INTERVALS`` intervals,
``SUBSTEPS`` RK4 steps per interval). The climb also has a row for multiple
shooting from the default guess.

Each NLP is built once per row (``build_s`` in the notes: symbolic transcription
plus ``nlpsol``); the timed unit is one ``TranscribedProblem.solve`` (wall clock of
the Ipopt call; ``function_s`` is the part spent evaluating the NLP functions and
their exact first and second derivatives, the rest is Ipopt's own work, mostly
MUMPS). The ``per iteration`` rows divide each solve time by its iteration count.
``cpu_ms_per_iteration`` is the same by the process clock (steadier than the
wall clock on a machine shared with other work). ``defect`` is the largest scaled
re-simulation defect of the solution (CVODES,
rtol = atol = 1e-10; speeds per 100 m/s, lengths per 1000 m, angles in rad), the
honest measure of the transcription error. ``<callback>_share`` is the share of
the solve's wall clock in each Ipopt callback (objective, constraints, their
gradient and Jacobian, the Lagrangian Hessian; CasADi's solver statistics, wall
clock; ``_<callback>_ms_per_call`` and ``_<callback>_proc_ms_per_call`` are the
time per call by the wall and the process clock).

symfd gives Ipopt the derivatives of the NLP as per-interval blocks (SX Jacobian
and Hessian blocks of each interval's function, mapped over the mesh and scattered
into the global sparsity; :mod:`symfd.ocp.structured`). The 6-DOF heading reversal
has two baselines of the same NLP in the same run: CasADi differentiating the
whole NLP graph itself (``derivatives="casadi"``, MX: symfd's path before the
blocks) and the whole NLP expanded to SX (``casadi.expand``, the plain CasADi SX
formulation): faster per iteration than the MX graph, much slower to build.
``--quick`` solves the climb once on its small test mesh.
"""

from __future__ import annotations

import importlib.util
import statistics
import time
from pathlib import Path
from typing import Any

from common import Result, measure_each

TITLE = "optimal control: solve time, iterations and time per Ipopt iteration of the examples"

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NAMES = ("min_time_climb", "heading_reversal", "pullup")


def _example(name: str) -> Any:
    spec = importlib.util.spec_from_file_location(f"bench_example_{name}",
                                                  EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CALLBACKS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
"""The Ipopt callbacks whose share of the solve is reported (CasADi solver stats)."""


def _callback_shares(nlp: Any, wall: float) -> dict[str, Any]:
    """Share of the solve's wall clock in each NLP callback and its time per call [ms]
    (wall and process clock)."""
    stats = nlp.solver.stats()
    out: dict[str, Any] = {}
    for name in CALLBACKS:
        t, n = float(stats.get(f"t_wall_{name}", 0.0)), int(stats.get(f"n_call_{name}", 0))
        out[f"{name}_share"] = round(t / wall, 3)
        out[f"_{name}_ms_per_call"] = 1e3 * t / max(n, 1)
        out[f"_{name}_proc_ms_per_call"] = 1e3 * float(stats.get(f"t_proc_{name}", 0.0)) / max(
            n, 1)
    return out


def _rows(row: str, problem: Any, transcription: Any, guess: Any, repeats: int,
          note: str, options: Any = None, derivatives: str = "blocks"
          ) -> tuple[list[Result], Any]:
    """A 'solve' row, a 'per iteration' row and a 'build' row; also the last result."""
    nlp = transcription.build(problem, solver_options=options, derivatives=derivatives)
    cpu: list[float] = []

    def solve() -> Any:
        start = time.process_time()
        result = nlp.solve(guess)
        cpu.append(time.process_time() - start)
        return result

    times, results = measure_each(solve, repeats)
    last = results[-1]
    iterations = [r.iterations for r in results]
    n_var, n_con = nlp.size
    extra = {"iterations": last.iterations, "objective": last.objective,
             "defect": last.resimulate().max_scaled_defect, "build_s": nlp.build_time_s,
             "function_s": last.stats["function_time_s"], "status": last.stats["status"],
             "variables": n_var, "constraints": n_con, "_t_final_s": last.t_final,
             "_iterations_each": iterations,
             "cpu_ms_per_iteration": round(1e3 * statistics.median(
                 [c / max(n, 1) for c, n in zip(cpu, iterations, strict=True)]), 2),
             **_callback_shares(nlp, last.stats["solve_time_s"])}
    per_iteration = [t / max(n, 1) for t, n in zip(times, iterations, strict=True)]
    rows = [Result(row, times, unit="solve", note=f"{transcription.describe()}; {note}",
                   extra=extra),
            Result(f"{row} per iteration", per_iteration, unit="iteration",
                   note=f"{statistics.median(iterations):g} iterations"),
            Result(f"{row} build", [nlp.build_time_s], unit="build",
                   note="symbolic transcription, derivative functions and nlpsol")]
    return rows, last


def _mesh(mod: Any, quick: bool) -> tuple[int, int]:
    """The example's mesh; its small test mesh (or a quarter of it) in quick mode."""
    if not quick:
        return mod.INTERVALS, mod.SUBSTEPS
    return getattr(mod, "TEST_INTERVALS", max(mod.INTERVALS // 4, 4)), 1


def _example_rows(name: str, quick: bool) -> list[Result]:
    from symfd.ocp import Guess
    from symfd.ocp.compare import transcriptions

    mod = _example(name)
    problem = mod.build_problem()
    tr = transcriptions(*_mesh(mod, quick))
    repeats = 1 if quick else (2 if name == "pullup" else 3)
    prefix = f"ocp: {name}"
    rows, col = _rows(f"{prefix} collocation", problem, tr["collocation"], None, repeats,
                      "from the default guess")
    if quick:
        return rows
    if name == "heading_reversal":  # the baselines: CasADi's own derivatives of the NLP
        whole, _ = _rows(f"{prefix} collocation, CasADi AD", problem, tr["collocation"],
                         None, repeats, "baseline: the same NLP, CasADi differentiates the "
                         "whole MX graph", derivatives="casadi")
        expanded, _ = _rows(f"{prefix} collocation, SX-expanded", problem, tr["collocation"],
                            None, repeats, "baseline: the same NLP expanded to SX "
                            "(casadi expand=True), CasADi's derivatives",
                            {"casadi.expand": True}, derivatives="casadi")
        for k in range(3):
            rows[k].baseline = (whole[k].name, expanded[k].name)
        rows += whole + expanded
    more, _ = _rows(f"{prefix} shooting", problem, tr["multiple shooting"],
                    Guess.from_result(col), repeats, "from the collocation solution")
    more[1].baseline = (f"{prefix} collocation per iteration",)
    rows += more
    if name == "min_time_climb":
        cold, _ = _rows(f"{prefix} shooting cold", problem, tr["multiple shooting"], None,
                        repeats, "from the default guess")
        cold[0].baseline = (f"{prefix} shooting",)
        rows += cold
    return rows


def run(quick: bool) -> list[Result]:
    rows: list[Result] = []
    for name in NAMES[:1] if quick else NAMES:
        rows.extend(_example_rows(name, quick))
    return rows
