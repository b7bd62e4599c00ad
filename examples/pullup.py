"""A constrained maximum-altitude pull-up of the business jet (6-DOF, quaternions).

The 13-state quaternion model of the FLIGHT business jet starts in straight and
level flight at 3050 m and 150 m/s and has 20 s to gain as much altitude as it
can, ending in level flight (gamma = 0) at no less than 80 m/s: a zoom climb
that trades speed for height. Controls: stabilator and throttle within their
limits, rate limited (20 deg/s, 0.5 /s) and starting from the trim; the lateral
controls, elevator, spoiler and flap are held at zero.

Path constraints show up active: the load factor sits at its limit n = 3 through
the pull, alpha at its lower limit -5 deg through the push-over that levels the
aircraft off at the top, and the throttle at full. The pitch attitude passes
70 deg, close to the Euler-angle singularity; the quaternion model has none (the
unit norm is kept by projecting the state at every node, see
:mod:`symfd.ocp.transcription`).

Solved with collocation (from the default guess) and with multiple shooting on
the same mesh (started from the collocation solution), both re-simulated with
CVODES. Writes, into the output folder (default ``out/examples/pullup``):

- ``trajectory.png``: states, controls and constrained outputs with their bounds;
- ``resimulation.png``: the collocation states against their re-simulation;
- ``path_constraints.png``: load factor, alpha, airspeed and gamma of both
  transcriptions;
- ``trajectory.csv`` and ``summary.json``.

Run: ``python examples/pullup.py [OUT_DIR]`` (about 15 s).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

from symfd.eom import build_model
from symfd.ocp import (
    Condition,
    OcpResult,
    OptimalControlProblem,
    PathConstraint,
)
from symfd.ocp.compare import defect_lines, solve_both
from symfd.plotting import compare
from symfd.trim import trim

ALTITUDE, AIRSPEED = 3050.0, 150.0  # m, m/s
DURATION = 20.0  # s
LOAD_FACTOR_MAX = 3.0
ALPHA_RANGE = (math.radians(-5.0), math.radians(12.0))  # rad
FINAL_AIRSPEED_MIN = 80.0  # m/s
RATES = {"stabilator": math.radians(20.0), "throttle": 0.5}  # rad/s, 1/s
HELD = ("elevator", "aileron", "rudder", "spoiler", "flap")
INTERVALS, SUBSTEPS = 40, 2
"""The mesh of :func:`main`; multiple shooting uses SUBSTEPS RK4 steps per interval."""
DEFECT_BOUNDS = {"collocation": 3e-3, "multiple shooting": 1e-2}
"""Largest max_scaled_defect of the re-simulation on that mesh (speeds per 100 m/s,
lengths per 1000 m, angles in rad, rates in rad/s), per transcription."""
AGREEMENT = 1e-3
"""Largest relative difference of the objectives of the two transcriptions."""
TEST_INTERVALS, TEST_SUBSTEPS = 20, 2
"""The coarse mesh of the tests."""
TEST_DEFECT_BOUNDS = {"collocation": 2e-2, "multiple shooting": 0.2}
TEST_AGREEMENT = 1e-2
"""DEFECT_BOUNDS and AGREEMENT on the coarse mesh."""


def build_problem(attitude: str = "quaternion", **options: Any) -> OptimalControlProblem:
    """The pull-up (see the module docstring); ``attitude="euler"`` for the 12-state model.

    ``options`` go to :class:`~symfd.ocp.OptimalControlProblem` (e.g. ``theta_warning``).
    """
    model = build_model("bizjet", attitude=attitude)
    start = trim(model, altitude=ALTITUDE, airspeed=AIRSPEED)
    return OptimalControlProblem(
        model, horizon=DURATION, objective=("final", "-h / 1000"),
        initial=Condition.from_trim(start, inputs=True, position=True),
        final={"gamma": 0.0, "airspeed": (FINAL_AIRSPEED_MIN, 300.0)},
        input_bounds={n: 0.0 for n in HELD}, input_rate_bounds=RATES,
        path=[PathConstraint("load_factor", 0.0, LOAD_FACTOR_MAX),
              PathConstraint("alpha", *ALPHA_RANGE)], **options)


def solve_all(intervals: int = INTERVALS, substeps: int = SUBSTEPS) -> dict[str, OcpResult]:
    """Collocation, then multiple shooting from its solution; both re-simulated."""
    return solve_both(build_problem(), intervals, substeps)


def altitude_gain(result: OcpResult) -> float:
    """Final minus initial altitude [m]."""
    h = result.outputs["h"]
    return float(h[-1] - h[0])


def main(out_dir: str | Path = "out/examples/pullup") -> list[Path]:
    """Solve, print the comparison, write the figures; returns their paths."""
    folder = Path(out_dir)
    results = solve_all()
    print("\n".join(defect_lines(results, DEFECT_BOUNDS)))
    col, ms = results["collocation"], results["multiple shooting"]
    print(f"altitude gain: collocation {altitude_gain(col):.2f} m, multiple shooting "
          f"{altitude_gain(ms):.2f} m; max pitch attitude "
          f"{math.degrees(max(col.outputs['theta'])):.1f} deg")
    paths = list(col.save(folder).values())
    series = {k: r.to_timeseries() for k, r in results.items()}
    paths.append(folder / "path_constraints.png")
    compare(series, ["load_factor", "alpha", "airspeed", "gamma", "h", "stabilator"],
            paths[-1])
    return paths


if __name__ == "__main__":
    for p in main(*sys.argv[1:2]):
        print(p)
