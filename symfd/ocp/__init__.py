"""Optimal control on symfd models: trajectory optimisation with the trim and simulation models.

The model that trims and linearizes is also the dynamics of an optimal-control
problem (OCP); trim results serve as boundary conditions and initial guesses.

>>> import math
>>> from symfd.eom import build_model
>>> from symfd.ocp import Collocation, OptimalControlProblem, PathConstraint
>>> from symfd.trim import trim
>>> model = build_model("bizjet")
>>> start = trim(model, altitude=3050, airspeed=120)
>>> end = trim(model, altitude=3050, airspeed=120, heading=math.pi)
>>> problem = OptimalControlProblem(
...     model, horizon=(5, 120, 30), objective="time", initial=start, final=end,
...     input_bounds={"elevator": 0, "spoiler": 0, "flap": 0},
...     path=[PathConstraint("load_factor", 0.0, 2.5)])
>>> result = problem.solve(Collocation(intervals=30))     # doctest: +SKIP
>>> result.t_final, result.resimulate().max_scaled_defect  # doctest: +SKIP

Modules: :mod:`~symfd.ocp.problem` (the problem, its conditions, objective and
guesses), :mod:`~symfd.ocp.transcription` (multiple shooting and collocation,
the NLP and Ipopt), :mod:`~symfd.ocp.structured` (the NLP from per-interval
derivative blocks), :mod:`~symfd.ocp.result` (the solution, diagnostics,
re-simulation, plots), :mod:`~symfd.ocp.problem_file` (the TOML problem file of
``symfd optimize``) and :mod:`~symfd.ocp.command` (that command).
"""

from __future__ import annotations

from symfd.ocp.problem import (
    Condition,
    Guess,
    Horizon,
    Objective,
    OptimalControlProblem,
    PathConstraint,
)
from symfd.ocp.problem_file import EXAMPLE, ProblemFile, load_problem
from symfd.ocp.result import OcpResult, Resimulation
from symfd.ocp.transcription import (
    Collocation,
    MultipleShooting,
    TranscribedProblem,
    Transcription,
    mesh_fractions,
)
from symfd.trim.point_mass import point_mass_trim

__all__ = ["EXAMPLE", "Collocation", "Condition", "Guess", "Horizon", "MultipleShooting",
           "Objective", "OcpResult", "OptimalControlProblem", "PathConstraint", "ProblemFile",
           "Resimulation", "TranscribedProblem", "Transcription", "load_problem",
           "mesh_fractions", "point_mass_trim"]
