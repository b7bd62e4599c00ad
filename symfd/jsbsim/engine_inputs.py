"""The engine inputs of an imported JSBSim aircraft that its flight-control chain writes.

JSBSim's engines read, per engine ``i``, ``fcs/throttle-pos-norm[i]``,
``fcs/mixture-pos-norm[i]`` and ``fcs/advance-pos-norm[i]`` (``FGEngine`` and
``FGPropeller`` through ``FGFCS``). ``FGFCS::Run`` sets each position to its command
(``fcs/throttle-cmd-norm[i]``, ...) and then runs the channels, which may write either:
the f16 doubles its throttle command into the throttle position (its afterburner range
1 to 2), the c172x's automatic mixture writes the mixture command. :func:`engine_wiring`
finds, per engine and input, the property the chain writes (the position, else the
command; ``name`` and ``name[0]`` are the same property for engine 0), and
:class:`EngineInputs` evaluates them with the aerodynamic model's chain
(:meth:`symfd.jsbsim.aero.JSBSimAero.property_values`) at the propulsion's air data. An
input the chain does not write keeps the importer's rule (one ``throttle`` control for
all engines, the mixture of :mod:`symfd.jsbsim.piston`, its governor control).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from symfd.aircraft.aero import AeroInput
from symfd.backend import Scalar
from symfd.jsbsim.fcs import FlightControl, Trace
from symfd.jsbsim.functions import properties_read

__all__ = ["CHAIN_GOVERNOR_ASSUMPTION", "ENGINE_INPUTS", "EngineInputs", "connect",
           "engine_wiring", "held_mixture_commands", "wiring_assumption"]

ENGINE_INPUTS: dict[str, tuple[str, str]] = {
    "throttle": ("fcs/throttle-pos-norm", "fcs/throttle-cmd-norm"),
    "mixture": ("fcs/mixture-pos-norm", "fcs/mixture-cmd-norm"),
    "advance": ("fcs/advance-pos-norm", "fcs/advance-cmd-norm"),
}
"""Engine input -> (position, command) property of ``FGFCS`` (indexed per engine)."""

CHAIN_GOVERNOR_ASSUMPTION = (
    "constant-speed propeller(s): blade angle a state (propeller_pitch_<i>), moving at "
    "(RPM - RPM_req) deg/s with RPM_req = minrpm + advance (maxrpm - minrpm) as in "
    "FGPropeller, the advance the flight-control chain writes; a pitch state beyond the "
    "blade-angle range returns to it (JSBSim holds it at the limit: the same steady "
    "states); no feathering or reverse")
"""The recorded assumption of constant-speed propellers governed by the chain."""


def _spellings(base: str, index: int) -> tuple[str, ...]:
    """The names of ``base`` of engine ``index`` (engine 0 also without the index)."""
    return (f"{base}[{index}]", base) if index == 0 else (f"{base}[{index}]",)


def _written(chain: FlightControl, bases: tuple[str, str], index: int) -> str | None:
    """The property of the position (else the command) of one engine input that the
    chain writes, the one written last in the frame where two spellings are; or None."""
    for base in bases:
        names = [n for n in _spellings(base, index) if n in chain.writers]
        if names:
            return max(names, key=lambda n: chain.writers[n][-1])
    return None


def engine_wiring(chain: FlightControl, engines: int) -> tuple[dict[str, str], ...]:
    """Per engine: engine input (:data:`ENGINE_INPUTS`) -> the property the chain writes
    for it (inputs it does not write are absent)."""
    out = []
    for i in range(engines):
        found = {k: _written(chain, bases, i) for k, bases in ENGINE_INPUTS.items()}
        out.append({k: v for k, v in found.items() if v is not None})
    return tuple(out)


def held_mixture_commands(chain: FlightControl) -> dict[str, float]:
    """The mixture commands (``fcs/mixture-cmd-norm[i]``) the chain reads and nothing
    writes -> 1, the importer's mixture rule (the pilot's lever full rich), as constants."""
    base = ENGINE_INPUTS["mixture"][1]
    return {p: 1.0 for p in sorted(chain.properties_read())
            if p.split("[")[0] == base and p not in chain.writers}


def wiring_assumption(wiring: tuple[dict[str, str], ...]) -> str | None:
    """The recorded text of the engine inputs the chain gives, or None if it gives none."""
    parts = [f"engine {i} {k} = {prop}" for i, w in enumerate(wiring) for k, prop in w.items()]
    if not parts:
        return None
    return ("engine inputs written by the flight-control chain, read by the engines as in "
            "JSBSim: " + ", ".join(parts))


@dataclass(frozen=True, eq=False)
class EngineInputs:
    """The chain-written engine inputs of an aircraft (module docstring).

    Attributes
    ----------
    model : the aerodynamic model whose flight-control chain computes them
        (:class:`~symfd.jsbsim.aero.JSBSimAero`)
    wiring : per engine, input -> property (:func:`engine_wiring`)
    reads : the properties the engines' own functions read (e.g. a turbine's
        ``IdleThrust`` table over a chain property), resolved through the chain where
        the propulsion's air data lack them (:meth:`engine_properties`)
    """

    model: Any
    wiring: tuple[dict[str, str], ...]
    reads: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        """Every property the engines read from the chain."""
        return tuple(sorted({p for w in self.wiring for p in w.values()}))

    def __call__(self, inp: AeroInput, air: Mapping[str, Scalar], record: Trace | None = None
                 ) -> list[dict[str, Scalar]]:
        """Per engine: input -> value at ``inp``; ``air`` holds the propulsion's air data
        the chain may read beyond the aerodynamic model's (e.g. ``atmosphere/P-psf``);
        ``record`` collects what the chain used."""
        if not self.names:
            return [{} for _ in self.wiring]
        bases = {b for pair in ENGINE_INPUTS.values() for b in pair}
        extra = {k: v for k, v in air.items() if k.split("[")[0] not in bases}
        values = self.model.property_values(inp, self.names, extra, engines=False,
                                            record=record)
        return [{k: values[p] for k, p in w.items()} for w in self.wiring]


    def engine_properties(self, inp: AeroInput, props: Mapping[str, Scalar],
                          record: Trace | None = None) -> dict[str, Scalar]:
        """The values of :attr:`reads` missing from ``props`` (the propulsion's air data),
        from the chain, its declared properties and the named functions, at ``inp``."""
        names = tuple(n for n in self.reads if n not in props)
        if not names:
            return {}
        return self.model.property_values(inp, names, props, engines=False, record=record)


def _function_reads(propulsion: Any) -> tuple[str, ...]:
    """Every property the function trees of the turbines read (none for other engines)."""
    names: set[str] = set()
    for engine in propulsion.engines:
        trees = [getattr(engine, k, None) for k in ("idle", "military")]
        augmentation = getattr(engine, "augmentation", None)
        trees.append(None if augmentation is None else augmentation.lookup)
        names |= {p for tree in trees if tree is not None for p, _ in properties_read(tree)}
    return tuple(sorted(names))


def connect(model: Any, propulsion: Any) -> tuple[dict[str, str], ...]:
    """Give ``propulsion`` (turbines or propeller engines) the inputs that the
    flight-control chain of ``model`` writes and the chain properties its functions read
    (none without a chain); returns the wiring."""
    if propulsion is None:
        return ()
    if model.fcs is None:
        propulsion.inputs = None
        return ()
    wiring = engine_wiring(model.fcs, len(propulsion.engines))
    reads = _function_reads(propulsion)
    propulsion.inputs = EngineInputs(model, wiring, reads) if any(wiring) or reads else None
    return wiring
