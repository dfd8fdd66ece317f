"""The robot advanced one communication step at a time: the same run as ``simulate``."""

import itertools

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.simulation.results import sample

P = oa.RobotParameters.paper()
REF = oa.paper_case(1)
X0 = REF.initial_state((0.0, 0.0, 0.0))


def _stepped(times, volts, **kwargs):
    stepper = oa.Stepper(P, initial_state=X0, **kwargs)
    outs = [stepper.advance(times[k + 1], volts[:, k]) for k in range(len(times) - 1)]
    return stepper, outs


@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_stepping_is_simulate_with_the_voltages_held(dt):
    """Case 1's inverse-dynamics voltages held over each step: the outputs at every
    communication point, the switches and the slides are those of one ``simulate`` run."""
    t_final = 14.0 if dt == 0.01 else 3.0  # Case 1 slides from 12.7 s
    times = np.round(np.arange(0.0, t_final + dt / 2, dt), 12)
    u = oa.inverse_dynamics_input(P, REF)
    volts = np.array([u(t) for t in times[:-1]]).T
    stepper, outs = _stepped(times, volts)
    res = oa.simulate(P, oa.held_input(times[:-1], volts), t_final, initial_state=X0, timepts=times)
    expected = sample(res, times[1:])
    got = np.array([o.state for o in outs]).T
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8)
    assert stepper.switch_counts == res.switch_counts and sum(res.switch_counts) > 20
    assert [(s.wheel, s.start) for s in stepper.sliding] == [
        (s.wheel, s.start) for s in res.sliding
    ]
    assert len(stepper.events) == len(res.events)
    if dt == 0.01:
        assert res.sliding  # the slides were in the comparison
    last = outs[-1]
    k = np.searchsorted(res.time, t_final, side="right") - 1
    np.testing.assert_allclose(last.radii, res.contact_radius[:, k], atol=1e-12)
    assert last.mode == res.mode[k] and last.time == t_final


def test_uneven_steps_and_events_inside_them():
    rng = np.random.default_rng(4)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.002, 0.05, 80))])
    volts = rng.uniform(-6.0, 6.0, (3, times.size - 1))
    _, outs = _stepped(times, volts)
    res = oa.simulate(
        P, oa.held_input(times[:-1], volts), times[-1], initial_state=X0, timepts=times
    )
    np.testing.assert_allclose(
        np.array([o.state for o in outs]).T, sample(res, times[1:]), rtol=0, atol=1e-8
    )
    inside = [e for o in outs for e in o.events]  # each step reports its own events
    assert len(inside) == len(res.events) > 0
    assert all(a.time <= b.time for a, b in itertools.pairwise(inside))


def test_a_master_closing_the_loop_is_simulate_with_the_sampled_controller():
    """A proportional voltage on the heading rate, computed by the master from each step's
    output: the same run as ``simulate`` with that controller sampled at the same instants."""
    dt, t_final, gain = 0.01, 2.0, 20.0
    feed = oa.inverse_dynamics_input(P, REF)

    def law(t, x):
        return feed(t) + gain * (REF.body_velocity(t)[2] - x[5])

    res = oa.simulate(
        P, None, t_final, initial_state=X0, controller=law, controller_dt=dt, saturation=4.0
    )
    times = np.append(res.controller_samples.time, t_final)  # its sample instants, and the end
    stepper = oa.Stepper(P, initial_state=X0, saturation=4.0)
    x, outs = X0.copy(), []
    for k in range(times.size - 1):
        outs.append(stepper.advance(times[k + 1], law(times[k], x)))
        x = outs[-1].state
    np.testing.assert_allclose(
        np.array([o.state for o in outs]).T, sample(res, times[1:]), rtol=0, atol=1e-8
    )
    assert stepper.switch_counts == res.switch_counts and sum(res.switch_counts) > 10
    assert np.abs([o.voltage for o in outs]).max() == 4.0  # the saturation acted


def test_saturation_clips_the_applied_voltage():
    stepper = oa.Stepper(P, saturation=5.0)
    out = stepper.advance(0.1, [20.0, -20.0, 3.0])
    np.testing.assert_array_equal(out.voltage, [5.0, -5.0, 3.0])


@pytest.mark.parametrize(
    ("t_next", "u", "message"),
    [
        (0.0, [0, 0, 0], r"t_next must be a finite time after the current time 0.0 s"),
        (float("nan"), [0, 0, 0], "t_next must be a finite time after"),
        ("1", [0, 0, 0], "t_next must be a time"),
        (0.1, [0, 0], r"u must be 3 finite voltages \[V\]"),
        (0.1, [0, float("nan"), 0], r"u must be 3 finite voltages"),
    ],
)
def test_bad_steps_are_refused_and_the_stepper_goes_on(t_next, u, message):
    stepper = oa.Stepper(P)
    with pytest.raises(ValueError, match=message):
        stepper.advance(t_next, u)
    assert stepper.advance(0.05, [1.0, 1.0, 1.0]).time == 0.05  # nothing was spoilt


def test_bad_construction_is_refused():
    with pytest.raises(ValueError, match="robot must be a RobotParameters"):
        oa.Stepper("paper")
    with pytest.raises(ValueError, match="give either initial_state"):
        oa.Stepper(P, initial_state=X0, wheel_angles=(0, 0, 0))
    with pytest.raises(ValueError, match="reset must be 'continuous' or 'impact'"):
        oa.Stepper(P, reset="elastic")
    with pytest.raises(ValueError, match="t0 must be a finite time"):
        oa.Stepper(P, t0=float("inf"))


def test_a_step_over_its_budget_fails_and_the_stepper_stops():
    stepper = oa.Stepper(P, initial_state=X0, budgets=oa.Budgets(max_steps=5))
    with pytest.raises(oa.SimulationError, match=r"work budget max_steps=5 exhausted at .* of 5 s"):
        stepper.advance(5.0, [4.0, -1.5, 1.0])
    with pytest.raises(RuntimeError, match="the run stopped at an earlier step"):
        stepper.advance(5.1, [0.0, 0.0, 0.0])
