"""Import of JSBSim aircraft files (XML) into symfd aircraft.

``symfd.load_aircraft("path/to/aircraft.xml")`` and ``jsbsim:NAME`` (an aircraft of
the installed ``jsbsim`` package) use :func:`import_jsbsim`; see
:mod:`symfd.jsbsim.importer` for what is imported and what is assumed,
:mod:`symfd.jsbsim.functions` for the function and table semantics and
:mod:`symfd.jsbsim.aero` for the axes and the moment transfer;
:func:`offline_copy` copies a shipped aircraft for JSBSim itself without its sockets.
"""

from symfd.jsbsim.functions import UnsupportedConstructError
from symfd.jsbsim.importer import PREFIX, JSBSimImport, import_jsbsim, jsbsim_path, shipped_aircraft
from symfd.jsbsim.offline import offline_copy

__all__ = ["PREFIX", "JSBSimImport", "UnsupportedConstructError", "import_jsbsim", "jsbsim_path",
           "offline_copy", "shipped_aircraft"]
