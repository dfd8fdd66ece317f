"""Maps of the design: a Monte-Carlo over the initial wheel angles in every cell, with common
random numbers, bootstrap intervals and marks, on any executor."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from omni_analysis import RobotParameters, inverse_dynamics_input, simulate
from omni_analysis.model.references import CircleReference
from omni_analysis.reporting.design_maps_md import ordered_pairs
from omni_analysis.simulation.errors import SimulationError
from omni_analysis.simulation.results import sample
from omni_analysis.studies import design_maps
from omni_analysis.studies.design_maps import MapEstimate, design_map, paper_design_maps
from omni_analysis.studies.design_radius import lever_arm_drift

from .helpers import dask_local_client

P = RobotParameters.paper()
CIRCLE = CircleReference(1.0, 0.2094, 0.3142)


def _ratio(r: float) -> RobotParameters:
    return P.replace(D_in=0.5 * r / (1 + r), D_out=0.5 / (1 + r))


def test_every_cell_runs_the_same_phases_scaled_by_its_own_contact_period():
    dmap = design_map(
        "switches",
        "speed [m/s]",
        [0.2094],
        "switches per turn [-]",
        [4.0, 8.0],
        lambda v, s: (P.replace(switches_per_turn=int(s)), CIRCLE),
        draws=2,
        seed=5,
    )
    grid = np.linspace(0.0, 30.0, 3001)
    for j, spt in enumerate((4, 8)):
        robot = P.replace(switches_per_turn=spt)
        u = inverse_dynamics_input(robot, CIRCLE)
        avg = sample(simulate(robot, u, 30.0, model="average", timepts=grid, core="python"), grid)
        for k in range(2):
            phi = dmap.phases[k] * 2 * robot.sector_width  # the same phases, this cell's period
            det = simulate(robot, u, 30.0, wheel_angles=phi, timepts=grid, core="python")
            expected = np.hypot(*(sample(det, grid)[:2] - avg[:2])).max()
            assert dmap.errors[j, 0, k] == pytest.approx(expected, rel=1e-6)
            assert dmap.drift[j, 0, k] == pytest.approx(lever_arm_drift(det).max(), rel=1e-6)
    assert np.array_equal(dmap.phases, np.random.default_rng(5).uniform(0, 1, (2, 3)))
    assert dmap.median.value[0, 0] == pytest.approx(np.median(dmap.errors[0, 0]))
    assert dmap.failures == 0
    # the same shaft motion crosses twice as many switching angles with twice the switches
    rate = dmap.switches_per_s[:, 0]
    assert rate[1] / rate[0] == pytest.approx(2.0, rel=0.05)


def _ratio_column(**options):
    """D_in/D_out 0.5, 0.725, 0.95 at Case 1's speed, 12 draws per cell."""
    return design_map(
        "ratio",
        "speed [m/s]",
        [0.2094],
        "D_in / D_out [-]",
        [0.5, 0.725, 0.95],
        lambda v, r: (_ratio(r), CIRCLE),
        draws=12,
        **options,
    )


@pytest.fixture(scope="module")
def ratio_column():
    return _ratio_column()


def test_the_error_falls_with_d_in_over_d_out_wherever_the_intervals_resolve(ratio_column):
    # physics: the nearer D_in/D_out is to 1, the smaller the radius ripple the average
    # model leaves out; both neighbouring pairs' intervals are apart, both fall
    assert ordered_pairs(ratio_column.median, axis=0) == (2, 0, 2)
    assert ordered_pairs(ratio_column.p95, axis=0)[1] == 0
    m = ratio_column.median
    assert np.all(m.low <= m.value) and np.all(m.value <= m.high)


def test_maps_run_on_any_executor_with_the_same_numbers(ratio_column):
    with ThreadPoolExecutor(2) as pool:
        again = _ratio_column(executor=pool)
    assert np.array_equal(again.errors, ratio_column.errors)
    assert np.array_equal(again.p95.high, ratio_column.p95.high)


def test_a_cell_is_marked_when_its_interval_is_wider_than_a_quarter_of_its_value():
    value = np.array([[10.0, 10.0, np.nan]])
    est = MapEstimate(
        "median", value, np.array([[8.0, 9.0, np.nan]]), np.array([[11.0, 11.0, np.nan]])
    )
    assert est.wide().tolist() == [[True, False, False]]
    assert est.summary()["ci95"] == [[[8.0, 11.0], [9.0, 11.0], None]]


def test_a_failed_run_leaves_its_draw_out_and_is_counted(monkeypatch):
    real = design_maps.simulate

    def failing(robot, u, t, **kw):
        if kw.get("wheel_angles") is not None and kw["wheel_angles"][0] < 0.3:
            raise SimulationError("budget")
        return real(robot, u, t, **kw)

    monkeypatch.setattr(design_maps, "simulate", failing)
    dmap = design_map(
        "f",
        "x [-]",
        [0.2094],
        "y [-]",
        [0.3142],
        lambda v, b: (P, CircleReference(1.0, v, b)),
        draws=6,
        seed=1,
    )
    failed = dmap.phases[:, 0] * 2 * P.sector_width < 0.3
    assert 0 < failed.sum() < 5 and dmap.failures == failed.sum()
    assert (
        np.isnan(dmap.errors[0, 0][failed]).all() and np.isfinite(dmap.errors[0, 0][~failed]).all()
    )
    assert dmap.median.value[0, 0] == pytest.approx(np.median(dmap.errors[0, 0][~failed]))


def test_maps_refuse_what_they_cannot_run():
    cell = lambda v, r: (P, CIRCLE)  # noqa: E731
    with pytest.raises(ValueError, match="draws"):
        design_map("m", "x", [1.0], "y", [1.0], cell, draws=1)
    with pytest.raises(ValueError, match="non-empty"):
        design_map("m", "x", [], "y", [1.0], cell)
    with pytest.raises(ValueError, match="size"):
        paper_design_maps(P, 100)
    four = P.replace(psi=(0.0, 1.5708, 3.1416, 4.7124))
    with pytest.raises(ValueError, match="same number of wheels"):
        design_map(
            "m", "x", [1.0, 2.0], "y", [1.0], lambda v, r: (P if v < 1.5 else four, CIRCLE), draws=2
        )


@pytest.mark.slow
def test_a_dask_cluster_runs_the_maps_with_the_same_numbers(ratio_column):
    with dask_local_client() as client:
        on_dask = _ratio_column(executor=client.get_executor())
    assert np.array_equal(on_dask.errors, ratio_column.errors)


def test_the_drift_explains_the_ratio_columns_errors(ratio_column):
    """The lever-arm drift is ``(L_i - L_a) omega`` integrated: it grows with ``D_out - D_in``
    (here 167, 80 and 13 mm), and it ranks the cells as the error does."""
    from scipy.stats import spearmanr

    medians = np.median(ratio_column.drift[:, 0], axis=1)
    assert np.all(np.diff(medians) < 0) and medians[-1] > 1e-3
    explained = ratio_column.drift_explanation()
    rho = spearmanr(ratio_column.median.value[:, 0], medians).statistic
    assert explained["spearman_rho"] == pytest.approx(rho) == 1.0 and explained["cells"] == 3
    assert explained["median"] == [[m] for m in medians.tolist()]
    lo, mid, hi = explained["error_over_drift"]
    ratios = ratio_column.median.value[:, 0] / medians
    assert (lo, mid, hi) == pytest.approx((ratios.min(), np.median(ratios), ratios.max()))


def test_the_drift_figure_shows_every_rotating_cell_against_its_drift(ratio_column):
    from .figure_checks import readable

    fig = ratio_column.plot("drift")
    (a,) = fig.axes
    assert readable(fig) == []
    assert (a.get_xscale(), a.get_yscale()) == ("log", "log")
    assert "[mm]" in a.get_xlabel() and "[mm]" in a.get_ylabel()
    (points, *_), (equal,) = a.containers[0], a.get_lines()[-1:]
    drift = np.median(ratio_column.drift[:, 0], axis=1) * 1e3
    assert np.allclose(np.sort(points.get_xdata()), np.sort(drift))  # the three cells, in mm
    assert np.allclose(points.get_ydata(), ratio_column.median.value[:, 0] * 1e3)
    assert equal.get_label() == "error = drift"
    assert "Spearman ρ = 1.00; 3 of 3 cells" in a.get_title(loc="left")
