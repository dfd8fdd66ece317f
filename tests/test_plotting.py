"""Every result draws itself: ``res.plot()``, the tables of a run, the figures' style."""

import numpy as np
import pytest
from matplotlib.figure import Figure

import omni_analysis as oa
from omni_analysis import plotting
from omni_analysis.plotting._style import COLORS, DPI, RADIUS_COLORS

from .figure_checks import legend_overlaps

P = oa.RobotParameters.paper()
REF = oa.paper_case(1)


@pytest.fixture(scope="module")
def runs():
    """Case 1 over 20 s, detailed (it slides after 12.7 s) and average."""
    return oa.simulate(P, REF, 20.0), oa.simulate(P, REF, 20.0, model="average")


def test_default_plot_shows_pose_velocity_inputs_and_radii(runs):
    res, avg = runs
    fig = res.plot(reference=REF, average=avg)
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels[:6] == ["x [m]", "y [m]", "θ [rad]", "v_x [m/s]", "v_y [m/s]", "ω [rad/s]"]
    assert labels[6] == "motor voltage u_i [V]" and "D_in 200 mm" in labels[7]
    assert fig.axes[-1].get_xlabel() == "time t [s]"
    assert legend_overlaps(fig) == []
    names = {t.get_text() for leg in fig.legends for t in leg.get_texts()}
    assert {"detailed (switched) model", "average model", "reference"} <= names
    assert {"a wheel sliding", "contact switch (any wheel)"} <= names


def test_signals_choose_the_panels(runs):
    res, _ = runs
    fig = res.plot(["omega", "L2", "u1", "mode", "angles"], events=False, sliding=False)
    assert [a.get_ylabel() for a in fig.axes] == [
        "ω [rad/s]",
        "L2 [mm]",
        "u1 [V]",
        "Table I mode [-]\n(0: a wheel slides)",
        "shaft angle φ_i [rad]",
    ]
    (omega,) = fig.axes[0].get_lines()
    np.testing.assert_array_equal(omega.get_ydata(), res.state("omega"))
    np.testing.assert_array_equal(
        fig.axes[1].get_lines()[0].get_ydata(), res.contact_radius[1] * 1e3
    )
    names = {t.get_text() for leg in fig.legends for t in leg.get_texts()}
    assert "contact switch (any wheel)" not in names and "a wheel sliding" not in names


def test_events_and_slides_are_marked(runs):
    res, _ = runs
    fig = res.plot(["omega"])
    ticks = [line for line in fig.axes[0].get_lines() if line.get_marker() == "|"]
    assert len(ticks) == 1 and len(ticks[0].get_xdata()) == sum(res.switch_counts)
    (band,) = fig.axes[0].collections
    assert band.get_label() == "a wheel sliding" and res.sliding  # Case 1 slides by 20 s


def test_radii_lanes_never_overlap(runs):
    res, _ = runs
    (lanes,) = res.plot(["radii"]).axes
    wheels = [line.get_ydata() for line in lanes.get_lines() if line.get_label().startswith("det")]
    assert len(wheels) == 3
    for i, y in enumerate(wheels):  # wheel i + 1 in [N-1-i, N-1-i + 0.8]
        assert np.all((y >= 2 - i - 1e-9) & (y <= 2 - i + 0.8 + 1e-9))


def test_path_and_reference_overlay(runs):
    res, avg = runs
    fig = res.plot("path", reference=REF, average=avg)
    (a,) = fig.axes
    assert (a.get_xlabel(), a.get_ylabel()) == ("x [m]", "y [m]")
    ref_line = next(line for line in a.get_lines() if line.get_label() == "reference")
    np.testing.assert_allclose(ref_line.get_xdata()[0], REF.pose(0.0)[0])
    assert legend_overlaps(fig) == []


def test_plot_draws_on_given_axes(runs):
    res, _ = runs
    outer = Figure()
    axes = outer.subplots(2, 1)
    assert res.plot(["x", "y"], ax=axes) is outer
    with pytest.raises(ValueError, match="ax: this figure needs 2 matplotlib Axes; got 1"):
        res.plot(["x", "y"], ax=axes[:1])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"signals": ["speed"]}, "signals: unknown signal 'speed'"),
        ({"signals": []}, "signals: name at least one signal"),
        ({"average": "avg"}, "average must be a SimulationResult"),
        ({"reference": 1.0}, "reference must be a Reference"),
    ],
)
def test_plot_rejects_bad_arguments(runs, kwargs, message):
    with pytest.raises(ValueError, match=message):
        runs[0].plot(**kwargs)


def test_time_response_keeps_the_chosen_signals(runs):
    res, _ = runs
    resp = res.to_time_response(["theta", "L3"])
    assert resp.output_labels == ["theta", "L3"]
    np.testing.assert_array_equal(resp.outputs[1], res.contact_radius[2])
    assert resp.to_pandas().shape[0] == res.time.size  # python-control's own table works
    with pytest.raises(ValueError, match="signals: expected names among"):
        res.to_time_response(["L4"])


def test_pandas_tables_agree_with_the_result(runs):
    res, _ = runs
    frame = res.to_pandas()
    assert list(frame.columns) == [
        "time", *res.state_labels, "u1", "u2", "u3", "L1", "L2", "L3", "mode",
        "sliding1", "sliding2", "sliding3",
    ]  # fmt: skip
    np.testing.assert_array_equal(frame["L2"], res.contact_radius[1])
    events = res.to_pandas("events")
    assert len(events) == len(res.events) and events["kind"].iloc[0] == res.events[0].kind
    slides = res.to_pandas("sliding")
    assert len(slides) == len(res.sliding) > 0
    for s in res.sliding:  # while a wheel slides its radius is strictly between the two
        inside = (frame.time > s.start) & (frame.time < s.end)
        assert frame.loc[inside, f"sliding{s.wheel}"].all()
        L = frame.loc[inside, f"L{s.wheel}"]
        assert ((L > P.D_in) & (L < P.D_out)).all()
    flags = frame[["sliding1", "sliding2", "sliding3"]].to_numpy().any(axis=1)
    assert (frame["mode"].to_numpy()[flags] == 0).all()  # mode 0 while any wheel slides
    with pytest.raises(ValueError, match="table must be 'signals', 'events' or 'sliding'"):
        res.to_pandas("modes")


def test_plot_kinds_list_the_figures(runs):
    res, _ = runs
    assert plotting.plot_kinds(res) == ("signals", "path")
    with pytest.raises(TypeError, match="there is no figure of a str"):
        plotting.plot("result")
    with pytest.raises(ValueError, match=r"kind: a SimulationResult draws \['path', 'signals'\]"):
        plotting.plot(res, "bode")


def test_every_figure_uses_one_palette(runs):
    res, _ = runs
    fig = res.plot(["inputs"])
    colors = [line.get_color() for line in fig.axes[0].get_lines() if line.get_label()[0] == "u"]
    styles = [
        line.get_linestyle() for line in fig.axes[0].get_lines() if line.get_label()[0] == "u"
    ]
    assert colors == list(COLORS[:3]) and len(set(styles)) == 3  # colour and line style differ
    assert set(RADIUS_COLORS.values()) <= set(COLORS)


def test_saved_figures_are_150_dpi_png_or_svg(runs, tmp_path):
    from PIL import Image

    fig = runs[0].plot(["omega"])
    plotting.save_figure(fig, tmp_path / "w.png")
    plotting.save_figure(fig, tmp_path / "w.svg")
    with Image.open(tmp_path / "w.png") as im:
        assert im.size == (round(fig.get_figwidth() * DPI), round(fig.get_figheight() * DPI))
    svg = (tmp_path / "w.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "ω [rad/s]" in svg  # text kept as text
    again = runs[0].plot(["omega"])  # the same figure drawn again gives the same file
    assert plotting.figure_bytes(again, "svg") == plotting.figure_bytes(
        runs[0].plot(["omega"]), "svg"
    )
    with pytest.raises(ValueError, match="format must be one of"):
        plotting.save_figure(fig, tmp_path / "w.pdf")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.png", "w.svg"]  # nothing half


def test_legend_check_sees_a_legend_over_data():
    fig = Figure(layout="constrained")
    a = fig.subplots()
    a.plot(np.linspace(0, 1, 50), np.linspace(0, 1, 50), label="a diagonal")
    a.axhline(0.5, label="a level")
    a.legend(loc="center")  # right on both lines
    assert legend_overlaps(fig)
    a.get_legend().remove()
    fig.legend(loc="outside lower center")
    assert legend_overlaps(fig) == []


def test_stacked_draws_one_panel_per_result(runs):
    res, avg = runs
    fig = plotting.stacked([res, avg], "signals", signals=["omega"], titles=["det", "avg"])
    assert [a.get_title(loc="left") for a in fig.axes] == ["det", "avg"]
    assert len(fig.legends) == 1 and all(a.get_legend() is None for a in fig.axes)
    with pytest.raises(ValueError, match="titles: give one per result"):
        plotting.stacked([res], titles=["a", "b"])


def test_results_below_the_plotting_layer_name_it_only_through_one_module():
    """The results' ``.plot()`` load the plotting layer by name, through ``_plotting`` alone
    (no module below it imports it: tests/test_layers.py)."""
    from pathlib import Path

    root = Path(oa.__file__).parent
    below = {"model", "simulation", "lmi", "control", "certify", "studies"}
    below |= {"_lazy.py", "_files.py", "_repr.py", "_plotting.py"}
    naming = sorted(
        p.relative_to(root).as_posix()
        for p in root.rglob("*.py")
        if p.relative_to(root).parts[0] in below and '"omni_analysis.plotting"' in p.read_text()
    )
    assert naming == ["_plotting.py"]


def test_a_closed_loop_run_plots_its_applied_voltages():
    """The README's closed loop: a sampled controller, the voltages it applied on one panel."""
    law = oa.computed_torque(P, REF, model="switching", dt=0.01)
    x0 = REF.initial_state((0, 0, 0)) + np.r_[0.05, np.zeros(8)]
    closed = oa.simulate(P, None, 2.0, initial_state=x0, controller=law, saturation=24.0)
    fig = closed.plot(["pose", "inputs"], reference=REF)
    assert legend_overlaps(fig) == [] and len(fig.axes) == 4
    volts = [line.get_ydata() for line in fig.axes[3].get_lines() if line.get_label()[0] == "u"]
    np.testing.assert_array_equal(volts, closed.inputs)
