"""Exact linearization: state-space models from symbolic Jacobians.

``linearize(model, point)`` evaluates the symbolic Jacobians of ``f`` and of
the output map at an operating point (usually a trim result):
``dx/dt = A dx + B du``, ``dy = C dx + D du`` (chapter 1 of the summary).
The same Jacobians are available as the named ``casadi.Function``
``<model>_linearization(x, u, p) -> (A, B, C, D)`` for gain scheduling.

Reduced and transformed models keep their names: :func:`subsystem`
(longitudinal [u, w, q, theta], lateral [v, p, r, phi], any subset),
:func:`eliminate` (ignorable states), :func:`change_states` (an exact change
of state variables such as [V, alpha, beta] for [u, v, w], or Euler angles
for a quaternion with the norm direction removed). :func:`coupling` reports
the size of the longitudinal-lateral coupling blocks instead of assuming them
zero. :func:`motion_map` gives the Jacobian of the body-axis motion variables
(airspeed, alpha, beta, body rates and small body rotations relative to the
local NED frame, height) with respect to any model's states, from the model's
own attitude kinematics; the linear model carries it (``lm.motion``) so that
eigenmotions are named the same in every model form.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import casadi as ca
import numpy as np

from symfd.aircraft import CONTROL_GROUPS
from symfd.compiled import BufferedFunction
from symfd.errors import ModelError
from symfd.model import Model
from symfd.modes import LATERAL_NAMES, LONGITUDINAL_NAMES, MotionMap

DEFAULT_OUTPUTS = ("airspeed", "alpha", "beta", "gamma", "n_x", "n_y", "n_z", "h")


@dataclass
class LinearModel:
    """``dx = A x + B u``, ``y = C x + D u`` about an operating point, with names.

    Attributes
    ----------
    A, B, C, D : the matrices (numpy)
    states, inputs, outputs : names of the (perturbation) variables
    units : name -> unit
    x0, u0, y0 : operating point values of the named states, inputs, outputs
    model_name : name of the model it was linearized from
    reference_speed : airspeed at the operating point [m/s] (1 without an airspeed
        output), the speed that scales the modes' dimensionless figures
    input_groups : control group ('longitudinal', 'lateral', 'other') -> input names,
        from the aircraft's control roles; None for a model without an aircraft
    neglected : state -> largest neglected coupling, recorded by :func:`eliminate`
        with ``neglect_coupling=True``
    motion : the map from the states to the body-axis motion variables
        (:func:`motion_map`), None for models without an attitude form
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: list[str]
    inputs: list[str]
    outputs: list[str]
    units: dict[str, str] = field(default_factory=dict)
    x0: dict[str, float] = field(default_factory=dict)
    u0: dict[str, float] = field(default_factory=dict)
    y0: dict[str, float] = field(default_factory=dict)
    model_name: str = "symfd"
    reference_speed: float | None = None
    input_groups: Mapping[str, list[str]] | None = None
    neglected: dict[str, float] = field(default_factory=dict)
    motion: MotionMap | None = None

    def __post_init__(self) -> None:
        n, m, k = len(self.states), len(self.inputs), len(self.outputs)
        for name, mat, shape in (("A", self.A, (n, n)), ("B", self.B, (n, m)),
                                 ("C", self.C, (k, n)), ("D", self.D, (k, m))):
            if np.shape(mat) != shape:
                raise ModelError(f"{name} has shape {np.shape(mat)}: expected {shape} for "
                                 f"{n} states, {m} inputs, {k} outputs")

    def to_statespace(self) -> Any:
        """A ``control.StateSpace`` with state, input and output names."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                          inputs=list(self.inputs), outputs=list(self.outputs),
                          name=self.model_name)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A."""
        return np.linalg.eigvals(self.A)


def linearization_function(model: Model, outputs: Sequence[str] | None = None) -> ca.Function:
    """``<model>_linearization(x, u, p) -> (A, B, C, D)``, exact symbolic Jacobians."""
    names = _output_names(model, outputs)
    idx = [model.outputs.index(n) for n in names]
    y = ca.vertcat(*[model.y[i] for i in idx]) if idx else ca.SX(0, 1)
    jac = [ca.jacobian(model.xdot, model.x), ca.jacobian(model.xdot, model.u),
           ca.jacobian(y, model.x), ca.jacobian(y, model.u)]
    return ca.Function(f"{model.name}_linearization", [model.x, model.u, model.p], jac,
                       ["x", "u", "p"], ["A", "B", "C", "D"])


def _output_names(model: Model, outputs: Sequence[str] | None) -> list[str]:
    if outputs is None:
        return [n for n in DEFAULT_OUTPUTS if n in model.outputs]
    for n in outputs:
        model.outputs.index(n)  # raises a ModelError naming the known outputs
    return list(outputs)


def linearize(model: Model, point: Any, u: Any = None, p: Any = None,
              outputs: Sequence[str] | None = None) -> LinearModel:
    """The linear model of ``model`` at ``point`` (a TrimResult, or a state vector with ``u``).

    ``outputs`` names the rows of C and D (default: airspeed, alpha, beta, gamma,
    load factors and h, those the model has). The point is validated like any
    numeric model call; the outputs, the four Jacobians and the motion map are then
    one call of a cached Function (:func:`_point_function`).
    """
    if hasattr(point, "x") and hasattr(point, "u"):
        x, u = point.x, point.u
        p = point.p if p is None else p
    else:
        x = point
        if u is None:
            raise ModelError("give the input vector u with a state vector")
    x, u, p = model.checked_point(x, u, p)
    names = _output_names(model, outputs)
    fun = _buffered(model, ("linear_point", tuple(names)),
                    lambda: _point_function(model, tuple(names)))
    values = [m.reshape(shape, order="F") for m, shape in zip(
        fun(x, u, p), _shapes(fun.fun), strict=True)]
    return _linear_model(model, names, x, u, values)


BATCH = 8
"""Points per call of the batched linearization (:func:`linearize_many`): the
point Function ``map``-ped over this many points, one compiled library per model."""


def linearize_many(model: Model, points: Sequence[Any],
                   outputs: Sequence[str] | None = None) -> list[LinearModel]:
    """The linear models of ``model`` at many trim results (a sweep's), as :func:`linearize`.

    The point Function of :func:`linearize` ``map``-ped over :data:`BATCH` points
    (``<model>_linear_points``, compiled C once hot, like :func:`linearize`'s) evaluates
    the outputs, Jacobians and motion maps of :data:`BATCH` points per call; the
    results are those of :func:`linearize` at each point.

    Parameters
    ----------
    model : the model
    points : trim results (anything with ``x``, ``u`` and ``p``)
    outputs : the rows of C and D (as in :func:`linearize`)
    """
    names = _output_names(model, outputs)
    checked = []
    for i, point in enumerate(points):
        if not (hasattr(point, "x") and hasattr(point, "u")):
            raise ModelError(f"point {i} is a {type(point).__name__}: expected a trim result "
                             "(with x, u and p)")
        checked.append(model.checked_point(point.x, point.u, getattr(point, "p", None)))
    if not checked:
        return []
    fun = _buffered(model, ("linear_points", tuple(names)),
                    lambda: _batch_function(model, tuple(names)))
    shapes = [(rows, cols // BATCH) for rows, cols in _shapes(fun.fun)]
    out = []
    for start in range(0, len(checked), BATCH):
        chunk = checked[start:start + BATCH]
        padded = chunk + [chunk[-1]] * (BATCH - len(chunk))  # the map's fixed width
        args = [np.concatenate([pt[k] for pt in padded]) for k in range(3)]
        results = fun(*args, points=BATCH)
        for i, (x, u, _) in enumerate(chunk):
            values = [r.reshape(BATCH, cols, rows)[i].T for r, (rows, cols)
                      in zip(results, shapes, strict=True)]
            out.append(_linear_model(model, names, x, u, values))
    return out


def _batch_function(model: Model, names: tuple[str, ...]) -> ca.Function:
    """``<model>_linear_points(x, u, p)``: :func:`_point_function` (dense) over
    :data:`BATCH` points, their vectors the columns of x, u and p and their results
    side by side."""
    inner = _dense(_point_function(model, names))
    mapped = inner.map(BATCH)
    args = [ca.MX.sym(name, inner.size1_in(i), BATCH) for i, name in enumerate(inner.name_in())]
    return ca.Function(f"{model.name}_linear_points", args, mapped.call(args),
                       inner.name_in(), inner.name_out())


def _linear_model(model: Model, names: list[str], x: np.ndarray, u: np.ndarray,
                  values: Sequence[np.ndarray]) -> LinearModel:
    """The :class:`LinearModel` of the point Function's results ``values`` at ``x``, ``u``."""
    y, *matrices = values
    a, b, c, d = matrices[:4]
    y_all = dict(zip(model.outputs.names, y.ravel().tolist(), strict=True))
    motion = None if len(matrices) == 4 else MotionMap(
        matrices[4], tuple(model.states.names), float(matrices[5][0, 0]))
    static = _static_data(model)
    return LinearModel(
        A=a, B=b, C=c, D=d, states=list(model.states.names), inputs=list(model.inputs.names),
        outputs=names, units=dict(static.units), motion=motion,
        x0=dict(zip(model.states.names, x.tolist(), strict=True)),
        u0=dict(zip(model.inputs.names, u.tolist(), strict=True)),
        y0=y_all, model_name=model.name, reference_speed=float(y_all.get("airspeed", 1.0)),
        input_groups=None if static.groups is None else {
            g: list(v) for g, v in static.groups.items()})


@dataclass(frozen=True)
class _StaticData:
    """What :func:`linearize` copies into every linear model of one model: units by name,
    control groups (None without an aircraft)."""

    units: dict[str, str]
    groups: dict[str, tuple[str, ...]] | None


def _static_data(model: Model) -> _StaticData:
    def build() -> _StaticData:
        groups = _input_groups(model)
        return _StaticData(
            {v.name: v.unit for v in (*model.states, *model.inputs, *model.outputs)},
            None if groups is None else {g: tuple(v) for g, v in groups.items()})

    return model.cached(("linearization", "static"), build)


def _point_function(model: Model, names: tuple[str, ...]) -> ca.Function:
    """``<model>_linear_point(x, u, p) -> (y, A, B, C, D[, M, airspeed])``: every output,
    the Jacobians of :func:`linearization_function` for ``names`` and, for a model with
    an attitude form, the motion map of :func:`motion_map`, in one Function."""
    args = [model.x, model.u, model.p]
    outs = [model.y, *_cached_function(model, names).call(args)]
    motion = _motion_function(model)
    if motion is not None:
        outs += motion.call(args)
    out_names = ["y", "A", "B", "C", "D"] + ([] if motion is None else ["M", "airspeed"])
    return ca.Function(f"{model.name}_linear_point", args, outs, ["x", "u", "p"], out_names)


def _input_groups(model: Model) -> dict[str, list[str]] | None:
    """Group -> control names of the model's aircraft, None without an aircraft."""
    aircraft = model.aircraft
    if aircraft is None:
        return None
    roles = aircraft.roles
    return {g: list(getattr(roles, g)) for g in CONTROL_GROUPS}


def _buffered(model: Model, key: tuple[Any, ...], build: Any) -> BufferedFunction:
    """The cached Function of ``key`` for numeric calls through buffers; compiled C (cached
    on disk per model hash) once it is hot, see :class:`symfd.compiled.BufferedFunction`."""
    return model.cached(("buffered", *key), lambda: BufferedFunction(
        _dense(build()), model.cached(("linearization", "hash"), model.hash)))


def _dense(fun: ca.Function) -> ca.Function:
    """``fun`` (an SX Function) with dense outputs, for reshaping its buffers."""
    args = fun.sx_in()
    outs = fun.call(args)
    return ca.Function(f"{fun.name()}_dense", args, [ca.densify(o) for o in outs],
                       fun.name_in(), fun.name_out())


def _shapes(fun: ca.Function) -> list[tuple[int, int]]:
    return [fun.size_out(i) for i in range(fun.n_out())]


def _cached_function(model: Model, names: tuple[str, ...]) -> ca.Function:
    return model.cached(("linearization", names),
                        lambda: linearization_function(model, list(names)))


AIR_DATA = ("airspeed", "alpha", "beta", "h")


def motion_map(model: Model, x: Any, u: Any, p: Any = None) -> MotionMap | None:
    """The Jacobian of the body-axis motion variables with respect to the model's states.

    Rows (:data:`symfd.modes.MOTION_VARIABLES`): airspeed, alpha, beta and h from
    the model's outputs; the angular velocity of the body relative to the local
    NED frame, ``Omega = vee(-dT/dt T^-1)`` with ``T = T_bE`` of the model's
    attitude form and ``dT/dt`` from the model's own state derivative; the small
    body-axis rotation ``dtheta = -vee(dT T^-1)`` (``T + dT = (I - [dtheta x]) T``).
    ``vee`` reads the skew-symmetric part only, and ``T^-1`` (not ``T^T``) keeps
    ``Omega`` exact off the rotation group, so perturbations that leave it (a
    quaternion's norm, a DCM's orthogonality) move no motion variable. None for a
    model without an attitude form or air-data outputs (e.g. the point-mass model).
    """
    if _motion_function(model) is None:
        return None
    fun = _buffered(model, ("linearization", "motion_map"), lambda: _motion_function(model))
    p = model.default_parameters if p is None else p
    matrix, speed = fun(*(np.ravel(v) for v in (x, u, p)))
    return MotionMap(matrix.reshape(_shapes(fun.fun)[0], order="F"),
                     tuple(model.states.names), float(speed[0]))


def _motion_function(model: Model) -> ca.Function | None:
    return model.cached(("linearization", "motion_map"),
                        lambda: _build_motion_function(model))


def _build_motion_function(model: Model) -> ca.Function | None:
    form = model.form.attitude
    if form is None or not hasattr(form, "dcm") or any(n not in model.outputs for n in AIR_DATA):
        return None
    xs = ca.vertcat(*[model.x[model.states.index(v.name)] for v in form.variables])
    t = form.dcm(xs)
    t_dot = ca.reshape(ca.jtimes(ca.vec(t), model.x, model.xdot), 3, 3)
    dx = ca.SX.sym("dx", model.nx)
    dt = ca.reshape(ca.jtimes(ca.vec(t), model.x, dx), 3, 3)
    air = {n: model.y[model.outputs.index(n)] for n in AIR_DATA}
    t_inv = ca.inv(t)
    rates = ca.jacobian(_vee(-t_dot @ t_inv), model.x)
    rotation = ca.jacobian(-_vee(dt @ t_inv), dx)
    matrix = ca.vertcat(ca.jacobian(ca.vertcat(air["airspeed"], air["alpha"], air["beta"]),
                                    model.x),
                        rates, rotation, ca.jacobian(air["h"], model.x))
    return ca.Function(f"{model.name}_motion_map", [model.x, model.u, model.p],
                       [matrix, air["airspeed"]], ["x", "u", "p"], ["M", "airspeed"])


def _vee(m: Any) -> Any:
    """The axial vector of the skew-symmetric part of a 3x3 matrix."""
    return 0.5 * ca.vertcat(m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1])


def subsystem(lm: LinearModel, states: Sequence[str], inputs: Sequence[str] | None = None,
              outputs: Sequence[str] | None = None) -> LinearModel:
    """The rows and columns of the named states (and inputs, outputs) only."""
    si = [_index(lm.states, n, "state") for n in states]
    ii = [_index(lm.inputs, n, "input") for n in (inputs if inputs is not None else lm.inputs)]
    oi = [_index(lm.outputs, n, "output") for n in (outputs if outputs is not None
                                                   else lm.outputs)]
    names = [lm.states[i] for i in si]
    return replace(lm, A=lm.A[np.ix_(si, si)], B=lm.B[np.ix_(si, ii)], C=lm.C[np.ix_(oi, si)],
                   D=lm.D[np.ix_(oi, ii)], states=names,
                   inputs=[lm.inputs[i] for i in ii], outputs=[lm.outputs[i] for i in oi],
                   motion=lm.motion.columns(names) if lm.motion is not None else None)


def _index(names: Sequence[str], name: str, kind: str) -> int:
    try:
        return list(names).index(name)
    except ValueError:
        raise ModelError(f"unknown {kind} {name!r}: expected one of {', '.join(names)}") from None


def input_group(lm: LinearModel, group: str) -> list[str]:
    """The inputs of ``lm`` in the control group ``group`` ('longitudinal', 'lateral', 'other').

    The groups are the aircraft's (:class:`symfd.aircraft.ControlRoles`), recorded
    by :func:`linearize` in ``lm.input_groups``.

    Raises
    ------
    ModelError
        ``lm`` has no recorded groups (not linearized from an aircraft model), or
        an unknown group.
    """
    groups = lm.input_groups
    if groups is None:
        raise ModelError(f"linear model {lm.model_name!r} has no control groups "
                         "(input_groups, recorded by linearize from an aircraft "
                         "model): expected inputs given by name")
    if group not in groups:
        raise ModelError(f"unknown control group {group!r}: expected one of "
                         f"{', '.join(groups)}")
    return [n for n in lm.inputs if n in groups[group]]


def longitudinal(lm: LinearModel, with_height: bool = False,
                 inputs: Sequence[str] | None = None) -> LinearModel:
    """The longitudinal subsystem: [u, w, q, theta] (or [V, alpha, q, theta]), optionally h."""
    speed = [s for s in ("u", "airspeed", "V") if s in lm.states][:1]
    aoa = [s for s in ("w", "alpha") if s in lm.states][:1]
    states = [*speed, *aoa, "q", "theta"]
    if with_height:
        states.append("h" if "h" in lm.states else "z")
    if inputs is None:
        inputs = input_group(lm, "longitudinal")
    return subsystem(lm, states, inputs, [o for o in lm.outputs if o in LONGITUDINAL_NAMES + (
        "gamma", "n_x", "n_z")])


def lateral(lm: LinearModel, with_heading: bool = False,
            inputs: Sequence[str] | None = None) -> LinearModel:
    """The lateral-directional subsystem: [v, p, r, phi] (or [beta, ...]), optionally psi."""
    side = [s for s in ("v", "beta") if s in lm.states][:1]
    states = [*side, "p", "r", "phi"] + (["psi"] if with_heading else [])
    if inputs is None:
        inputs = input_group(lm, "lateral")
    return subsystem(lm, states, inputs, [o for o in lm.outputs if o in LATERAL_NAMES + ("n_y",)])


def eliminate(lm: LinearModel, names: Sequence[str], tol: float = 1e-9,
              neglect_coupling: bool = False) -> LinearModel:
    """Remove ignorable states: no other state's derivative depends on them.

    Raises :class:`ModelError` for a state that is not ignorable (e.g. h when
    the density gradient makes the dynamics depend on it), naming the largest
    dependence, unless ``neglect_coupling`` is set: then the state is dropped
    anyway and the neglected dependence is recorded in ``neglected``
    (an approximation the caller chose, e.g. dropping h to get the classical
    4th-order longitudinal model).
    """
    drop = [_index(lm.states, n, "state") for n in names]
    keep = [i for i in range(len(lm.states)) if i not in drop]
    scale = max(1.0, float(np.max(np.abs(lm.A))))
    neglected = {}
    for j in drop:
        col = np.abs(lm.A[keep, j])
        if neglect_coupling:
            neglected[lm.states[j]] = float(col.max()) if col.size else 0.0
            continue
        col = np.abs(lm.A[keep, j])
        if col.size and col.max() > tol * scale:
            k = keep[int(np.argmax(col))]
            raise ModelError(f"state {lm.states[j]!r} is not ignorable: d({lm.states[k]}_dot)/"
                             f"d({lm.states[j]}) = {lm.A[k, j]:.3e} (neglect_coupling=True "
                             "drops it anyway)")
    reduced = subsystem(lm, [lm.states[i] for i in keep])
    if neglected:
        reduced.neglected = {**reduced.neglected, **neglected}
    return reduced


def coupling(lm: LinearModel) -> dict[str, float]:
    """Largest |entry| of the longitudinal-lateral coupling blocks of A and B.

    ``A_lon_lat`` holds d(longitudinal rates)/d(lateral states) and so on;
    exactly zero for a symmetric aircraft in symmetric flight.
    """
    lon = [i for i, s in enumerate(lm.states) if s in LONGITUDINAL_NAMES]
    lat = [i for i, s in enumerate(lm.states) if s in LATERAL_NAMES]
    lon_in = [lm.inputs.index(n) for n in input_group(lm, "longitudinal")]
    lat_in = [lm.inputs.index(n) for n in input_group(lm, "lateral")]

    def block(m: np.ndarray, rows: list[int], cols: list[int]) -> float:
        return float(np.max(np.abs(m[np.ix_(rows, cols)]))) if rows and cols else 0.0

    return {"A_lon_lat": block(lm.A, lon, lat), "A_lat_lon": block(lm.A, lat, lon),
            "B_lon_lat": block(lm.B, lon, lat_in), "B_lat_lon": block(lm.B, lat, lon_in)}


def change_states(lm: LinearModel, model: Model, point: Any,
                  replacements: Sequence[tuple[Sequence[str], Sequence[str]]]) -> LinearModel:
    """An exact change of state variables at the operating point.

    ``replacements`` is a list of ``(new, old)``: new variables (model outputs
    or states, e.g. ``("airspeed", "alpha", "beta")``) replacing old states
    (e.g. ``("u", "v", "w")``). With ``z = T x`` (T the Jacobian of the new
    variables, identity on the untouched states) and a right inverse ``R``
    (``T R = I``): ``A' = (T A + dT/dt) R``, ``B' = T B``, ``C' = C R``, where
    ``dT/dt`` (the derivative of T along the motion) vanishes at an equilibrium and not
    where the old states move, such as a quaternion in a steady turn. When fewer new
    variables replace more states (Euler angles for a quaternion or a DCM),
    ``R`` is the minimum-norm right inverse within the directions that keep the
    attitude a rotation (``dT T^-1`` skew-symmetric, ``T = T_bE`` of the model's
    attitude form): the quaternion's norm direction and the DCM's six
    orthogonality directions, with their spurious zero eigenvalues, drop out and
    the remaining roots are those of the constrained motion. The motion map
    follows: ``M' = M R``.
    """
    x, u, p = point.x, point.u, point.p
    first_old: dict[str, tuple[list[str], np.ndarray, np.ndarray]] = {}
    replaced: set[str] = set()
    for new, old in replacements:
        new, old = list(new), list(old)
        for n in (*new, *old):
            if n not in model.outputs and n not in model.states:
                raise ModelError(f"unknown variable {n!r}: expected model outputs or states")
        missing = [o for o in old if o not in lm.states]
        if missing:
            raise ModelError(f"cannot replace {', '.join(missing)}: not states of the linear "
                             f"model ({', '.join(lm.states)})")
        jac, rate = _output_jacobian(model, new, x, u, p)
        cols = [model.states.index(s) for s in lm.states]
        first_old[old[0]] = (new, jac[:, cols], rate[:, cols])
        replaced.update(old)
    rows: list[Any] = []
    rate_rows: list[Any] = []
    names: list[str] = []
    for i, s in enumerate(lm.states):
        if s in first_old:
            new, jac, rate = first_old[s]
            rows.extend(jac)
            rate_rows.extend(rate)
            names.extend(new)
        elif s not in replaced:
            e = np.zeros(len(lm.states))
            e[i] = 1.0
            rows.append(e)
            rate_rows.append(np.zeros(len(lm.states)))
            names.append(s)
    t = np.array(rows)
    if t.shape[0] < t.shape[1]:  # min-norm within the directions that keep T_bE a rotation
        directions = _rotation_directions(model, x, lm.states)
        r = directions @ _right_inverse(t @ directions)
    else:
        r = _right_inverse(t)
    x0 = {n: lm.y0.get(n, lm.x0.get(n, 0.0)) for n in names}
    motion = lm.motion.through(r, names) if lm.motion is not None else None
    return replace(lm, A=(t @ lm.A + np.array(rate_rows)) @ r, B=t @ lm.B, C=lm.C @ r,
                   states=names, x0=x0, motion=motion)


def _output_jacobian(model: Model, names: Sequence[str], x: Any, u: Any, p: Any
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``T = dz/dx`` of the variables ``z`` named, and its rate ``dT/dt = (dT/dx) xdot``
    along the model's motion (computed as ``d(T xdot)/dx - T dxdot/dx``)."""
    exprs = ca.vertcat(*[model.y[model.outputs.index(n)] if n in model.outputs
                         else model.x[model.states.index(n)] for n in names])
    jac = ca.jacobian(exprs, model.x)
    rate = (ca.jacobian(ca.jtimes(exprs, model.x, model.xdot), model.x)
            - jac @ ca.jacobian(model.xdot, model.x))
    fun = ca.Function(f"{model.name}_change_of_states", [model.x, model.u, model.p],
                      [jac, rate], ["x", "u", "p"], ["T", "T_dot"])
    t, t_dot = fun(x, u, p)
    return np.array(t.full()), np.array(t_dot.full())


def _rotation_directions(model: Model, x: Any, states: Sequence[str]) -> np.ndarray:
    """Orthonormal basis of the directions of ``states`` that keep ``T_bE`` a rotation.

    The constraint rows are dimensionless per unit of the (dimensionless, order-one)
    attitude states; singular values below 1e-9 are round-off (a normalising
    quaternion formula, whose norm direction leaves ``T`` unchanged).
    """
    fun = model.cached(("linearization", "attitude_constraints"),
                       lambda: _build_constraint_function(model))
    if fun is None:
        return np.eye(len(states))
    c = np.array(fun(x).full())[:, [model.states.index(s) for s in states]]
    _, sv, vt = np.linalg.svd(c)
    rank = int(np.sum(sv > 1e-9))
    return vt[rank:].T if rank else np.eye(len(states))


def _build_constraint_function(model: Model) -> ca.Function | None:
    """``C dx``: the symmetric part of ``dT T^-1`` (zero for a small rotation)."""
    form = model.form.attitude
    if form is None or not hasattr(form, "dcm"):
        return None
    t = form.dcm(ca.vertcat(*[model.x[model.states.index(v.name)] for v in form.variables]))
    dx = ca.SX.sym("dx", model.nx)
    s = ca.reshape(ca.jtimes(ca.vec(t), model.x, dx), 3, 3) @ ca.inv(t)
    sym = ca.vertcat(*[s[i, j] + s[j, i] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2),
                                                      (1, 2))])
    return ca.Function(f"{model.name}_attitude_constraints", [model.x],
                       [ca.jacobian(sym, dx)], ["x"], ["C"])


def _right_inverse(t: np.ndarray) -> np.ndarray:
    """``R`` with ``T R = I`` in the row space of ``T`` (minimum-norm right inverse)."""
    if t.shape[0] > t.shape[1]:
        raise ModelError(f"more new variables ({t.shape[0]}) than states ({t.shape[1]})")
    gram = t @ t.T
    if np.linalg.cond(gram) > 1e12:
        raise ModelError("the change of state variables is singular at this point")
    return t.T @ np.linalg.inv(gram)


from symfd.callable_modules import make_callable  # noqa: E402

make_callable(__name__, "linearize")
