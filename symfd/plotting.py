"""Plots of simulation results (:class:`symfd.simulation.TimeSeries`) with matplotlib.

Every function builds a :class:`matplotlib.figure.Figure` on the non-interactive
Agg canvas, without pyplot: no window is ever opened and no global matplotlib
state (backend, current figure) is touched. The figure is returned; it is also
written to ``path`` if one is given (format from the extension, PNG if none).

Axis labels are ``name [unit]`` from the column names and units of the time
series. Values are SI and radians inside symfd; angles are shown in degrees
and angular rates in deg/s, and labelled so (``alpha [deg]``, ``q [deg/s]``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.projections.polar import PolarAxes

from symfd.errors import ModelError
from symfd.files import atomic_path, check_output_path
from symfd.simulation import TimeSeries
from symfd.units import display_scale, display_unit

__all__ = [
    "CONTROLS_GROUP",
    "LATERAL",
    "LONGITUDINAL",
    "STANDARD_GROUPS",
    "axis_label",
    "check_figure_path",
    "compare",
    "display_unit",
    "display_values",
    "figure_formats",
    "plot_bode",
    "plot_crossplot",
    "plot_dutch_roll_hq",
    "plot_groups",
    "plot_lateral",
    "plot_longitudinal",
    "plot_carpet",
    "plot_mode_grid",
    "plot_mode_shapes",
    "plot_mode_tracks",
    "plot_poles",
    "plot_short_period_hq",
    "plot_transfer_responses",
    "plot_transient",
    "plot_trim_map",
    "standard_groups",
]

PathLike = str | os.PathLike[str]

STANDARD_GROUPS: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {
        "velocity and angles": ("airspeed", "alpha", "beta", "gamma"),
        "rates": ("p", "q", "r"),
        "attitude": ("phi", "theta", "psi"),
        "position": ("x", "y", "h"),
    }
)
"""The standard groups of :func:`plot_groups`: group title -> column names."""

CONTROLS_GROUP = "controls"
"""Title of the group holding every input column (kind ``'input'``)."""

LONGITUDINAL: tuple[str, ...] = ("airspeed", "alpha", "theta", "q", "h")
"""Columns of :func:`plot_longitudinal`, top to bottom."""

LATERAL: tuple[str, ...] = ("beta", "phi", "psi", "p", "r")
"""Columns of :func:`plot_lateral`, top to bottom."""

_MAX_COLUMNS = 4
_PANEL_WIDTH, _PANEL_HEIGHT = 3.2, 2.2  # inches per subplot


# --- values and labels ---------------------------------------------------------------------


def axis_label(name: str, unit: str) -> str:
    """``name [unit]``, or just ``name`` if the unit is unknown (empty)."""
    return f"{name} [{unit}]" if unit else name


def _si_unit(ts: TimeSeries, name: str) -> str:
    return "s" if name == "t" else ts.units.get(name, "")


def display_values(ts: TimeSeries, name: str) -> tuple[np.ndarray, str]:
    """Column ``name`` (or ``"t"``) in display units, and its axis label.

    Parameters
    ----------
    ts : the time series
    name : column name, or ``"t"`` for time

    Returns
    -------
    values : the column, converted from radians to degrees if it is an angle
        or an angular rate (a new array; the time series is not changed)
    label : ``name [display unit]``

    Raises
    ------
    ModelError
        ``name`` is not a column of ``ts``.
    """
    values = np.asarray(ts[name], dtype=float)
    unit = _si_unit(ts, name)
    shown = display_unit(unit)
    if shown != unit:
        values = np.rad2deg(values)
    return values, axis_label(name, shown)


# --- figure helpers ------------------------------------------------------------------------


def _new_figure(nrows: int, ncols: int) -> Figure:
    """An empty figure on an Agg canvas, sized for ``nrows`` x ``ncols`` subplots.

    A single column of subplots gets double width (time histories read better).
    """
    width = _PANEL_WIDTH * (2 if ncols == 1 else ncols)
    fig = Figure(figsize=(width, _PANEL_HEIGHT * max(nrows, 2)), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure_formats() -> tuple[str, ...]:
    """The file extensions (with the dot) a figure can be written to."""
    return tuple(f".{ext}" for ext in sorted(FigureCanvasAgg.get_supported_filetypes()))


def check_figure_path(path: PathLike) -> Path:
    """``path`` as a Path if a figure can be written there (call before long work).

    Raises
    ------
    OutputError
        Unknown extension (no extension means PNG), a directory, or a missing folder.
    """
    target = Path(path)
    if not target.suffix:
        return check_output_path(target, None, "figure file")
    return check_output_path(target, figure_formats(), "figure file")


def _finish(fig: Figure, path: PathLike | None) -> Figure:
    """Write ``fig`` atomically to ``path`` if given; return it."""
    if path is not None:
        target = check_figure_path(path)
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=target.suffix[1:].lower() or "png")
    return fig


def _title(ts: TimeSeries, what: str) -> str:
    model = ts.meta.get("model")
    return f"{what}: {model}" if model else what


def _plot_time(ax: Axes, ts: TimeSeries, name: str) -> None:
    """Plot column ``name`` against time on ``ax``, labelled."""
    values, label = display_values(ts, name)
    ax.plot(ts.t, values)
    ax.set_xlabel(axis_label("t", "s"))
    ax.set_ylabel(label)
    ax.grid(True)


def _present(ts: TimeSeries, names: Sequence[str]) -> list[str]:
    return [n for n in names if n in ts.columns]


def _column_list(columns: str | Sequence[str], what: str) -> list[str]:
    """``columns`` as a list of names (a single name is allowed); not empty."""
    names = [columns] if isinstance(columns, str) else list(columns)
    if not names:
        raise ModelError(f"{what}: expected at least one column name, got none")
    return names


def _stack(ts: TimeSeries, names: Sequence[str], what: str, path: PathLike | None) -> Figure:
    """One subplot per present column of ``names``, stacked, sharing the time axis."""
    present = _present(ts, names)
    if not present:
        raise ModelError(
            f"{what}: none of the columns {list(names)} is in the time series; "
            f"it has {', '.join(ts.columns)}"
        )
    fig = _new_figure(len(present), 1)
    axes = fig.subplots(len(present), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, present, strict=True):
        _plot_time(ax, ts, name)
    fig.suptitle(_title(ts, what))
    return _finish(fig, path)


# --- public plots --------------------------------------------------------------------------


def standard_groups(ts: TimeSeries) -> dict[str, list[str]]:
    """The standard groups of ``ts``: :data:`STANDARD_GROUPS` plus the controls.

    Columns that ``ts`` lacks are left out, and so are groups left empty. The
    ``"controls"`` group holds every column of kind ``'input'``, in column order.
    """
    groups = {title: _present(ts, names) for title, names in STANDARD_GROUPS.items()}
    groups[CONTROLS_GROUP] = [n for n in ts.columns if ts.kinds.get(n) == "input"]
    return {title: names for title, names in groups.items() if names}


def _checked_groups(ts: TimeSeries, groups: Mapping[str, Sequence[str]]) -> dict[str, list[str]]:
    """Explicit groups with every column checked to exist (ModelError otherwise)."""
    checked = {}
    for title, names in groups.items():
        names = _column_list(names, f"plot_groups: group {title!r}")
        for name in names:
            ts[name]  # raises ModelError for an unknown column
        checked[title] = names
    return checked


def _rows(groups: Mapping[str, list[str]]) -> list[tuple[str, list[str]]]:
    """Split groups into rows of at most ``_MAX_COLUMNS`` columns."""
    return [
        (title, names[i : i + _MAX_COLUMNS])
        for title, names in groups.items()
        for i in range(0, len(names), _MAX_COLUMNS)
    ]


def plot_groups(
    ts: TimeSeries,
    path: PathLike | None = None,
    groups: Mapping[str, Sequence[str]] | None = None,
) -> Figure:
    """Time histories in groups: one subplot per column, one row (or more) per group.

    Parameters
    ----------
    ts : the time series
    path : file to write the figure to (e.g. ``run.png``), or None
    groups : group title -> column names. Default: :func:`standard_groups`
        ("velocity and angles", "rates", "attitude", "position", "controls"),
        skipping the columns ``ts`` lacks. Columns named explicitly here must exist.

    Returns
    -------
    Figure
        The first subplot of each row is titled with its group; a group of more
        than four columns continues on the next row.

    Raises
    ------
    ModelError
        An explicit group names an unknown column, or there is nothing to plot.
    """
    chosen = standard_groups(ts) if groups is None else _checked_groups(ts, groups)
    if not chosen:
        raise ModelError(
            f"plot_groups: none of the standard columns is in the time series; "
            f"it has {', '.join(ts.columns)}"
        )
    rows = _rows(chosen)
    ncols = max(len(names) for _, names in rows)
    fig = _new_figure(len(rows), ncols)
    grid = fig.add_gridspec(len(rows), ncols)
    for i, (title, names) in enumerate(rows):
        for j, name in enumerate(names):
            ax = fig.add_subplot(grid[i, j])
            _plot_time(ax, ts, name)
            if j == 0:
                ax.set_title(title, loc="left")
    fig.suptitle(_title(ts, "time histories"))
    return _finish(fig, path)


def plot_longitudinal(ts: TimeSeries, path: PathLike | None = None) -> Figure:
    """FLIGHT-style longitudinal plot: airspeed, alpha, theta, q, h against time.

    Columns that ``ts`` lacks are skipped. Raises ModelError if none is present.
    """
    return _stack(ts, LONGITUDINAL, "longitudinal motion", path)


def plot_lateral(ts: TimeSeries, path: PathLike | None = None) -> Figure:
    """Lateral-directional plot: beta, phi, psi, p, r against time.

    Columns that ``ts`` lacks are skipped. Raises ModelError if none is present.
    """
    return _stack(ts, LATERAL, "lateral-directional motion", path)


def plot_crossplot(ts: TimeSeries, x: str, y: str, path: PathLike | None = None) -> Figure:
    """Cross-plot of column ``y`` against column ``x`` (FLIGHT's, e.g. beta vs phi).

    The trajectory is ``ax.lines[0]``; a marker at the first sample
    (``ax.lines[1]``) shows where it starts. ``"t"`` is allowed for either axis.

    Raises
    ------
    ModelError
        ``x`` or ``y`` is not a column of ``ts``.
    """
    xv, xlabel = display_values(ts, x)
    yv, ylabel = display_values(ts, y)
    fig = _new_figure(1, 1)
    ax = fig.add_subplot()
    ax.plot(xv, yv)
    ax.plot(xv[:1], yv[:1], "o", label="start")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True)
    ax.legend()
    ax.set_title(_title(ts, f"{y} vs {x}"))
    return _finish(fig, path)


def _run_column(label: str, ts: TimeSeries, name: str) -> tuple[np.ndarray, str]:
    """Column ``name`` of the run ``label`` in display units, and its unit."""
    try:
        values, _ = display_values(ts, name)
    except ModelError as err:
        raise ModelError(f"compare: run {label!r}: {err}") from None
    return values, display_unit(_si_unit(ts, name))


_RUN_STYLES = (("-", "", 2.2), ("--", "o", 1.3), (":", "s", 1.3), ("-.", "^", 1.3))


def _run_style(k: int, n: int) -> dict[str, Any]:
    """Line style of the ``k``-th run: solid, then dashed with markers and so on, so
    that runs that coincide (a linear and a nonlinear response) stay distinguishable."""
    style, marker, width = _RUN_STYLES[k % len(_RUN_STYLES)]
    every = max(1, n // 12)
    return {"linestyle": style, "marker": marker or None, "linewidth": width,
            "markevery": (k * every // 3 % every, every), "markersize": 4,
            "color": f"C{k}"}


def _compare_axis(ax: Axes, series: Mapping[str, TimeSeries], name: str) -> None:
    """One line per run of column ``name`` on ``ax``; units must agree."""
    units = {}
    for k, (label, ts) in enumerate(series.items()):
        values, units[label] = _run_column(label, ts, name)
        ax.plot(ts.t, values, label=label, **_run_style(k, len(ts.t)))
    if len(set(units.values())) > 1:
        raise ModelError(f"compare: column {name!r} has different units in the runs: {units}")
    ax.set_xlabel(axis_label("t", "s"))
    ax.set_ylabel(axis_label(name, next(iter(units.values()))))
    ax.grid(True)


def compare(
    series: Mapping[str, TimeSeries],
    columns: str | Sequence[str],
    path: PathLike | None = None,
) -> Figure:
    """Overlay several runs: one subplot per column, one line per run.

    Parameters
    ----------
    series : run label (legend entry) -> time series, e.g.
        ``{"nonlinear": ts1, "linear": ts2}``
    columns : the column name(s) to compare, top to bottom
    path : file to write the figure to, or None

    Returns
    -------
    Figure
        Line ``k`` of each subplot is the ``k``-th run (solid, then dashed with
        circles, dotted with squares, ...: coinciding runs stay visible); the
        legend is on the first subplot.

    Raises
    ------
    ModelError
        No runs or no columns, a column missing from a run, or a column whose
        units differ between runs.
    """
    if not series:
        raise ModelError("compare: expected at least one time series, got none")
    names = _column_list(columns, "compare")
    fig = _new_figure(len(names), 1)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, names, strict=True):
        _compare_axis(ax, series, name)
    axes[0].legend()
    fig.suptitle(f"comparison of {', '.join(series)}")
    return _finish(fig, path)


def plot_trim_map(table: object, speed: str, path: PathLike | None = None,
                  columns: Sequence[str] | None = None, aircraft: Any = None) -> Figure:
    """Trim map of a sweep: trimmed values against speed, one line per altitude.

    Parameters
    ----------
    table : a :class:`symfd.trim.sweep.SweepTable` over altitude and ``speed``
    speed : the speed variable of the grid ('airspeed' or 'mach')
    columns : what to plot (default: alpha and the trim effectors of ``aircraft``,
        those in the table and not zero throughout)
    aircraft : the :class:`symfd.aircraft.Aircraft` of the sweep (default columns:
        alpha only without it)
    """
    rows = list(table.rows)  # type: ignore[attr-defined]
    units = dict(table.units)  # type: ignore[attr-defined]
    if columns is None:
        effectors = tuple(aircraft.trim_effectors) if aircraft is not None else ()
        columns = [c for c in ("alpha", *effectors)
                   if rows and c in rows[0] and any(abs(r[c]) > 0 for r in rows)]
    fig = _new_figure(len(columns), 1)
    axes = fig.subplots(len(columns), 1, sharex=True, squeeze=False)[:, 0]
    altitudes = sorted({r["altitude"] for r in rows})
    for ax, col in zip(axes, columns, strict=True):
        unit = units.get(col, "-")
        scale = display_scale(unit)
        for h in altitudes:
            pts = [r for r in rows if r["altitude"] == h and r["success"]]
            ax.plot([r[speed] for r in pts], [r[col] * scale for r in pts], marker=".",
                    label=f"h = {h:g} m")
        ax.set_ylabel(axis_label(col, display_unit(unit)))
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(axis_label(speed, display_unit(units.get(speed, "-"))))
    axes[0].legend(fontsize="x-small", ncols=2)
    axes[0].set_title("trim map (failed points omitted)")
    return _finish(fig, path)


def plot_transient(ts: TimeSeries, path: PathLike | None = None, title: str = "") -> Figure:
    """FLIGHT-style transient response: longitudinal (left) and lateral (right) panels."""
    left, right = _present(ts, LONGITUDINAL), _present(ts, LATERAL)
    rows = max(len(left), len(right))
    if rows == 0:
        raise ModelError("none of the longitudinal or lateral columns are in the time series")
    fig = _new_figure(rows, 2)
    axes = fig.subplots(rows, 2, sharex=True, squeeze=False)
    for col, names in enumerate((left, right)):
        for i in range(rows):
            ax = axes[i, col]
            if i < len(names):
                _plot_time(ax, ts, names[i])
            else:
                ax.set_visible(False)
        axes[0, col].set_title("longitudinal" if col == 0 else "lateral-directional")
    for ax in axes[:-1].ravel():
        ax.set_xlabel("")
    if title:
        fig.suptitle(title)
    return _finish(fig, path)


def plot_poles(modes: Sequence[object], path: PathLike | None = None) -> Figure:
    """Pole map: eigenvalues in the complex plane, each labelled with its mode name."""
    fig = _new_figure(1, 2)
    ax_all, ax_slow = fig.subplots(1, 2)
    for ax, title in ((ax_all, "all modes"), (ax_slow, "slow modes (|lambda| < 0.2 1/s)")):
        for m in modes:
            for lam in m.eigenvalues:  # type: ignore[attr-defined]
                if title.startswith("slow") and abs(lam) >= 0.2:
                    continue
                ax.plot(lam.real, lam.imag, "x" if m.stable is not False else "o",  # type: ignore
                        color="C3" if m.stable is False else "C0")  # type: ignore[attr-defined]
                if lam.imag >= 0:
                    ax.annotate(m.name, (lam.real, lam.imag), fontsize="x-small",  # type: ignore
                                textcoords="offset points", xytext=(4, 4))
        ax.axvline(0.0, color="k", lw=0.8)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel("Re(lambda) [1/s]")
        ax.set_ylabel("Im(lambda) [rad/s]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    return _finish(fig, path)


def plot_mode_shapes(modes: Sequence[object], path: PathLike | None = None,
                     min_magnitude: float = 0.05) -> Figure:
    """Phasor diagram of each mode shape: one arrow per state (dimensionless magnitude)."""
    shown = [m for m in modes if m.name != "neutral"]  # type: ignore[attr-defined]
    ncols = min(3, max(1, len(shown)))
    nrows = max(1, -(-len(shown) // ncols))
    fig = _new_figure(nrows, ncols)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, subplot_kw={"projection": "polar"})).ravel()
    for ax, m in zip(axes, shown, strict=False):
        vec = m.vector  # type: ignore[attr-defined]
        states = list(m.shape)  # type: ignore[attr-defined]
        top = float(np.max(np.abs(vec)))
        for k, s in enumerate(states):
            mag = abs(vec[k]) / top
            if mag < min_magnitude:
                continue
            ang = float(np.angle(vec[k] / vec[int(np.argmax(np.abs(vec)))]))
            ax.plot([ang, ang], [0.0, mag], color=f"C{k % 10}", lw=1.5, marker="o",
                    markevery=[1], markersize=3, label=s)
        _phasor_axes(ax)
        ax.legend(loc="upper left", bbox_to_anchor=(1.08, 1.0), fontsize="x-small",
                  frameon=False, handlelength=1.2)
        ax.set_title(f"{m.name}  ({m.eigenvalue.real:.3g}{m.eigenvalue.imag:+.3g}j)",  # type: ignore
                     fontsize="small")
    for ax in axes[len(shown):]:
        ax.set_visible(False)
    return _finish(fig, path)


def _phasor_axes(ax: PolarAxes) -> None:
    """Polar axes of a phasor diagram whose tick labels do not overprint each other.

    Two radial rings (0.5, 1) labelled small along 112.5 deg, between the
    90 and 135 deg angle labels, and the angle labelled every 90 deg.
    """
    ax.set_ylim(0, 1.2)
    ax.set_rticks([0.5, 1.0])
    ax.set_rlabel_position(112.5)
    ax.set_thetagrids([0, 90, 180, 270])
    ax.tick_params(axis="y", labelsize="x-small")
    ax.tick_params(axis="x", labelsize="small", pad=1)


def plot_mode_tracks(speeds: Sequence[float], tracks: Sequence[Sequence[object]],
                     speed_label: str = "airspeed [m/s]", path: PathLike | None = None) -> Figure:
    """Natural frequency and damping ratio of each tracked mode against speed.

    Neutral roots (no damping ratio) are left out, also where a track passes through one.
    """
    fig = _new_figure(2, 1)
    ax_w, ax_z = fig.subplots(2, 1, sharex=True)
    for track in tracks:
        pts = [(v, m) for v, m in zip(speeds, track, strict=True)
               if m is not None and m.name != "neutral"]  # type: ignore[attr-defined]
        names = [m.name for _, m in pts]  # type: ignore[attr-defined]
        if not pts:
            continue
        label = max(set(names), key=names.count)
        ax_w.plot([v for v, _ in pts], [m.natural_frequency for _, m in pts], marker=".",  # type: ignore
                  label=label)
        ax_z.plot([v for v, _ in pts], [m.damping_ratio for _, m in pts], marker=".",  # type: ignore
                  label=label)
    ax_w.set_ylabel("omega_n [rad/s]")
    ax_w.set_yscale("log")
    ax_z.set_ylabel("zeta [-]")
    ax_z.set_xlabel(speed_label)
    for ax in (ax_w, ax_z):
        ax.grid(True, alpha=0.3)
    ax_w.legend(fontsize="x-small", ncols=2)
    return _finish(fig, path)


# --- handling qualities and transfer functions ---------------------------------------------


def _level_rows(rows: Sequence[Any], mode: str, quantity: str) -> dict[int, Any]:
    return {r.level: r for r in rows if r.mode == mode and r.quantity == quantity}


def plot_short_period_hq(points: Sequence[tuple[float, float, str]], limits: Sequence[Any],
                         path: PathLike | None = None, title: str = "") -> Figure:
    """Short-period frequency against n/alpha with the CAP Level boundaries (log-log).

    Parameters
    ----------
    points : ``(n/alpha [1/rad], omega_sp [rad/s], label)`` of each flight condition
    limits : the :class:`symfd.handling_qualities.Limit` rows of one class and
        category (``limits_for``): the CAP rows give the lines
        ``omega = sqrt(CAP n/alpha)``, the ``omega_n`` rows the minimum frequencies
    """
    fig = _new_figure(1, 3)  # wide: the legend stands right of the axes
    ax = fig.add_subplot()
    n_alpha = np.logspace(0, 2, 50)
    cap = _level_rows(limits, "short_period", "CAP")
    omega_min = _level_rows(limits, "short_period", "omega_n")
    for level, style in ((1, "-"), (2, "--")):
        row = cap.get(level)
        if row is None:
            continue
        floor = omega_min[level].lower if level in omega_min else 0.0
        color = "k" if level == 1 else "0.45"
        ax.plot(n_alpha, np.maximum(np.sqrt(row.lower * n_alpha), floor), style, color=color,
                lw=1.0, label=f"Level {level}: CAP >= {row.lower:g} 1/s^2"
                              + (f", omega_sp >= {floor:g} rad/s" if floor > 0 else ""))
        ax.plot(n_alpha, np.sqrt(row.upper * n_alpha), style, color=color, lw=1.0,
                label=f"Level {level}: CAP <= {row.upper:g} 1/s^2")
    for k, (na, omega, label) in enumerate(points):
        ax.plot(na, omega, "o", color=f"C{k % 10}", label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(axis_label("n/alpha", "1/rad"))
    ax.set_ylabel(axis_label("omega_sp", "rad/s"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    source = next(iter(cap.values())).source if cap else ""
    ax.set_title(title or f"short-period frequency ({source})", fontsize="small")
    return _finish(fig, path)


def plot_dutch_roll_hq(points: Sequence[tuple[float, float, str]], limits: Sequence[Any],
                       path: PathLike | None = None, title: str = "") -> Figure:
    """Dutch-roll damping ratio against frequency with the Level 1 and 2 minimums.

    Parameters
    ----------
    points : ``(omega_d [rad/s], zeta_d [-], label)`` of each flight condition
    limits : the :class:`symfd.handling_qualities.Limit` rows of one class and
        category; each Level's boundary is ``zeta = max(zeta_min,
        (zeta omega)_min / omega)`` for ``omega >= omega_min``
    """
    fig = _new_figure(1, 3)  # wide: the legend stands right of the axes
    ax = fig.add_subplot()
    omega = np.linspace(0.05, 4.0, 400)
    zeta_rows = _level_rows(limits, "dutch_roll", "zeta")
    zw_rows = _level_rows(limits, "dutch_roll", "zeta_omega")
    w_rows = _level_rows(limits, "dutch_roll", "omega_n")
    for level, style in ((1, "-"), (2, "--")):
        if level not in zeta_rows:
            continue
        zmin = zeta_rows[level].lower
        zw = zw_rows[level].lower if level in zw_rows else 0.0
        wmin = w_rows[level].lower if level in w_rows else 0.0
        bound = np.maximum(zmin, zw / omega)
        keep = omega >= wmin
        ax.plot(omega[keep], bound[keep], style, color="k" if level == 1 else "0.45", lw=1.0,
                label=f"Level {level}: zeta >= {zmin:g},\nzeta*omega >= {zw:g} rad/s, "
                      f"omega >= {wmin:g} rad/s")
        ax.axvline(wmin, color="k" if level == 1 else "0.45", ls=style, lw=0.6)
    for k, (w, z, label) in enumerate(points):
        ax.plot(w, z, "o", color=f"C{k % 10}", label=label)
    ax.set_xlabel(axis_label("omega_d", "rad/s"))
    ax.set_ylabel(axis_label("zeta_d", "-"))
    ax.set_ylim(0.0, max([0.5, *(1.2 * z for _, z, _ in points)]))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    source = next(iter(zeta_rows.values())).source if zeta_rows else ""
    ax.set_title(title or f"Dutch roll ({source})", fontsize="small")
    return _finish(fig, path)


def plot_transfer_responses(pairs: Mapping[str, Mapping[str, Any]], kind: str = "step",
                            path: PathLike | None = None, duration: float = 20.0) -> Figure:
    """Step or impulse responses of transfer functions, one subplot per pair.

    Parameters
    ----------
    pairs : subplot title (e.g. ``"q/stabilator [(rad/s)/(rad)]"``) -> model label
        (e.g. ``"full"``, ``"short-period approximation"``) -> ``control.TransferFunction``
    kind : ``"step"`` or ``"impulse"`` (unit input in the input's SI unit)
    duration : time span [s]
    """
    import control

    if kind not in ("step", "impulse"):
        raise ModelError(f"response kind {kind!r}: expected 'step' or 'impulse'")
    run = control.step_response if kind == "step" else control.impulse_response
    t = np.linspace(0.0, duration, 801)
    fig = _new_figure(len(pairs), 1)
    axes = fig.subplots(max(1, len(pairs)), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (title, systems) in zip(axes, pairs.items(), strict=False):
        for k, (label, tf) in enumerate(systems.items()):
            res = run(tf, T=t)
            ax.plot(res.time, np.ravel(res.outputs), label=label, **_run_style(k, t.size))
        ax.set_ylabel(title, fontsize="small")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    axes[-1].set_xlabel(axis_label("t", "s"))
    fig.suptitle("step responses (unit step of the input, SI units)" if kind == "step" else
                 "impulse responses (unit impulse of the input: 1 SI unit x 1 s)")
    return _finish(fig, path)


def plot_bode(pairs: Mapping[str, Mapping[str, Any]], path: PathLike | None = None,
              omega: np.ndarray | None = None) -> Figure:
    """Bode magnitude and phase of transfer functions, one column per pair.

    ``pairs`` as in :func:`plot_transfer_responses`; magnitude in dB of the SI
    gain, phase in degrees, frequency in rad/s.
    """
    import control

    w = np.logspace(-3, 2, 400) if omega is None else np.asarray(omega, dtype=float)
    fig = _new_figure(2, max(1, len(pairs)))
    axes = fig.subplots(2, max(1, len(pairs)), sharex=True, squeeze=False)
    for col, (title, systems) in enumerate(pairs.items()):
        for k, (label, tf) in enumerate(systems.items()):
            mag, phase, _ = control.frequency_response(tf, w)
            style = _run_style(k, w.size)
            axes[0, col].semilogx(w, 20 * np.log10(np.ravel(mag)), label=label, **style)
            axes[1, col].semilogx(w, np.degrees(np.unwrap(np.ravel(phase))), **style)
        axes[0, col].set_title(title, fontsize="small")
        axes[0, col].set_ylabel(axis_label("magnitude", "dB"))
        axes[1, col].set_ylabel(axis_label("phase", "deg"))
        axes[1, col].set_xlabel(axis_label("omega", "rad/s"))
        axes[0, col].legend(fontsize="x-small")
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.3)
    return _finish(fig, path)

# --- studies (symfd.study) ------------------------------------------------------------------


def _study_unit(table: Any, name: str) -> str:
    from symfd.study import study_units

    return study_units(table).get(name, "")


def _study_column(table: Any, name: str, degrees: bool = True) -> tuple[np.ndarray, str]:
    """Column ``name`` of a study table (angles in degrees if ``degrees``), and its label."""
    if name not in table.column_names:
        raise ModelError(f"unknown study column {name!r}: expected one of "
                         f"{', '.join(table.column_names)}")
    unit = _study_unit(table, name)
    values = np.array(table.column(name).to_pylist(), dtype=float)
    shown = display_unit(unit) if degrees else unit
    if shown != unit:
        values = np.rad2deg(values)
    return values, axis_label(name, shown)


def plot_carpet(table: Any, x: str, family: str, z: str, path: PathLike | None = None
                ) -> Figure:
    """Carpet of a trim quantity over two study variables.

    Parameters
    ----------
    table : a study table (:func:`symfd.study.read_study`) over a grid of ``x`` and ``family``
    x, family : the two grid variables: lines of constant ``family`` against ``x``, crossed
        by lines of constant ``x``
    z : the quantity (e.g. ``state.theta``, ``input.<control>``, ``mode.<name>.zeta``)

    Failed points are left out of the lines.
    """
    xs, x_label = _study_column(table, x)
    fs, _ = _study_column(table, family)
    zs, z_label = _study_column(table, z)
    ok = np.array(table.column("success").to_pylist(), dtype=bool) & np.isfinite(zs)
    fig = _new_figure(1, 1)
    ax = fig.subplots()
    f_unit = display_unit(_study_unit(table, family))
    for f in np.unique(fs):
        sel = ok & (fs == f)
        order = np.argsort(xs[sel])
        ax.plot(xs[sel][order], zs[sel][order], marker=".",
                label=f"{family} = {f:g}{' ' + f_unit if f_unit else ''}")
    for xv in np.unique(xs):
        sel = ok & (xs == xv)
        order = np.argsort(fs[sel])
        ax.plot(xs[sel][order], zs[sel][order], color="0.6", lw=0.8, zorder=0)
    ax.set_xlabel(x_label)
    ax.set_ylabel(z_label)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small")
    ax.set_title(f"{z} over {x} and {family} (failed points omitted)", fontsize="medium")
    return _finish(fig, path)


def plot_mode_grid(table: Any, x: str, family: str | None = None,
                   modes: Sequence[str] | None = None, path: PathLike | None = None) -> Figure:
    """Natural frequency and damping ratio of the named modes over a study grid.

    Parameters
    ----------
    table : a study table with ``modes=True`` columns ``mode.<name>.omega_n`` / ``.zeta``
    x : the study variable on the horizontal axis
    family : a second grid variable: one line style per value (default: none)
    modes : mode names (default: every named mode in the table)
    """
    names = sorted({c.split(".")[1] for c in table.column_names
                    if c.startswith("mode.") and c.endswith(".omega_n")})
    if modes is not None:
        for m in modes:
            if m not in names:
                raise ModelError(f"unknown mode {m!r} in the study: expected one of "
                                 f"{', '.join(names) or '(none; run the study with modes)'}")
        names = list(modes)
    xs, x_label = _study_column(table, x)
    fs = _study_column(table, family)[0] if family else np.zeros_like(xs)
    fig = _new_figure(2, 1)
    axes = fig.subplots(2, 1, sharex=True, squeeze=False)[:, 0]
    styles = ("-", "--", ":", "-.")
    families = np.unique(fs)
    for k, f in enumerate(families):
        for j, name in enumerate(names):
            for ax, quantity in zip(axes, ("omega_n", "zeta"), strict=True):
                values = _study_column(table, f"mode.{name}.{quantity}", degrees=False)[0]
                sel = (fs == f) & np.isfinite(values)
                order = np.argsort(xs[sel])
                ax.plot(xs[sel][order], values[sel][order], styles[k % len(styles)],
                        color=f"C{j}", marker=".",
                        label=name if ax is axes[0] and k == 0 else None)
    if family:
        key = ", ".join(f"'{styles[k % len(styles)]}' {family} = {f:g}"
                        for k, f in enumerate(families))
        axes[1].set_title(f"line styles: {key}", fontsize="small")
    axes[0].set_ylabel(axis_label("omega_n", "rad/s"))
    axes[1].set_ylabel(axis_label("zeta", "-"))
    axes[1].set_xlabel(x_label)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].set_yscale("log")
    axes[0].legend(fontsize="x-small", ncols=2)
    axes[0].set_title("named modes over the study (absent points omitted)")
    return _finish(fig, path)
