"""Design studies: Monte-Carlo over the wheel angles, the best constant radius, design maps."""

from __future__ import annotations

import numpy as np
import pytest

from omni_analysis import RobotParameters, inverse_dynamics_input, paper_case, simulate
from omni_analysis.reporting import strict_json
from omni_analysis.reporting.design_md import design_report, design_summary
from omni_analysis.simulation.results import sample
from omni_analysis.studies.design import design_map, paper_design_maps, wheel_angle_study

from .figure_checks import readable

P = RobotParameters.paper()


@pytest.fixture(scope="module")
def study():
    return wheel_angle_study(P, 1, draws=6, seed=3, n_radii=5)


def test_each_draw_is_an_independent_detailed_against_average_run(study):
    assert study.wheel_angles.shape == (6, 3)
    assert study.wheel_angles.min() >= 0 and study.wheel_angles.max() < 2 * P.sector_width
    phi = study.wheel_angles[4]
    grid = np.linspace(0.0, 30.0, 3001)
    u = inverse_dynamics_input(P, paper_case(1))
    det = sample(simulate(P, u, 30.0, wheel_angles=phi, timepts=grid, core="python"), grid)
    avg = sample(simulate(P, u, 30.0, model="average", timepts=grid, core="python"), grid)
    expected = np.hypot(*(det[:2] - avg[:2])).max()
    assert study.position_error[4] == pytest.approx(expected, rel=1e-6)
    # the average radius is the middle of the five radii compared: its column is that error
    np.testing.assert_allclose(study.error_by_radius[:, 2], study.position_error, rtol=1e-9)
    assert study.paper["position_error"] == pytest.approx(0.0358, abs=5e-4)  # the report's


def test_best_and_robust_radii_come_from_the_error_table(study):
    best = study.best_radius
    assert np.all((best >= P.D_in) & (best <= P.D_out))
    k = np.argmin(study.error_by_radius, axis=1)
    np.testing.assert_array_equal(best, study.radii[k])
    _, worst = study.robust_radius("max")
    assert worst == pytest.approx(study.error_by_radius.max(axis=0).min())
    assert worst <= study.position_error.max() + 1e-12  # never worse than the average radius
    with pytest.raises(ValueError, match="statistic"):
        study.robust_radius("mean")


def test_the_study_refuses_absurd_sizes():
    with pytest.raises(ValueError, match="draws"):
        wheel_angle_study(P, 1, draws=0)
    with pytest.raises(ValueError, match="n_radii"):
        wheel_angle_study(P, 1, draws=2, n_radii=10**6)
    with pytest.raises(ValueError, match="paper case"):
        wheel_angle_study(P, 3, draws=2)
    with pytest.raises(ValueError, match="size"):
        paper_design_maps(P, 100)


def test_a_map_cell_is_the_open_loop_error_of_its_design():
    dmap = design_map(
        "ratio",
        "speed [m/s]",
        np.array([0.2]),
        "D_in / D_out",
        np.array([2 / 3]),
        lambda v, r: (P, paper_case(1)),
    )
    grid = np.linspace(0.0, 30.0, 3001)
    u = inverse_dynamics_input(P, paper_case(1))
    det = sample(simulate(P, u, 30.0, timepts=grid), grid)
    avg = sample(simulate(P, u, 30.0, model="average", timepts=grid), grid)
    assert dmap.error[0, 0] == pytest.approx(np.hypot(*(det[:2] - avg[:2])).max(), rel=1e-12)
    assert dmap.failures == 0 and dmap.switches_per_s[0, 0] > 5


def test_maps_and_report_render_and_are_strict_json(study):
    maps = paper_design_maps(P, 2)
    assert [m.error.shape for m in maps] == [(2, 2), (2, 2), (2, 2)]
    text = design_report(
        [study],
        maps,
        {"distribution": "d.png", "radius": "r.png"}
        | {m.title: f"{i}.png" for i, m in enumerate(maps)},
    )
    assert "# Design studies" in text
    for fig in (study.plot("distribution"), study.plot("radius"), maps[0].plot()):
        assert readable(fig) == []
    assert maps[0].plot().axes[0].get_xlabel() == maps[0].x_name
    assert "φ(0) = 0 is" in text
    summary = strict_json(design_summary([study], maps))
    assert summary["wheel_angles"]["case 1"]["draws"] == 6
