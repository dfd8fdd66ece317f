"""State feedback in the loop of the event-accurate simulator (issue 9, first part)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from omni_analysis import (
    RobotParameters,
    average_system,
    inverse_dynamics_input,
    mode_system,
    paper_case,
    simulate,
    wheel_jacobian,
)
from omni_analysis.linearization import trim_input

P = RobotParameters.paper()


def _velocity_feedback(gain):
    """Velocity regulation ``u = -gain * J_a V``: each motor opposes its wheel's surface speed
    (``B2 u = -gain p2 J^T J_a V``, dissipative for gain > 0)."""
    J = wheel_jacobian((P.L_average,) * 3, P)

    def k(t, x):
        return -gain * (J @ x[3:6])

    return k


def test_zero_controller_reproduces_the_open_loop_run_exactly():
    u = inverse_dynamics_input(paper_case(1), P)
    open_loop = simulate(P, u, 30.0)
    closed = simulate(P, u, 30.0, controller=lambda t, x: np.zeros(3))
    assert [(e.kind, e.wheel, e.mode_after) for e in closed.events] == [
        (e.kind, e.wheel, e.mode_after) for e in open_loop.events
    ]
    np.testing.assert_allclose(closed.time, open_loop.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(closed.states, open_loop.states, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(closed.inputs, open_loop.inputs)
    np.testing.assert_array_equal(closed.feedforward, open_loop.inputs)
    assert open_loop.feedforward is None and closed.time_saturated == 0.0


@pytest.mark.parametrize("model", ["average", "mode:3"])
def test_state_feedback_equals_an_independent_integration(model):
    """Smooth models: the closed loop integrated by scipy on python-control's update function."""
    k = _velocity_feedback(20.0)
    u_ff = np.array([3.0, -2.0, 1.0])
    x0 = np.array([0.0, 0.0, 0.3, 0.4, -0.2, 1.0, 0.0, 0.0, 0.0])
    res = simulate(P, u_ff, 2.0, model=model, initial_state=x0, controller=k, rtol=1e-12)
    sys_ = average_system(P) if model == "average" else mode_system(3, P)

    def f(t, x):
        return sys_.dynamics(t, x, u_ff + k(t, x))

    ref = solve_ivp(f, (0.0, 2.0), x0, rtol=1e-12, atol=1e-14, method="DOP853")
    np.testing.assert_allclose(res.states[:, -1], ref.y[:, -1], rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.inputs[:, -1], u_ff + k(2.0, res.states[:, -1]), atol=1e-12)


def test_feedback_on_the_switched_robot_keeps_events_consistent():
    """Velocity tracking on the detailed model: trim feedforward for V* plus feedback on the
    velocity error. It switches often; every event sits on a switching angle, the applied
    voltage is what the controller said, and the velocity error is a small ripple."""
    V_star = np.array([0.3, 0.0, 2.0])
    u_ff = trim_input("average", P, V_star)
    J = wheel_jacobian((P.L_average,) * 3, P)

    def k(t, x):
        return -10.0 * (J @ (x[3:6] - V_star))

    x0 = np.concatenate([np.zeros(3), V_star, np.zeros(3)])
    grid = np.linspace(0.0, 3.0, 301)
    res = simulate(P, u_ff, 3.0, initial_state=x0, controller=k, timepts=grid)
    assert len(res.events) > 10
    w = P.sector_width
    for e in res.events:
        assert abs((e.angle / w - 0.5) - round(e.angle / w - 0.5)) < 1e-9
    # the feedback acts: the velocity error is smaller than with the feedforward alone
    free = simulate(P, u_ff, 3.0, initial_state=x0, timepts=grid)

    def rms_error(r):
        tail = r.time > 1.0
        return np.sqrt(np.mean((r.states[3:6, tail] - V_star[:, None]) ** 2, axis=1))

    assert np.all(rms_error(res) < rms_error(free))
    for j in range(0, res.time.size, 7):
        expected = u_ff + k(res.time[j], res.states[:, j])
        np.testing.assert_allclose(res.inputs[:, j], expected, atol=1e-12)


def test_saturation_clips_the_applied_voltage_and_reports_the_time():
    k = _velocity_feedback(400.0)
    x0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    res = simulate(P, None, 1.0, initial_state=x0, controller=k, saturation=24.0)
    assert np.abs(res.inputs).max() <= 24.0
    on_limit = np.any(np.abs(res.inputs) >= 24.0 * (1 - 1e-12), axis=0)
    assert on_limit.any() and not on_limit.all()
    expected = math.fsum(np.diff(res.time)[on_limit[:-1]].tolist())
    assert res.time_saturated == pytest.approx(expected) and 0 < res.time_saturated < 1.0
    unclipped = simulate(P, None, 1.0, initial_state=x0, controller=k)
    assert np.abs(unclipped.inputs).max() > 24.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(controller=lambda t, x: np.zeros(2)), r"controller k\(t, x\) has the wrong shape"),
        (dict(controller=lambda t, x: np.full(3, np.nan)), r"controller k\(t, x\) is not finite"),
        (dict(controller=lambda t, x: np.zeros(3) + 1j), "non-real values"),
        (dict(controller="pid"), "controller must be a callable"),
        (dict(controller=lambda t, x: np.zeros(3), saturation=0.0), "saturation must be"),
        (dict(controller=lambda t, x: np.zeros(3), saturation=[1.0, 2.0]), "saturation must be"),
        (dict(inputs=None), "inputs may be None only with a controller"),
    ],
)
def test_bad_controllers_get_clear_errors(kwargs, match):
    args = dict(inputs=np.zeros(3))
    args.update(kwargs)
    inputs = args.pop("inputs")
    with pytest.raises(ValueError, match=match):
        simulate(P, inputs, 0.5, **args)
