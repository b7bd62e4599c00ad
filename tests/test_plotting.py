"""Plots of time series: the plotted data, units in degrees, labels, skipping, files."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from symfd.errors import ModelError
from symfd.plotting import (
    LATERAL,
    LONGITUDINAL,
    compare,
    display_values,
    plot_bode,
    plot_crossplot,
    plot_groups,
    plot_lateral,
    plot_longitudinal,
    standard_groups,
)
from symfd.simulation import TimeSeries

UNITS = {
    "u": "m/s", "airspeed": "m/s", "alpha": "rad", "beta": "rad",
    "p": "rad/s", "q": "rad/s", "r": "rad/s",
    "phi": "rad", "theta": "rad", "psi": "rad",
    "x": "m", "y": "m", "h": "m",
    "elevator": "rad", "throttle": "-",
}
KINDS = {name: "state" for name in ("u", "p", "q", "r", "phi", "theta", "psi", "x", "y")}
KINDS.update(airspeed="output", alpha="output", beta="output", h="output",
             elevator="input", throttle="input")


def make_series(drop: tuple[str, ...] = (), scale: float = 1.0, model: str = "hand") -> TimeSeries:
    """A hand-made time series: no gamma; each column a distinct known curve."""
    t = np.linspace(0.0, 10.0, 41)
    columns = {
        name: scale * (0.01 * (i + 1) * np.sin(0.3 * (i + 1) * t) + 0.1 * i)
        for i, name in enumerate(UNITS)
        if name not in drop
    }
    names = list(columns)
    return TimeSeries(t, columns, {n: UNITS[n] for n in names}, {n: KINDS[n] for n in names},
                      {"model": model})


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def by_label(fig) -> dict[str, object]:
    """The figure's axes by their y label."""
    return {ax.get_ylabel(): ax for ax in fig.axes}


def expected(ts: TimeSeries, name: str) -> tuple[np.ndarray, str]:
    """What the plot must show: degrees and deg/s for angles and rates, else SI."""
    unit = ts.units[name]
    if unit == "rad":
        return np.degrees(ts[name]), f"{name} [deg]"
    if unit == "rad/s":
        return np.degrees(ts[name]), f"{name} [deg/s]"
    return ts[name], f"{name} [{unit}]"


def assert_time_history(ax, ts: TimeSeries, name: str) -> None:
    values, label = expected(ts, name)
    assert ax.get_ylabel() == label
    assert ax.get_xlabel() == "t [s]"
    np.testing.assert_allclose(ax.lines[0].get_xdata(), ts.t, rtol=0, atol=0)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), values, rtol=1e-15, atol=0)


def test_display_values_converts_angles_and_rates_only():
    ts = make_series()
    values, label = display_values(ts, "alpha")
    np.testing.assert_allclose(values, ts["alpha"] * 180 / np.pi, rtol=1e-15)
    assert label == "alpha [deg]"
    assert display_values(ts, "q")[1] == "q [deg/s]"
    airspeed, label = display_values(ts, "airspeed")
    np.testing.assert_array_equal(airspeed, ts["airspeed"])
    assert label == "airspeed [m/s]"
    assert display_values(ts, "throttle")[1] == "throttle [-]"
    np.testing.assert_array_equal(display_values(ts, "t")[0], ts.t)
    assert display_values(ts, "t")[1] == "t [s]"
    before = ts["alpha"].copy()
    display_values(ts, "alpha")
    np.testing.assert_array_equal(ts["alpha"], before)  # the series is not changed


def test_plot_groups_shows_every_standard_column_in_display_units():
    ts = make_series()
    fig = plot_groups(ts)
    axes = by_label(fig)
    plotted = ["airspeed", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi",
               "x", "y", "h", "elevator", "throttle"]
    assert len(fig.axes) == len(plotted)
    for name in plotted:
        assert_time_history(axes[expected(ts, name)[1]], ts, name)
    # the angle panels really are in degrees: 0.1 rad offset shows as ~5.7 deg
    assert np.mean(axes["beta [deg]"].lines[0].get_ydata()) == pytest.approx(
        np.degrees(np.mean(ts["beta"])), rel=1e-12
    )


def test_plot_groups_rows_titles_and_skipped_columns():
    ts = make_series(drop=("beta", "psi", "x", "y", "h"))
    groups = standard_groups(ts)
    assert groups == {
        "velocity and angles": ["airspeed", "alpha"],  # no beta, no gamma
        "rates": ["p", "q", "r"],
        "attitude": ["phi", "theta"],
        "controls": ["elevator", "throttle"],  # every input, position group gone
    }
    fig = plot_groups(ts)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["airspeed [m/s]", "alpha [deg]", "p [deg/s]", "q [deg/s]", "r [deg/s]",
                      "phi [deg]", "theta [deg]", "elevator [deg]", "throttle [-]"]
    assert not any(label.startswith(("u ", "beta", "gamma", "psi")) for label in labels)
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert [t for t in titles if t] == ["velocity and angles", "rates", "attitude", "controls"]


def test_plot_groups_with_explicit_groups():
    ts = make_series()
    fig = plot_groups(ts, groups={"pitch": ["theta", "q"], "speed": "u"})
    assert [ax.get_ylabel() for ax in fig.axes] == ["theta [deg]", "q [deg/s]", "u [m/s]"]
    assert_time_history(fig.axes[1], ts, "q")
    with pytest.raises(ModelError, match=r"unknown column 'gamma'"):
        plot_groups(ts, groups={"path": ["gamma"]})


def test_plot_groups_with_nothing_to_plot():
    t = np.linspace(0.0, 1.0, 3)
    ts = TimeSeries(t, {"u": t}, {"u": "m/s"}, {"u": "state"})
    with pytest.raises(ModelError, match=r"plot_groups.*none.*standard.*u"):
        plot_groups(ts)


def test_a_long_group_wraps_onto_several_rows():
    t = np.linspace(0.0, 1.0, 5)
    names = [f"c{i}" for i in range(7)]
    ts = TimeSeries(t, {n: t * i for i, n in enumerate(names)}, dict.fromkeys(names, "rad"),
                    dict.fromkeys(names, "input"))
    fig = plot_groups(ts)
    assert [ax.get_ylabel() for ax in fig.axes] == [f"{n} [deg]" for n in names]
    rows = [ax.get_subplotspec().rowspan.start for ax in fig.axes]
    assert rows == [0, 0, 0, 0, 1, 1, 1]


def test_png_file_is_written(tmp_path):
    ts = make_series()
    path = tmp_path / "groups.png"
    fig = plot_groups(ts, path=path)
    assert fig.axes
    data = path.read_bytes()
    assert len(data) > 1000 and data[:8] == b"\x89PNG\r\n\x1a\n"
    for name, plot in (("long.png", plot_longitudinal), ("lat.png", plot_lateral)):
        plot(ts, path=str(tmp_path / name))
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    plot_crossplot(ts, "beta", "phi", path=tmp_path / "cross.png")
    compare({"a": ts}, ["alpha"], path=tmp_path / "cmp.png")
    assert (tmp_path / "cross.png").stat().st_size > 0
    assert (tmp_path / "cmp.png").stat().st_size > 0


def test_no_pyplot_figures_are_created():
    plt.close("all")
    ts = make_series()
    plot_groups(ts)
    plot_longitudinal(ts)
    plot_crossplot(ts, "beta", "phi")
    assert plt.get_fignums() == []


def test_longitudinal_and_lateral_panels():
    ts = make_series()
    fig = plot_longitudinal(ts)
    assert len(fig.axes) == len(LONGITUDINAL)
    for ax, name in zip(fig.axes, LONGITUDINAL, strict=True):
        assert_time_history(ax, ts, name)
    fig = plot_lateral(ts)
    assert len(fig.axes) == len(LATERAL)
    for ax, name in zip(fig.axes, LATERAL, strict=True):
        assert_time_history(ax, ts, name)
    assert "hand" in fig.get_suptitle()


def test_longitudinal_skips_missing_columns_and_rejects_none():
    ts = make_series(drop=("h", "airspeed"))
    fig = plot_longitudinal(ts)
    assert [ax.get_ylabel() for ax in fig.axes] == ["alpha [deg]", "theta [deg]", "q [deg/s]"]
    bare = make_series(drop=tuple(UNITS))
    with pytest.raises(ModelError, match=r"longitudinal.*none of the columns"):
        plot_longitudinal(bare)


def test_crossplot_data_labels_and_unknown_column():
    ts = make_series()
    fig = plot_crossplot(ts, "beta", "phi")
    (ax,) = fig.axes
    np.testing.assert_allclose(ax.lines[0].get_xdata(), np.degrees(ts["beta"]), rtol=1e-15)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.degrees(ts["phi"]), rtol=1e-15)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("beta [deg]", "phi [deg]")
    np.testing.assert_allclose(ax.lines[1].get_xydata(),
                               [[np.degrees(ts["beta"][0]), np.degrees(ts["phi"][0])]])
    fig = plot_crossplot(ts, "t", "airspeed")
    np.testing.assert_array_equal(fig.axes[0].lines[0].get_xdata(), ts.t)
    with pytest.raises(ModelError, match=r"unknown column 'gamma'"):
        plot_crossplot(ts, "beta", "gamma")
    with pytest.raises(ModelError, match=r"unknown column 'bta'"):
        plot_crossplot(ts, "bta", "phi")


def test_compare_overlays_runs():
    runs = {"nonlinear": make_series(), "linear": make_series(scale=1.1)}
    fig = compare(runs, ["alpha", "airspeed"])
    assert len(fig.axes) == 2
    for ax, name in zip(fig.axes, ("alpha", "airspeed"), strict=True):
        assert len(ax.lines) == 2
        assert [line.get_label() for line in ax.lines] == ["nonlinear", "linear"]
        for line, ts in zip(ax.lines, runs.values(), strict=True):
            values, label = expected(ts, name)
            np.testing.assert_allclose(line.get_ydata(), values, rtol=1e-15)
            assert ax.get_ylabel() == label
    legend = fig.axes[0].get_legend()
    assert [text.get_text() for text in legend.get_texts()] == ["nonlinear", "linear"]
    single = compare(runs, "q")  # one column name
    assert single.axes[0].get_ylabel() == "q [deg/s]"


def test_compare_errors():
    runs = {"full": make_series(), "short": make_series(drop=("h",))}
    with pytest.raises(ModelError, match=r"run 'short'.*unknown column 'h'"):
        compare(runs, ["alpha", "h"])
    with pytest.raises(ModelError, match=r"at least one time series"):
        compare({}, ["alpha"])
    with pytest.raises(ModelError, match=r"at least one column"):
        compare(runs, [])
    other = make_series()
    other.units["airspeed"] = "ft/s"
    with pytest.raises(ModelError, match=r"'airspeed'.*different units.*'ft/s'"):
        compare({"a": make_series(), "b": other}, ["airspeed"])
    other.units["alpha"] = "deg"  # shown in degrees like 'rad': the same display unit
    assert compare({"a": make_series(), "b": other}, ["alpha"]).axes[0].get_ylabel() == (
        "alpha [deg]"
    )


def test_bode_returns_and_writes_the_first_order_response(tmp_path):
    """plot_bode draws |G| in dB and the phase of G(s) = a/(s + a) (closed form:
    -10 log10(1 + (w/a)^2) dB, -atan(w/a)), and writes the file it is given."""
    import control

    a = 2.0
    w = np.logspace(-2, 2, 50)
    path = tmp_path / "bode.png"
    fig = plot_bode({"G": {"first order": control.tf([a], [1, a])}}, path, omega=w)
    mag_ax, phase_ax = fig.axes[0], fig.axes[1]
    (mag_line,), (phase_line,) = mag_ax.get_lines(), phase_ax.get_lines()
    np.testing.assert_allclose(mag_line.get_ydata(), -10 * np.log10(1 + (w / a) ** 2),
                               atol=1e-12)
    np.testing.assert_allclose(phase_line.get_ydata(), -np.degrees(np.arctan(w / a)),
                               atol=1e-10)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
