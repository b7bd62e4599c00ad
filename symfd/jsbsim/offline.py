"""An offline copy of a shipped JSBSim aircraft, to run JSBSim itself beside symfd.

Some shipped aircraft open network sockets when JSBSim loads them (``<input port=...>``,
the 737's) or write files (``<output type=...>``). :func:`offline_copy` copies the
aircraft's folder without those elements into a folder of the caller's, next to links to
the package's ``engine`` and ``systems`` folders, so that ``jsbsim.FGFDMExec(folder)``
loads it with neither. symfd's own import never evaluates these elements.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

from symfd.errors import AircraftError
from symfd.jsbsim.importer import jsbsim_package_root, shipped_aircraft

__all__ = ["offline_copy"]

_REMOVED = (r"<!--.*?-->", r"<input\b[^>]*\bport=[^>]*/>",
            r"<input\b[^>]*\bport=[^>]*>.*?</input>", r"<output\b[^>]*\btype=[^>]*/>",
            r"<output\b[^>]*\btype=[^>]*>.*?</output>")
"""Comments (which may hide either), socket inputs and file or socket outputs."""


def offline_copy(name: str, folder: Path) -> Path:
    """Copy the shipped aircraft ``name`` into ``folder/aircraft/name`` without its socket
    inputs and outputs; return the path of its XML file.

    Raises
    ------
    AircraftError
        ``name`` is not a shipped aircraft, or its file still names a port after the
        removal.
    """
    if name not in shipped_aircraft():
        raise AircraftError(f"unknown JSBSim aircraft {name!r}; expected one of "
                            f"{', '.join(shipped_aircraft())}")
    root = jsbsim_package_root()
    target = Path(folder) / "aircraft" / name
    shutil.copytree(root / "aircraft" / name, target)
    xml = target / f"{name}.xml"
    text = xml.read_text()
    for pattern in _REMOVED:
        text = re.sub(pattern, "", text, flags=re.S)
    if "port=" in text:
        raise AircraftError(f"{xml}: a network port is still named after removing the "
                            "<input>/<output> elements; expected none")
    xml.write_text(text)
    for shared in ("engine", "systems"):
        link = Path(folder) / shared
        if not link.exists():
            link.symlink_to(root / shared)
    return xml
