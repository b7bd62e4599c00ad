"""Minimum-time 180 deg heading reversal of the business jet (6-DOF).

The 12-state Euler-angle model of the FLIGHT business jet starts in a straight
and level trim at 3050 m and 120 m/s heading north and must end in the straight
and level trim at the same altitude and speed heading south (every state of the
final trim but the horizontal position), in minimum time. Controls: aileron,
rudder, stabilator and throttle within their limits, starting from the trimmed
positions and rate limited (20 deg/s each and 0.5 /s); elevator, spoiler and
flap are held at zero. Path constraints: load factor 0 to 2.5, alpha -5 to 12 deg,
sideslip within 5 deg, and the aircraft's envelope (Mach).

Solved with collocation (from the default guess) and with multiple shooting on
the same mesh (started from the collocation solution), both re-simulated with
CVODES. Writes, into the output folder (default ``out/examples/heading_reversal``):

- ``trajectory.png``: states, controls and constrained outputs (collocation);
- ``resimulation.png``: the collocation states against their re-simulation;
- ``shooting_vs_collocation.png``: the two transcriptions overlaid;
- ``ground_track.png``: north against east position;
- ``trajectory.csv`` and ``summary.json``.

Run: ``python examples/heading_reversal.py [OUT_DIR]`` (about 15 s).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from symfd.eom import build_model
from symfd.ocp import (
    Condition,
    OcpResult,
    OptimalControlProblem,
    PathConstraint,
)
from symfd.ocp.compare import defect_lines, solve_both
from symfd.plotting import compare, plot_crossplot
from symfd.trim import trim

ALTITUDE, AIRSPEED = 3050.0, 120.0  # m, m/s
LOAD_FACTOR_MAX = 2.5
ALPHA_RANGE = (math.radians(-5.0), math.radians(12.0))  # rad
BETA_MAX = math.radians(5.0)  # rad
RATES = {"aileron": math.radians(20.0), "rudder": math.radians(20.0),
         "stabilator": math.radians(20.0), "throttle": 0.5}  # rad/s, 1/s
HELD = ("elevator", "spoiler", "flap")
INTERVALS, SUBSTEPS = 40, 2
"""The mesh of :func:`main`; multiple shooting uses SUBSTEPS RK4 steps per interval."""
DEFECT_BOUNDS = {"collocation": 1e-3, "multiple shooting": 3e-3}
"""Largest max_scaled_defect of the re-simulation on that mesh (speeds per 100 m/s,
lengths per 1000 m, angles in rad, rates in rad/s), per transcription."""
AGREEMENT = 1e-3
"""Largest relative difference of the objectives of the two transcriptions."""
TEST_INTERVALS, TEST_SUBSTEPS = 20, 2
"""The coarse mesh of the tests."""
TEST_DEFECT_BOUNDS = {"collocation": 1e-2, "multiple shooting": 5e-2}
TEST_AGREEMENT = 1e-2
"""DEFECT_BOUNDS and AGREEMENT on the coarse mesh."""


def build_problem(attitude: str = "euler") -> OptimalControlProblem:
    """The heading reversal (see the module docstring)."""
    model = build_model("bizjet", attitude=attitude)
    start = trim(model, altitude=ALTITUDE, airspeed=AIRSPEED)
    end = trim(model, altitude=ALTITUDE, airspeed=AIRSPEED, heading=math.pi)
    return OptimalControlProblem(
        model, horizon=(5.0, 120.0, 25.0), objective="time",
        initial=Condition.from_trim(start, inputs=True, position=True), final=end,
        input_bounds={n: 0.0 for n in HELD}, input_rate_bounds=RATES,
        path=[PathConstraint("load_factor", 0.0, LOAD_FACTOR_MAX),
              PathConstraint("alpha", *ALPHA_RANGE),
              PathConstraint("beta", -BETA_MAX, BETA_MAX)])


def solve_all(intervals: int = INTERVALS, substeps: int = SUBSTEPS) -> dict[str, OcpResult]:
    """Collocation, then multiple shooting from its solution; both re-simulated."""
    return solve_both(build_problem(), intervals, substeps)


def main(out_dir: str | Path = "out/examples/heading_reversal") -> list[Path]:
    """Solve, print the comparison, write the figures; returns their paths."""
    folder = Path(out_dir)
    results = solve_all()
    print("\n".join(defect_lines(results, DEFECT_BOUNDS)))
    col, ms = results["collocation"], results["multiple shooting"]
    print(f"minimum time: collocation {col.t_final:.3f} s, multiple shooting "
          f"{ms.t_final:.3f} s (relative difference {abs(col.t_final / ms.t_final - 1):.1e})")
    paths = list(col.save(folder).values())
    series = {k: r.to_timeseries() for k, r in results.items()}
    paths.append(folder / "shooting_vs_collocation.png")
    compare(series, ["phi", "psi", "load_factor", "alpha", "aileron", "stabilator",
                     "throttle"], paths[-1])
    paths.append(folder / "ground_track.png")
    plot_crossplot(series["collocation"], "y", "x", paths[-1])
    return paths


if __name__ == "__main__":
    for p in main(*sys.argv[1:2]):
        print(p)
