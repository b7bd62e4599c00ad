"""Solving one problem with both transcriptions, as the examples and benchmarks do.

Collocation from the problem's default guess, then multiple shooting on the
same mesh started from the collocation solution; both re-simulated with CVODES.
Agreement between the two, and each one's re-simulation defect, are the honest
measures of transcription error.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from symfd.ocp.problem import Guess, OptimalControlProblem
from symfd.ocp.result import OcpResult
from symfd.ocp.transcription import Collocation, MultipleShooting


def transcriptions(intervals: int, substeps: int, degree: int = 3,
                   scheme: str = "radau") -> dict[str, Any]:
    """Collocation and multiple shooting on the same mesh."""
    return {"collocation": Collocation(intervals, degree=degree, scheme=scheme),
            "multiple shooting": MultipleShooting(intervals, substeps=substeps)}


def solve_both(problem: OptimalControlProblem, intervals: int, substeps: int
               ) -> dict[str, OcpResult]:
    """Collocation, then shooting warm-started from it; both re-simulated."""
    tr = transcriptions(intervals, substeps)
    col = problem.solve(tr["collocation"])
    shooting = problem.solve(tr["multiple shooting"], guess=Guess.from_result(col))
    for result in (col, shooting):
        result.resimulate()
    return {"collocation": col, "multiple shooting": shooting}


def defect_lines(results: Mapping[str, OcpResult], bounds: Mapping[str, float]) -> list[str]:
    """Each result's summary and whether its re-simulation defect meets the stated bound."""
    lines = []
    for label, r in results.items():
        met = r.resimulate().max_scaled_defect <= bounds[label]
        lines += [r.text(), f"  defect bound {bounds[label]:g}: {'met' if met else 'EXCEEDED'}"]
    return lines
