"""Envelope sweeps: trims over a grid, ordered for continuation, in one NLP.

The grid's points are visited in serpentine (boustrophedon) order so that each
trim is warm-started from a neighbour; one :class:`~symfd.trim.TrimProblem`
serves every point (the condition values are NLP parameters). Failed points
stay in the table, flagged, and the next point starts from the last success.

Grid variables are TrimSpec fields (``altitude``, ``airspeed``, ``mach``,
``gamma``, ``turn_rate``, ...) or model parameters (``mass``, ``Ixx``, ...).

Large sweeps run in worker processes (``workers > 1``): the serpentine order is
cut into one contiguous chunk per worker, each worker rebuilds the model from
its recipe and sweeps its chunk with warm starts; :func:`sweep_chunk` is the unit of work and is a
plain picklable function, so the same chunks can be handed to a Dask cluster.
"""

from __future__ import annotations

import csv
import itertools
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from symfd.errors import ModelError, TrimSpecError
from symfd.trim.problem import TrimProblem
from symfd.trim.spec import TrimSpec

SPEC_FIELDS = {f.name for f in fields(TrimSpec)}


@dataclass
class SweepTable:
    """One row per grid point: condition, states, inputs, outputs, solver columns.

    Attributes
    ----------
    variables : the grid variables, in grid order
    rows : list of name -> value maps, in grid order (not solve order)
    units : column name -> unit
    builds : TrimProblem constructions used for the sweep (per process)
    """

    variables: list[str]
    rows: list[dict[str, Any]]
    units: dict[str, str] = field(default_factory=dict)
    builds: int = 0

    def __len__(self) -> int:
        return len(self.rows)

    def column(self, name: str) -> np.ndarray:
        """The values of one column (NaN where a row lacks it)."""
        if not self.rows or name not in self.rows[0]:
            raise ModelError(f"unknown column {name!r}: expected one of "
                             f"{', '.join(self.rows[0]) if self.rows else '(empty table)'}")
        return np.array([r.get(name, math.nan) for r in self.rows], dtype=float)

    @property
    def failures(self) -> list[dict[str, Any]]:
        """The rows whose trim failed."""
        return [r for r in self.rows if not r["success"]]

    def to_csv(self, path: str | Path) -> Path:
        """Write the table (header: column names) to a CSV file."""
        path = Path(path)
        names = list(self.rows[0]) if self.rows else self.variables
        with path.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=names)
            writer.writeheader()
            for row in self.rows:
                writer.writerow({k: (repr(v) if isinstance(v, float) else v)
                                 for k, v in row.items()})
        return path


def serpentine(grid: Mapping[str, Sequence[float]]) -> list[tuple[int, ...]]:
    """Index tuples of the grid in boustrophedon order: neighbours are adjacent."""
    shape = [len(v) for v in grid.values()]
    order: list[tuple[int, ...]] = []
    for idx in itertools.product(*[range(n) for n in shape]):
        order.append(idx)
    out = []
    for outer in itertools.groupby(order, key=lambda t: t[:-1]):
        block = [t for t in outer[1]]
        flip = sum(outer[0]) % 2 == 1
        out.extend(reversed(block) if flip else block)
    return out


def _split(spec: TrimSpec, model: Any, point: Mapping[str, float]) -> tuple[TrimSpec, Any]:
    spec_changes = {k: v for k, v in point.items() if k in SPEC_FIELDS}
    params = {k: v for k, v in point.items() if k not in SPEC_FIELDS}
    unknown = [k for k in params if k not in model.parameters]
    if unknown:
        raise TrimSpecError(f"unknown sweep variable(s) {', '.join(unknown)}: expected trim "
                            f"conditions or model parameters ({', '.join(model.parameters.names)})")
    new_spec = spec.with_condition(**spec_changes) if spec_changes else spec
    return new_spec, model.parameter_vector(**params)


def _row(model: Any, point: Mapping[str, float], result: Any) -> dict[str, Any]:
    """Condition first; outputs of the same name as a condition (mach, airspeed) are the
    condition itself at a successful trim and are not repeated."""
    row: dict[str, Any] = dict(point)
    for group in (result.states, result.inputs, result.outputs):
        row.update({k: v for k, v in group.items() if k not in point})
    row.update(success=bool(result.success), solver=result.solver,
               iterations=int(result.iterations), time_s=float(result.time_s))
    return row


def sweep_chunk(model: Any, spec: TrimSpec, points: Sequence[Mapping[str, float]],
                solver: str = "auto",
                progress: Callable[[int], None] | None = None) -> tuple[list[dict], int]:
    """Trim at ``points`` in the given order with warm starts; returns rows and builds."""
    from symfd.trim import problem_for

    problem: TrimProblem | None = None
    last_good = None
    rows = []
    builds = 0
    for point in points:
        pspec, p_model = _split(spec, model, point)
        if problem is None:
            builds_before = TrimProblem.builds
            problem = problem_for(model, pspec)
            builds = TrimProblem.builds - builds_before
        result = problem.solve(pspec, guess=last_good, solver=solver if last_good else "ipopt",
                               p_model=p_model, raise_on_failure=False)
        if not result.success and solver != "ipopt":
            result = problem.solve(pspec, guess=None, solver="ipopt", p_model=p_model,
                                   raise_on_failure=False)
        if result.success:
            last_good = result
        rows.append(_row(model, point, result))
        if progress:
            progress(1)
    return rows, builds


def _worker(recipe: dict[str, Any], spec: TrimSpec, points: list[dict[str, float]],
            solver: str) -> tuple[list[dict], int]:
    from symfd.eom import build_model

    return sweep_chunk(build_model(**recipe), spec, points, solver)


def sweep(model: Any, spec: TrimSpec, grid: Mapping[str, Sequence[float]], solver: str = "auto",
          workers: int = 1, progress: bool | Callable[[int, int], None] = False) -> SweepTable:
    """Trim over the Cartesian ``grid`` (variable -> values).

    Parameters
    ----------
    model : the model (its ``meta['recipe']`` is needed for ``workers > 1``)
    spec : the base condition; grid values replace its fields or model parameters
    grid : e.g. ``{"altitude": [0, 3000, 6000], "mach": [0.3, 0.5]}``
    solver : 'auto' (Newton/SQP warm-started, Ipopt fallback) or any trim solver
    workers : processes to use (1: in this process)
    progress : True for a text progress bar on stderr, or ``callback(done, total)``
    """
    if not grid:
        raise TrimSpecError("the sweep grid is empty: give at least one variable")
    names = list(grid)
    values = {k: [float(v) for v in vs] for k, vs in grid.items()}
    order = serpentine(values)
    points = [{n: values[n][i] for n, i in zip(names, idx, strict=True)} for idx in order]
    total = len(points)
    report = _progress(progress, total)
    if workers <= 1:
        rows, builds = sweep_chunk(model, spec, points, solver, report)
    else:
        rows, builds = _parallel(model, spec, points, names, solver, workers, report)
    shape = [len(values[n]) for n in names]
    position = {tuple(values[n][i] for n, i in zip(names, idx, strict=True)):
                int(np.ravel_multi_index(idx, shape)) for idx in order}
    rows.sort(key=lambda r: position[tuple(r[n] for n in names)])
    units = {v.name: v.unit for v in (*model.states, *model.inputs, *model.outputs)}
    return SweepTable(names, rows, units, builds)


def _parallel(model: Any, spec: TrimSpec, points: list[dict[str, float]], names: list[str],
              solver: str, workers: int,
              report: Callable[[int], None]) -> tuple[list[dict], int]:
    recipe = model.meta.get("recipe")
    if recipe is None:
        raise TrimSpecError(f"model {model.name!r} cannot be rebuilt in worker processes (it "
                            "was not made by symfd.eom.build_model from a file or built-in "
                            "aircraft); use workers=1")
    size = -(-len(points) // workers)
    chunks = [points[i:i + size] for i in range(0, len(points), size)]
    rows: list[dict] = []
    builds = 0
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_worker, recipe, spec, chunk, solver) for chunk in chunks]
        for fut in futures:
            chunk_rows, chunk_builds = fut.result()
            rows.extend(chunk_rows)
            builds = max(builds, chunk_builds)
            report(len(chunk_rows))
    return rows, builds


def _progress(progress: bool | Callable[[int, int], None], total: int) -> Callable[[int], None]:
    done = [0]

    def report(n: int) -> None:
        done[0] += n
        if callable(progress):
            progress(done[0], total)
        elif progress:
            width = 40
            filled = int(width * done[0] / total)
            sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done[0]}/{total}")
            if done[0] == total:
                sys.stderr.write("\n")
            sys.stderr.flush()

    return report
