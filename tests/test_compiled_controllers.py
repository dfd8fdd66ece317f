"""The user's controllers on the compiled core: python-control LTI systems (continuous and
discrete, state space and transfer functions, MIMO), discrete-time python-control systems of
any kind (their Python functions called at the sample instants only), ``numba.njit``
controllers; each checked against the interpreted core on random designs."""

from __future__ import annotations

import control as ct
import numba
import numpy as np
import pytest

from omni_analysis import CircleReference, RobotParameters, paper_case, simulate, wheel_jacobian
from omni_analysis.simulation import Budgets

from .helpers import TOL, assert_same_run, random_design, run_both_cores

P = RobotParameters.paper()
VELOCITY = ["vx", "vy", "omega"]


def _reference(rng):
    return CircleReference(
        rng.uniform(0.5, 1.5), rng.uniform(0.1, 0.4), rng.uniform(-0.6, 0.6), phase=1.0
    )


def _velocity_gain(rng, n_wheels):
    """A damping gain from body velocities to volts (it slows the robot, keeps it sane)."""
    angles = np.linspace(0.0, 2.0 * np.pi, n_wheels, endpoint=False)
    return -rng.uniform(0.5, 2.0) * np.vstack([np.cos(angles), np.ones(n_wheels), angles]).T


def _assert_controller_matches(ref, fast):
    assert_same_run(ref, fast)
    np.testing.assert_allclose(fast.inputs, ref.inputs, rtol=0, atol=100 * TOL)
    if ref.controller_states is None:
        assert fast.controller_states is None
    else:
        np.testing.assert_allclose(fast.controller_states, ref.controller_states, atol=TOL)
    a, b = ref.controller_samples, fast.controller_samples
    assert (a is None) == (b is None)
    if a is not None:
        np.testing.assert_allclose(b.time, a.time, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=100 * TOL)
        assert b.states.shape == a.states.shape
        np.testing.assert_allclose(b.states, a.states, rtol=0, atol=100 * TOL)


@pytest.mark.parametrize("n_wheels", [3, 4, 5, 6])
@pytest.mark.parametrize("dt", [0.0, 0.02])
def test_a_dynamic_state_space_controller_runs_compiled_and_matches(n_wheels, dt):
    rng = np.random.default_rng(10 * n_wheels + int(100 * dt))
    params = random_design(rng, n_wheels)
    K = _velocity_gain(rng, n_wheels)
    # a filtered velocity feedback: xc' = -a xc + a v (continuous) or its Euler step
    a = rng.uniform(5.0, 20.0)
    A, B = -a * np.eye(3), a * np.eye(3)
    if dt:
        A, B = np.eye(3) + dt * A, dt * B
    ctrl = ct.ss(A, B, K, 0.1 * K, dt, inputs=VELOCITY, outputs=n_wheels, name="filtered")
    kw = {"wheel_angles": rng.uniform(-3.0, 3.0, n_wheels), "controller": ctrl}
    ref, fast = run_both_cores(params, _reference(rng), 6.0, **kw)
    assert fast.stats["python_controller_calls"] == 0
    _assert_controller_matches(ref, fast)
    assert fast.events


def test_a_mimo_transfer_function_reading_radii_runs_compiled_and_matches():
    # one PI entry per wheel on its own contact radius and one on the heading rate
    num = [[[-2.0, -1.0], [0.0]], [[0.0], [-1.5, -0.5]], [[-1.0], [-1.0]]]
    den = [[[1.0, 0.0], [1.0]], [[1.0], [1.0, 0.0]], [[1.0, 2.0], [1.0, 3.0]]]
    tf = ct.tf(num, den, inputs=["L1", "omega"], outputs=["u1", "u2", "u3"])
    ref, fast = run_both_cores(P, _reference(np.random.default_rng(3)), 5.0, controller=tf)
    _assert_controller_matches(ref, fast)
    assert fast.controller_states.shape[0] > 0


def test_a_discrete_transfer_function_runs_compiled_and_matches():
    tf = ct.tf(
        [[[0.5, -0.4]], [[0.3]], [[-0.2, 0.1]]],
        [[[1.0, -0.9]], [[1.0, -0.5]], [[1.0, 0.2]]],
        0.01,
        inputs=["vx"],
        outputs=["u1", "u2", "u3"],
    )
    ref, fast = run_both_cores(P, _reference(np.random.default_rng(4)), 4.0, controller=tf)
    _assert_controller_matches(ref, fast)
    assert fast.stats["python_controller_calls"] == 0


@pytest.mark.parametrize("n_wheels", [3, 5])
def test_a_discrete_nonlinear_system_is_called_only_at_its_samples(n_wheels):
    rng = np.random.default_rng(7 * n_wheels)
    params = random_design(rng, n_wheels)
    K = _velocity_gain(rng, n_wheels)
    calls = []

    def update(t, x, u, params):  # a leaky integral of the heading rate
        return 0.9 * x + 0.01 * u[2:3]

    def output(t, x, u, params):
        calls.append(t)
        return K @ np.tanh(u[:3]) - 0.5 * x[0]

    names = ["vx", "vy", "omega"]
    ctrl = ct.nlsys(update, output, inputs=names, outputs=n_wheels, states=1, dt=0.02)
    ref, fast = run_both_cores(params, _reference(rng), 4.0, controller=ctrl)
    _assert_controller_matches(ref, fast)
    n_samples = fast.controller_samples.time.size
    assert n_samples == 200  # t = 0, 0.02, ..., 3.98
    assert fast.stats["python_controller_calls"] == n_samples
    # the interpreted core called it as often (the samples are its only calls there too)
    assert len(calls) == 2 * n_samples


def test_a_python_controller_that_fails_at_a_sample_fails_the_same_way():
    def output(t, x, u, params):
        return np.full(3, np.nan) if t > 0.5 else np.zeros(3)

    ctrl = ct.nlsys(None, output, inputs=VELOCITY, outputs=3, dt=0.1, name="bad")
    messages = []
    for core in ("python", "compiled"):
        with pytest.raises(ValueError, match="not finite") as caught:
            simulate(P, None, 2.0, controller=ctrl, core=core)
        messages.append(str(caught.value))
    assert messages[0] == messages[1]


@numba.njit(cache=False)
def _damping(t, x):
    return -0.8 * np.array([x[3] + 0.2 * x[5], x[4] - 0.1 * x[5], x[3] - x[4]])


def test_a_numba_state_feedback_runs_inside_the_compiled_core():
    ref, fast = run_both_cores(P, _reference(np.random.default_rng(5)), 5.0, controller=_damping)
    _assert_controller_matches(ref, fast)
    assert fast.stats["compiled"] == 1 and ref.stats["compiled"] == 0


@numba.njit(cache=False)
def _numba_update(t, x, u, params):
    return 0.95 * x + 0.02 * u[:2]


@numba.njit(cache=False)
def _numba_output(t, x, u, params):
    return np.array([-u[0] - x[0], -u[1] - x[1], -0.3 * u[2]])


def test_numba_functions_of_a_discrete_system_run_inside_the_compiled_core():
    ctrl = ct.nlsys(
        _numba_update, _numba_output, inputs=VELOCITY, outputs=3, states=2, dt=0.01, name="nb"
    )
    ref, fast = run_both_cores(P, _reference(np.random.default_rng(6)), 4.0, controller=ctrl)
    _assert_controller_matches(ref, fast)
    assert fast.stats["python_controller_calls"] == 0


@numba.njit(cache=False)
def _nan_late(t, x):
    return np.zeros(3) if t <= 0.5 else np.array([0.0, np.nan, 0.0])


@numba.njit(cache=False)
def _too_short(t, x):
    return np.zeros(2)


def test_a_numba_controller_with_bad_values_or_shape_gets_a_clear_error():
    told = []
    for core in ("python", "compiled"):  # at the first stage past 0.5 s, on either core
        with pytest.raises(ValueError, match=r"controller k\(t, x\) is not finite at t = ") as e:
            simulate(P, None, 2.0, controller=_nan_late, core=core)
        told.append(str(e.value).split(" s")[0])
    assert told[0] == told[1] and float(told[0].split("= ")[1]) > 0.5
    with pytest.raises(ValueError, match="wrong shape; expected \\(3,\\)"):
        simulate(P, None, 2.0, controller=_too_short, core="compiled")


def test_what_the_compiled_core_cannot_run_is_said_and_run_interpreted():
    def plain(t, x):
        return np.zeros(3)

    with pytest.raises(ValueError, match="Python callable k\\(t, x\\)"):
        simulate(P, None, 1.0, controller=plain, core="compiled")
    assert simulate(P, None, 1.0, controller=plain).stats["compiled"] == 0
    continuous = ct.nlsys(
        lambda t, x, u, params: -x, lambda t, x, u, params: np.zeros(3), inputs=VELOCITY,
        outputs=3, states=1,
    )  # fmt: skip
    with pytest.raises(ValueError, match="continuous-time python-control system other than"):
        simulate(P, None, 1.0, controller=continuous, core="compiled")


def test_a_paused_run_keeps_the_budgets():
    ctrl = ct.nlsys(None, lambda t, x, u, params: np.zeros(3), inputs=VELOCITY, outputs=3,
                    dt=0.01)  # fmt: skip
    outcomes = []
    for core in ("python", "compiled"):
        with pytest.raises(Exception) as caught:
            simulate(
                P, paper_case(2), 5.0, controller=ctrl, core=core, budgets=Budgets(max_steps=520)
            )
        outcomes.append((type(caught.value), str(caught.value)))
    assert outcomes[0] == outcomes[1]


@numba.njit(cache=False)
def _sampled_gain(t, x):
    return np.array([-2.0 * x[3] - 0.5 * x[0], -2.0 * x[4], -1.0 * x[5] + 0.1 * x[2]])


def _plain_gain(t, x):
    return np.array([-2.0 * x[3] - 0.5 * x[0], -2.0 * x[4], -1.0 * x[5] + 0.1 * x[2]])


@pytest.mark.parametrize("k", [_sampled_gain, _plain_gain], ids=["numba", "python"])
def test_a_callable_with_a_sample_period_is_held_between_its_instants(k):
    rng = np.random.default_rng(8)
    ref, fast = run_both_cores(P, _reference(rng), 3.0, controller=k, controller_dt=0.05)
    _assert_controller_matches(ref, fast)
    samples = fast.controller_samples
    np.testing.assert_allclose(samples.time, 0.05 * np.arange(60), atol=1e-12)
    calls = fast.stats["python_controller_calls"]
    assert calls == (0 if k is _sampled_gain else 60)
    # the held voltage is k at the last sample instant: recompute it from the states there
    inside = (fast.time > 1.0) & (fast.time < 1.05)
    x_at = fast.states[:, np.argmin(np.abs(fast.time - 1.0))]
    feedback = fast.inputs[:, inside] - fast.feedforward[:, inside]
    np.testing.assert_allclose(
        feedback, np.repeat(_plain_gain(1.0, x_at)[:, None], inside.sum(), 1), atol=1e-7
    )


def test_controller_dt_is_for_callables_only():
    ctrl = ct.ss([], [], [], np.zeros((3, 1)), 0.01, inputs=["vx"])
    with pytest.raises(ValueError, match="controller_dt is the sample period of a callable"):
        simulate(P, None, 1.0, controller=ctrl, controller_dt=0.01)
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="controller_dt must be a sample period"):
            simulate(P, None, 1.0, controller=_plain_gain, controller_dt=bad)


@numba.njit(cache=False)
def _raises_late(t, x):
    if t > 0.5:
        raise ValueError("no estimate")
    return np.zeros(3)


def test_a_numba_controller_that_raises_fails_the_run_with_its_time():
    with pytest.raises(ValueError, match="an exception raised in it"):
        simulate(P, None, 2.0, controller=_raises_late, core="compiled")


def test_a_state_that_decays_below_the_smallest_float_ends_in_both_cores():
    """A strong damping from a moving start: after a few hundred time constants the error
    estimate's terms underflow (0.01 * e3 rounds to zero); both cores go on to the end."""
    J = wheel_jacobian(P, (P.L_average,) * 3)  # the drive directions and lever arms
    ctrl = ct.ss([], [], [], -20.0 * J, 0.01, inputs=VELOCITY, outputs=3)
    x0 = np.zeros(9)
    x0[3:6] = (0.3, -0.2, 0.5)
    ref, fast = run_both_cores(P, None, 30.0, initial_state=x0, controller=ctrl)
    assert np.abs(ref.states[3:6, -1]).max() < 1e-200
    _assert_controller_matches(ref, fast)


def test_a_sampled_callable_has_no_state_to_start():
    with pytest.raises(ValueError, match="controller_state0 needs a python-control controller"):
        simulate(P, None, 1.0, controller=_plain_gain, controller_dt=0.1, controller_state0=[1.0])
