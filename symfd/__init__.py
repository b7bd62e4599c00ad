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

# The workflow, by function (these names shadow the modules of the same name as
# attributes of the package; `from symfd.linearize import subsystem` still works).
from symfd.aircraft import load_aircraft  # noqa: E402
from symfd.eom import build_model  # noqa: E402
from symfd.linearize import linearize  # noqa: E402
from symfd.modes import classify_modes  # noqa: E402
from symfd.report import report  # noqa: E402
from symfd.simulation import simulate  # noqa: E402
from symfd.trim import trim  # noqa: E402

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
    "build_model",
    "classify_modes",
    "linearize",
    "load_aircraft",
    "report",
    "simulate",
    "standard_frames",
    "transform",
    "trim",
]
