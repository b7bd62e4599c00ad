"""The mode report and the modes/report commands."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from support import model_of

from symfd.cli import main
from symfd.report import analyze, linear_vs_nonlinear, write_report
from symfd.trim import TrimSpec

MODE_KEYS = {"name", "eigenvalues", "natural_frequency", "damping_ratio", "period",
             "time_constant", "time_to_half", "time_to_double", "stable", "dominant_states"}


@pytest.fixture(scope="module")
def rep():
    return analyze(model_of("bizjet"), TrimSpec(altitude=3050.0, airspeed=102.0))


def test_linear_model_predicts_the_nonlinear_response_to_second_order(rep):
    """Linearization error of the response shrinks as the square of the perturbation."""
    errors = []
    for delta in (0.02, 0.01):
        nonlinear, linear = linear_vs_nonlinear(rep, "r", delta, duration=20.0, dt=0.5)
        err = max(np.max(np.abs(nonlinear[c] - linear[c])) for c in ("beta", "p", "r", "phi"))
        size = max(np.max(np.abs(linear[c])) for c in ("beta", "p", "r", "phi"))
        errors.append(err / size)
    assert errors[0] < 0.05
    assert 3.0 < errors[0] / errors[1] < 5.0  # relative error ~ delta


def test_report_files(rep, tmp_path):
    paths = write_report(rep, tmp_path, figures=True, duration=5.0)
    data = json.loads(paths["json"].read_text())
    assert set(data) >= {"trim", "modes", "A", "B", "states", "inputs"}
    assert data["states"] == rep.model.states.names and len(data["A"]) == 12
    assert np.array(data["B"]).shape == (12, 7)
    for mode in data["modes"]:
        assert set(mode) >= MODE_KEYS
    sp = next(m for m in data["modes"] if m["name"] == "short_period")
    assert sp["period"] > 0 and sp["time_constant"] is None  # null where it does not apply
    md = paths["markdown"].read_text()
    assert "| short_period |" in md and "![poles](figures/poles.png)" in md
    assert "| theta |" in md  # A with names
    for key in ("poles", "mode_shapes", "linear_vs_nonlinear_q", "linear_vs_nonlinear_p",
                "linear_vs_nonlinear_r", "mode_tracks"):
        assert paths[key].stat().st_size > 10_000
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert "figures/bode.png" in linked
    assert [f for f in linked if not (tmp_path / f).is_file()] == []  # every figure exists


def test_modes_command_json_and_state_subset(capsys):
    assert main(["modes", "bizjet", "--altitude", "3050", "--airspeed", "102", "--states",
                 "u,w,q,theta", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["states"] == ["u", "w", "q", "theta"]
    assert sorted(m["name"] for m in data["modes"]) == ["phugoid", "short_period"]
    assert data["trim"]["solver"]["success"] is True


def test_report_command_uses_the_reference_condition(capsys, tmp_path):
    assert main(["report", "bizjet", "--out", str(tmp_path), "--no-figures", "--no-c"]) == 0
    out = capsys.readouterr().out
    assert "altitude=3050, airspeed=102" in out
    for name in ("short_period", "phugoid", "dutch_roll", "roll", "spiral"):
        assert name in out
    assert (tmp_path / "report.md").exists() and (tmp_path / "report.json").exists()


def test_report_generates_builds_and_self_tests_the_c_library(capsys, tmp_path):
    assert main(["report", "bizjet", "--out", str(tmp_path), "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "C library bizjet: self-test passed" in out
    data = json.loads((tmp_path / "report.json").read_text())
    c = data["c_library"]
    assert c["selftest_ok"] is True and c["heap_symbols"] == []
    assert c["time_per_call_s"]["dynamics"] < 1e-4  # C: microseconds at most
    assert (tmp_path / "c" / "bizjet.h").exists() and (tmp_path / "c" / "libbizjet.a").exists()
    md = (tmp_path / "report.md").read_text()
    assert "## Generated C library" in md and re.search(r"\d+ passed, 0 failed", md)
