"""Transient responses of the FLIGHT business jet to initial pitch, roll and yaw rates.

The three examples of Stengel's FLIGHT lecture (seed 000): the business jet
trimmed in straight and level flight at M = 0.3 and h = 3052 m, then released
with an initial pitch rate, roll rate or yaw rate. Writes, into the output
folder (default ``out/examples``):

- ``pitch_rate.png``, ``roll_rate.png``, ``yaw_rate.png``: longitudinal and
  lateral-directional panels of each response;
- ``yaw_rate_crossplot.png``: sideslip against roll angle after the yaw-rate
  perturbation (the lecture's cross-plot of the longitudinal-lateral coupling).

Run: ``python examples/transient_responses.py [OUT_DIR]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from symfd.eom import build_model
from symfd.plotting import plot_crossplot, plot_transient
from symfd.simulation import TimeSeries, simulate
from symfd.trim import trim

ALTITUDE = 3052.0  # m
MACH = 0.3
PERTURBATIONS = {"pitch_rate": ("q", 0.1), "roll_rate": ("p", 0.1), "yaw_rate": ("r", 0.1)}
"""Figure name -> (state, initial increment [rad/s])."""


def responses(duration: float = 60.0, dt: float = 0.1) -> dict[str, TimeSeries]:
    """Trim at the FLIGHT condition and simulate each perturbation."""
    model = build_model("bizjet")
    start = trim(model, altitude=ALTITUDE, mach=MACH)
    runs = {}
    for name, (state, delta) in PERTURBATIONS.items():
        x0 = start.x.copy()
        x0[model.states.index(state)] += delta
        runs[name] = simulate(model, x0, start.u, start.p, t_final=duration, dt=dt)
    return runs


def main(out_dir: str | Path = "out/examples", duration: float = 60.0) -> list[Path]:
    """Write the figures; returns their paths."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, run in responses(duration).items():
        state, delta = PERTURBATIONS[name]
        path = folder / f"{name}.png"
        plot_transient(run, path, title=f"bizjet, M = {MACH}, h = {ALTITUDE:g} m: initial "
                                        f"{state} = {delta:g} rad/s")
        paths.append(path)
        if name == "yaw_rate":
            cross = folder / "yaw_rate_crossplot.png"
            plot_crossplot(run, "phi", "beta", cross)
            paths.append(cross)
    return paths


if __name__ == "__main__":
    for p in main(*sys.argv[1:2]):
        print(p)
