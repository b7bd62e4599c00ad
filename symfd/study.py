"""Envelope and design studies: trim (and linear models and named modes) over grids and
Monte Carlo samples of conditions and model parameters, serially or on Dask.

A :class:`Study` names a model recipe (aircraft, attitude form, Earth model),
a base condition (TrimSpec keyword arguments, SI), a grid (``name -> values``)
over any TrimSpec condition and any model parameter (``mass``, ``Iyy``,
``g``, ``wind_N``, ...), and optionally Monte Carlo draws (``name ->
("normal", mean, sd)`` or ``("uniform", low, high)``, ``samples``, ``seed``).
Its points are the grid (last name fastest) for each sample; they are cut
into chunks of neighbouring points, and each chunk is trimmed in order with
warm starts from the previous converged point. The chunk is the unit of work:
the serial path and every Dask worker run exactly the same chunks, so their
results agree point for point.

Execution: serial in this process (the default; Dask is not imported), or
on ``dask.distributed``: ``scheduler="local"`` starts a LocalCluster of
``workers`` processes on 127.0.0.1, ``scheduler="tcp://HOST:PORT"`` uses a
running cluster (its workers need symfd installed). A worker rebuilds the
model from the recipe once and keeps it (and its compiled trim problem).
Dask re-runs the chunks of a worker that dies; the client writes every chunk
once.

Results: a Parquet dataset (a folder ``NAME.parquet`` of one file per finished
chunk, each written to a temporary name and renamed), with the study
definition and the column units as Parquet metadata. Finished chunks are kept
when the run stops (Ctrl-C, a lost cluster); ``resume=True`` skips them.
:func:`read_study` returns one ``pyarrow.Table`` ordered by point
(``.to_pandas()`` with pandas installed).

Columns: ``point``, ``chunk``, the study variables by name (SI), ``success``,
``iterations``, ``max_residual``, ``message``, ``state.<name>``,
``input.<name>``, ``output.<name>`` and, with ``modes=True``,
``mode.<name>.re``, ``.im`` [1/s], ``.omega_n`` [rad/s], ``.zeta`` [-] of each
named, non-neutral mode (a second mode of the same name gets ``<name>_2``);
with only ``linearize=True``, ``eig.<i>.re`` and ``.im`` of every eigenvalue
(largest first). A name that is both a model parameter and a condition
(``mu`` on the rotating Earth) is the model parameter.
"""

from __future__ import annotations

import json
import math
import os
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from symfd.errors import StudyError, SymfdError
from symfd.trim.sensitivity import CONDITION_UNITS

DISTRIBUTIONS = ("normal", "uniform")
SCHEMA_KEY = b"symfd.study"
UNITS_KEY = b"symfd.units"
PART_PREFIX = "part-"

__all__ = ["Study", "StudyError", "read_study", "run_chunk", "run_study", "study_units"]


@dataclass(frozen=True)
class Study:
    """A grid and/or Monte Carlo study (see the module docstring).

    Attributes
    ----------
    aircraft : built-in aircraft name or TOML file (the workers rebuild it)
    base : TrimSpec keyword arguments of every point (SI, radians)
    grid : name -> values; names are TrimSpec conditions or model parameters (a
        name that is both, ``mu`` on the rotating Earth, is the model parameter)
    distributions : name -> (kind, a, b): ('normal', mean, sd) or ('uniform', low, high)
    samples, seed : Monte Carlo draws per grid point and the generator seed
    attitude, earth : the model form
    solver : trim solver ('ipopt', 'newton', 'sqp', 'auto')
    linearize : store the eigenvalues of the linear model (implied by ``modes``)
    modes : store the named modes (eigenvalue, omega_n, zeta)
    chunk_size : points per task
    """

    aircraft: str
    base: Mapping[str, Any]
    grid: Mapping[str, Sequence[float]] = field(default_factory=dict)
    distributions: Mapping[str, Sequence[Any]] = field(default_factory=dict)
    samples: int = 0
    seed: int = 0
    attitude: str = "euler"
    earth: str = "flat"
    solver: str = "ipopt"
    linearize: bool = False
    modes: bool = False
    chunk_size: int = 16

    def __post_init__(self) -> None:
        object.__setattr__(self, "base", dict(self.base))
        object.__setattr__(self, "grid", {k: [float(v) for v in vals]
                                          for k, vals in dict(self.grid).items()})
        object.__setattr__(self, "distributions", {
            k: (str(d[0]), float(d[1]), float(d[2])) for k, d in
            _checked_distributions(self.distributions).items()})
        for name, values in self.grid.items():
            if not values or not all(math.isfinite(v) for v in values):
                raise StudyError(f"grid {name!r} = {values!r}: expected one or more finite "
                                 "numbers")
        if set(self.grid) & set(self.distributions):
            raise StudyError(f"{', '.join(sorted(set(self.grid) & set(self.distributions)))}: "
                             "expected each variable in the grid or in the distributions, "
                             "not both")
        if self.distributions and self.samples < 1:
            raise StudyError(f"samples = {self.samples!r}: expected a positive count with "
                             "distributions")
        if self.samples and not self.distributions:
            raise StudyError(f"samples = {self.samples!r} without distributions: expected "
                             "distributions to draw from (or samples = 0)")
        if not isinstance(self.chunk_size, int) or self.chunk_size < 1:
            raise StudyError(f"chunk_size = {self.chunk_size!r}: expected a positive integer")

    @property
    def variables(self) -> list[str]:
        """The study variables: grid names then distribution names."""
        return [*self.grid, *self.distributions]

    @property
    def n_points(self) -> int:
        """Number of points: grid points times samples."""
        n_grid = math.prod(len(v) for v in self.grid.values())
        return n_grid * (self.samples if self.distributions else 1)

    @property
    def n_chunks(self) -> int:
        """Number of chunks (tasks)."""
        return -(-self.n_points // self.chunk_size)

    def draws(self) -> dict[str, np.ndarray]:
        """The Monte Carlo samples by name: ``numpy.random.default_rng(seed)`` draws,
        ``samples`` per distribution in name order (computed once per process)."""
        key = self.to_json()
        if key not in _DRAWS:
            rng = np.random.default_rng(self.seed)
            _DRAWS.clear()  # one study at a time per process
            _DRAWS[key] = {name: (rng.normal(a, b, self.samples) if kind == "normal"
                                  else rng.uniform(a, b, self.samples))
                           for name, (kind, a, b) in self.distributions.items()}
        return _DRAWS[key]

    def chunk(self, index: int) -> list[tuple[int, dict[str, float]]]:
        """(point index, values) of chunk ``index``: the grid (last name fastest) for each
        sample, cut into runs of ``chunk_size`` neighbouring points."""
        if not 0 <= index < self.n_chunks:
            raise StudyError(f"chunk {index!r}: expected 0 to {self.n_chunks - 1}")
        shape = [len(v) for v in self.grid.values()]
        n_grid = math.prod(shape)
        draws = self.draws() if self.distributions else {}
        out = []
        for i in range(index * self.chunk_size, min(self.n_points,
                                                     (index + 1) * self.chunk_size)):
            sample, g = divmod(i, n_grid)
            idx = np.unravel_index(g, shape) if shape else ()
            values = {n: vals[int(k)] for (n, vals), k in zip(self.grid.items(), idx,
                                                               strict=True)}
            values.update({n: float(c[sample]) for n, c in draws.items()})
            out.append((i, values))
        return out

    def recipe(self) -> dict[str, Any]:
        """The model recipe (arguments of :func:`symfd.eom.build_model`)."""
        return {"aircraft": self.aircraft, "attitude": self.attitude, "earth": self.earth}

    def to_json(self) -> str:
        """The definition as JSON text (stored with the results)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> Study:
        """The study of :meth:`to_json`."""
        return cls(**json.loads(text))


def _checked_distributions(dists: Mapping[str, Sequence[Any]]) -> dict[str, Sequence[Any]]:
    for name, d in dict(dists).items():
        if len(d) != 3 or d[0] not in DISTRIBUTIONS:
            raise StudyError(f"distribution of {name!r} = {d!r}: expected (kind, a, b) with "
                             f"kind one of {', '.join(DISTRIBUTIONS)}")
        kind, a, b = d[0], float(d[1]), float(d[2])
        if not (math.isfinite(a) and math.isfinite(b)):
            raise StudyError(f"distribution of {name!r} = {d!r}: expected finite numbers")
        if kind == "normal" and not b > 0:
            raise StudyError(f"normal distribution of {name!r}: expected sd > 0, got {b!r}")
        if kind == "uniform" and not b > a:
            raise StudyError(f"uniform distribution of {name!r}: expected high > low, got "
                             f"{a!r}, {b!r}")
    return dict(dists)


# ----------------------------------------------------------------- per chunk

_DRAWS: dict[str, dict[str, np.ndarray]] = {}
"""The Monte Carlo draws of the study this process works on."""
_MODELS: dict[str, Any] = {}
"""Models of this process by recipe (a Dask worker builds each once)."""


def study_model(study: Study) -> Any:
    """The study's model, built once per process from its recipe."""
    from symfd.eom import build_model

    key = json.dumps(study.recipe(), sort_keys=True)
    if key not in _MODELS:
        _MODELS[key] = build_model(**study.recipe())
    return _MODELS[key]


def check_study(study: Study, model: Any) -> None:
    """Refuse an unknown solver, or a study variable that is neither a TrimSpec condition
    nor a model parameter."""
    from symfd.trim import SOLVERS, TrimSpec

    if study.solver not in SOLVERS:
        raise StudyError(f"unknown trim solver {study.solver!r}: expected one of "
                         f"{', '.join(SOLVERS)}")

    for name in study.variables:
        if name not in CONDITION_UNITS and name not in model.parameters:
            raise StudyError(f"unknown study variable {name!r}: expected a condition "
                             f"({', '.join(CONDITION_UNITS)}) or a model parameter "
                             f"({', '.join(model.parameters.names)})")
    try:
        _spec(study, model, study.chunk(0)[0][1], TrimSpec)
    except TypeError as err:
        raise StudyError(f"study base condition {study.base!r}: expected TrimSpec keyword "
                         f"arguments ({' '.join(str(err).split())})") from None


def _spec(study: Study, model: Any, values: Mapping[str, float], spec_type: Any) -> Any:
    """The TrimSpec of a point (a name that is a model parameter is not a condition)."""
    conditions = {k: v for k, v in values.items()
                  if k in CONDITION_UNITS and k not in model.parameters}
    base = dict(study.base)
    if any(k in conditions for k in ("airspeed", "mach", "cas")):
        base.update(airspeed=None, mach=None, cas=None)
    return spec_type(**{**base, **conditions})


def run_chunk(study: Study, index: int) -> dict[str, list[Any]]:
    """Trim (and linearize, classify) the points of chunk ``index``: columns by name."""
    from symfd.trim import TrimSpec, problem_for

    model = study_model(study)
    rows = []
    guess = None
    trimmed: list[tuple[dict[str, Any], Any]] = []
    for point, values in study.chunk(index):
        row: dict[str, Any] = {"point": point, "chunk": index, **values}
        try:
            spec = _spec(study, model, values, TrimSpec)
            p = model.parameter_vector(**{k: v for k, v in values.items()
                                          if k in model.parameters})
            result = problem_for(model, spec).solve(spec, guess=guess, solver=study.solver,
                                                    p_model=p, raise_on_failure=False)
        except SymfdError as err:
            row.update(success=False, iterations=0, max_residual=math.nan,
                       message=" ".join(str(err).split()))
            rows.append(row)
            continue
        row.update(success=bool(result.success), iterations=int(result.iterations),
                   max_residual=float(result.max_residual),
                   message="; ".join(result.messages))
        row.update({f"state.{k}": v for k, v in result.states.items()})
        row.update({f"input.{k}": v for k, v in result.inputs.items()})
        row.update({f"output.{k}": v for k, v in result.outputs.items()})
        if result.success:
            guess = result
            trimmed.append((row, result))
        rows.append(row)
    if trimmed and (study.modes or study.linearize):
        for (row, _), columns in zip(trimmed, _mode_columns(
                model, [result for _, result in trimmed], study.modes), strict=True):
            row.update(columns)
    return _columns(rows)


def _mode_columns(model: Any, results: Sequence[Any], named: bool
                  ) -> list[dict[str, float]]:
    """Per trim result, its eigenvalues (or named modes) columns; all points linearized
    and classified together (:func:`symfd.linearize.linearize_many`,
    :func:`symfd.modes.modes_of_many`)."""
    from symfd.linearize import linearize_many
    from symfd.modes import modes_of_many

    models = linearize_many(model, results)
    if not named:
        return [_eigenvalue_columns(lm.A) for lm in models]
    return [_named_columns(modes) for modes in modes_of_many(models)]


def _eigenvalue_columns(a: np.ndarray) -> dict[str, float]:
    out: dict[str, float] = {}
    lam = sorted(np.linalg.eigvals(a), key=lambda c: (-abs(c), c.imag))
    for i, c in enumerate(lam):
        out[f"eig.{i}.re"], out[f"eig.{i}.im"] = float(c.real), float(c.imag)
    return out


def _named_columns(modes: Sequence[Any]) -> dict[str, float]:
    out: dict[str, float] = {}
    for m in modes:
        if m.name == "neutral":
            continue
        name, k = m.name, 2
        while f"mode.{name}.re" in out:
            name, k = f"{m.name}_{k}", k + 1
        eig = m.eigenvalue
        out.update({f"mode.{name}.re": float(eig.real), f"mode.{name}.im": float(eig.imag),
                    f"mode.{name}.omega_n": float(m.natural_frequency),
                    f"mode.{name}.zeta": float(m.damping_ratio)})
    return out


def _columns(rows: list[dict[str, Any]]) -> dict[str, list[Any]]:
    names: list[str] = []
    for r in rows:
        names += [k for k in r if k not in names]
    return {n: [r.get(n, _missing(n)) for r in rows] for n in names}


def _missing(name: str) -> Any:
    return "" if name == "message" else (False if name == "success" else math.nan)


def column_units(study: Study, model: Any, columns: Sequence[str]) -> dict[str, str]:
    """Column name -> unit."""
    units = {"point": "-", "chunk": "-", "success": "-", "iterations": "-",
             "max_residual": "(equation units)", "message": "-"}
    for name in study.variables:
        units[name] = model.parameters[name].unit if name in model.parameters \
            else CONDITION_UNITS[name]
    for kind, vs in (("state", model.states), ("input", model.inputs),
                     ("output", model.outputs)):
        units.update({f"{kind}.{v.name}": v.unit for v in vs})
    suffix = {"re": "1/s", "im": "1/s", "omega_n": "rad/s", "zeta": "-"}
    for c in columns:
        if c.startswith(("mode.", "eig.")):
            units[c] = suffix[c.rsplit(".", 1)[1]]
    return {c: units[c] for c in columns}


# ----------------------------------------------------------------- storage

class StudyStore:
    """The Parquet dataset folder of a study: one part file per finished chunk."""

    def __init__(self, path: str | Path, study: Study, model: Any, resume: bool) -> None:
        self.path = Path(path)
        self.study, self.model = study, model
        if self.path.exists() and not self.path.is_dir():
            raise StudyError(f"{self.path}: expected a study folder (NAME.parquet), got an "
                             "existing file")
        parts = sorted(self.path.glob(f"{PART_PREFIX}*.parquet")) if self.path.exists() else []
        if parts and not resume:
            raise StudyError(f"{self.path} already holds {len(parts)} finished chunks: "
                             "expected an empty or new folder (or resume=True / --resume)")
        self.done = self._finished(parts)
        self.path.mkdir(parents=True, exist_ok=True)

    def _finished(self, parts: list[Path]) -> set[int]:
        import pyarrow.parquet as pq

        done = set()
        for part in parts:
            meta = pq.read_schema(part).metadata or {}
            if meta.get(SCHEMA_KEY, b"").decode() != self.study.to_json():
                raise StudyError(f"{part} belongs to a different study: expected the same "
                                 "definition to resume (or a new folder)")
            done.add(int(part.stem[len(PART_PREFIX):]))
        return done

    def part(self, index: int) -> Path:
        """The file of chunk ``index``."""
        return self.path / f"{PART_PREFIX}{index:06d}.parquet"

    def write(self, index: int, columns: Mapping[str, list[Any]]) -> None:
        """Write chunk ``index`` atomically (temporary name, then rename)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table(dict(columns))
        units = column_units(self.study, self.model, table.column_names)
        table = table.replace_schema_metadata({SCHEMA_KEY: self.study.to_json(),
                                               UNITS_KEY: json.dumps(units)})
        tmp = self.path / f".{PART_PREFIX}{index:06d}.parquet.tmp"
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, self.part(index))
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        self.done.add(index)


def read_study(path: str | Path) -> Any:
    """The results of a study folder as one ``pyarrow.Table`` ordered by point.

    The schema metadata holds ``symfd.study`` (the definition, JSON) and
    ``symfd.units`` (column -> unit, JSON); :func:`study_units` decodes them.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = Path(path)
    parts = sorted(folder.glob(f"{PART_PREFIX}*.parquet")) if folder.is_dir() else []
    if not parts:
        raise StudyError(f"{folder}: expected a study folder with part files, found none")
    tables = [pq.read_table(p) for p in parts]
    units: dict[str, str] = {}
    for t in tables:
        units.update(json.loads(t.schema.metadata[UNITS_KEY]))
    table = pa.concat_tables(tables, promote_options="default")
    table = table.sort_by("point")
    return table.replace_schema_metadata({SCHEMA_KEY: tables[0].schema.metadata[SCHEMA_KEY],
                                          UNITS_KEY: json.dumps(units)})


def study_units(table: Any) -> dict[str, str]:
    """Column -> unit of a table from :func:`read_study`."""
    return json.loads(table.schema.metadata[UNITS_KEY])


# ----------------------------------------------------------------- running

def run_study(study: Study, out: str | Path, *, workers: int = 1, scheduler: str | None = None,
              client: Any = None, resume: bool = False, progress: bool = False,
              on_chunk: Callable[[int], None] | None = None) -> Path:
    """Run ``study`` and write its results into the folder ``out`` (see the module docstring).

    Parameters
    ----------
    study : the study
    out : output folder (``NAME.parquet``)
    workers : Dask worker processes of a local cluster (1: serial, unless ``scheduler``)
    scheduler : None (serial if ``workers`` is 1, else a local cluster), 'local', or the
        address ``tcp://HOST:PORT`` of a running Dask scheduler
    client : a ``dask.distributed.Client`` to use instead (not closed)
    resume : skip the chunks already in ``out`` (same definition)
    progress : show a progress bar (tqdm, on stderr)
    on_chunk : called with each chunk index once its file is written

    Returns
    -------
    the output folder; a ``KeyboardInterrupt`` keeps the finished chunks and
    propagates
    """
    if not isinstance(workers, int) or workers < 1:
        raise StudyError(f"workers = {workers!r}: expected a positive integer")
    if scheduler is not None and scheduler != "local" and not str(scheduler).startswith(
            "tcp://"):
        raise StudyError(f"scheduler = {scheduler!r}: expected 'local' or tcp://HOST:PORT")
    _require("pyarrow")
    model = study_model(study)
    check_study(study, model)
    store = StudyStore(out, study, model, resume)
    todo = [i for i in range(study.n_chunks) if i not in store.done]
    bar = _progress(study.n_chunks, len(store.done), progress)

    def finished(index: int, columns: Mapping[str, list[Any]]) -> None:
        store.write(index, columns)
        bar.update(1)
        if on_chunk is not None:
            on_chunk(index)

    try:
        if client is None and scheduler is None and workers == 1:
            for i in todo:
                finished(i, run_chunk(study, i))
        else:
            _run_dask(study, todo, finished, workers, scheduler, client)
    finally:
        bar.close()
    return store.path


class _NoProgress:
    def update(self, n: int) -> None:
        """Nothing to show."""

    def close(self) -> None:
        """Nothing to close."""


def _require(module: str) -> Any:
    """Import ``module`` or raise a StudyError saying how to install it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise StudyError(f"studies need {module.split('.')[0]}: expected it installed "
                         "(pip install 'symfd[study]')") from None


def _progress(total: int, done: int, show: bool) -> Any:
    if not show:
        return _NoProgress()
    tqdm = _require("tqdm").tqdm
    return tqdm(total=total, initial=done, unit="chunk", disable=None, desc="study",
                leave=False)


def _run_dask(study: Study, todo: list[int], finished: Callable[[int, Any], None],
              workers: int, scheduler: str | None, client: Any) -> None:
    distributed = _require("dask.distributed")
    own_cluster = own_client = None
    try:
        if client is None:
            if scheduler in (None, "local"):
                own_cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                    dashboard_address=None)
                own_client = distributed.Client(own_cluster)
            else:
                own_client = _connect(distributed, scheduler)
            client = own_client
        token = f"{study_token(study)}-{uuid.uuid4().hex[:8]}"  # this run's own keys
        futures = [client.submit(run_chunk, study, i, key=f"symfd-study-{token}-{i}")
                   for i in todo]
        index = {f.key: i for f, i in zip(futures, todo, strict=True)}
        try:
            for fut in distributed.as_completed(futures):
                finished(index[fut.key], _result(distributed, fut, index[fut.key]))
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach a Dask scheduler [s]."""


def _connect(distributed: Any, address: str) -> Any:
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as err:
        raise StudyError(f"no Dask scheduler at {address} ({type(err).__name__}): expected a "
                         f"running scheduler reachable within {CONNECT_TIMEOUT_S:g} s") from None


def _result(distributed: Any, future: Any, index: int) -> Any:
    try:
        return future.result()
    except distributed.KilledWorker:
        raise StudyError(f"chunk {index} was lost with every worker that ran it: expected "
                         "workers that survive it (finished chunks are kept; --resume)") from None


def study_token(study: Study) -> str:
    """A short hash of the definition (the task keys of its chunks)."""
    import hashlib

    return hashlib.sha256(study.to_json().encode()).hexdigest()[:12]

