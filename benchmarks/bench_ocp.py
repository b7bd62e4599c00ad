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
``defect`` is the largest scaled re-simulation defect of the solution (CVODES,
rtol = atol = 1e-10; speeds per 100 m/s, lengths per 1000 m, angles in rad), the
honest measure of the transcription error.
"""

from __future__ import annotations

import importlib.util
import statistics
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


def _rows(row: str, problem: Any, transcription: Any, guess: Any, repeats: int,
          note: str) -> tuple[list[Result], Any]:
    """A 'solve' row and a 'per iteration' row; also the last result."""
    nlp = transcription.build(problem)
    times, results = measure_each(lambda: nlp.solve(guess), repeats)
    last = results[-1]
    iterations = [r.iterations for r in results]
    n_var, n_con = nlp.size
    extra = {"iterations": last.iterations, "objective": last.objective,
             "defect": last.resimulate().max_scaled_defect, "build_s": nlp.build_time_s,
             "function_s": last.stats["function_time_s"], "status": last.stats["status"],
             "variables": n_var, "constraints": n_con, "_t_final_s": last.t_final,
             "_iterations_each": iterations}
    per_iteration = [t / max(n, 1) for t, n in zip(times, iterations, strict=True)]
    rows = [Result(row, times, unit="solve", note=f"{transcription.describe()}; {note}",
                   extra=extra),
            Result(f"{row} per iteration", per_iteration, unit="iteration",
                   note=f"{statistics.median(iterations):g} iterations")]
    return rows, last


def _example_rows(name: str, quick: bool) -> list[Result]:
    from symfd.ocp import Guess
    from symfd.ocp.compare import transcriptions

    mod = _example(name)
    problem = mod.build_problem()
    tr = transcriptions(mod.INTERVALS, mod.SUBSTEPS)
    repeats = 1 if quick else (3 if name == "min_time_climb" else 2)
    prefix = f"ocp: {name}"
    rows, col = _rows(f"{prefix} collocation", problem, tr["collocation"], None, repeats,
                      "from the default guess")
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
    for name in NAMES:
        rows.extend(_example_rows(name, quick))
    return rows
