"""JSBSim aircraft: symfd's import, model build and trim against JSBSim's own load and trim.

Both trim the same aircraft from the same (offline) files at the same condition,
straight and level: the 737 at 20000 ft (6096 m) and Mach 0.6, the c172x at 5000 ft
(1524 m) and 100 kt true airspeed. JSBSim: ``load_model`` and ``run_ic`` + ``do_trim(1)``
(its full trim, engines running, WGS-84 rotating Earth by default). symfd:
``import_jsbsim`` (the flight-control chain included), ``build_model`` and
``trim(model, altitude=h, airspeed=V)``; the first trim (problem construction, guess
Function) is timed on a fresh model, the later ones after the warm-up calls that compile
the hot Functions into the cache (:data:`symfd.compiled.COMPILE_AFTER`).
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path
from typing import Any

from common import Result, measure, measure_each

TITLE = "JSBSim aircraft: symfd import, build and trim against JSBSim's load and trim"

KT = 1852.0 / 3600.0
CASES = {"737": (6096.0, None, 0.6), "c172x": (1524.0, 100.0 * KT, None)}
"""Aircraft -> (altitude [m], true airspeed [m/s] or None, Mach or None)."""


def run(quick: bool) -> list[Result]:
    try:
        import jsbsim
    except ImportError:
        return [Result.skip("jsbsim: all rows", "jsbsim is not installed (the benchmark "
                            "does not install it)")]
    folder = Path(tempfile.mkdtemp(prefix="symfd-bench-jsbsim-"))
    rows: list[Result] = []
    for name in (("c172x",) if quick else tuple(CASES)):
        rows.extend(_rows(jsbsim, name, folder, quick))
    return rows


def _jsbsim_rows(jsbsim: Any, name: str, folder: Path, repeats: int) -> list[Result]:
    altitude, speed, mach = CASES[name]
    loads, trims = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        fdm = jsbsim.FGFDMExec(str(folder), None)
        fdm.set_debug_level(0)
        fdm.load_model(name)
        fdm.disable_output()
        loads.append(time.perf_counter() - start)
        fdm["ic/h-sl-ft"] = altitude / 0.3048
        if mach is None:
            fdm["ic/vt-fps"] = speed / 0.3048
        else:
            fdm["ic/mach"] = mach
        fdm["ic/gamma-deg"] = 0.0
        fdm["propulsion/set-running"] = -1
        start = time.perf_counter()
        fdm.run_ic()
        fdm.do_trim(1)
        trims.append(time.perf_counter() - start)
    extra = {"alpha_rad": float(fdm["aero/alpha-rad"]),
             "throttle": float(fdm["fcs/throttle-cmd-norm[0]"])}
    return [Result(f"jsbsim: JSBSim load_model ({name})", loads, unit="load"),
            Result(f"jsbsim: JSBSim run_ic + do_trim ({name})", trims, unit="solve",
                   note="its full trim, engines running", extra=extra)]


def _rows(jsbsim: Any, name: str, folder: Path, quick: bool) -> list[Result]:
    from symfd.compiled import COMPILE_AFTER
    from symfd.eom import build_model
    from symfd.jsbsim import import_jsbsim, offline_copy
    from symfd.trim import trim

    altitude, speed, mach = CASES[name]
    repeats = 2 if quick else 9
    xml = offline_copy(name, folder) if not (folder / "aircraft" / name).exists() else (
        folder / "aircraft" / name / f"{name}.xml")
    rows = _jsbsim_rows(jsbsim, name, folder, repeats)
    baseline = (f"jsbsim: JSBSim run_ic + do_trim ({name})",)
    imports, _ = measure_each(lambda: import_jsbsim(xml), repeats)
    aircraft = import_jsbsim(xml).aircraft
    builds, models = measure_each(lambda: build_model(aircraft), repeats)
    condition: dict[str, float] = {"altitude": altitude}
    if mach is None:
        condition["airspeed"] = speed
    else:
        condition["mach"] = mach
    firsts, results = measure_each(lambda: trim(models.pop(), **condition), repeats)
    model = build_model(aircraft)
    for _ in range(1 if quick else COMPILE_AFTER + 1):  # quick: no compile (smoke run)
        trim(model, **condition)
    later = measure(lambda: trim(model, **condition), repeats, 1 if quick else 10)
    result = results[-1]
    extra = {"alpha_rad": float(result.outputs["alpha"]),
             "max_residual": float(result.max_residual),
             "solver": result.solver}
    assert math.isfinite(result.max_residual)
    rows += [
        Result(f"jsbsim: symfd import_jsbsim ({name})", imports, unit="import",
               note="XML to Aircraft, flight-control chain included",
               baseline=(f"jsbsim: JSBSim load_model ({name})",)),
        Result(f"jsbsim: symfd build_model ({name})", builds, unit="build"),
        Result(f"jsbsim: symfd first trim ({name})", firsts, unit="solve",
               note="fresh model: problem, guess and Newton Functions built", baseline=baseline),
        Result(f"jsbsim: symfd trim ({name})", later, unit="solve",
               note="model built, hot Functions compiled", baseline=baseline, extra=extra),
    ]
    return rows
