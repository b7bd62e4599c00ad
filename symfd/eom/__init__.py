"""Equations of motion generated from the frame machinery.

:func:`build_model` is the one entry point by name: it records how the model
was built (``model.meta["recipe"]``) so that worker processes can rebuild the
same model for parallel sweeps.
"""

from __future__ import annotations

from typing import Any

from symfd.eom.flat_earth import flat_earth_model
from symfd.eom.point_mass import point_mass_model
from symfd.eom.rotating_earth import rotating_earth_model
from symfd.errors import ModelError

EARTH_MODELS = ("flat", "rotating", "point_mass")

__all__ = ["EARTH_MODELS", "build_model", "flat_earth_model", "point_mass_model",
           "rotating_earth_model"]


def build_model(aircraft: Any, attitude: str = "euler", earth: str = "flat",
                atmosphere: Any = None, settings: dict[str, float] | None = None,
                gravity: str = "constant", name: str | None = None) -> Any:
    """The model of ``aircraft`` (an Aircraft or a built-in name / file path).

    ``earth`` is 'flat' (6-DOF, ``attitude`` euler/quaternion/dcm, ``gravity``
    constant/inverse_square), 'rotating' (6-DOF, Euler) or 'point_mass'.
    """
    from symfd.aircraft import load_aircraft

    source = aircraft if isinstance(aircraft, str) else getattr(aircraft, "source", None)
    ac = load_aircraft(aircraft) if isinstance(aircraft, str) else aircraft
    if earth == "flat":
        model = flat_earth_model(ac, attitude, atmosphere, gravity, settings, name)
    elif earth in ("rotating", "point_mass"):
        if attitude != "euler":
            raise ModelError(f"the {earth} model has Euler attitude only, got {attitude!r}")
        builder = rotating_earth_model if earth == "rotating" else point_mass_model
        model = builder(ac, atmosphere, settings, name)
    else:
        raise ModelError(f"unknown Earth model {earth!r}: expected one of "
                         f"{', '.join(EARTH_MODELS)}")
    recipe = None
    if source and source != "<memory>":
        recipe = {"aircraft": source, "attitude": attitude, "earth": earth,
                  "atmosphere": atmosphere, "settings": settings, "gravity": gravity,
                  "name": name}
    model.meta["recipe"] = recipe
    return model
