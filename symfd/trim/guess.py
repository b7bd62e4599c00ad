"""A cheap physical estimate of the trim point, used as the solver's initial guess.

Angle of attack from the lift balance, throttle from the drag balance and the
pitch effector from the moment balance, each by one secant step on the model
itself (two model evaluations), after the kinematics of the manoeuvre:
bank from tan(phi) = V Omega / g for a turn, body rates from the Euler-rate
relation with psi_dot = Omega.

The secant steps are built once per trim problem and manoeuvre as one SX
``casadi.Function`` (:func:`guess_function`) of the manoeuvre's numbers
(:func:`conditions`) and the NLP parameter vector, so that a trim evaluates its
guess in one compiled call instead of Python iterations around model calls.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from symfd import airpath
from symfd.attitude import body_rates_from_euler_rates, dcm_from_euler, quat_from_euler
from symfd.eom.loads import STANDARD_GRAVITY
from symfd.model import Model

G0 = STANDARD_GRAVITY
CONDITIONS = ("speed", "gamma", "beta", "heading", "altitude", "latitude", "longitude", "bank",
              "omega", "n_normal", "p", "q", "r")
"""The inputs of the guess function's ``c`` vector, in order (SI, radians)."""


def _kinematics(spec: Any, speed: float) -> dict[str, float]:
    """Bank, turn rate, body rates and the normal load factor of the manoeuvre."""
    gamma = spec.gamma
    bank, omega, n_normal = 0.0, 0.0, math.cos(gamma)
    p = q = r = 0.0
    if spec.maneuver == "turn":
        if spec.turn_rate is not None:
            omega = spec.turn_rate
            bank = math.atan(speed * omega * math.cos(gamma) / G0)
        else:
            given = next((b for b in (spec.bank, spec.mu) if b is not None), None)
            bank = math.acos(1.0 / spec.load_factor) if given is None else float(given)
            omega = G0 * math.tan(bank) / (speed * math.cos(gamma))
        n_normal = math.cos(gamma) / math.cos(bank)
    elif spec.maneuver == "pullup":
        q = spec.pitch_rate if spec.pitch_rate is not None else (
            (spec.load_factor - 1.0) * G0 / speed)
        n_normal = math.cos(gamma) + speed * q / G0
    elif spec.maneuver == "roll":
        p = spec.roll_rate
    return {"bank": bank, "omega": omega, "n_normal": n_normal, "p": p, "q": q, "r": r}


def conditions(problem: Any, spec: Any) -> np.ndarray:
    """The guess function's ``c`` input for ``spec`` (the order of :data:`CONDITIONS`)."""
    speed = problem.true_airspeed(spec)
    values = {"speed": speed, "gamma": spec.gamma, "beta": spec.sideslip or 0.0,
              "heading": spec.heading, "altitude": spec.altitude, "latitude": spec.latitude,
              "longitude": spec.longitude, **_kinematics(spec, speed)}
    return np.array([values[n] for n in CONDITIONS], dtype=float)


def flight_state(model: Model, c: dict[str, Any], alpha: Any, phi: Any, theta: Any, psi: Any,
                 rates: tuple[Any, Any, Any], pm: Any) -> Any:
    """The model's state vector (SX column) for an Euler-angle description of the flight."""
    uvw = airpath.body_velocity(c["speed"], alpha, c["beta"])
    values = dict(zip(("p", "q", "r"), rates, strict=True))
    states = model.states.names
    if "u" in states:
        values.update(u=uvw[0], v=uvw[1], w=uvw[2], x=0.0, y=0.0, z=-c["altitude"])
    else:
        ned = dcm_from_euler(phi, theta, psi).T @ uvw
        r_earth = pm[model.parameters.index("R_earth")]
        values.update(V_N=ned[0], V_E=ned[1], V_D=ned[2], delta=c["latitude"],
                      tau=c["longitude"], R=r_earth + c["altitude"])
    attitude = model.form.attitude_name
    if attitude == "euler":
        values.update(phi=phi, theta=theta, psi=psi)
    elif attitude == "quaternion":
        e = quat_from_euler(phi, theta, psi)
        values.update(zip(("e0", "e1", "e2", "e3"), (e[i] for i in range(4)), strict=True))
    else:
        t = dcm_from_euler(phi, theta, psi)
        values.update({f"h{i + 1}{j + 1}": t[i, j] for i in range(3) for j in range(3)})
    start = getattr(getattr(model.aircraft, "propulsion", None), "state_guess", {})
    return ca.vertcat(*[values.get(n, start.get(n, 0.0)) for n in states])


def _secant(fun: Callable[[Any], Any], a: float, b: float, lo: float, hi: float) -> Any:
    """One secant step from ``a`` and ``b``, clipped to [lo, hi]; ``a`` if it is undefined."""
    fa, fb = fun(a), fun(b)
    defined = ca.logic_and(ca.logic_and(ca.fabs(fa) < ca.inf, ca.fabs(fb) < ca.inf), fa != fb)
    step = ca.fmin(ca.fmax(a - fa * (b - a) / (fb - fa), lo), hi)
    return ca.if_else(defined, step, a)


class _Estimate:
    """The symbolic secant estimate for one trim problem and manoeuvre."""

    def __init__(self, problem: Any, maneuver: str, c: Any, params: Any) -> None:
        model = problem.model
        layout = problem.description.parameters
        self.model, self.maneuver = model, maneuver
        self.c = {n: c[i] for i, n in enumerate(CONDITIONS)}
        self.pm = params[layout.model]
        held_p = params[layout.held]
        held = {n: held_p[i] for i, n in enumerate(problem.structure.fixed)}
        self.u_vals: dict[str, Any] = {n: held.get(n, 0.0) for n in model.inputs.names}
        self.phi = held["phi"] if "phi" in held else self.c["bank"]
        self.psi = held.get("psi", self.c["heading"])

    def state(self, alpha: Any) -> Any:
        c, phi = self.c, self.phi
        theta = alpha * ca.cos(phi) + c["gamma"]
        rates = (c["p"], c["q"], c["r"])
        if self.maneuver == "turn":
            omega = body_rates_from_euler_rates(phi, theta, 0.0, 0.0, c["omega"])
            rates = (omega[0], omega[1], omega[2])
        elif self.maneuver == "roll":
            rates = (c["p"], 0.0, c["p"] * ca.tan(alpha))
        return flight_state(self.model, c, alpha, phi, theta, self.psi, rates, self.pm)

    def inputs(self) -> Any:
        return ca.vertcat(*[self.u_vals[n] for n in self.model.inputs.names])

    def output(self, alpha: Any, name: str) -> Any:
        return self.model.h(self.state(alpha), self.inputs(), self.pm)[
            self.model.outputs.index(name)]

    def lift_gap(self, alpha: Any) -> Any:
        """Normal specific force against the required one."""
        n_x, n_z = self.output(alpha, "n_x"), self.output(alpha, "n_z")
        return -(n_z * ca.cos(alpha) - n_x * ca.sin(alpha)) - self.c["n_normal"]

    def drag_gap(self, alpha: Any, name: str, value: Any) -> Any:
        """Axial specific force along the path against the climb's share of gravity."""
        self.u_vals[name] = value
        n_x, n_z = self.output(alpha, "n_x"), self.output(alpha, "n_z")
        return n_x * ca.cos(alpha) + n_z * ca.sin(alpha) - ca.sin(self.c["gamma"])

    def moment_gap(self, alpha: Any, name: str, value: Any) -> Any:
        """The pitch acceleration q_dot."""
        self.u_vals[name] = value
        return self.model.f(self.state(alpha), self.inputs(), self.pm)[
            self.model.states.index("q")]


def guess_function(problem: Any, maneuver: str) -> ca.Function:
    """The physical guess as one SX Function ``(c, p) -> (x, u)``.

    ``c`` holds the manoeuvre's numbers (:func:`conditions`), ``p`` the trim
    NLP's parameter vector; ``x`` and ``u`` are the model's state and input
    vectors at the estimate.
    """
    model = problem.model
    c = ca.SX.sym("c", len(CONDITIONS))
    params = ca.SX.sym("p", problem.description.parameters.size)
    est = _Estimate(problem, maneuver, c, params)
    aircraft = model.aircraft
    free = problem.structure.free
    effectors = aircraft.trim_effectors if aircraft is not None else ()
    thrust = getattr(getattr(aircraft, "propulsion", None), "throttle", None)
    pitch = next((n for n in effectors if n != thrust), None)
    pitch = pitch if pitch in free else None
    throttle = thrust if thrust in free else None
    if throttle is not None:
        est.u_vals[throttle] = 0.5
    alpha = _secant(est.lift_gap, 0.02, 0.08, -0.1, 0.35)
    if aircraft is not None and throttle is not None:
        lim, t_name = aircraft.control(throttle), throttle
        est.u_vals[throttle] = _secant(lambda t: est.drag_gap(alpha, t_name, t), 0.2, 0.8,
                                       lim.min, lim.max)
    if aircraft is not None and pitch is not None:
        lim, p_name = aircraft.control(pitch), pitch
        est.u_vals[pitch] = _secant(lambda d: est.moment_gap(alpha, p_name, d), 0.0,
                                    0.05 * (lim.max - lim.min), lim.min, lim.max)
    return ca.Function(f"{model.name}_trim_guess_{maneuver}", [c, params],
                       [est.state(alpha), est.inputs()], ["c", "p"], ["x", "u"])


def physical_guess(problem: Any, spec: Any, params: np.ndarray) -> dict[str, float]:
    """Name -> value for every state and input: the physical estimate of the trim."""
    x, u = problem.guess_vectors(spec, params)
    model = problem.model
    return {**dict(zip(model.states.names, map(float, x), strict=True)),
            **dict(zip(model.inputs.names, map(float, u), strict=True))}
