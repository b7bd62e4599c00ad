"""The ``symfd`` command line.

Each subcommand is a small function: argparse builds the options, the
function calls the Python API and prints. Errors from symfd (bad names, bad
values, failed trims) end the program with exit status 2 and a one-line
reason, never a traceback. Options take SI units and radians except where the
option name says degrees (``--gamma DEG``, ``--bank DEG``, ...).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from symfd import __version__
from symfd.errors import CliError, SizeLimitError, SymfdError
from symfd.model import Model
from symfd.units import display, display_unit

MAX_SIMULATION_STEPS = 1_000_000
"""Default limit on the output steps of ``symfd simulate`` (``--force-size`` lifts it)."""
MAX_AXIS_POINTS = 10_000_000
"""Hard limit on the values of one sweep range (``START:STOP:COUNT``)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``symfd CMD: error: ...``, status 2."""

    def error(self, message: str) -> Any:
        """Print the one-line error and exit with status 2 (no usage block)."""
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


# ------------------------------------------------------------ number types

def finite_float(text: str) -> float:
    """An argparse type: a finite number (no nan, no inf)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    value = finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


# ------------------------------------------------------------------ frames

def cmd_frames(args: argparse.Namespace) -> int:
    """Print the standard frame tree, one transformation matrix and one angular velocity."""
    from symfd.frames import standard_frames
    from symfd.printing import expression_text as _expr

    tree = standard_frames()
    a, b = args.to_frame, args.from_frame
    expressed = args.expressed_in or a
    matrix = tree.transform(a, b)
    omega = tree.angular_velocity(a, b, expressed_in=expressed)
    print("Standard reference frames (passive rotations; 3-2-1 Euler angles; NED; "
          "body x fwd, y right, z down; SI, rad)")
    print(tree.describe())
    print()
    print("Coordinates:")
    for c in tree.coordinates:
        print(f"  {c.name:8s} [{c.unit}]  {c.description}")
    print()
    print(f"T_{a}{b}: components in {b} -> components in {a}")
    for i in range(3):
        for j in range(3):
            print(f"  T[{i + 1},{j + 1}] = {_expr(matrix[i, j])}")
    print()
    print(f"Omega_{a}{b}: angular velocity of {a} relative to {b}, in {expressed} "
          "components [rad/s]")
    for i, axis in enumerate("xyz"):
        print(f"  {axis}: {_expr(omega[i])}")
    return 0


# ------------------------------------------------------------ trim options

def _assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number after '=' in {text!r}") from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"expected a finite number after '=' in {text!r}")
    return name.strip(), number


def add_model_options(p: argparse.ArgumentParser, parameters: bool = True) -> None:
    """Options that choose the model: aircraft, attitude form, atmosphere override and
    (with ``parameters``) ``--param NAME=VALUE``."""
    p.add_argument("aircraft", help="built-in aircraft name (e.g. bizjet) or a TOML file")
    p.add_argument("--attitude", choices=("euler", "quaternion", "dcm"), default="euler",
                   help="attitude states of the 6-DOF model (default: euler)")
    p.add_argument("--earth", choices=("flat", "rotating"), default="flat",
                   help="flat non-rotating or rotating spherical Earth (default: flat)")
    p.add_argument("--density", type=positive_float, metavar="KG_M3",
                   help="override the air density [kg/m^3] (with --sound-speed)")
    p.add_argument("--sound-speed", type=positive_float, metavar="M_S",
                   help="override the speed of sound [m/s]")
    if parameters:
        add_param_option(p)


def add_param_option(p: argparse.ArgumentParser) -> None:
    """``--param NAME=VALUE``: set a model parameter (SI units), e.g. g or x_cg."""
    p.add_argument("--param", type=_assignment, action="append", default=[],
                   metavar="NAME=VALUE",
                   help="set a model parameter [SI], e.g. --param g=9.8 --param x_cg=0.17")


def add_condition_options(p: argparse.ArgumentParser, speed_required: bool = True) -> None:
    """The flight condition and manoeuvre options shared by trim, modes and report."""
    p.add_argument("--altitude", type=finite_float, required=True, metavar="M",
                   help="geometric altitude [m]")
    speed = p.add_mutually_exclusive_group(required=speed_required)
    speed.add_argument("--airspeed", type=positive_float, metavar="M_S",
                       help="true airspeed [m/s]")
    speed.add_argument("--mach", type=positive_float, metavar="M", help="Mach number")
    speed.add_argument("--cas", type=positive_float, metavar="M_S",
                       help="calibrated airspeed [m/s]")
    add_maneuver_options(p)


def add_maneuver_options(p: argparse.ArgumentParser) -> None:
    """Manoeuvre, held and freed variables, solver."""
    p.add_argument("--maneuver", default="level",
                   choices=("level", "climb", "turn", "pullup", "roll", "sideslip"))
    p.add_argument("--gamma", type=finite_float, default=0.0, metavar="DEG",
                   help="flight-path angle [deg], positive up")
    turn = p.add_mutually_exclusive_group()
    turn.add_argument("--turn-rate", type=finite_float, metavar="DEG_S", help="turn rate [deg/s]")
    turn.add_argument("--bank", type=finite_float, metavar="DEG",
                      help="bank angle [deg]: the Euler roll angle phi (about body x)")
    turn.add_argument("--mu", type=finite_float, metavar="DEG",
                      help="velocity-axis bank angle mu [deg] (about the air-relative velocity, "
                           "positive right wing down)")
    turn.add_argument("--load-factor", type=finite_float, metavar="N", help="load factor [-]")
    p.add_argument("--pitch-rate", type=finite_float, metavar="DEG_S", help="pull-up rate [deg/s]")
    p.add_argument("--roll-rate", type=finite_float, metavar="DEG_S", help="roll rate [deg/s]")
    p.add_argument("--sideslip", type=finite_float, metavar="DEG", help="sideslip angle [deg]")
    p.add_argument("--coordination", choices=("side_force", "beta"), default="side_force",
                   help="turn coordination: zero lateral specific force or zero sideslip")
    p.add_argument("--fix", type=_assignment, action="append", default=[],
                   metavar="NAME=VALUE", help="hold a state or input at VALUE (SI units)")
    p.add_argument("--free", action="append", default=[], metavar="NAME",
                   help="free a state or input, or drop a condition (e.g. gamma)")
    p.add_argument("--solver", choices=("ipopt", "auto", "newton", "sqp"), default="ipopt")


def build_cli_model(args: argparse.Namespace) -> Any:
    """The model the options describe."""
    from symfd.atmosphere import StandardAtmosphere1976, override
    from symfd.eom import build_model

    if (args.density is None) != (args.sound_speed is None):
        raise CliError("give --density and --sound-speed together (the atmosphere override "
                       "needs both)")
    atmosphere = None
    if args.density is not None:
        atmosphere = override(StandardAtmosphere1976(), density=args.density,
                              speed_of_sound=args.sound_speed)
    return build_model(args.aircraft, attitude=args.attitude, earth=args.earth,
                       atmosphere=atmosphere, parameters=dict(getattr(args, "param", [])))


def _rad(deg: float | None) -> float | None:
    return None if deg is None else math.radians(deg)


def build_spec(args: argparse.Namespace, **override: Any) -> Any:
    """The TrimSpec the options describe."""
    from symfd.trim import TrimSpec

    values = dict(
        altitude=args.altitude, airspeed=args.airspeed, mach=args.mach, cas=args.cas,
        maneuver=args.maneuver, gamma=math.radians(args.gamma),
        turn_rate=_rad(args.turn_rate), bank=_rad(args.bank), mu=_rad(args.mu),
        load_factor=args.load_factor,
        pitch_rate=_rad(args.pitch_rate), roll_rate=_rad(args.roll_rate),
        sideslip=_rad(args.sideslip), coordination=args.coordination,
        fix=dict(args.fix), free=tuple(args.free))
    values.update(override)
    if values["maneuver"] == "level" and values["gamma"] != 0.0:
        values["maneuver"] = "climb"
    return TrimSpec(**values)


_LIMITED_CONDITIONS = {"mach": "mach", "airspeed": "airspeed", "load_factor": "load_factor",
                       "sideslip": "beta"}


def check_envelope(model: Model, spec: Any) -> None:
    """Refuse a condition outside the aircraft's envelope (``[limits]`` of its file).

    The limits are inequality constraints of every trim, so such a condition cannot be
    trimmed; a Mach number given as true airspeed is compared through the atmosphere.

    Raises
    ------
    CliError
        A requested Mach number, airspeed, load factor or sideslip outside its limits.
    AtmosphereError
        The altitude is outside the atmosphere model's range.
    """
    requested = {out: (field, getattr(spec, field)) for field, out in _LIMITED_CONDITIONS.items()
                 if getattr(spec, field) is not None}
    atmosphere = model.form.atmosphere
    if atmosphere is not None:
        sound = float(atmosphere.properties(spec.altitude).speed_of_sound)
        if spec.airspeed is not None:
            requested["mach"] = (f"the Mach number of airspeed {spec.airspeed:g} m/s at "
                                 f"{spec.altitude:g} m", spec.airspeed / sound)
    for out, (field, value) in requested.items():
        check_limit(model, out, value, f"{field} = {value:.4g}")


def check_limit(model: Model, out: str, value: float, label: str) -> None:
    """Raise CliError if ``value`` of output ``out`` is outside the aircraft's ``[limits]``
    (``label`` names the value in the message)."""
    limits = model.aircraft.limits if model.aircraft else {}
    if out in limits and not limits[out][0] <= value <= limits[out][1]:
        lo, hi = limits[out]
        unit = model.outputs[out].unit if out in model.outputs else "-"
        unit = "" if unit == "-" else f" {unit}"
        raise CliError(f"{label}{unit} is outside the envelope of {model.name}: expected "
                       f"{out} in [{lo:.4g}, {hi:.4g}]{unit} (the aircraft's [limits])")


def trim_text(result: Any) -> str:
    """The human table of a trim result."""
    from symfd.tables import named_values, table

    model = result.model
    units = {v.name: v.unit for v in (*model.states, *model.inputs, *model.outputs)}
    cond = result.condition()
    lines = [f"Trim of {model.name} ({model.description})",
             "condition: " + ", ".join(f"{k}={v}" for k, v in _display_condition(cond)),
             "", "states:", named_values(result.states, units),
             "", "inputs:", named_values(result.inputs, units),
             "", "outputs:", named_values(result.outputs, units),
             "", "residuals (trim equations, own units):",
             table([(k, v) for k, v in result.residuals.items()]),
             "", f"solver: {result.solver} {result.status}, {result.iterations} iterations, "
                 f"{result.time_s * 1e3:.2f} ms, max residual {result.max_residual:.2e}"]
    return "\n".join(lines)


def _display_condition(cond: dict[str, Any]) -> list[tuple[str, str]]:
    from symfd.tables import format_number

    angle = {"gamma", "bank", "mu", "sideslip"}
    rate = {"turn_rate", "pitch_rate", "roll_rate"}
    out = []
    for k, v in cond.items():
        if k in angle:
            out.append((f"{k}_deg", format_number(math.degrees(v))))
        elif k in rate:
            out.append((f"{k}_deg_s", format_number(math.degrees(v))))
        else:
            out.append((k, format_number(v) if isinstance(v, float) else str(v)))
    return out


def cmd_trim(args: argparse.Namespace) -> int:
    """Trim the aircraft at a flight condition and print the trimmed point."""
    from symfd.trim import trim

    model = build_cli_model(args)
    spec = build_spec(args)
    check_envelope(model, spec)
    result = trim(model, spec, solver=args.solver)
    if args.json:
        print(result.to_json(indent=2))
    else:
        print(trim_text(result))
    return 0


# ------------------------------------------------------------------- sweep

def parse_range(text: str) -> list[float]:
    """``START:STOP:COUNT`` (inclusive, COUNT points) or ``a,b,c``: finite numbers, at most
    :data:`MAX_AXIS_POINTS` of them."""
    import numpy as np

    expected = f"expected START:STOP:COUNT or comma-separated numbers, got {text!r}"
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            n = int(count)
            if not 1 <= n <= MAX_AXIS_POINTS:
                raise argparse.ArgumentTypeError(f"COUNT = {n} in {text!r}: expected 1 to "
                                                 f"{MAX_AXIS_POINTS} points")
            values = [float(start), float(stop)]
        else:
            values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(expected) from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    if ":" in text:
        return [float(v) for v in np.linspace(values[0], values[1], n)]
    return values


def journal_path(out: str) -> Path:
    """The append-only journal of a sweep writing the table ``out``."""
    return Path(f"{out}.journal.jsonl")


def cmd_sweep(args: argparse.Namespace) -> int:
    """Trim over a grid of conditions and write the table (and a trim-map plot)."""
    from symfd.trim.sweep import MAX_POINTS, check_sweep_size, sweep

    speed = [(n, getattr(args, n)) for n in ("airspeed", "mach") if getattr(args, n)]
    if len(speed) != 1:
        raise CliError("give exactly one of --airspeed and --mach ranges")
    name, values = speed[0]
    grid: dict[str, list[float]] = {"altitude": args.altitude, name: values}
    max_points = None if args.force_size else MAX_POINTS
    check_sweep_size(len(args.altitude) * len(values), max_points)
    _check_sweep_files(args)
    model = build_cli_model(args)
    _check_grid_envelope(model, name, values)
    first = {"altitude": args.altitude[0], "airspeed": None, "mach": None, "cas": None}
    first[name] = values[0]
    journal = journal_path(args.out) if args.out else None
    table = sweep(model, build_spec(args, **first), grid, solver="auto", workers=args.workers,
                  progress=not args.quiet, journal=journal, resume=args.resume,
                  max_points=max_points)
    if args.out:  # files first: a closed stdout must not lose the table
        table.to_csv(args.out)
        if journal is not None:
            journal.unlink(missing_ok=True)  # the complete table replaces it
    if args.plot:
        from symfd.plotting import plot_trim_map

        plot_trim_map(table, name, args.plot, aircraft=model.aircraft)
    n_fail = len(table.failures)
    print(f"{len(table)} trims, {len(table) - n_fail} succeeded, {n_fail} failed")
    for row in table.failures:
        print(f"  failed: altitude={row['altitude']:g} m, {name}={row[name]:g}")
    if args.out:
        print(f"table: {args.out}")
    if args.plot:
        print(f"trim map: {args.plot}")
    return 0


def _check_sweep_files(args: argparse.Namespace) -> None:
    """The table, journal and plot paths of a sweep, checked before the first trim."""
    from symfd.files import check_output_path

    if args.out:
        check_output_path(args.out, (".csv",), "sweep table")
    elif args.resume:
        raise CliError("--resume needs --out FILE.csv (the journal is FILE.csv.journal.jsonl)")
    if args.plot:
        from symfd.plotting import check_figure_path

        check_figure_path(args.plot)


def _check_grid_envelope(model: Model, name: str, values: Sequence[float]) -> None:
    """Refuse speed values outside the aircraft's ``[limits]`` of the same quantity: the
    limits are constraints of every trim, so those points could never be trimmed."""
    for v in values:
        check_limit(model, name, v, f"--{name} {v:g}")


# ---------------------------------------------------------------- simulate

def cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate from the straight-and-level trim with perturbed states."""
    import numpy as np

    from symfd.files import check_output_path
    from symfd.simulation import SAVE_FORMATS, simulate
    from symfd.trim import trim

    out = Path(args.out) if args.out else None
    if out:
        check_output_path(out, SAVE_FORMATS, "time-series file")
    check_folder(args.plots, "--plots")
    model = build_cli_model(args)
    check_simulation_size(model, args.duration, args.dt, args.force_size)
    spec = build_spec(args)
    check_envelope(model, spec)
    start = trim(model, spec, solver="ipopt")
    x0 = np.array(start.x, dtype=float)
    for name, value in args.perturb:
        x0[model.states.index(name)] += value
    run = simulate(model, x0, start.u, start.p, t_final=args.duration, dt=args.dt,
                   method=args.method, limits=not args.no_limits)
    if out:
        run.save(out)
        print(f"wrote {len(run.t)} rows x {len(run.names) + 1} columns to {out}")
    if args.plots:
        from symfd.plotting import plot_groups, plot_lateral, plot_longitudinal

        folder = Path(args.plots)
        folder.mkdir(parents=True, exist_ok=True)
        plot_groups(run, folder / "groups.png")
        plot_longitudinal(run, folder / "longitudinal.png")
        plot_lateral(run, folder / "lateral.png")
        print(f"plots in {folder}")
    if run.stop_reason:
        print(f"stopped at t = {run.t[-1]:.4g} s: {run.stop_reason}")
    if not out and not args.plots:
        from symfd.tables import table

        cols = ["airspeed", "alpha", "beta", "theta", "phi", "q", "p", "r", "h"]
        cols = [c for c in cols if c in run.columns]
        step = max(1, len(run.t) // 10)
        rows = [[run.t[i], *[_shown(run, c, i) for c in cols]] for i in range(0, len(run.t),
                                                                              step)]
        print(table(rows, header=["t [s]", *[_label(run, c) for c in cols]]))
    return 0


def check_folder(path: str | None, option: str) -> None:
    """Refuse an output folder option naming an existing file (before any work is done)."""
    if path and Path(path).exists() and not Path(path).is_dir():
        raise CliError(f"{option} {path!r} is a file: expected a folder")


def check_simulation_size(model: Model, duration: float, dt: float, force: bool = False) -> None:
    """Refuse a simulation of more than :data:`MAX_SIMULATION_STEPS` output steps.

    Raises
    ------
    SizeLimitError
        ``duration / dt`` exceeds the limit and ``force`` is False.
    """
    steps = duration / dt
    if force or steps <= MAX_SIMULATION_STEPS:
        return
    columns = 1 + len(model.states) + len(model.inputs) + len(model.outputs)
    raise SizeLimitError(f"simulation of {steps:.3g} steps (--duration {duration:g} / --dt "
                         f"{dt:g}; about {steps * columns * 8 / 1e9:.2g} GB): expected at most "
                         f"{MAX_SIMULATION_STEPS} steps (use --force-size to run it anyway)")


def _shown(run: Any, col: str, i: int) -> float:
    return display(float(run[col][i]), run.units[col])[0]


def _label(run: Any, col: str) -> str:
    return f"{col} [{display_unit(run.units[col])}]"


# ------------------------------------------------------------- modes, report

def _reference_spec(args: argparse.Namespace) -> Any:
    """The TrimSpec of the options, with the aircraft's reference condition as default."""
    from symfd.aircraft import load_aircraft

    if args.altitude is None or (args.airspeed is None and args.mach is None
                                 and args.cas is None):
        ref = load_aircraft(args.aircraft).reference_condition
        if args.altitude is None:
            if "altitude" not in ref:
                raise CliError(f"give --altitude: aircraft {args.aircraft!r} has no reference "
                               "altitude ([trim] reference_altitude)")
            args.altitude = ref["altitude"]
        if args.airspeed is None and args.mach is None and args.cas is None:
            if "airspeed" not in ref:
                raise CliError(f"give --airspeed or --mach: aircraft {args.aircraft!r} has no "
                               "reference airspeed ([trim] reference_airspeed)")
            args.airspeed = ref["airspeed"]
    return build_spec(args)


def cmd_modes(args: argparse.Namespace) -> int:
    """Trim, linearize and classify the eigenmotions; print the mode table."""
    from symfd.report import analyze, make_figures, mode_text

    check_folder(args.plots, "--plots")
    model = build_cli_model(args)
    states = [s.strip() for s in args.states.split(",")] if args.states else None
    spec = _reference_spec(args)
    check_envelope(model, spec)
    rep = analyze(model, spec, solver=args.solver, states=states)
    if args.plots:
        rep.figures = make_figures(rep, Path(args.plots))
    if args.json:
        print(json.dumps(rep.to_dict(), indent=2))
    else:
        print(f"Eigenmotions of {model.name} at "
              + ", ".join(f"{k}={v}" for k, v in _display_condition(rep.trim.condition())))
        print(mode_text(rep))
        print("coupling: " + ", ".join(f"{k}={v:.3g}" for k, v in rep.coupling.items()))
        for key, path in rep.figures.items():
            print(f"{key}: {path}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """Write the full report (trim, A and B, modes, figures) and print the mode table."""
    from symfd.report import analyze, mode_text, write_report

    check_folder(args.out, "--out")
    model = build_cli_model(args)
    spec = _reference_spec(args)
    check_envelope(model, spec)
    rep = analyze(model, spec, solver=args.solver)
    if not args.no_c and model.form.earth == "flat":
        from symfd.report import c_library_section

        rep.extra["c_library"] = c_library_section(rep, Path(args.out) / "c")
        print(rep.extra["c_library"]["summary"])
    if args.hq_class is not None or args.category is not None:
        from symfd.report import handling_qualities_section

        rep.extra["handling_qualities"] = handling_qualities_section(
            rep, args.out, args.hq_class, args.category, figures=not args.no_figures)
    paths = write_report(rep, args.out, figures=not args.no_figures)
    print(f"Eigenmotions of {model.name} at "
          + ", ".join(f"{k}={v}" for k, v in _display_condition(rep.trim.condition())))
    print(mode_text(rep))
    _print_levels(rep.extra.get("handling_qualities", {}))
    print(f"report: {paths['markdown']} and {paths['json']}")
    return 0


# ------------------------------------------------- handling qualities, linearize

def cmd_hq(args: argparse.Namespace) -> int:
    """Trim, linearize and judge the modes against MIL-F-8785C; print each mode's Level."""
    from symfd.handling_qualities import (
        ASSESSMENT_HEADER,
        assess_linear_model,
        assessment_rows,
        class_category_of,
        load_factor_per_alpha,
    )
    from symfd.linearize import linearize
    from symfd.tables import table
    from symfd.trim import trim

    model = build_cli_model(args)
    hq_class, category = class_category_of(model.aircraft, args.hq_class, args.category)
    result = trim(model, _reference_spec(args), solver=args.solver)
    lm = linearize(model, result)
    judged = assess_linear_model(lm, hq_class, category)
    n_alpha = load_factor_per_alpha(lm)
    if args.json:
        print(json.dumps({"model": model.name, "class": hq_class, "category": category,
                          "condition": result.condition(), "n_alpha": n_alpha,
                          "modes": [m.to_dict() for m in judged]}, indent=2))
        return 0
    print(f"Handling qualities of {model.name} (MIL-F-8785C, Class {hq_class}, Category "
          f"{category}) at " + ", ".join(f"{k}={v}" for k, v in
                                         _display_condition(result.condition())))
    print(f"n/alpha = {n_alpha:.4g} 1/rad (exact Jacobian of n_z at constant airspeed)")
    print(table(assessment_rows(judged), list(ASSESSMENT_HEADER)))
    return 0


def cmd_linearize(args: argparse.Namespace) -> int:
    """Trim and linearize; write A, B, C, D with names, units, frames, trim point and modes."""
    from symfd.linear_export import FORMATS, LinearExportError, save_linear_model
    from symfd.linearize import linearize
    from symfd.trim import trim

    if args.format is not None and args.format not in FORMATS:
        raise LinearExportError(f"unknown --format {args.format!r}: expected one of "
                                f"{', '.join(FORMATS)}")
    out = Path(args.out)
    if args.format is None and out.suffix.lstrip(".").lower() not in FORMATS:
        raise LinearExportError(f"--out {args.out!r}: expected a file ending in "
                                f"{', '.join('.' + f for f in FORMATS)}, or --format")
    model = build_cli_model(args)
    lm = linearize(model, trim(model, _reference_spec(args), solver=args.solver))
    path = save_linear_model(lm, out, args.format, model=model)
    print(f"wrote the linear model of {model.name} ({len(lm.states)} states, {len(lm.inputs)} "
          f"inputs, {len(lm.outputs)} outputs) to {path}")
    return 0


def _print_levels(section: dict[str, Any]) -> None:
    """One line of the report's handling-qualities Levels (or why there are none)."""
    from symfd.handling_qualities import level_text

    if not section.get("judged"):
        print(f"handling qualities: {section.get('reason', 'not judged')}")
        return
    print(f"handling qualities (MIL-F-8785C, Class {section['class']}, Category "
          f"{section['category']}): " + ", ".join(f"{k} Level {level_text(v)}" for k, v in
                                                  section["levels"].items()))


# ----------------------------------------------------------------- codegen

def cmd_codegen(args: argparse.Namespace) -> int:
    """Generate the C library (and with --build, compile it strictly and self-test it)."""
    from symfd.codegen import build, generate
    from symfd.eom import build_model

    check_folder(args.out, "--out")
    model = build_model(args.aircraft, attitude=args.attitude, parameters=dict(args.param))
    lib = generate(model, args.out, prefix=args.prefix,
                   real="float" if args.float else "double", trim=not args.no_trim,
                   substeps=args.substeps, force=args.force)
    print(f"generated {lib.prefix} ({lib.real}) in {lib.folder}: "
          + ", ".join(sorted(p.name for p in lib.files.values())))
    print(f"model hash {lib.model_hash}; static work buffers {lib.work_bytes} bytes")
    if args.build:
        result = build(lib)
        print(f"built lib{lib.prefix}.a warning-free ({result.text_bytes} bytes of code); "
              f"heap symbols: {', '.join(result.heap_symbols) or 'none'}")
        print(result.summary)
        return 0 if result.ok else 1
    return 0


# ------------------------------------------------------------- sensitivity

def _names(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"expected NAME[,NAME...], got {text!r}")
    return names


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """Exact d(trim)/d(parameter) and d(lambda, omega_n, zeta)/d(parameter) of the named modes."""
    from symfd.mode_sensitivity import by_name
    from symfd.mode_sensitivity import sensitivity as mode_sensitivity
    from symfd.trim import sensitivity, trim

    model = build_cli_model(args)
    point = trim(model, build_spec(args), solver=args.solver)
    trim_sens = sensitivity(model, point, args.wrt)
    modes = mode_sensitivity(model, point, args.wrt, trim_sens)
    if args.json:
        print(json.dumps({"trim": trim_sens.to_dict(),
                          "modes": {n: m.to_dict() for n, m in by_name(modes).items()}},
                         indent=2))
        return 0
    print(sensitivity_text(trim_sens, modes, point.spec.maneuver))
    return 0


def sensitivity_text(trim_sens: Any, modes: Sequence[Any], maneuver: str) -> str:
    """The sensitivity tables as text: free trim variables, then the named modes."""
    params = trim_sens.parameters
    head = "".join(f"{f'd/d {p} [/{trim_sens.parameter_units[p]}]':>24s}" for p in params)
    lines = [f"Trim sensitivities ({maneuver}; SI units, rad)", f"  {'variable':14s}{head}"]
    for names, mat in ((trim_sens.states, trim_sens.dx), (trim_sens.inputs, trim_sens.du)):
        for i, n in enumerate(names):
            if mat[i].any():
                unit = trim_sens.units[n]
                lines.append(f"  {n + ' [' + unit + ']':14s}"
                             + "".join(f"{v:24.6g}" for v in mat[i]))
    lines.append("")
    lines.append("Mode sensitivities (d omega_n [rad/s per unit], d zeta [per unit])")
    for m in modes:
        lines.append(f"  {m.mode} (omega_n = {m.natural_frequency:.5g} rad/s, "
                     f"zeta = {m.damping_ratio:.5g})")
        for p in params:
            lines.append(f"    d/d {p:10s} omega_n {m.d_natural_frequency[p]:13.6g}   "
                         f"zeta {m.d_damping_ratio[p]:13.6g}")
    return "\n".join(lines)


# ------------------------------------------------------------------- study

def _grid_axis(text: str) -> tuple[str, list[float]]:
    name, sep, values = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=START:STOP:COUNT or NAME=a,b,c, "
                                         f"got {text!r}")
    return name.strip(), parse_range(values)


def _distribution(text: str) -> tuple[str, tuple[str, float, float]]:
    name, sep, rest = text.partition("=")
    kind, sep2, numbers = rest.partition(":")
    bad = argparse.ArgumentTypeError(f"expected NAME=normal:MEAN,SD or "
                                     f"NAME=uniform:LOW,HIGH, got {text!r}")
    try:
        a, b = (float(v) for v in numbers.split(","))
    except ValueError:
        raise bad from None
    if not (sep and sep2 and name.strip()):
        raise bad
    return name.strip(), (kind, a, b)


def _unique(pairs: Sequence[tuple[str, Any]], option: str) -> dict[str, Any]:
    names = [n for n, _ in pairs]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise CliError(f"{option} {', '.join(dupes)} given twice: expected each name once")
    return dict(pairs)


def _base_condition(spec: Any) -> dict[str, Any]:
    """The set fields of a TrimSpec as plain keyword arguments (the study's base)."""
    from symfd.trim.spec import MANEUVER_PARAMETERS

    base = {"altitude": spec.altitude, spec.speed_kind: getattr(spec, spec.speed_kind),
            "maneuver": spec.maneuver, "gamma": spec.gamma, "coordination": spec.coordination}
    base.update({n: getattr(spec, n) for n in MANEUVER_PARAMETERS
                 if getattr(spec, n) is not None})
    if spec.fix:
        base["fix"] = dict(spec.fix)
    if spec.free:
        base["free"] = list(spec.free)
    return base


def cmd_study(args: argparse.Namespace) -> int:
    """Trim (and linearize, name the modes) over a grid and/or Monte Carlo samples of
    conditions and model parameters; Parquet results; serial or on Dask."""
    from symfd.study import Study, read_study, run_study

    grid = _unique(args.grid, "--grid")
    speed = {}
    if args.airspeed is None and args.mach is None and args.cas is None:
        kinds = [k for k in ("airspeed", "mach", "cas") if k in grid]
        if not kinds:
            raise CliError("no speed: expected --airspeed, --mach or --cas, or a --grid of one")
        speed = {kinds[0]: grid[kinds[0]][0]}
    base = _base_condition(build_spec(args, **speed))
    study = Study(aircraft=args.aircraft, attitude=args.attitude, earth=args.earth, base=base,
                  grid=grid, distributions=_unique(args.dist, "--dist"),
                  samples=args.samples, seed=args.seed, solver=args.solver,
                  linearize=args.linearize, modes=args.modes, chunk_size=args.chunk_size)
    try:
        out = run_study(study, args.out, workers=args.workers, scheduler=args.scheduler,
                        resume=args.resume, progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"symfd study: interrupted; finished chunks kept in {args.out} (rerun with "
              "--resume)", file=sys.stderr)
        return 130
    table = read_study(out)
    ok = sum(table.column("success").to_pylist())
    print(f"{table.num_rows} points in {study.n_chunks} chunks: {ok} trimmed, "
          f"{table.num_rows - ok} failed; results: {out}")
    if args.plots:
        for path in study_plots(table, study, Path(args.plots)):
            print(f"figure: {path}")
    return 0


def study_plots(table: Any, study: Any, folder: Path) -> list[Path]:
    """Carpets of alpha and the trim effectors over the first two grid axes, and the named
    modes over the first axis (with ``--modes``)."""
    from symfd.plotting import plot_carpet, plot_mode_grid

    axes = list(study.grid)
    if not axes:
        raise CliError("--plots needs a --grid axis: expected at least one")
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    if len(axes) >= 2:
        from symfd.aircraft import load_aircraft

        effectors = load_aircraft(study.aircraft).trim_effectors or ()
        for col in ["output.alpha", *(f"input.{n}" for n in effectors)]:
            if col in table.column_names:
                paths.append(folder / f"carpet_{col.split('.', 1)[1]}.png")
                plot_carpet(table, axes[0], axes[1], col, paths[-1])
    if study.modes:
        paths.append(folder / "modes.png")
        plot_mode_grid(table, axes[0], axes[1] if len(axes) >= 2 else None, path=paths[-1])
    return paths


# ------------------------------------------------------------------ parser

DESCRIPTION = "The ``symfd`` command line."
"""The parser's description (a constant: docstrings are gone under ``python -OO``)."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``symfd`` command."""
    parser = Parser(prog="symfd", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"symfd {__version__}")
    parser.add_argument("--no-python-models", action="store_true",
                        help="refuse aircraft files whose aero model is Python code from "
                             "outside symfd (also: SYMFD_NO_PYTHON_MODELS=1)")
    sub = parser.add_subparsers(dest="command", required=True)

    frames = sub.add_parser("frames", help="print the frame tree and a symbolic transform",
                            description=cmd_frames.__doc__)
    frames.add_argument("--from", dest="from_frame", default="E",
                        help="frame whose components are transformed (default: E)")
    frames.add_argument("--to", dest="to_frame", default="b",
                        help="frame the components are transformed into (default: b)")
    frames.add_argument("--in", dest="expressed_in", default=None,
                        help="frame in which the angular velocity is expressed (default: --to)")
    frames.set_defaults(func=cmd_frames)

    trim_p = sub.add_parser("trim", help="trim at a flight condition",
                            description=cmd_trim.__doc__)
    add_model_options(trim_p)
    add_condition_options(trim_p)
    trim_p.add_argument("--json", action="store_true", help="print one JSON object")
    trim_p.set_defaults(func=cmd_trim)

    sweep_p = sub.add_parser("sweep", help="trim over a grid of conditions",
                             description=cmd_sweep.__doc__)
    add_model_options(sweep_p)
    sweep_p.add_argument("--altitude", type=parse_range, required=True,
                         metavar="START:STOP:COUNT", help="altitudes [m]")
    sweep_p.add_argument("--airspeed", type=parse_range, metavar="START:STOP:COUNT",
                         help="true airspeeds [m/s]")
    sweep_p.add_argument("--mach", type=parse_range, metavar="START:STOP:COUNT",
                         help="Mach numbers")
    sweep_p.set_defaults(cas=None)
    add_maneuver_options(sweep_p)
    sweep_p.add_argument("--out", metavar="FILE.csv", help="write the table")
    sweep_p.add_argument("--plot", metavar="FILE.png", help="plot the trim map")
    sweep_p.add_argument("--workers", type=positive_int, default=1, help="processes (default 1)")
    sweep_p.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep_p.add_argument("--resume", action="store_true",
                         help="continue an interrupted sweep from FILE.csv.journal.jsonl, "
                              "skipping its finished points")
    sweep_p.add_argument("--force-size", action="store_true",
                         help="run grids larger than the documented limit")
    sweep_p.set_defaults(func=cmd_sweep)

    sim = sub.add_parser("simulate", help="nonlinear simulation from a trim",
                         description=cmd_simulate.__doc__)
    add_model_options(sim)
    add_condition_options(sim)
    sim.add_argument("--perturb", type=_assignment, action="append", default=[],
                     metavar="NAME=VALUE", help="add VALUE (SI) to a state, e.g. q=0.1")
    sim.add_argument("--duration", type=positive_float, default=20.0, metavar="S")
    sim.add_argument("--dt", type=positive_float, default=0.05, metavar="S", help="output step")
    sim.add_argument("--method", choices=("cvodes", "rk4"), default="cvodes")
    sim.add_argument("--no-limits", action="store_true",
                     help="run through the aircraft's envelope limits instead of stopping")
    sim.add_argument("--out", metavar="FILE.csv|FILE.npz", help="write the time series")
    sim.add_argument("--plots", metavar="DIR", help="write the standard plots")
    sim.add_argument("--force-size", action="store_true",
                     help="run simulations longer than the documented limit of steps")
    sim.set_defaults(func=cmd_simulate)

    for name, func, text in (("modes", cmd_modes, "eigenmotions at a trim point"),
                             ("report", cmd_report, "trim, linear model, modes and figures"),
                             ("hq", cmd_hq, "handling-qualities Levels (MIL-F-8785C)"),
                             ("linearize", cmd_linearize, "write the linear model to a file")):
        sp = sub.add_parser(name, help=text, description=func.__doc__)
        add_model_options(sp)
        sp.add_argument("--altitude", type=finite_float, metavar="M",
                        help="geometric altitude [m] (default: the aircraft's reference)")
        speed = sp.add_mutually_exclusive_group()
        speed.add_argument("--airspeed", type=positive_float, metavar="M_S",
                           help="true airspeed [m/s]")
        speed.add_argument("--mach", type=positive_float, metavar="M", help="Mach number")
        speed.add_argument("--cas", type=positive_float, metavar="M_S",
                           help="calibrated airspeed [m/s]")
        add_maneuver_options(sp)
        sp.set_defaults(func=func)
    modes_p = sub.choices["modes"]
    modes_p.add_argument("--states", metavar="NAME,...", help="states of the linear model")
    modes_p.add_argument("--json", action="store_true", help="print one JSON object")
    modes_p.add_argument("--plots", metavar="DIR", help="write the figures")
    report_p = sub.choices["report"]
    report_p.add_argument("--out", default="out/report", metavar="DIR",
                          help="output folder (default: out/report)")
    report_p.add_argument("--no-figures", action="store_true", help="skip the figures")
    report_p.add_argument("--no-c", action="store_true",
                          help="skip generating and self-testing the C library")
    report_p.add_argument("--class", dest="hq_class", metavar="CLASS",
                          help="aircraft class for the handling qualities (default: the "
                               "aircraft file's [handling_qualities])")
    report_p.add_argument("--category", metavar="A|B|C",
                          help="flight-phase category (default: the aircraft file's)")

    hq_p = sub.choices["hq"]
    hq_p.add_argument("--class", dest="hq_class", metavar="CLASS",
                      help="aircraft class I, II, II-C, II-L, III, IV (default: the aircraft "
                           "file's [handling_qualities])")
    hq_p.add_argument("--category", metavar="A|B|C",
                      help="flight-phase category (default: the aircraft file's)")
    hq_p.add_argument("--json", action="store_true", help="print one JSON object")
    lin_p = sub.choices["linearize"]
    lin_p.add_argument("--out", required=True, metavar="FILE",
                       help="output file (.json, .mat or .npz)")
    lin_p.add_argument("--format", metavar="json|mat|npz",
                       help="file format (default: from the extension of --out)")

    cg = sub.add_parser("codegen", help="generate the C library of an aircraft model",
                        description=cmd_codegen.__doc__)
    cg.add_argument("aircraft", help="built-in aircraft name (e.g. bizjet) or a TOML file")
    cg.add_argument("--out", required=True, metavar="DIR", help="output folder")
    cg.add_argument("--prefix", metavar="NAME", help="C name prefix (default: the model name)")
    cg.add_argument("--float", action="store_true", help="single precision")
    cg.add_argument("--attitude", choices=("euler", "quaternion"), default="euler")
    cg.add_argument("--no-trim", action="store_true", help="leave out the on-board trim")
    cg.add_argument("--substeps", type=positive_int, default=1, metavar="N",
                    help="RK4 sub-steps per step (default 1)")
    cg.add_argument("--build", action="store_true",
                    help="compile with strict flags and run the self-test")
    cg.add_argument("--force", action="store_true",
                    help="write into a non-empty folder that symfd did not generate")
    add_param_option(cg)
    cg.set_defaults(func=cmd_codegen)

    sens_p = sub.add_parser("sensitivity", help="exact trim and mode sensitivities",
                            description=cmd_sensitivity.__doc__)
    add_model_options(sens_p, parameters=False)
    add_condition_options(sens_p)
    sens_p.add_argument("--param", dest="wrt", type=_names, required=True, metavar="NAME,...",
                        help="model parameters (mass, Iyy, g, wind_N, ...) or conditions "
                             "(airspeed, altitude, gamma, ...), SI units")
    sens_p.add_argument("--json", action="store_true", help="print one JSON object")
    sens_p.set_defaults(func=cmd_sensitivity)

    study_p = sub.add_parser("study", help="trim over grids and Monte Carlo samples (Dask)",
                             description=cmd_study.__doc__)
    add_model_options(study_p)
    add_condition_options(study_p, speed_required=False)
    study_p.add_argument("--grid", type=_grid_axis, action="append", default=[],
                         metavar="NAME=START:STOP:COUNT|a,b,c",
                         help="a grid axis over a condition or model parameter (SI, rad)")
    study_p.add_argument("--dist", type=_distribution, action="append", default=[],
                         metavar="NAME=normal:MEAN,SD|uniform:LOW,HIGH",
                         help="a Monte Carlo distribution (SI, rad)")
    study_p.add_argument("--samples", type=int, default=0, metavar="N",
                         help="Monte Carlo samples per grid point")
    study_p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed")
    study_p.add_argument("--linearize", action="store_true",
                         help="store the eigenvalues of the linear model")
    study_p.add_argument("--modes", action="store_true",
                         help="store the named modes (omega_n, zeta)")
    study_p.add_argument("--workers", type=int, default=1, metavar="N",
                         help="Dask worker processes (default 1: serial, no Dask)")
    study_p.add_argument("--scheduler", metavar="local|tcp://HOST:PORT",
                         help="a local Dask cluster or a running scheduler")
    study_p.add_argument("--chunk-size", type=int, default=16, metavar="N",
                         help="neighbouring points per task (default 16)")
    study_p.add_argument("--out", required=True, metavar="FILE.parquet",
                         help="output folder of Parquet part files")
    study_p.add_argument("--resume", action="store_true", help="skip finished chunks")
    study_p.add_argument("--plots", metavar="DIR",
                         help="write carpets over the first two grid axes and the mode grid")
    study_p.add_argument("--quiet", action="store_true", help="no progress bar")
    study_p.set_defaults(func=cmd_study)

    jsb = sub.add_parser("import-jsbsim", help="import a JSBSim aircraft and print what it "
                         "assumes", description=cmd_import_jsbsim.__doc__)
    jsb.add_argument("aircraft", help="jsbsim:NAME (installed jsbsim package) or an .xml file")
    jsb.add_argument("--out", metavar="FILE.toml", help="write the symfd aircraft file")
    jsb.add_argument("--surfaces", action="store_true", help="the surface positions are the "
                     "controls (the flight-control chain is not imported)")
    jsb.set_defaults(func=cmd_import_jsbsim)

    from symfd.ocp import command as ocp_command

    ocp_command.add_arguments(sub.add_parser("optimize", help=ocp_command.HELP,
                                             description=ocp_command.DESCRIPTION))
    return parser


def cmd_import_jsbsim(args: argparse.Namespace) -> int:
    """Import a JSBSim aircraft; print its mass, controls and the recorded assumptions, and
    with --out write it as a symfd aircraft file (TOML)."""
    from symfd.jsbsim import import_jsbsim
    from symfd.jsbsim.tomlfile import aircraft_toml

    imported = import_jsbsim(args.aircraft, fcs=not args.surfaces)
    a = imported.aircraft
    print(f"{a.name} ({imported.source}): mass {a.mass:.6g} kg, Ixx {a.Ixx:.6g}, "
          f"Iyy {a.Iyy:.6g}, Izz {a.Izz:.6g}, Ixz {a.Ixz:.6g} kg*m^2")
    print("controls: " + ", ".join(f"{c.name} [{c.min:.4g}, {c.max:.4g}] {c.unit} ({c.role})"
                                   for c in a.controls))
    print("assumptions:")
    for line in imported.assumptions:
        print(f"  - {line}")
    if args.out:
        if not args.out.endswith(".toml"):
            raise CliError(f"--out: expected a FILE.toml, got {args.out!r}")
        Path(args.out).write_text(aircraft_toml(a, imported.assumptions, imported.source))
        print(f"wrote {args.out}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Every failure ends in one line on stderr: bad input (a symfd error, a file that
    cannot be read or written) exits with 2, an interrupt (Ctrl-C) with 130, and an
    unexpected bug with 1 (``internal error (please report)``). Parse errors exit 2
    through :class:`Parser`.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    from symfd.aircraft.fileformat import no_python_models

    prefix = f"symfd {args.command}"
    try:
        with no_python_models(args.no_python_models):
            return args.func(args)
    except SymfdError as err:
        return _fail(f"{prefix}: error: {_one_line(err)}", 2)
    except BrokenPipeError:  # output piped into a reader that stopped (e.g. head)
        sys.stderr.close()
        return 0
    except OSError as err:
        return _fail(f"{prefix}: error: {_os_error_text(err)}", 2)
    except KeyboardInterrupt as err:
        return _fail(f"{prefix}: {_one_line(err) or 'interrupted'}", 130)
    except (RecursionError, MemoryError) as err:
        return _fail(f"{prefix}: error: input too large or too deeply nested "
                     f"({type(err).__name__})", 2)
    except Exception as err:  # a bug: still one line, never a traceback
        return _fail(f"{prefix}: internal error (please report): {type(err).__name__}: "
                     f"{_one_line(err)}", 1)


def _os_error_text(err: OSError) -> str:
    """``'PATH': reason`` of a file-system error, saying what was expected where it can."""
    reason = err.strerror or _one_line(err)
    if isinstance(err, (FileExistsError, NotADirectoryError)):
        reason += " (expected a folder, or a path where one can be created)"
    return f"{str(err.filename)!r}: {reason}" if err.filename else reason


def _fail(line: str, status: int) -> int:
    print(line, file=sys.stderr)
    return status


def _one_line(err: BaseException | str) -> str:
    """The text of ``err`` on one line (runs of whitespace and newlines become one space)."""
    return " ".join(str(err).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
