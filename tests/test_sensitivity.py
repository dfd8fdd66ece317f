"""Sobol' indices of the average model's error: the design space, the groups, the sample that
grows until the leading indices are resolved, failed runs."""

from __future__ import annotations

import numpy as np
import pytest

from omni_analysis import RobotParameters, inverse_dynamics_input, simulate
from omni_analysis.model.references import CircleReference
from omni_analysis.simulation.results import sample
from omni_analysis.studies import sensitivity
from omni_analysis.studies.sensitivity import GROUPS, design_space, error_at, sensitivity_study

P = RobotParameters.paper()
SPACE = design_space(P)
LOW = np.array([s[2] for s in SPACE])
SPAN = np.array([s[3] - s[2] for s in SPACE])


def _share(point, k):
    return (point[k] - LOW[k]) / SPAN[k]


def test_a_point_of_the_design_space_is_the_robot_and_circle_it_names():
    # D_in/D_out 0.6, mean radius 0.22 m, 0.3 m/s, 0.4 rad/s, m 30 kg, Iv 1.2, switches share
    # 0.5 -> 2 (2 + 7) = 18 per turn, wheel phases 0.1, 0.5, 0.9 of the contact period
    point = np.array([0.6, 0.22, 0.3, 0.4, 30.0, 1.2, 0.5, 0.1, 0.5, 0.9])
    robot = P.replace(
        D_in=2 * 0.22 * 0.6 / 1.6, D_out=2 * 0.22 / 1.6, m=30.0, Iv=1.2, switches_per_turn=18
    )
    ref = CircleReference(1.0, 0.3, 0.4)
    grid = np.linspace(0.0, 30.0, 3001)
    u = inverse_dynamics_input(robot, ref)
    phi = np.array([0.1, 0.5, 0.9]) * 2 * (2 * np.pi / 18)  # period 2 w, w = 2 pi / 18
    det = simulate(robot, u, 30.0, wheel_angles=phi, timepts=grid, core="python")
    avg = simulate(robot, u, 30.0, model="average", timepts=grid, core="python")
    expected = np.hypot(*(sample(det, grid)[:2] - sample(avg, grid)[:2])).max()
    assert error_at(P, point) == pytest.approx(expected, rel=1e-6)


def _additive(robot, point):
    # log(error) = 4 s_ratio + 2 s_rotation: first-order = total indices 0.8 and 0.2
    return float(np.exp(4 * _share(point, 0) + 2 * _share(point, 3)))


def test_the_indices_of_a_known_model_are_its_analytic_variance_shares(monkeypatch):
    monkeypatch.setattr(sensitivity, "error_at", _additive)
    st = sensitivity_study(P, base_samples=1024, max_samples=1024)
    ix = st.log_error
    expected = dict.fromkeys(GROUPS, 0.0) | {"D_in/D_out": 0.8, "rotation rate": 0.2}
    for k, g in enumerate(GROUPS):
        assert abs(ix.total[k] - expected[g]) <= max(ix.total_ci[k], 0.01), g
        assert abs(ix.first[k] - expected[g]) <= max(ix.first_ci[k], 0.03), g
    assert ix.leading == ("D_in/D_out",)
    assert abs(ix.total_sum - 1.0) <= ix.total_sum_ci
    assert st.resolved and st.runs == 1024 * (len(GROUPS) + 2)


def test_the_sample_doubles_until_resolved_and_runs_each_point_once(monkeypatch):
    calls = []
    rng = np.random.default_rng(0)

    def noise(robot, point):  # nothing to resolve: the sample grows to its cap
        calls.append(point.copy())
        return float(np.exp(rng.normal()))

    monkeypatch.setattr(sensitivity, "error_at", noise)
    st = sensitivity_study(P, base_samples=8, max_samples=32)
    assert st.base_samples == 32 and not st.resolved and st.log_error.leading == ()
    assert len(calls) == st.runs == 32 * (len(GROUPS) + 2)  # 72 + 72 + 144, none twice
    assert np.array_equal(np.array(calls), st.points)


def test_a_failed_run_drops_its_block_and_is_counted(monkeypatch):
    def failing(robot, point):
        return float("nan") if _share(point, 1) < 0.1 else _additive(robot, point)

    monkeypatch.setattr(sensitivity, "error_at", failing)
    st = sensitivity_study(P, base_samples=256, max_samples=256)
    assert st.failures == int(np.sum(np.isnan(st.errors))) > 0
    assert np.all(np.isfinite(st.log_error.total))
    assert st.summary()["failures"] == st.failures


def test_the_study_refuses_sample_sizes_it_cannot_use():
    with pytest.raises(ValueError, match="base_samples must be a power of 2"):
        sensitivity_study(P, base_samples=100)
    with pytest.raises(ValueError, match="max_samples"):
        sensitivity_study(P, base_samples=64, max_samples=32)


@pytest.mark.slow
def test_the_reports_default_size_resolves_the_leading_indices():
    from omni_analysis.reporting.analyses import DESIGN_SIZES

    size = DESIGN_SIZES["report"]
    st = sensitivity_study(P, base_samples=size.sobol_samples, max_samples=size.sobol_max)
    assert st.resolved and "D_in/D_out" in st.log_error.leading
    assert st.failures == 0
    # the wheel angles (chance) are not what drives the error over this design space
    assert "initial wheel angles" not in st.log_error.leading


def test_the_intervals_are_the_same_on_every_run_of_a_seed(monkeypatch):
    monkeypatch.setattr(sensitivity, "error_at", _additive)
    first = sensitivity_study(P, base_samples=64, max_samples=64, seed=0)
    again = sensitivity_study(P, base_samples=64, max_samples=64, seed=0)  # global RNG moved on
    assert np.array_equal(first.log_error.total_ci, again.log_error.total_ci)
    assert first.log_error.total_sum_ci == again.log_error.total_sum_ci
    with pytest.raises(ValueError, match="seed"):
        sensitivity_study(P, seed=-1)
