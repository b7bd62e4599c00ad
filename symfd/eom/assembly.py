"""One assembly routine for every aircraft model form (layer: ``eom``).

Layer: above ``frames``, ``attitude``, ``atmosphere`` and ``model``; below
``trim``, ``linearize``, ``codegen`` and ``ocp``. An Earth model (flat,
rotating, point mass, ...) is a file of physics: an :class:`EarthModel`
declares its own states, inputs before the aircraft's controls, and
parameters with defaults, and gives the air state and the dynamics from the
symbols by name. An attitude form (:mod:`symfd.eom.attitude_forms`) adds the
body rates and attitude states of a 6-DOF model. :func:`assemble` does what
every model form shares, once:

1. the variable sets: Earth states, body rates and attitude states (6-DOF),
   the extension's states; Earth inputs, then the controls; Earth
   parameters, then the extension's parameters;
2. one symbol per variable (the frame tree's own symbols where the Earth
   model or the attitude form names them, so that no parameter vector is
   spliced by position);
3. the air state (Earth model), the loads (:func:`~symfd.eom.loads.body_loads`);
4. the dynamics: the Earth model's state rates, Euler's law for the body
   rates and the attitude form's kinematics (6-DOF), the extension's rates;
5. the outputs: the Earth model's, then load factors, the attitude form's and
   the aerodynamic coefficients;
6. the numeric validity checks and the :class:`~symfd.model.Model`.

Two extension points let an aircraft add to every model form without an
Earth model knowing (:class:`~symfd.eom.extension.Extension`):

(a) extra states (actuators, engine lag): named variables with units, their
    derivatives as a function of the :class:`Signals` (extra states, inputs,
    air data, parameters), appended to the state vector; through
    :attr:`Extension.controls` they may replace what the loads see as a
    control (an actuator's position instead of its command);
(b) extra runtime parameters (e.g. a c.g. position [m]) with defaults,
    appended to the parameter vector, feeding the loads through
    :attr:`Extension.loads` (or the extra states' rates).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from symfd.atmosphere import Atmosphere, StandardAtmosphere1976
from symfd.eom import common
from symfd.eom.aircraft_extension import aircraft_extension
from symfd.eom.attitude_forms import AttitudeForm, EulerForm
from symfd.eom.extension import Extension, Signals
from symfd.eom.loads import AirState, BodyLoads, body_loads, load_factor_outputs
from symfd.eom.rigid_body import rotational_dynamics
from symfd.errors import ModelError
from symfd.frames import FrameTree, standard_frames
from symfd.model import Model, ModelForm, Variable, VariableSet


@dataclass
class Context:
    """The symbols an Earth model's physics reads, by name.

    Attributes
    ----------
    x, u, p : states, inputs and parameters by name
    atmosphere : the atmosphere model
    form : the attitude form (6-DOF models) or None
    omega : body rates relative to inertial space [rad/s] (zeros without a form)
    x_att : the attitude states (SX column; empty without a form)
    t_be : ``T_bE`` from the attitude states (None without a form)
    """

    x: dict[str, Any]
    u: dict[str, Any]
    p: dict[str, Any]
    atmosphere: Atmosphere
    form: AttitudeForm | None
    omega: Any
    x_att: Any
    t_be: Any = None

    def vector(self, *names: str) -> Any:
        """An SX column of states or parameters by name."""
        return ca.vertcat(*[self.x[n] if n in self.x else self.p[n] for n in names])

    @property
    def wind_ned(self) -> Any:
        """The constant wind [m/s], NED components."""
        return self.vector("wind_N", "wind_E", "wind_D")


@dataclass(frozen=True)
class Physics:
    """What an Earth model's dynamics give.

    Attributes
    ----------
    rates : time derivatives of the Earth model's own states, in their order
    outputs : the Earth model's outputs (name and expression)
    omega_be : body rate relative to the local Earth frame E (for the attitude form's
        kinematics; None without a form)
    """

    rates: Any
    outputs: Sequence[tuple[Variable, Any]]
    omega_be: Any = None


@dataclass(frozen=True)
class EarthModel(ABC):
    """An Earth model's physics (one file per model: flat, rotating, point mass).

    Attributes
    ----------
    name : the model's Earth kind ('flat', 'rotating', 'point_mass'), as in ``model.form.earth``
    states : the Earth model's own states (first in the state vector)
    inputs : inputs before the aircraft's controls
    tree : the frame tree whose symbols the physics uses (one per model: the attitude
        form's too)
    """

    name: str
    states: tuple[Variable, ...]
    inputs: tuple[Variable, ...] = ()
    tree: FrameTree = field(default_factory=standard_frames, repr=False, compare=False)

    @abstractmethod
    def parameters(self, aircraft: Any) -> tuple[tuple[Variable, float], ...]:
        """The model parameters with their defaults for ``aircraft`` [SI]."""

    def symbols(self) -> dict[str, Any]:
        """Symbols (from the frame tree) to use for some states or parameters, by name."""
        return {}

    def gravity_model(self) -> str | None:
        """The gravity model's name, recorded in ``model.form.gravity`` (None: not selectable)."""
        return None

    @abstractmethod
    def air_state(self, ctx: Context) -> AirState:
        """The air data at the c.m."""

    @abstractmethod
    def dynamics(self, ctx: Context, air: AirState, loads: BodyLoads) -> Physics:
        """The state rates and the outputs of the Earth model."""

    @abstractmethod
    def model_name(self, identifier: str, form: AttitudeForm | None) -> str:
        """The default model name for an aircraft identifier."""

    @abstractmethod
    def description(self, aircraft: Any, form: AttitudeForm | None,
                    atmosphere: Atmosphere) -> str:
        """One line on what the model is."""


def settings_of(aircraft: Any, settings: Mapping[str, float] | None) -> dict[str, float]:
    """The aircraft's configuration settings with ``settings`` applied (names checked)."""
    known = set(aircraft.setting_names)
    unknown = sorted(set(settings or {}) - known)
    if unknown:
        raise ModelError(f"unknown setting(s) {', '.join(unknown)} for aircraft "
                         f"{aircraft.name!r}: expected names among {', '.join(sorted(known))}")
    return {**aircraft.setting_defaults, **(settings or {})}


def assemble(aircraft: Any, earth: EarthModel, form: AttitudeForm | None = None,
             atmosphere: Atmosphere | None = None, settings: Mapping[str, float] | None = None,
             name: str | None = None, extension: Extension | None = None) -> Model:
    """The model of ``aircraft`` from an Earth model's and an attitude form's physics.

    Parameters
    ----------
    aircraft : symfd.aircraft.Aircraft
    earth : the Earth model
    form : the attitude form of a 6-DOF model; None for a point-mass model
    atmosphere : atmosphere model (default: US Standard Atmosphere 1976)
    settings : configuration settings of the aircraft (e.g. ``{"gear": 1}``)
    name : model name (default: the Earth model's name for the aircraft)
    extension : the aircraft's extra states and parameters (default: those the aircraft
        declares, :func:`symfd.eom.aircraft_extension.aircraft_extension`)

    Returns
    -------
    Model
    """
    atmosphere = atmosphere or StandardAtmosphere1976()
    if extension is None:
        extension = aircraft_extension(aircraft)
    extension = extension or Extension()
    settings = settings_of(aircraft, settings)
    name = name or earth.model_name(aircraft.identifier, form)
    rigid = (*common.RATE_STATES, *form.variables) if form is not None else ()
    own = {**earth.symbols(), **(_form_symbols(form) if form is not None else {})}
    states = VariableSet("state", (*earth.states, *rigid, *extension.states))
    inputs = VariableSet("input", (*earth.inputs, *common.control_inputs(aircraft)))
    pairs = (*earth.parameters(aircraft), *zip(extension.parameters, extension.defaults,
                                               strict=True))
    parameters = VariableSet("parameter", tuple(v for v, _ in pairs))
    x, xs = _symbols(states, own, exclude=extension.states)
    u, us = _symbols(inputs, {})
    p, ps = _symbols(parameters, own, exclude=extension.parameters)

    ctx = _context(xs, us, ps, atmosphere, form)
    air = earth.air_state(ctx)
    signals = Signals({v.name: xs[v.name] for v in extension.states}, us, ps, air)
    attitude = tuple(form.euler(ctx.x_att)) if form is not None else None
    loads = _loads(aircraft, air, ctx.omega, us, settings, extension, signals, attitude)
    physics = earth.dynamics(ctx, air, loads)

    xdot = ca.vertcat(physics.rates, *_rigid_body_rates(ctx, ps, loads, physics),
                      *_extension_rates(extension, signals))
    outputs, y = common.stack_outputs([
        *physics.outputs,
        *load_factor_outputs(loads.contact_force, ps["mass"]),
        *(form.extra_outputs(ctx.x_att) if form is not None else ()),
        *common.coefficient_outputs(loads.coefficients),
    ])
    air_fun = ca.Function(f"{name}_air_check", [x, u, p], [air.airspeed, air.altitude],
                          ["x", "u", "p"], ["airspeed", "h"])
    return Model(name=name, states=states, inputs=inputs, parameters=parameters,
                 outputs=outputs, x=x, u=u, p=p, xdot=xdot, y=y,
                 default_parameters=np.array([d for _, d in pairs], dtype=float),
                 description=earth.description(aircraft, form, atmosphere),
                 aircraft=aircraft,
                 form=ModelForm(earth=earth.name, attitude=form, atmosphere=atmosphere,
                                gravity=earth.gravity_model(), settings=settings),
                 checks=_checks(states, parameters, form, air_fun, atmosphere, aircraft))


def _form_symbols(form: AttitudeForm) -> dict[str, Any]:
    if not isinstance(form, EulerForm):
        return {}
    syms = form.state_symbols()
    return {v.name: syms[i] for i, v in enumerate(form.variables)}


def _symbols(variables: VariableSet, given: Mapping[str, Any],
             exclude: Sequence[Variable] = ()) -> tuple[Any, dict[str, Any]]:
    """One symbol per variable (``given`` ones where named, except for ``exclude``)."""
    skip = {v.name for v in exclude}
    by_name = {v.name: given[v.name] if v.name in given and v.name not in skip
               else ca.SX.sym(v.name) for v in variables}
    column = ca.vertcat(*by_name.values()) if by_name else ca.SX(0, 1)
    return column, by_name


def _context(xs: dict[str, Any], us: dict[str, Any], ps: dict[str, Any],
             atmosphere: Atmosphere, form: AttitudeForm | None) -> Context:
    if form is None:
        return Context(xs, us, ps, atmosphere, None, ca.SX.zeros(3), ca.SX(0, 1))
    omega = ca.vertcat(*[xs[v.name] for v in common.RATE_STATES])
    x_att = ca.vertcat(*[xs[v.name] for v in form.variables])
    return Context(xs, us, ps, atmosphere, form, omega, x_att, form.dcm(x_att))


def _loads(aircraft: Any, air: AirState, omega: Any, inputs: Mapping[str, Any],
           settings: dict[str, float], extension: Extension, signals: Signals,
           attitude: tuple[Any, Any, Any] | None) -> BodyLoads:
    controls = {n: inputs[n] for n in aircraft.control_names}
    if extension.controls is not None:
        replaced = dict(extension.controls(signals))
        unknown = sorted(set(replaced) - set(controls))
        if unknown:
            raise ModelError(f"extension: unknown control(s) {', '.join(unknown)}: expected "
                             f"names among {', '.join(controls)}")
        controls.update(replaced)
    loads = body_loads(aircraft, air, omega, controls, settings,
                       common.cg_of(signals.parameters, aircraft), signals.states, attitude)
    return extension.loads(loads, signals) if extension.loads is not None else loads


def _extension_rates(extension: Extension, signals: Signals) -> list[Any]:
    if extension.rates is None:
        return []
    rates = list(extension.rates(signals))
    if len(rates) != len(extension.states):
        raise ModelError(f"extension: expected {len(extension.states)} state rates "
                         f"({', '.join(v.name for v in extension.states)}), got {len(rates)}")
    return [ca.SX(r) for r in rates]


def _rigid_body_rates(ctx: Context, ps: dict[str, Any], loads: BodyLoads,
                      physics: Physics) -> list[Any]:
    """Euler's law for the body rates and the attitude kinematics (6-DOF models)."""
    if ctx.form is None:
        return []
    return [rotational_dynamics(common.inertia_of(ps), ctx.omega, loads.moment),
            ctx.form.rates(ctx.x_att, physics.omega_be)]


def _checks(states: VariableSet, parameters: VariableSet, form: AttitudeForm | None,
            air_fun: ca.Function, atmosphere: Atmosphere, aircraft: Any
            ) -> tuple[Callable[[np.ndarray, np.ndarray, np.ndarray], None], ...]:
    checks = [common.air_check(air_fun, atmosphere)]
    if form is not None:
        checks.insert(0, common.mass_check(parameters, aircraft.triangle_inequality))
    if isinstance(form, EulerForm):
        checks.append(common.euler_check(states.index("theta")))
    if aircraft.extra_states:
        checks.append(common.own_state_check(states, aircraft))
    return tuple(checks)
