"""The mode report: trim, exact linear model, eigenmotions, figures (the main job).

:func:`analyze` trims, linearizes and classifies; :func:`write_report` writes
``report.md`` (condition, trim table, A and B with names, coupling, mode table,
figures embedded, the linear model handed on with its transfer functions, the
handling-qualities Levels) and ``report.json``; :func:`report` does both.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import expm

from symfd.files import atomic_write_text
from symfd.linearize import LinearModel, coupling, linearize, linearize_many, subsystem
from symfd.model import Model
from symfd.modes import MODE_TABLE_HEADER, Mode, mode_table, modes_of, modes_of_many, track_modes
from symfd.simulation import TimeSeries, simulate
from symfd.tables import format_number, table
from symfd.trim import TrimResult, TrimSpec, problem_for, trim
from symfd.units import display

PERTURBATIONS = (("q", 0.05), ("p", 0.05), ("r", 0.05))
"""Initial-rate perturbations [rad/s] of the linear vs nonlinear comparisons."""


@dataclass
class ModeReport:
    """Trim, linear model, modes and coupling at one flight condition."""

    model: Model
    trim: TrimResult
    linear: LinearModel
    modes: list[Mode]
    coupling: dict[str, float]
    figures: dict[str, Path] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """``{"trim", "modes", "A", "B", "states", "inputs", "coupling"}`` (SI units)."""
        extra = {k: ({kk: vv for kk, vv in v.items() if kk != "markdown"}
                     if isinstance(v, dict) else v) for k, v in self.extra.items()}
        return {"trim": json.loads(self.trim.to_json()),
                "modes": [_mode_dict(m) for m in self.modes],
                "A": self.linear.A.tolist(), "B": self.linear.B.tolist(),
                "states": list(self.linear.states), "inputs": list(self.linear.inputs),
                "coupling": dict(self.coupling), **extra}


def _mode_dict(m: Mode) -> dict[str, Any]:
    d = m.to_dict()
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in d.items()}


def analyze(model: Model, spec: TrimSpec, solver: str = "ipopt",
            states: Sequence[str] | None = None) -> ModeReport:
    """Trim ``model`` for ``spec``, linearize exactly and classify the modes.

    ``states`` selects a subset of the states for the linear model (default:
    all; the ignorable ones then appear as neutral modes).
    """
    result = trim(model, spec, solver=solver)
    lm = linearize(model, result)
    if states:
        lm = subsystem(lm, list(states))
    return ModeReport(model, result, lm, modes_of(lm), coupling(lm))


def mode_text(rep: ModeReport) -> str:
    """The mode table as text."""
    return table(mode_table(rep.modes), MODE_TABLE_HEADER)


# ------------------------------------------------------------------ figures

def linear_response(lm: LinearModel, dx0: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
    """Perturbation states and outputs of the linear model from ``dx0`` (exact, expm)."""
    step = expm(lm.A * (times[1] - times[0])) if times.size > 1 else np.eye(len(lm.states))
    xs = np.empty((times.size, len(lm.states)))
    x = np.asarray(dx0, dtype=float)
    for i in range(times.size):
        xs[i] = x
        x = step @ x
    ys = xs @ lm.C.T
    out = {s: xs[:, j] for j, s in enumerate(lm.states)}
    out.update({o: ys[:, j] for j, o in enumerate(lm.outputs)})
    return out


def linear_vs_nonlinear(rep: ModeReport, state: str, delta: float, duration: float = 30.0,
                        dt: float = 0.1) -> tuple[TimeSeries, TimeSeries]:
    """Perturbation histories (minus the trim) of the nonlinear and the linear model."""
    model, lm = rep.model, rep.linear
    x0 = rep.trim.x.copy()
    x0[model.states.index(state)] += delta
    run = simulate(model, x0, rep.trim.u, rep.trim.p, t_final=duration, dt=dt)
    dx0 = np.zeros(len(lm.states))
    dx0[lm.states.index(state)] = delta
    lin = linear_response(lm, dx0, run.t)
    base = {**rep.trim.states, **rep.trim.outputs, **rep.trim.inputs}
    names = [n for n in lin if n in run.columns]
    nonlinear = TimeSeries(run.t, {n: run[n] - base[n] for n in names},
                           {n: run.units[n] for n in names}, {n: "state" for n in names},
                           {"model": "nonlinear"})
    linear = TimeSeries(run.t, {n: lin[n] for n in names}, {n: run.units[n] for n in names},
                        {n: "state" for n in names}, {"model": "linear"})
    return nonlinear, linear


def speed_tracks(rep: ModeReport, factors: Sequence[float] = tuple(np.linspace(0.8, 1.8, 11))
                 ) -> tuple[list[float], list[list[Mode | None]]]:
    """Modes tracked over airspeeds ``factor * V`` at the trim altitude (warm-started)."""
    spec = rep.trim.spec
    v_ref = rep.trim.outputs["airspeed"]
    problem = problem_for(rep.model, spec.with_condition(airspeed=v_ref))
    speeds, points, guess = [], [], rep.trim
    for f in factors:
        s = spec.with_condition(airspeed=float(f * v_ref))
        res = problem.solve(s, guess=guess, solver="auto", raise_on_failure=False)
        if not res.success:
            continue
        guess = res
        points.append(res)
        speeds.append(float(f * v_ref))
    models = [lm if rep.linear.states == lm.states else subsystem(lm, rep.linear.states)
              for lm in linearize_many(rep.model, points)]
    return speeds, track_modes(modes_of_many(models), rep.linear.states)


def make_figures(rep: ModeReport, folder: Path, duration: float = 30.0) -> dict[str, Path]:
    """Pole map, mode shapes, linear vs nonlinear responses, omega_n and zeta vs speed."""
    from symfd.plotting import compare, plot_mode_shapes, plot_mode_tracks, plot_poles

    folder.mkdir(parents=True, exist_ok=True)
    figs = {"poles": folder / "poles.png", "mode_shapes": folder / "mode_shapes.png"}
    plot_poles(rep.modes, figs["poles"])
    plot_mode_shapes(rep.modes, figs["mode_shapes"])
    columns = {"q": ["airspeed", "alpha", "q", "theta"], "p": ["beta", "p", "r", "phi"],
               "r": ["beta", "p", "r", "phi"]}
    for state, delta in PERTURBATIONS:
        if state not in rep.linear.states:
            continue
        nonlinear, linear = linear_vs_nonlinear(rep, state, delta, duration)
        cols = [c for c in columns[state] if c in nonlinear.columns]
        path = folder / f"linear_vs_nonlinear_{state}.png"
        compare({"nonlinear": nonlinear, "linear": linear}, cols, path)
        figs[f"linear_vs_nonlinear_{state}"] = path
    speeds, tracks = speed_tracks(rep)
    if len(speeds) > 1:
        figs["mode_tracks"] = folder / "mode_tracks.png"
        plot_mode_tracks(speeds, tracks, path=figs["mode_tracks"])
    return figs


# ------------------------------------------------------------------- writing

def _matrix_md(m: np.ndarray, rows: Sequence[str], cols: Sequence[str]) -> str:
    head = "| | " + " | ".join(cols) + " |"
    sep = "|---" * (len(cols) + 1) + "|"
    body = ["| " + r + " | " + " | ".join(format_number(float(v)) for v in m[i]) + " |"
            for i, r in enumerate(rows)]
    return "\n".join([head, sep, *body])


def _values_md(values: dict[str, float], units: dict[str, str]) -> str:
    lines = ["| name | value | unit |", "|---|---|---|"]
    for k, v in values.items():
        shown, unit = display(v, units.get(k, ""))
        lines.append(f"| {k} | {format_number(shown)} | {unit} |")
    return "\n".join(lines)


def report_markdown(rep: ModeReport, folder: Path) -> str:
    """The text of report.md."""
    model, res, lm = rep.model, rep.trim, rep.linear
    units = {v.name: v.unit for v in (*model.states, *model.inputs, *model.outputs)}
    modes = ["| " + " | ".join(MODE_TABLE_HEADER) + " |", "|---" * len(MODE_TABLE_HEADER) + "|"]
    modes += ["| " + " | ".join(format_number(c) if not isinstance(c, str) else c for c in row)
              + " |" for row in mode_table(rep.modes)]
    cond = ", ".join(f"{k} = {format_number(v) if isinstance(v, float) else v}"
                     for k, v in res.condition().items())
    parts = [
        f"# {model.name}: trim, linear model and eigenmotions", "",
        f"Model: {model.description}.", "",
        f"Condition: {cond} (SI units, radians).", "",
        f"Trim: {res.solver} {res.status}, {res.iterations} iterations, "
        f"{res.time_s * 1e3:.2f} ms, max residual {res.max_residual:.2e}.", "",
        "## Trimmed states", "", _values_md(res.states, units), "",
        "## Trimmed inputs", "", _values_md(res.inputs, units), "",
        "## Outputs at trim", "", _values_md(res.outputs, units), "",
        "## Linear model (SI units, radians)", "",
        "State matrix A (row: derivative of, column: with respect to):", "",
        _matrix_md(lm.A, lm.states, lm.states), "", "Input matrix B:", "",
        _matrix_md(lm.B, lm.states, lm.inputs), "",
        "Longitudinal-lateral coupling (largest |entry| of each block): "
        + ", ".join(f"{k} = {v:.3g}" for k, v in rep.coupling.items()) + ".", "",
        "## Eigenmotions", "", *modes, "",
    ]
    for key, path in rep.figures.items():
        parts += [f"### {key.replace('_', ' ')}", "", f"![{key}]({path.relative_to(folder)})", ""]
    if "sensitivity" in rep.extra:
        parts += [rep.extra["sensitivity"]["markdown"], ""]
    if "c_library" in rep.extra:
        parts += [rep.extra["c_library"]["markdown"], ""]
    parts += [text for key in SECTIONS if key in rep.extra
              for text in (rep.extra[key]["markdown"], "")]
    return "\n".join(parts)


def write_report(rep: ModeReport, out_dir: str | Path, figures: bool = True,
                 duration: float = 30.0) -> dict[str, Path]:
    """Write report.md, report.json and the figures into ``out_dir``."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    if figures:
        rep.figures = make_figures(rep, folder / "figures", duration)
    _add_sections(rep, folder, figures)
    rep.extra.setdefault("sensitivity", sensitivity_section(rep))
    md = folder / "report.md"
    js = folder / "report.json"
    atomic_write_text(md, report_markdown(rep, folder))
    data = rep.to_dict()
    data["figures"] = {k: str(v.relative_to(folder)) for k, v in rep.figures.items()}
    atomic_write_text(js, json.dumps(data, indent=2))
    return {"markdown": md, "json": js, **rep.figures}


SENSITIVITY_PARAMETERS = ("mass", "x_cg", "Ixx", "Iyy", "Izz")
"""Model parameters of the report's mode-sensitivity table (those the model has)."""


def sensitivity_section(rep: ModeReport, parameters: Sequence[str] | None = None
                        ) -> dict[str, Any]:
    """d omega_n / d parameter and d zeta / d parameter of the named modes (total
    derivatives through the trim, :mod:`symfd.mode_sensitivity`), as a markdown table."""
    from symfd.errors import SymfdError
    from symfd.mode_sensitivity import by_name, sensitivity

    names = list(parameters if parameters is not None else
                 [n for n in SENSITIVITY_PARAMETERS if n in rep.model.parameters])
    units = {n: rep.model.parameters[n].unit for n in names if n in rep.model.parameters}
    head = ["## Mode sensitivities", "",
            "Exact total derivatives through the trim (implicit function theorem, left and "
            "right eigenvectors) of the full model's named modes, per unit of each parameter "
            "(SI)."]
    try:
        results = sensitivity(rep.model, rep.trim, names)
    except SymfdError as err:
        text = " ".join(str(err).split())
        return {"error": text, "markdown": "\n".join([*head, "", f"Not available: {text}."])}
    cols = [f"d {q} / d {n} [{u} / {units[n]}]" for n in names
            for q, u in (("omega_n", "rad/s"), ("zeta", "-"))]
    rows = ["| mode | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for r in results:
        cells = [format_number(v) for n in names
                 for v in (r.d_natural_frequency[n], r.d_damping_ratio[n])]
        rows.append(f"| {r.mode} | " + " | ".join(cells) + " |")
    return {"parameters": units, "modes": {n: r.to_dict() for n, r in by_name(results).items()},
            "markdown": "\n".join([*head, "", *rows])}


def c_library_section(rep: ModeReport, folder: Path) -> dict[str, Any]:
    """The generated C library section: :func:`symfd.codegen.library_report`, rendered."""
    from symfd.codegen import library_report

    c = library_report(rep.model, folder, rep.trim.x, rep.trim.u, rep.trim.p)
    lib, built = c.library, c.build
    seconds = dict(c.timings.seconds) if c.timings else {}
    iterations = dict(c.timings.iterations) if c.timings else {}
    rows = [f"| {k} | {v * 1e6:.3g} | "
            + (f"{iterations[k]} iterations" if k in iterations else "") + " |"
            for k, v in seconds.items()]
    comparison = (f"For comparison, the CasADi virtual machine evaluates the dynamics in "
                  f"{c.vm_dynamics_s * 1e6:.3g} us per call from Python "
                  f"({c.vm_dynamics_s / seconds['dynamics']:.0f} x the C time)."
                  if "dynamics" in seconds else "")
    markdown = "\n".join([
        "## Generated C library", "",
        f"`{lib.folder}`: `{lib.prefix}.h`, `{lib.prefix}.c`, kernels, Makefile, "
        f"CMakeLists.txt, README.md. Model hash `{lib.model_hash}`.", "",
        f"Built with `-std=c99 -O2 -Wall -Wextra -Werror -pedantic`: warning-free; heap symbols: "
        f"{', '.join(built.heap_symbols) or 'none'}; {built.text_bytes} bytes of code, "
        f"{lib.work_bytes} bytes of static work buffers.", "",
        f"Self-test against the symbolic model: {built.summary} ({c.status}).", "",
        "| C function | time per call [us] | |", "|---|---|---|", *rows, "", comparison, ""])
    summary = (f"C library {lib.prefix}: self-test {c.status} ({built.summary}); per call: "
               f"dynamics {seconds.get('dynamics', float('nan')) * 1e6:.3g} us, trim "
               f"{seconds.get('trim_cold', float('nan')) * 1e6:.3g} us (cold)")
    return {"prefix": lib.prefix, "folder": str(lib.folder), "selftest": built.summary,
            "selftest_ok": built.selftest_ok, "heap_symbols": list(built.heap_symbols),
            "text_bytes": built.text_bytes, "work_bytes": lib.work_bytes,
            "time_per_call_s": seconds, "iterations": iterations,
            "casadi_vm_dynamics_s": c.vm_dynamics_s, "summary": summary, "markdown": markdown}


# ------------------------------------------------- handling qualities, linear model

HQ_SPEED_FACTORS = (0.8, 1.0, 1.2, 1.4, 1.6)
"""Airspeeds of the handling-qualities sweep, as multiples of the report's airspeed."""

SECTIONS = ("linear_outputs", "handling_qualities")
"""Keys of ``ModeReport.extra`` written as sections of report.md (after the C library)."""


def _md_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|---" * len(header) + "|",
            *("| " + " | ".join(str(c) for c in r) + " |" for r in rows)]


def _roots_text(roots: np.ndarray) -> str:
    return ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" if abs(z.imag) > 0 else f"{z.real:.4g}"
                     for z in roots if z.imag >= 0) or "none"


def _hq_point(model: Model, result: TrimResult, hq_class: str, category: str) -> dict[str, Any]:
    """Levels and the plotted quantities at one trim point."""
    from symfd.handling_qualities import assess_linear_model, load_factor_per_alpha

    lm = linearize(model, result)
    judged = assess_linear_model(lm, hq_class, category)
    modes = {m.name: m for m in modes_of(lm)}
    point: dict[str, Any] = {"airspeed": float(result.outputs["airspeed"]),
                             "assessment": judged}
    if "n_z" in lm.outputs:
        point["n_alpha"] = load_factor_per_alpha(lm)
    for name in ("short_period", "dutch_roll"):
        if name in modes:
            point[name] = (modes[name].natural_frequency, modes[name].damping_ratio)
    return point


def _hq_sweep(rep: ModeReport, hq_class: str, category: str,
              factors: Sequence[float]) -> list[dict[str, Any]]:
    """Trim and judge at ``factor * V`` (the trims that fail, e.g. beyond the limits, skipped)."""
    spec = rep.trim.spec
    v_ref = float(rep.trim.outputs["airspeed"])
    problem = problem_for(rep.model, spec.with_condition(airspeed=v_ref))
    points, guess = [], rep.trim
    for f in sorted(factors, key=lambda f: abs(f - 1.0)):
        res = problem.solve(spec.with_condition(airspeed=float(f * v_ref)), guess=guess,
                            solver="auto", raise_on_failure=False)
        if res.success:
            guess = res
            points.append(_hq_point(rep.model, res, hq_class, category))
    return sorted(points, key=lambda p: p["airspeed"])


def handling_qualities_section(rep: ModeReport, folder: str | Path, hq_class: str | None = None,
                               category: str | None = None, figures: bool = True,
                               factors: Sequence[float] = HQ_SPEED_FACTORS) -> dict[str, Any]:
    """The MIL-F-8785C Levels at the report's condition and over a speed sweep.

    The class and category are those given, else the aircraft file's
    ``[handling_qualities]``; with neither, the section says so and judges
    nothing. Figures (``figures/hq_short_period.png``, ``figures/hq_dutch_roll.png``)
    go below ``folder``, the report folder.

    Raises
    ------
    HandlingQualitiesError
        A class or category given that is not valid.
    """
    from symfd.handling_qualities import (
        ASSESSMENT_HEADER,
        assessment_rows,
        check_class_category,
        class_category_of,
        level_text,
        limits_for,
    )

    aircraft = rep.model.aircraft
    declared = getattr(aircraft, "handling_qualities", {}) or {}
    if hq_class is None and category is None and not declared:
        reason = ("not judged: no aircraft class and flight-phase category (give --class and "
                  "--category, or declare [handling_qualities] in the aircraft file)")
        return {"judged": False, "reason": reason,
                "markdown": "\n".join(["## Handling qualities", "", reason.capitalize() + "."])}
    hq_class, category = (check_class_category(hq_class, category)
                          if hq_class is not None and category is not None
                          else class_category_of(aircraft, hq_class, category))
    here = _hq_point(rep.model, rep.trim, hq_class, category)
    sweep = _hq_sweep(rep, hq_class, category, factors)
    modes = [m.mode for m in here["assessment"]]
    sweep_rows = [[f"{p['airspeed']:.4g}", *(level_text(m.level) for m in p["assessment"])]
                  for p in sweep]
    title = f"MIL-F-8785C, Class {hq_class}, Category {category}"
    md = ["## Handling qualities", "",
          f"{title}, at the report's condition (n/alpha = "
          f"{here.get('n_alpha', float('nan')):.4g} 1/rad, from the exact Jacobian of n_z):", "",
          *_md_table(ASSESSMENT_HEADER, assessment_rows(here["assessment"])), "",
          "Levels over airspeed (same altitude, the trims that succeed):", "",
          *_md_table(["airspeed [m/s]", *modes], sweep_rows), ""]
    figs = {}
    if figures:
        figs = _hq_figures(sweep, limits_for(hq_class, category), Path(folder), title)
        md += [f"![{k}]({v})\n" for k, v in figs.items()]
    return {"judged": True, "class": hq_class, "category": category,
            "levels": {m.mode: m.level for m in here["assessment"]},
            "assessment": [m.to_dict() for m in here["assessment"]],
            "n_alpha": here.get("n_alpha"),
            "sweep": [{"airspeed": p["airspeed"], "n_alpha": p.get("n_alpha"),
                       "levels": {m.mode: m.level for m in p["assessment"]}} for p in sweep],
            "figures": figs, "markdown": "\n".join(md)}


def _hq_figures(sweep: Sequence[dict[str, Any]], limits: Sequence[Any], folder: Path,
                title: str) -> dict[str, str]:
    from symfd.plotting import plot_dutch_roll_hq, plot_short_period_hq

    (folder / "figures").mkdir(parents=True, exist_ok=True)
    sp = [(p["n_alpha"], p["short_period"][0], f"V = {p['airspeed']:.4g} m/s") for p in sweep
          if "short_period" in p and p.get("n_alpha", 0) > 0]
    dr = [(p["dutch_roll"][0], p["dutch_roll"][1], f"V = {p['airspeed']:.4g} m/s")
          for p in sweep if "dutch_roll" in p]
    figs = {"hq_short_period": "figures/hq_short_period.png",
            "hq_dutch_roll": "figures/hq_dutch_roll.png"}
    plot_short_period_hq(sp, limits, folder / figs["hq_short_period"],
                         title=f"short-period frequency, {title}")
    plot_dutch_roll_hq(dr, limits, folder / figs["hq_dutch_roll"], title=f"Dutch roll, {title}")
    return figs


def linear_outputs_section(rep: ModeReport, folder: str | Path, figures: bool = True
                           ) -> dict[str, Any]:
    """The linear model handed on: names, units, frames, eigenvectors, transfer functions.

    The transfer functions are the default pairs of the aircraft's control
    roles (q / pitch, phi / roll, beta / yaw effector), the first and last
    beside their short-period and Dutch-roll approximations where the model
    has their states (body-axis w or alpha, v or beta); figures
    (step, impulse, Bode) go to ``folder/figures``.
    """
    from symfd.linear_export import (
        default_pairs,
        dutch_roll_approximation,
        linear_model_dict,
        short_period_approximation,
        transfer_function,
    )

    lm = _with_pair_outputs(rep)
    aircraft = rep.model.aircraft
    pairs = default_pairs(lm, aircraft) if aircraft is not None else []
    approximations = {"q": ("short-period approximation", short_period_approximation,
                            ("alpha", "w")),
                      "beta": ("Dutch-roll approximation", dutch_roll_approximation,
                               ("beta", "v"))}
    tfs, plotted, rows = [], {}, []
    for output, inp in pairs:
        full = transfer_function(lm, output, inp)
        systems = {"full model": full}
        label, make, needs = approximations.get(output, ("", None, ()))
        if make is not None and any(n in lm.states for n in needs):
            systems[label] = transfer_function(make(lm, [inp]), output, inp)
        tfs.append({**full.to_dict(), "approximations": {k: v.to_dict() for k, v in
                                                        systems.items() if k != "full model"}})
        plotted[f"{full.label} [{full.unit}]"] = {k: v.tf for k, v in systems.items()}
        rows += [[f"{v.label} ({k})", v.unit, _roots_text(v.poles), _roots_text(v.zeros),
                  f"{v.gain:.4g}"] for k, v in systems.items()]
    md = ["## Linear model outputs", "",
          "report.json `linear_outputs.linear_model` holds A, B, C, D with the name, unit and "
          "frame of every state, input and output, the trim point, eigenvalues, eigenvectors "
          "and the mode of each; `symfd linearize` writes the same as JSON, MAT or npz.", "",
          "Transfer functions (poles and zeros in 1/s, upper of each pair; static gain "
          "-C A^-1 B + D in SI units):", "",
          *_md_table(["pair", "unit", "poles", "zeros", "static gain"], rows), ""]
    figs = {}
    if figures and plotted:
        figs = _tf_figures(plotted, Path(folder))
        md += [f"![{k}]({v})\n" for k, v in figs.items()]
    return {"linear_model": linear_model_dict(lm, rep.model), "transfer_functions": tfs,
            "figures": figs, "markdown": "\n".join(md)}


def _with_pair_outputs(rep: ModeReport) -> LinearModel:
    """The report's linear model, with q, phi and beta as outputs where they are no states
    (e.g. phi of a quaternion model), so that every default pair has its row of C."""
    lm = rep.linear
    missing = [n for n in ("q", "phi", "beta") if n not in lm.states and n not in lm.outputs
               and n in rep.model.outputs.names]
    if not missing or lm.states != list(rep.model.states.names):
        return lm
    return linearize(rep.model, rep.trim, outputs=[*lm.outputs, *missing])


def _tf_figures(plotted: dict[str, dict[str, Any]], folder: Path) -> dict[str, str]:
    from symfd.plotting import plot_bode, plot_transfer_responses

    (folder / "figures").mkdir(parents=True, exist_ok=True)
    figs = {"step_responses": "figures/step_responses.png",
            "impulse_responses": "figures/impulse_responses.png", "bode": "figures/bode.png"}
    plot_transfer_responses(plotted, "step", folder / figs["step_responses"])
    plot_transfer_responses(plotted, "impulse", folder / figs["impulse_responses"])
    plot_bode(plotted, folder / figs["bode"])
    return figs


def _add_sections(rep: ModeReport, folder: Path, figures: bool) -> None:
    """The linear-output and handling-qualities sections, unless the caller made them."""
    if "linear_outputs" not in rep.extra:
        rep.extra["linear_outputs"] = linear_outputs_section(rep, folder, figures)
    if "handling_qualities" not in rep.extra:
        rep.extra["handling_qualities"] = handling_qualities_section(rep, folder,
                                                                     figures=figures)


def report(model: Model, spec: TrimSpec, out_dir: str | Path, figures: bool = True,
           states: Sequence[str] | None = None) -> ModeReport:
    """Analyze and write the report; returns the ModeReport."""
    rep = analyze(model, spec, states=states)
    write_report(rep, out_dir, figures=figures)
    return rep


from symfd.callable_modules import make_callable  # noqa: E402

make_callable(__name__, "report")
