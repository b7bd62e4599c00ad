"""Equations of motion generated from the frame machinery."""

from symfd.eom.flat_earth import flat_earth_model

__all__ = ["flat_earth_model"]
