"""Design studies: Monte-Carlo over the wheel angles, the best constant radius, the report."""

from __future__ import annotations

import numpy as np
import pytest

from omni_analysis import RobotParameters, inverse_dynamics_input, paper_case, simulate
from omni_analysis.reporting import strict_json
from omni_analysis.reporting.design_md import design_report, design_summary
from omni_analysis.simulation.results import sample
from omni_analysis.studies.design import wheel_angle_study
from omni_analysis.studies.design_maps import paper_design_maps
from omni_analysis.studies.design_radius import (
    RADIUS_TOLERANCE,
    constant_trajectory,
    kinematic_radius,
    lever_arm_drift,
    minimise,
    position_error,
)
from omni_analysis.studies.sensitivity import sensitivity_study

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


def _scan(objective, lo, hi, step=2e-5):
    radii = np.arange(lo, hi + step / 2, step)
    values = np.array([objective(L) for L in radii])
    return radii[int(np.argmin(values))], float(values.min())


def test_the_best_radius_of_a_run_is_the_minimum_a_fine_scan_finds(study):
    """Brent's result against a brute-force scan at 0.02 mm around it: within 0.1 mm (the
    tolerance), and no scanned radius does better by more than the error's slope allows."""
    grid = np.linspace(0.0, 30.0, 3001)
    u = inverse_dynamics_input(P, paper_case(1))
    det = sample(simulate(P, u, 30.0, timepts=grid), grid)[:2]
    choice = study.paper_choice
    assert P.D_in < choice.radius < P.D_out and choice.radius != P.L_average

    def error(L):
        return position_error(det, constant_trajectory(P, u, grid, L))

    assert choice.error == pytest.approx(error(choice.radius), rel=1e-12)
    radius, value = _scan(error, choice.radius - 5e-4, choice.radius + 5e-4)
    assert abs(radius - choice.radius) <= RADIUS_TOLERANCE
    assert choice.error <= value * (1 + 1e-3)
    assert choice.error < choice.average_error  # it buys error against the paper's radius
    assert choice.average_error == pytest.approx(study.paper["position_error"], rel=1e-9)


def test_the_robust_radius_minimises_the_statistic_over_the_draws(study):
    grid = np.linspace(0.0, 30.0, 3001)
    u = inverse_dynamics_input(P, paper_case(1))
    paths = [
        sample(simulate(P, u, 30.0, wheel_angles=phi, timepts=grid), grid)[:2]
        for phi in study.wheel_angles
    ]
    for stat, fn in (("max", np.max), ("p95", lambda e: np.percentile(e, 95))):
        radius, value = study.robust_radius(stat)

        def objective(L, fn=fn):
            path = constant_trajectory(P, u, grid, L)
            return float(fn([position_error(x, path) for x in paths]))

        assert value == pytest.approx(objective(radius), rel=1e-12)
        scanned, best = _scan(objective, radius - 4e-4, radius + 4e-4, step=4e-5)
        assert abs(scanned - radius) <= RADIUS_TOLERANCE + 4e-5
        assert value <= best * (1 + 1e-3)
        assert value <= study.robust[stat].average_error + 1e-12
    best = study.best_radius
    assert np.all((best >= P.D_in) & (best <= P.D_out))
    assert np.all(study.best_errors <= study.error_by_radius.min(axis=1) + 1e-12)
    with pytest.raises(ValueError, match="statistic"):
        study.robust_radius("mean")


def test_the_kinematic_radius_is_the_least_squares_fit_of_the_wheel_speeds():
    """Against an independent fit: wheel speeds by finite differences of the shaft angles,
    ``R phi' - cos(psi) vx - sin(psi) vy = L omega`` solved for one L by lstsq."""
    grid = np.linspace(0.0, 30.0, 30001)
    u = inverse_dynamics_input(P, paper_case(2))
    res = simulate(P, u, 30.0, timepts=grid)
    x = sample(res, grid)
    rates = np.gradient(x[6:], grid, axis=1)
    lhs = P.R * rates - np.cos(P.psi)[:, None] * x[3] - np.sin(P.psi)[:, None] * x[4]
    omega = np.broadcast_to(x[5], lhs.shape)
    fitted = np.linalg.lstsq(omega.reshape(-1, 1), lhs.reshape(-1), rcond=None)[0][0]
    assert kinematic_radius(res, grid) == pytest.approx(fitted, abs=2e-4)
    assert abs(kinematic_radius(res, grid) - P.L_average) > 1e-3  # not the average by another name


def test_the_lever_arm_drift_is_the_wheels_rolling_beyond_the_average_geometry():
    """Independent check through the shaft angles the simulator integrates: from
    ``R phi_i' = d_i . v + L_i omega``, the drift's integral equals
    ``R (phi_i - phi_i(0)) - int d_i . v - L_a (theta - theta(0))``, here with a slide."""
    grid = np.linspace(0.0, 14.0, 14001)  # Case 1: a wheel slides
    res = simulate(P, paper_case(1), 14.0, wheel_angles=[0.1, 0.3, 0.5], timepts=grid)
    assert res.sliding, "the run should include a slide"
    x, t = res.states, res.time  # every event time among them: the kinks of d . v are nodes
    rolled = np.column_stack([np.cos(P.psi), np.sin(P.psi)]) @ x[3:5]  # d_i . v, (N, T)
    steps = 0.5 * (rolled[:, 1:] + rolled[:, :-1]) * np.diff(t)
    along = np.concatenate([np.zeros((P.n_wheels, 1)), np.cumsum(steps, axis=1)], axis=1)
    drift = P.R * (x[6:] - x[6:, :1]) - along - P.L_average * (x[2] - x[2, 0])
    expected = np.abs(drift).max(axis=1)
    assert lever_arm_drift(res) == pytest.approx(expected, rel=1e-4)
    assert expected.min() > 1e-3  # the wheels did drift (not a comparison of zeros)
    constant = simulate(P, paper_case(1), 14.0, model="constant:0.25")
    assert np.abs(lever_arm_drift(constant)).max() < 1e-15  # the average geometry drifts not


def test_minimise_keeps_the_grid_point_when_the_bracket_holds_nothing_lower():
    radii = np.linspace(0.0, 1.0, 11)
    calls = []

    def v_shape(L):
        calls.append(L)
        return abs(L - 0.5)

    radius, value, n = minimise(v_shape, radii, np.array([v_shape(L) for L in radii]))
    assert radius == pytest.approx(0.5, abs=RADIUS_TOLERANCE) and value <= 1e-4
    assert n == len(calls) - len(radii)  # the evaluations it reports are the ones it made
    radius, _, _ = minimise(lambda L: (L - 0.73) ** 2, radii, (radii - 0.73) ** 2)
    assert radius == pytest.approx(0.73, abs=RADIUS_TOLERANCE)


def test_the_study_refuses_absurd_sizes():
    with pytest.raises(ValueError, match="draws"):
        wheel_angle_study(P, 1, draws=0)
    with pytest.raises(ValueError, match="n_radii"):
        wheel_angle_study(P, 1, draws=2, n_radii=10**6)
    with pytest.raises(ValueError, match="paper case"):
        wheel_angle_study(P, 3, draws=2)
    with pytest.raises(ValueError, match="size"):
        paper_design_maps(P, 100)


def test_maps_and_report_render_and_are_strict_json(study):
    maps = paper_design_maps(P, 2, draws=2)
    sens = sensitivity_study(P, base_samples=8, max_samples=8)
    assert [m.median.value.shape for m in maps] == [(2, 2), (2, 2), (2, 2)]
    figures = {"distribution": "d.png", "radius": "r.png", "sensitivity": "s.png", "drift": "l.png"}
    text = design_report(
        P, [study], maps, sens, figures | {m.title: f"{i}.png" for i, m in enumerate(maps)}
    )
    assert text.startswith("# Design studies") and "## The answers" in text
    for fig in (study.plot("distribution"), study.plot("radius"), maps[0].plot(), sens.plot()):
        assert readable(fig) == []
    assert maps[0].plot().axes[0].get_xlabel() == maps[0].x_name
    assert "φ(0) = 0 is" in text and "s.png" in text and "(l.png)" in text
    summary = strict_json(design_summary(P, [study], maps, sens))
    assert summary["wheel_angles"]["case 1"]["draws"] == 6
    assert summary["sensitivity"]["runs"] == 72
    assert set(summary["effects"]) == {"D_in/D_out", "switches per turn"}
