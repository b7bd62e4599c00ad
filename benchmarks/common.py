"""Shared machinery of the symfd benchmarks: results, timing, registry, machine, report.

A benchmark module is a file ``benchmarks/bench_<name>.py`` that defines

- ``TITLE``: one line saying what it measures (optional; the docstring's first
  line is used otherwise);
- ``run(quick: bool) -> list[Result]``: the measurements. ``quick`` asks for
  fewer repeats (a smoke run), not for different measurements.

Dropping a new ``bench_linearize.py`` / ``bench_codegen.py`` / ``bench_ocp.py``
next to the others registers it under ``linearize`` / ``codegen`` / ``ocp``;
nothing else needs editing. :func:`measure` does the timing (median of
repeats, each repeat a batch of calls), :class:`Result` holds one row of the
report, and ``Result.baseline`` names other rows of the same run that the row
is compared with (the time ratios are filled in by :func:`resolve_ratios`).
"""

from __future__ import annotations

import gc
import importlib
import json
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
PREFIX = "bench_"


# ---------------------------------------------------------------------------- results
@dataclass
class Result:
    """One row of the report: a timed quantity and its statistics.

    Attributes
    ----------
    name : row label, unique within the run (e.g. ``trim: newton warm``)
    times_s : time per unit (per call, per solve, per build) of each repeat [s]
    unit : what one time is for: 'call', 'solve', 'build', 'sweep', ...
    number : units timed together in each repeat (times are already divided)
    note : short free text shown in the table (what the row is, caveats)
    extra : further numbers and facts (residuals, iterations, throughput), kept in
        the JSON and shown compactly in the table
    baseline : names of other rows of the same run to compare with; the ratio
        ``this median / that median`` lands in ``ratios``
    ratios : baseline name -> time ratio (filled by :func:`resolve_ratios`)
    group : the benchmark module that produced the row (set by the runner)
    skipped : reason the measurement was not made (then ``times_s`` is empty)
    """

    name: str
    times_s: list[float] = field(default_factory=list)
    unit: str = "call"
    number: int = 1
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    baseline: tuple[str, ...] = ()
    ratios: dict[str, float] = field(default_factory=dict)
    group: str = ""
    skipped: str | None = None

    @classmethod
    def skip(cls, name: str, reason: str, **kw: Any) -> Result:
        """A row for a measurement that was not made, with the reason."""
        return cls(name=name, skipped=reason, **kw)

    @property
    def n(self) -> int:
        """Number of repeats."""
        return len(self.times_s)

    @property
    def median_s(self) -> float:
        return statistics.median(self.times_s) if self.times_s else math.nan

    @property
    def min_s(self) -> float:
        return min(self.times_s) if self.times_s else math.nan

    @property
    def max_s(self) -> float:
        return max(self.times_s) if self.times_s else math.nan

    @property
    def quartiles_s(self) -> tuple[float, float]:
        """First and third quartiles (inclusive method; min/max for fewer than 2 repeats)."""
        if len(self.times_s) < 2:
            return self.min_s, self.max_s
        q = statistics.quantiles(self.times_s, n=4, method="inclusive")
        return q[0], q[2]

    @property
    def iqr_s(self) -> float:
        q1, q3 = self.quartiles_s
        return q3 - q1

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["baseline"] = list(self.baseline)
        q1, q3 = self.quartiles_s
        d.update(median_s=self.median_s, min_s=self.min_s, max_s=self.max_s, q1_s=q1, q3_s=q3,
                 iqr_s=self.iqr_s, repeats=self.n)
        return _jsonable(d)


def resolve_ratios(results: Sequence[Result]) -> None:
    """Fill ``ratios`` of every row that names baselines present in ``results``."""
    by_name = {r.name: r for r in results}
    for r in results:
        for b in r.baseline:
            other = by_name.get(b)
            if other is not None and other.times_s and r.times_s:
                r.ratios[b] = r.median_s / other.median_s


# ----------------------------------------------------------------------------- timing
def _compiled_path_ready() -> None:
    """Let the background compilations the warm-up started finish, so that the timed
    calls are of the compiled path and do not share the processor with the compiler."""
    from symfd.compiled import wait_for_compilations

    wait_for_compilations()


def measure(fn: Callable[[], Any], repeats: int, number: int = 1, warmup: int = 1,
            setup: Callable[[], Any] | None = None) -> list[float]:
    """Time per call of ``fn()`` in each of ``repeats`` batches of ``number`` calls [s].

    ``warmup`` untimed calls come first (lazy construction, caches). ``setup``
    (untimed) runs before each batch. The garbage collector is off while a
    batch runs, as in :mod:`timeit`.
    """
    for _ in range(warmup):
        fn()
    _compiled_path_ready()
    times = []
    for _ in range(repeats):
        if setup is not None:
            setup()
        enabled = gc.isenabled()
        gc.disable()
        try:
            start = time.perf_counter()
            for _ in range(number):
                fn()
            elapsed = time.perf_counter() - start
        finally:
            if enabled:
                gc.enable()
        times.append(elapsed / number)
    return times


def measure_each(fn: Callable[[], Any], repeats: int, warmup: int = 0) -> tuple[list[float],
                                                                                list[Any]]:
    """Time each of ``repeats`` single calls of ``fn()``; also return what each call returned.

    For expensive, stateful operations (a fresh build, a whole sweep) where a
    batch would not be representative.
    """
    for _ in range(warmup):
        fn()
    _compiled_path_ready()
    times, values = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        values.append(fn())
        times.append(time.perf_counter() - start)
    return times, values


# --------------------------------------------------------------------------- registry
def available() -> dict[str, Path]:
    """Short name -> file of every benchmark module next to this file, sorted by name."""
    return {p.stem[len(PREFIX):]: p for p in sorted(HERE.glob(f"{PREFIX}*.py"))}


def load(name: str) -> Any:
    """Import the benchmark module ``bench_<name>``."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    module = importlib.import_module(PREFIX + name)
    if not callable(getattr(module, "run", None)):
        raise TypeError(f"{PREFIX}{name}.py does not define run(quick) -> list[Result]")
    return module


def title(module: Any) -> str:
    """The module's TITLE, or the first line of its docstring."""
    return getattr(module, "TITLE", None) or (module.__doc__ or module.__name__).strip(
        ).splitlines()[0]


# ---------------------------------------------------------------------------- machine
def cpu_model() -> str:
    """CPU model name from /proc/cpuinfo (Linux), else the platform's processor string."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                if key.strip() in ("model name", "Model", "Hardware", "cpu model"):
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _version(module: str) -> str:
    try:
        return str(importlib.import_module(module).__version__)
    except Exception:  # a missing or odd package is just reported
        return "not installed"


def machine_info() -> dict[str, Any]:
    """The facts needed to compare runs: CPU, cores, versions, BLAS/thread settings."""
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    env = {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS",
                                       "OMP_NUM_THREADS", "MKL_NUM_THREADS") if k in os.environ}
    symfd_path = "not importable"
    try:
        import symfd

        symfd_path = str(Path(symfd.__file__).resolve().parent)
    except Exception:
        pass
    return {
        "cpu": cpu_model(),
        "cores_logical": os.cpu_count(),
        "cores_usable": usable,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "casadi": _version("casadi"),
        "numpy": _version("numpy"),
        "scipy": _version("scipy"),
        "symfd": _version("symfd"),
        "symfd_path": symfd_path,
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "thread_env": env,
        "time": time.strftime("%Y-%m-%d %H:%M:%S %z"),
    }


def format_header(info: dict[str, Any]) -> str:
    coretype = info["openblas_coretype"]
    threads = ", ".join(f"{k}={v}" for k, v in info["thread_env"].items()
                        if k != "OPENBLAS_CORETYPE") or "none set"
    lines = [
        "symfd benchmarks",
        f"  machine : {info['cpu']}; {info['cores_usable']} usable of "
        f"{info['cores_logical']} logical cores; {info['platform']}",
        f"  python  : {info['python']} ({info['python_implementation']})",
        f"  versions: casadi {info['casadi']}, numpy {info['numpy']}, scipy {info['scipy']}, "
        f"symfd {info['symfd']} ({info['symfd_path']})",
        f"  OPENBLAS_CORETYPE: {'set to ' + repr(coretype) if coretype else 'not set'}; "
        f"thread variables: {threads}",
        f"  started : {info['time']}",
    ]
    return "\n".join(lines)


# ----------------------------------------------------------------------------- report
def fmt_time(seconds: float) -> str:
    """A time with a unit that keeps 3-4 significant digits readable."""
    if not math.isfinite(seconds):
        return "-"
    a = abs(seconds)
    if a < 1e-6:
        return f"{seconds * 1e9:.1f} ns"
    if a < 1e-3:
        return f"{seconds * 1e6:.1f} us"
    if a < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def fmt_value(v: Any) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        if v == 0 or not math.isfinite(v):
            return f"{v:g}"
        return f"{v:.3g}" if 1e-3 <= abs(v) < 1e5 else f"{v:.2e}"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {fmt_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt_value(x) for x in v) + "]"
    return str(v)


def table(results: Sequence[Result], shown_extra: int = 6) -> str:
    """A fixed-width table: name, median per unit, IQR and range, repeats, ratios, notes.

    ``extra`` entries whose key starts with ``_`` are kept for the JSON only;
    of the others, the first ``shown_extra`` appear in the table.
    """
    rows = [("benchmark", "median", "IQR [q1..q3]", "min..max", "n", "vs baseline")]
    notes: list[str] = []
    for r in results:
        if r.skipped is not None:
            rows.append((r.name, "skipped", "", "", "", ""))
            notes.append(f"{r.name}: SKIPPED - {r.skipped}")
            continue
        q1, q3 = r.quartiles_s
        ratio = "; ".join(f"x{v:.3g} vs {_short(k, r.name)}" for k, v in r.ratios.items())
        rows.append((r.name, f"{fmt_time(r.median_s)}/{r.unit}",
                     f"{fmt_time(r.iqr_s)} [{fmt_time(q1)}..{fmt_time(q3)}]",
                     f"{fmt_time(r.min_s)}..{fmt_time(r.max_s)}",
                     f"{r.n}x{r.number}" if r.number > 1 else str(r.n), ratio))
        shown = [(k, v) for k, v in r.extra.items() if not k.startswith("_")][:shown_extra]
        text = "; ".join(f"{k}={fmt_value(v)}" for k, v in shown)
        if r.note or text:
            notes.append(f"{r.name}: " + " | ".join(s for s in (r.note, text) if s))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    out = []
    for k, row in enumerate(rows):
        out.append("  ".join(c.ljust(w) if i in (0, 5) else c.rjust(w)
                             for i, (c, w) in enumerate(zip(row, widths, strict=True))).rstrip())
        if k == 0:
            out.append("  ".join("-" * w for w in widths))
    if notes:
        out.append("")
        out.extend(f"  * {n}" for n in notes)
    return "\n".join(out)


def _short(baseline: str, name: str) -> str:
    """The baseline's name without the prefix it shares with ``name`` (``trim: ``...)."""
    head, sep, _ = name.partition(": ")
    return baseline[len(head) + 2:] if sep and baseline.startswith(head + ": ") else baseline


def write_json(path: Path, info: dict[str, Any], groups: dict[str, dict[str, Any]],
               results: Iterable[Result], elapsed_s: float) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"machine": info, "elapsed_s": elapsed_s, "modules": groups,
               "results": [r.to_dict() for r in results]}
    path.write_text(json.dumps(_jsonable(payload), indent=2) + "\n", encoding="utf-8")
    return path


def _jsonable(obj: Any) -> Any:
    """Plain JSON data: numpy scalars/arrays to Python, non-finite floats to None."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return _jsonable(obj.tolist())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, (int, str, bool)) or obj is None:
        return obj
    return str(obj)
