"""Linear models handed on: files for MATLAB, numpy and JSON, transfer functions, approximations.

:func:`linear_model_dict` is the whole linear model as plain data: A, B, C, D;
the name, unit, frame and description of every state, input and output (read
from the model's :class:`symfd.model.Variable` objects); the operating point;
the eigenvalues, eigenvectors and the mode of each eigenvalue.
:func:`save_linear_model` writes it as ``json``, ``mat`` (MATLAB, through
``scipy.io.savemat``: ``ss(A, B, C, D, 'StateName', StateName, ...)`` loads
it with names) or ``npz`` (numpy, no pickled objects).

:func:`transfer_function` gives one output/input pair through python-control
(``control.ss2tf`` on the states that lie on a path from the input to the
output, the others cannot appear in it; pole-zero pairs closer than
:data:`CANCEL_TOL` cancelled), with its poles, zeros and static gain;
:func:`default_pairs` picks pitch rate / pitch effector, bank / roll effector
and sideslip / yaw effector from the aircraft's control roles.
:func:`short_period_approximation` and :func:`dutch_roll_approximation` are the
classical two-state models: the [angle of attack (or w), q] and [sideslip (or
v), r] blocks of A and B, speed and attitude (and roll) held constant.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import BadCoefficients

from symfd.errors import LinearExportError, ModelError
from symfd.linearize import LinearModel, input_group, subsystem

__all__ = [
    "FORMATS",
    "LinearExportError",
    "TransferFunction",
    "default_pairs",
    "dutch_roll_approximation",
    "linear_model_dict",
    "save_linear_model",
    "short_period_approximation",
    "transfer_function",
]

FORMATS: tuple[str, ...] = ("json", "mat", "npz")
"""File formats of :func:`save_linear_model`."""

CANCEL_TOL = 1e-6
"""Pole-zero pairs of a transfer function closer than this [1/s] are cancelled: the
round-off of exact cancellations, such as the quaternion's norm root at zero."""



# ------------------------------------------------------------------ variables

def _variable_table(model: Any) -> dict[str, Any]:
    """name -> Variable of every state, input and output of ``model`` (None: none)."""
    if model is None:
        return {}
    return {v.name: v for v in (*model.states, *model.inputs, *model.outputs)}


def _describe(names: Sequence[str], lm: LinearModel, variables: dict[str, Any]
              ) -> list[dict[str, str]]:
    out = []
    for n in names:
        v = variables.get(n)
        out.append({"name": n, "unit": lm.units.get(n, v.unit if v else ""),
                    "frame": v.frame if v else "", "description": v.description if v else ""})
    return out


def _mode_names(lm: LinearModel, eigenvalues: np.ndarray) -> list[str]:
    """The mode (symfd.modes name) of each eigenvalue, nearest root of the classified modes."""
    from symfd.modes import modes_of

    roots = [(lam, m.name) for m in modes_of(lm) for lam in m.eigenvalues]
    names = []
    for lam in eigenvalues:
        names.append(min(roots, key=lambda r: abs(r[0] - lam))[1] if roots else "")
    return names


def _eigen(lm: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    lam, vec = np.linalg.eig(lm.A)
    order = np.lexsort((-lam.imag, -lam.real))  # fastest decay last; pairs upper first
    return lam[order], vec[:, order]


def linear_model_dict(lm: LinearModel, model: Any = None) -> dict[str, Any]:
    """The linear model as plain data (JSON-ready).

    Parameters
    ----------
    lm : the linear model
    model : the model it was linearized from (frames and descriptions of the
        variables); None leaves them empty

    Returns
    -------
    dict
        ``model``, ``states``/``inputs``/``outputs`` (lists of ``{name, unit,
        frame, description}``), ``A``, ``B``, ``C``, ``D`` (row lists),
        ``operating_point`` (``states``, ``inputs``, ``outputs``: name -> SI
        value), ``eigenvalues`` (``[re, im]``), ``eigenvectors`` (one per
        eigenvalue, ``{"re": [...], "im": [...]}`` over the states, unit
        2-norm) and ``modes`` (the mode of each eigenvalue).
    """
    variables = _variable_table(model)
    lam, vec = _eigen(lm)
    return {
        "model": lm.model_name,
        "states": _describe(lm.states, lm, variables),
        "inputs": _describe(lm.inputs, lm, variables),
        "outputs": _describe(lm.outputs, lm, variables),
        "A": lm.A.tolist(), "B": lm.B.tolist(), "C": lm.C.tolist(), "D": lm.D.tolist(),
        "operating_point": {"states": {n: lm.x0.get(n) for n in lm.states},
                            "inputs": {n: lm.u0.get(n) for n in lm.inputs},
                            "outputs": {n: lm.y0.get(n) for n in lm.outputs}},
        "eigenvalues": [[float(v.real), float(v.imag)] for v in lam],
        "eigenvectors": [{"re": vec[:, k].real.tolist(), "im": vec[:, k].imag.tolist()}
                         for k in range(vec.shape[1])],
        "modes": _mode_names(lm, lam),
    }


# ---------------------------------------------------------------------- files

def _format_of(path: Path, fmt: str | None) -> str:
    chosen = fmt if fmt is not None else path.suffix.lstrip(".").lower()
    if chosen not in FORMATS:
        what = f"format {fmt!r}" if fmt is not None else f"file extension {path.suffix!r}"
        raise LinearExportError(f"unknown {what} for a linear model: expected one of "
                                f"{', '.join(FORMATS)}")
    return chosen


def _cell(items: Sequence[str]) -> np.ndarray:
    """A column cell array of strings for MATLAB (an object array)."""
    out = np.empty((len(items), 1), dtype=object)
    for i, s in enumerate(items):
        out[i, 0] = s
    return out


def _arrays(data: dict[str, Any]) -> dict[str, Any]:
    """The matrices (arrays), names, units and frames (lists of strings), operating point
    and eigen data."""
    out: dict[str, Any] = {k: np.array(data[k], dtype=float).reshape(
        len(data["states" if k in "AB" else "outputs"]),
        len(data["states" if k in "AC" else "inputs"])) for k in "ABCD"}
    for kind, key in (("states", "State"), ("inputs", "Input"), ("outputs", "Output")):
        rows = data[kind]
        out[f"{key}Name"] = [r["name"] for r in rows]
        out[f"{key}Unit"] = [r["unit"] for r in rows]
        out[f"{key}Frame"] = [r["frame"] for r in rows]
        point = data["operating_point"][kind]
        out[{"states": "x0", "inputs": "u0", "outputs": "y0"}[kind]] = np.array(
            [np.nan if point[r["name"]] is None else point[r["name"]] for r in rows], dtype=float)
    out["eigenvalues"] = np.array([complex(re, im) for re, im in data["eigenvalues"]])
    out["eigenvectors"] = np.array([np.array(v["re"]) + 1j * np.array(v["im"])
                                    for v in data["eigenvectors"]]).T.reshape(
        len(data["states"]), len(data["eigenvalues"]))
    out["modes"] = list(data["modes"])
    return out


def save_linear_model(lm: LinearModel, path: str | Path, fmt: str | None = None,
                      model: Any = None) -> Path:
    """Write the linear model to ``path`` as JSON, a MATLAB MAT-file or a numpy npz.

    Parameters
    ----------
    lm : the linear model
    path : the file
    fmt : ``"json"``, ``"mat"`` or ``"npz"``; default: from the extension
    model : the model ``lm`` comes from (frames and descriptions)

    Notes
    -----
    The MAT-file holds ``A``, ``B``, ``C``, ``D``, the cell arrays ``StateName``,
    ``StateUnit``, ``StateFrame``, ``InputName``, ... ``OutputFrame`` and
    ``modes``, the vectors ``x0``, ``u0``, ``y0``, the complex ``eigenvalues``
    and ``eigenvectors`` (one column per eigenvalue). In MATLAB::

        s = load('bizjet.mat');
        sys = ss(s.A, s.B, s.C, s.D, 'StateName', s.StateName, ...
                 'InputName', s.InputName, 'OutputName', s.OutputName, ...
                 'StateUnit', s.StateUnit, 'InputUnit', s.InputUnit, ...
                 'OutputUnit', s.OutputUnit);

    The npz file holds the same names as string arrays (``np.load`` without
    ``allow_pickle``).

    Raises
    ------
    LinearExportError
        An unknown format or extension.
    """
    target = Path(path)
    chosen = _format_of(target, fmt)
    data = linear_model_dict(lm, model)
    target.parent.mkdir(parents=True, exist_ok=True)
    if chosen == "json":
        target.write_text(json.dumps(data, indent=2))
        return target
    arrays = _arrays(data)
    if chosen == "mat":
        from scipy.io import savemat

        for key in [k for k, v in arrays.items() if isinstance(v, list)]:
            arrays[key] = _cell(arrays[key])
        savemat(target, arrays, oned_as="column")
        return target
    for key in [k for k, v in arrays.items() if isinstance(v, list)]:
        arrays[key] = np.array(arrays[key], dtype=str)
    with target.open("wb") as fh:
        np.savez(fh, **arrays)
    return target


# ---------------------------------------------------------- transfer functions

@dataclass(frozen=True)
class TransferFunction:
    """One output/input transfer function of a linear model.

    Attributes
    ----------
    output, input : names; ``unit`` is ``output unit / input unit``
    tf : the ``control.TransferFunction``
    poles, zeros : its roots [1/s]
    gain : static gain ``-C A^-1 B + D`` of the pair (inf when A is singular in it)
    """

    output: str
    input: str
    unit: str
    tf: Any
    poles: np.ndarray
    zeros: np.ndarray
    gain: float

    @property
    def label(self) -> str:
        """``output/input``."""
        return f"{self.output}/{self.input}"

    def to_dict(self) -> dict[str, Any]:
        """Plain data: numerator and denominator coefficients (highest power first), roots."""
        num, den = (np.ravel(c[0][0]).tolist() for c in (self.tf.num, self.tf.den))
        return {"output": self.output, "input": self.input, "unit": self.unit,
                "numerator": num, "denominator": den,
                "poles": [[float(p.real), float(p.imag)] for p in self.poles],
                "zeros": [[float(z.real), float(z.imag)] for z in self.zeros],
                "gain": self.gain if math.isfinite(self.gain) else None}


def _output_row(lm: LinearModel, name: str) -> tuple[np.ndarray, np.ndarray]:
    """The rows of C and D that give ``name`` (a state or an output of ``lm``)."""
    if name in lm.states:
        c = np.zeros(len(lm.states))
        c[lm.states.index(name)] = 1.0
        return c, np.zeros(len(lm.inputs))
    if name in lm.outputs:
        i = lm.outputs.index(name)
        return lm.C[i], lm.D[i]
    raise ModelError(f"unknown output {name!r}: expected a state ({', '.join(lm.states)}) or "
                     f"an output ({', '.join(lm.outputs)}) of the linear model")


def _structural_states(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> list[int]:
    """The states on a path from the input to the output through the nonzero entries of A.

    The others are exactly uncontrollable or unobservable for this pair (the
    ignorable positions and heading, the other axis of a symmetric flight), so
    leaving them out changes no pole or zero of the transfer function but
    keeps ``ss2tf`` well conditioned.
    """
    scale = max(1.0, float(np.max(np.abs(a))))
    nz = np.abs(a) > 1e-13 * scale  # nz[i, j]: state j drives the derivative of state i
    reach = _closure(nz, np.abs(b).ravel() > 0)  # reachable from the input
    seen = _closure(nz.T, np.abs(c).ravel() > 0)  # seen by the output
    return [i for i in range(a.shape[0]) if reach[i] and seen[i]]


def _closure(graph: np.ndarray, start: np.ndarray) -> np.ndarray:
    marked = start.copy()
    while True:
        grown = marked | graph[:, marked].any(axis=1)
        if (grown == marked).all():
            return marked
        marked = grown


def transfer_function(lm: LinearModel, output: str, input: str) -> TransferFunction:
    """The transfer function ``output(s) / input(s)`` through python-control (``ss2tf``).

    Parameters
    ----------
    lm : the linear model
    output : a state or an output of ``lm``
    input : an input of ``lm``
    """
    import control

    if input not in lm.inputs:
        raise ModelError(f"unknown input {input!r}: expected one of {', '.join(lm.inputs)}")
    c, d = _output_row(lm, output)
    j = lm.inputs.index(input)
    keep = _structural_states(lm.A, lm.B[:, j], c)
    a, b, c = lm.A[np.ix_(keep, keep)], lm.B[keep][:, [j]], c[keep]
    unit = f"({lm.units.get(output, '')})/({lm.units.get(input, '')})"
    if not keep:
        tf = control.tf([float(d[j])], [1.0])
    else:
        with warnings.catch_warnings():  # scipy warns of the round-off leading terms trimmed here
            warnings.simplefilter("ignore", BadCoefficients)
            tf = control.ss2tf(control.ss(a, b, c.reshape(1, -1), [[float(d[j])]]))
        tf = control.tf(_trimmed(np.ravel(tf.num[0][0])), np.ravel(tf.den[0][0]))
        tf = control.minreal(tf, tol=CANCEL_TOL, verbose=False)
    return TransferFunction(output, input, unit, tf, np.asarray(tf.poles()),
                            np.asarray(tf.zeros()), _static_gain(a, b, c, float(d[j])))


def _trimmed(num: np.ndarray, rel: float = 1e-10) -> np.ndarray:
    """The numerator without leading coefficients at round-off level (ss2tf's cancellations)."""
    big = float(np.max(np.abs(num))) if num.size else 0.0
    keep = np.flatnonzero(np.abs(num) > rel * big)
    return num[keep[0]:] if keep.size else np.zeros(1)


def _static_gain(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> float:
    if a.size == 0:
        return d
    if np.linalg.cond(a) > 1e14:
        return math.inf
    return float(-(c @ np.linalg.solve(a, b))[0] + d)


def default_pairs(lm: LinearModel, aircraft: Any) -> list[tuple[str, str]]:
    """(output, input) pairs from the control roles: q / pitch, phi / roll, beta / yaw effector.

    The first effector of each role that is an input of ``lm``; pairs whose
    output ``lm`` lacks are left out.
    """
    roles = aircraft.roles
    pairs = []
    for output, effectors in (("q", roles.pitch), ("phi", roles.roll), ("beta", roles.yaw)):
        present = [e for e in effectors if e in lm.inputs]
        if present and (output in lm.states or output in lm.outputs):
            pairs.append((output, present[0]))
    return pairs


# -------------------------------------------------------------- approximations

def _first(lm: LinearModel, names: Sequence[str], what: str) -> str:
    for n in names:
        if n in lm.states:
            return n
    raise ModelError(f"the {what} approximation needs one of the states {', '.join(names)}: "
                     f"the linear model has {', '.join(lm.states)}")


def _approximation(lm: LinearModel, first: Sequence[str], second: str, group: str,
                   inputs: Sequence[str] | None, what: str) -> LinearModel:
    """The two-state block ``[first state present, second]`` of ``lm`` with the inputs
    given or those of the control ``group``."""
    states = [_first(lm, first, what), _first(lm, (second,), what)]
    chosen = list(inputs) if inputs is not None else input_group(lm, group)
    return replace(subsystem(lm, states, chosen),
                   model_name=f"{lm.model_name} ({what} approximation)")


def short_period_approximation(lm: LinearModel, inputs: Sequence[str] | None = None
                               ) -> LinearModel:
    """The classical short-period model: states [alpha (or w), q], speed and theta held."""
    return _approximation(lm, ("alpha", "w"), "q", "longitudinal", inputs, "short-period")


def dutch_roll_approximation(lm: LinearModel, inputs: Sequence[str] | None = None
                             ) -> LinearModel:
    """The classical Dutch-roll model: states [beta (or v), r], roll rate and bank held."""
    return _approximation(lm, ("beta", "v"), "r", "lateral", inputs, "Dutch-roll")
