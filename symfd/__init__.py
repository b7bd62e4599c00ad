"""symfd: symbolic aircraft flight dynamics on CasADi.

Reference-frame chains and equations of motion are built symbolically, trimmed
with Ipopt, linearized exactly and exported as C code. Conventions: passive
rotations (eq. 3.1-3.3 of the seed summary), 3-2-1 Euler angles, NED Earth
axes, body x forward / y right / z down, SI units and radians inside.
"""

from symfd.errors import (
    AircraftError,
    AirDataError,
    AtmosphereError,
    AttitudeError,
    FrameError,
    ModelError,
    SingularityError,
    SymfdError,
    TrimError,
    TrimSpecError,
)
from symfd.frames import Frame, FrameTree, Rotation, standard_frames, transform

__version__ = "0.1.0"

__all__ = [
    "AircraftError",
    "AirDataError",
    "AtmosphereError",
    "AttitudeError",
    "Frame",
    "FrameError",
    "FrameTree",
    "ModelError",
    "Rotation",
    "SingularityError",
    "SymfdError",
    "TrimError",
    "TrimSpecError",
    "standard_frames",
    "transform",
]
