"""Linearization and eigenmotion classification: per trim point and across a tracked sweep."""

from __future__ import annotations

import numpy as np
from common import Result, measure, measure_each

from symfd.compiled import COMPILE_AFTER
from symfd.eom import build_model
from symfd.linearize import linearize, linearize_many
from symfd.modes import modes_of, modes_of_many, track_modes
from symfd.trim import problem_for, trim

TITLE = "exact linearization and mode classification; tracking across a speed sweep"


def run(quick: bool) -> list[Result]:
    model = build_model("bizjet")
    ref = trim(model, altitude=3050.0, airspeed=102.0)
    repeats, number = (1, 5) if quick else (7, 200)
    lm = linearize(model, ref)
    for _ in range(COMPILE_AFTER + 1):  # the hot path: compiled C (its compile is not timed)
        linearize(model, ref)
    rows = [
        Result("modes: linearize", measure(lambda: linearize(model, ref), repeats, number),
               note="outputs, A, B, C, D and motion map at the trim: one compiled call"),
        Result("modes: classify", measure(lambda: modes_of(lm), repeats, number),
               note="eigen-decomposition and naming of 9 modes",
               baseline=("modes: numpy eig alone",)),
        Result("modes: linearize + classify",
               measure(lambda: modes_of(linearize(model, ref)), repeats, number)),
        Result("modes: numpy eig alone", measure(lambda: np.linalg.eig(lm.A), repeats, number),
               note="baseline: numpy.linalg.eig of the same A, nothing else"),
    ]
    speeds = np.linspace(85.0, 180.0, 3 if quick else 20)
    problem = problem_for(model, ref.spec)
    points, guess = [], ref
    for v in speeds:
        guess = problem.solve(ref.spec.with_condition(airspeed=float(v)), guess=guess,
                              solver="auto")
        points.append(guess)

    def per_point() -> int:
        return len(track_modes([modes_of(linearize(model, pt)) for pt in points],
                               model.states.names))

    def batched() -> int:
        return len(track_modes(modes_of_many(linearize_many(model, points)),
                               model.states.names))

    for _ in range(COMPILE_AFTER // speeds.size + 1):  # the batch Function's C (untimed)
        batched()
    for name, fn, note, baseline in (
            ("modes: linearize + classify + track per point, one at a time", per_point,
             "linearize, modes_of per point, then track_modes", ("modes: numpy eig alone",)),
            ("modes: linearize + classify + track per point", batched,
             "linearize_many, modes_of_many, track_modes: the sweep in one batch",
             ("modes: linearize + classify + track per point, one at a time",
              "modes: numpy eig alone"))):
        times, counts = measure_each(fn, 3 if quick else 15, warmup=0 if quick else 1)
        rows.append(Result(name, [t / speeds.size for t in times], unit="point",
                           note=f"{note}; {speeds.size} trimmed airspeeds 85..180 m/s "
                                "(trims not timed)",
                           extra={"tracks": counts[-1], "points": int(speeds.size)},
                           baseline=baseline))

    def tracked_sweep() -> int:
        guess, trims = ref, []
        for v in speeds:
            spec = ref.spec.with_condition(airspeed=float(v))
            guess = problem.solve(spec, guess=guess, solver="auto")
            trims.append(guess)
        tracks = track_modes(modes_of_many(linearize_many(model, trims)), model.states.names)
        return len(tracks)

    times, counts = measure_each(tracked_sweep, 1 if quick else 5, warmup=0 if quick else 1)
    rows.append(Result("modes: sweep point (trim+linearize+classify+track)",
                       [t / speeds.size for t in times], unit="point",
                       note=f"{speeds.size} airspeeds 85..180 m/s, warm-started trims, then "
                            "one batch",
                       extra={"tracks": counts[-1], "points": int(speeds.size)}))
    return rows
