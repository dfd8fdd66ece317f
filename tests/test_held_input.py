"""Voltages held between samples (a zero-order hold, as drives log them), in both cores."""

from __future__ import annotations

import numpy as np
import pytest

import omni_analysis as oa

from .helpers import assert_same_run

P = oa.RobotParameters.paper()


@pytest.fixture(scope="module")
def held():
    rng = np.random.default_rng(1)
    T = np.concatenate([[0.0], np.cumsum(rng.uniform(0.005, 0.015, 150))])  # not uniform
    U = rng.uniform(-12.0, 12.0, (3, T.size))
    return T, U


def _at(res, T):
    idx = np.searchsorted(res.time, T, side="left")
    np.testing.assert_array_equal(res.time[idx], T)
    return res.states[:, idx]


def test_held_input_runs_the_same_in_both_cores(held):
    T, U = held
    u = oa.held_input(T, U)
    ref, fast = (
        oa.simulate(P, u, T[-1], timepts=T, wheel_angles=[0.1, 0.2, 0.3], core=core)
        for core in ("python", "compiled")
    )
    assert len(ref.events) > 5  # the wheels switch within the run
    assert_same_run(ref, fast)


def test_held_input_equals_a_chain_of_constant_voltage_runs(held):
    """Independent check: one simulation per sample interval, each with constant voltages."""
    T, U = held
    res = oa.simulate(P, oa.held_input(T, U), T[-1], timepts=T, wheel_angles=[0.1, 0.2, 0.3])
    state, chained = None, [res.states[:, 0]]
    for k in range(T.size - 1):
        piece = oa.simulate(
            P,
            U[:, k],
            T[k + 1] - T[k],
            initial_state=state,
            wheel_angles=[0.1, 0.2, 0.3] if state is None else None,
        )
        state = piece.states[:, -1]
        chained.append(state)
    np.testing.assert_allclose(_at(res, T), np.array(chained).T, atol=1e-8, rtol=0)
    # the recorded input is the held sample, not an interpolation between samples
    mid = 0.5 * (T[3] + T[4])
    np.testing.assert_array_equal(oa.held_input(T, U)(mid), U[:, 3])


def test_held_input_is_held_before_the_first_and_after_the_last_sample():
    u = oa.held_input([1.0, 2.0], np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]))
    assert u(0.0).tolist() == [1.0, 3.0, 5.0] and u(9.0).tolist() == [2.0, 4.0, 6.0]
    assert u(1.999999).tolist() == [1.0, 3.0, 5.0] and u(2.0).tolist() == [2.0, 4.0, 6.0]


@pytest.mark.parametrize(
    ("times", "voltages", "match"),
    [
        ([0.0, 1.0], np.ones((3, 3)), r"expected \(N, 2\) to match times"),
        ([0.0, 0.0], np.ones((3, 2)), r"strictly increasing; times\[1\]"),
        ([0.0, np.nan], np.ones((3, 2)), "must be finite"),
        ([[0.0, 1.0]], np.ones((3, 2)), "1-D array of sample times"),
        ([0.0, 1.0], [["a", "b"]] * 3, "voltages must be an array of real numbers"),
    ],
)
def test_bad_held_input_is_refused_naming_the_argument(times, voltages, match):
    with pytest.raises(ValueError, match=match):
        oa.held_input(times, voltages)


def test_a_held_input_for_another_number_of_wheels_is_refused():
    u = oa.held_input([0.0, 1.0], np.ones((4, 2)))
    with pytest.raises(ValueError, match="drives 4 motors; the robot has 3 wheels"):
        oa.simulate(P, u, 1.0)
