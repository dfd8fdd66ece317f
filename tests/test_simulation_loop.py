"""State feedback in the loop of the event-accurate simulator."""

import itertools
import math

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from omni_analysis import (
    RobotParameters,
    average_system,
    concatenate,
    inverse_dynamics_input,
    mode_system,
    paper_case,
    simulate,
    wheel_jacobian,
)
from omni_analysis.model.linearization import trim_input
from omni_analysis.simulation import SimulationError, Tolerances

P = RobotParameters.paper()


def _velocity_feedback(gain):
    """Velocity regulation ``u = -gain * J_a V``: each motor opposes its wheel's surface speed
    (``B2 u = -gain p2 J^T J_a V``, dissipative for gain > 0)."""
    J = wheel_jacobian(P, (P.L_average,) * 3)

    def k(t, x):
        return -gain * (J @ x[3:6])

    return k


def test_zero_controller_reproduces_the_open_loop_run_exactly():
    u = inverse_dynamics_input(P, paper_case(1))
    # the same (interpreted) core: a zero controller must change nothing at all
    open_loop = simulate(P, u, 30.0, core="python")
    closed = simulate(P, u, 30.0, controller=lambda t, x: np.zeros(3))
    assert [(e.kind, e.wheel, e.mode_after) for e in closed.events] == [
        (e.kind, e.wheel, e.mode_after) for e in open_loop.events
    ]
    np.testing.assert_allclose(closed.time, open_loop.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(closed.states, open_loop.states, rtol=0, atol=1e-12)
    # closed loop records u(t) one output time at a time, open loop vectorised: last-ulp
    # differences only
    np.testing.assert_allclose(closed.inputs, open_loop.inputs, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(closed.feedforward, open_loop.inputs)
    assert open_loop.feedforward is None and closed.time_saturated == 0.0


@pytest.mark.parametrize("model", ["average", "mode:3"])
def test_state_feedback_equals_an_independent_integration(model):
    """Smooth models: the closed loop integrated by scipy on python-control's update function."""
    k = _velocity_feedback(20.0)
    u_ff = np.array([3.0, -2.0, 1.0])
    x0 = np.array([0.0, 0.0, 0.3, 0.4, -0.2, 1.0, 0.0, 0.0, 0.0])
    res = simulate(
        P, u_ff, 2.0, model=model, initial_state=x0, controller=k, tolerances=Tolerances(rtol=1e-12)
    )
    sys_ = average_system(P) if model == "average" else mode_system(P, 3)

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
    u_ff = trim_input(P, "average", V_star)
    J = wheel_jacobian(P, (P.L_average,) * 3)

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


# --- python-control controllers -------------------------------------------------------


def _linear_controller(dt=0, feedthrough=-5.0, c_scale=1.0):
    """A two-state linear controller from (vx, vy, omega) to (u1, u2, u3)."""
    rng = np.random.default_rng(0)
    A = np.array([[-2.0, 0.5], [0.0, -3.0]])
    if dt:
        A = np.eye(2) + dt * A  # a stable discrete counterpart
    return control.ss(
        A,
        0.5 * rng.normal(size=(2, 3)),
        c_scale * rng.normal(size=(3, 2)),
        feedthrough * np.eye(3),
        dt,
        inputs=["vx", "vy", "omega"],
        outputs=["u1", "u2", "u3"],
        states=["c1", "c2"],
        name="ctrl",
    )


def test_continuous_linear_controller_equals_python_controls_interconnection():
    """Around the average model: interconnect + input_output_response, tight tolerances."""
    ctrl = _linear_controller()
    avg = average_system(P)
    closed = control.interconnect([avg, ctrl], inputs=[], outputs=avg.output_labels)
    x0 = np.array([0.0, 0.0, 0.2, 0.5, -0.3, 1.0, 0.0, 0.0, 0.0, 0.1, -0.2])
    T = np.linspace(0.0, 2.0, 201)
    ref = control.input_output_response(
        closed, T, 0, x0, solve_ivp_kwargs=dict(rtol=1e-12, atol=1e-14, method="DOP853")
    )
    res = simulate(
        P,
        None,
        2.0,
        model="average",
        initial_state=x0[:9],
        controller=ctrl,
        controller_state0=x0[9:],
        timepts=T,
        tolerances=Tolerances(rtol=1e-12),
    )
    np.testing.assert_allclose(res.states, ref.states[:9], rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.controller_states, ref.states[9:], rtol=0, atol=1e-8)


def test_outputs_matched_by_name_and_transfer_functions_converted():
    """Outputs named u3, u1, u2 go to the plant's motors by name; a MIMO TransferFunction is
    realised without slycot. Rows -2, -1, -3 over (s + 4) from omega, named (u3, u1, u2):
    the applied voltages are (-1, -3, -2) q with q' = -4 q + omega, q(0) = 0."""
    tf = control.tf([[[-2.0]], [[-1.0]], [[-3.0]]], [[[1.0, 4.0]], [[1.0, 4.0]], [[1.0, 4.0]]])
    tf = control.tf(tf, inputs="omega", outputs=["u3", "u1", "u2"])
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.5, 0.0, 0.0, 0.0])
    T = np.linspace(0.0, 0.5, 5001)
    res = simulate(P, None, 0.5, model="average", initial_state=x0, controller=tf, timepts=T)
    u = res.inputs[:, -1]
    np.testing.assert_allclose(u / u[0], [1.0, 3.0, 2.0], rtol=1e-10)
    omega = res.states[5]
    q = np.zeros_like(T)  # the filter by hand: trapezoidal rule on the fine grid
    for k in range(1, T.size):
        h = T[k] - T[k - 1]
        q[k] = (q[k - 1] * (1 - 2 * h) + 0.5 * h * (omega[k] + omega[k - 1])) / (1 + 2 * h)
    np.testing.assert_allclose(u[0], -q[-1], rtol=1e-5)


def _chained(u_ff, ctrl, x0, t_final, dt):
    """The discrete controller by hand: simulate each sample period with the output held."""
    x, xd = x0.copy(), np.zeros(ctrl.nstates)
    sliding, events = [], []
    n = round(t_final / dt)
    for k in range(n):
        tk = k * dt
        uc = x[[3, 4, 5]]
        held = np.asarray(ctrl.output(tk, xd, uc)).reshape(-1)
        xd = np.asarray(ctrl.dynamics(tk, xd, uc)).reshape(-1)
        seg = simulate(P, lambda t, tk=tk, held=held: u_ff(t + tk) + held, dt, initial_state=x)
        sliding += [(s.wheel, s.start + tk, s.end + tk, s.angle) for s in seg.sliding]
        events += [(e.time + tk, e.wheel, e.kind) for e in seg.events]
        x = seg.states[:, -1]
    merged = []
    for s in sliding:  # a restart splits an episode: join the pieces
        if merged and merged[-1][0] == s[0] and abs(merged[-1][2] - s[1]) < 1e-12:
            merged[-1] = (s[0], merged[-1][1], s[2], s[3])
        else:
            merged.append(s)
    return x, merged, events


def test_discrete_controller_equals_chaining_simulate_per_sample():
    """100 Hz, the paper's Case 2 feedforward: the same state to 1e-9, and sliding episodes
    not fragmented by the sample instants (the chained run's pieces merged give the list)."""
    dt, t_final = 0.01, 2.5
    ctrl = _linear_controller(dt, feedthrough=-2.0)
    u_ff = inverse_dynamics_input(P, paper_case(2))
    x0 = paper_case(2).initial_state(np.zeros(3))
    res = simulate(P, u_ff, t_final, controller=ctrl)
    x_chain, slides, events = _chained(u_ff, ctrl, x0, t_final, dt)
    np.testing.assert_allclose(res.states[:, -1], x_chain, rtol=0, atol=1e-9)
    assert res.sliding, "this run should slide"
    assert len(res.sliding) == len(slides)
    for a, b in zip(res.sliding, slides, strict=True):
        assert (a.wheel, a.angle) == (b[0], b[3])
        assert abs(a.start - b[1]) < 1e-9 and abs(a.end - b[2]) < 1e-9
    switches = [(e.time, e.wheel) for e in res.events if e.kind == "switch"]
    chained = [(t, w) for t, w, kind in events if kind == "switch"]
    assert len(switches) == len(chained)
    samples = res.controller_samples
    assert samples.time.size == round(t_final / dt)
    np.testing.assert_allclose(samples.time, dt * np.arange(samples.time.size), atol=1e-15)
    assert samples.states.shape == (2, samples.time.size)
    assert samples.outputs.shape == (3, samples.time.size)


@pytest.mark.parametrize(
    ("controller", "match"),
    [
        (
            control.ss(-1, [[1]], [[1], [1], [1]], 0, inputs=["speed"], outputs=3),
            r"input\(s\) \['speed'\] that the plant does not output",
        ),
        (control.ss(-1, [[1]], [[1], [1]], 0, inputs=["vx"], outputs=2), "has 2 output"),
        (control.ss(0.5, [[1]], [[1], [1], [1]], 0, True, inputs=["vx"]), "needs a sample time"),
        (
            control.nlsys(
                None, lambda t, x, u, p: np.full(3, np.nan), inputs=["vx"], outputs=3, name="bad"
            ),
            r"controller 'bad': its output 'y\[0\]' is not finite",
        ),
    ],
)
def test_bad_python_control_controllers(controller, match):
    with pytest.raises(ValueError, match=match):
        simulate(P, np.zeros(3), 0.2, controller=controller)
    with pytest.raises(ValueError, match="controller_state0"):
        simulate(P, np.zeros(3), 0.2, controller=_linear_controller(), controller_state0=[1.0])


# --- t0 and concatenation ---------------------------------------------------------------


def test_t0_starts_the_clock_and_pieces_concatenate_into_the_whole_run():
    """Case 2 in three pieces (t0 = 0, 4, 7.5 s) equals the one run: events, sliding
    intervals (one across a seam when a wheel slides there) and the final state."""
    u = inverse_dynamics_input(P, paper_case(2))
    whole = simulate(P, u, 12.0)
    seams = [0.0, 4.0, 7.5, 12.0]
    pieces, x = [], None
    for a, b in itertools.pairwise(seams):
        piece = simulate(P, u, b, t0=a, **({} if x is None else {"initial_state": x}))
        assert piece.t0 == a and piece.time[0] == a and piece.time[-1] == b
        pieces.append(piece)
        x = piece.states[:, -1]
    joined = pieces[0].concatenate(*pieces[1:])
    assert joined.t0 == 0.0 and joined.t_final == 12.0
    np.testing.assert_allclose(joined.states[:, -1], whole.states[:, -1], rtol=0, atol=1e-8)
    assert [(e.kind, e.wheel) for e in joined.events] == [(e.kind, e.wheel) for e in whole.events]
    np.testing.assert_allclose(
        [e.time for e in joined.events], [e.time for e in whole.events], atol=1e-8
    )
    assert len(joined.sliding) == len(whole.sliding)
    assert concatenate(pieces).switch_counts == whole.switch_counts
    assert sum(joined.mode_occupancy.values()) == pytest.approx(1.0)


def test_a_slide_across_a_seam_stays_one_interval():
    u = inverse_dynamics_input(P, paper_case(2))
    whole = simulate(P, u, 12.0)
    s = max(whole.sliding, key=lambda s: s.duration)
    seam = 0.5 * (s.start + s.end)  # cut in the middle of the longest slide
    first = simulate(P, u, seam)
    second = simulate(P, u, 12.0, t0=seam, initial_state=first.states[:, -1])
    assert any(e.kind == "slide_start" and e.time == seam for e in second.events)
    joined = concatenate([first, second])
    match = [j for j in joined.sliding if j.wheel == s.wheel and j.start <= seam <= j.end]
    assert len(match) == 1
    assert abs(match[0].start - s.start) < 1e-8 and abs(match[0].end - s.end) < 1e-6


def test_concatenate_refuses_pieces_that_do_not_continue():
    u = inverse_dynamics_input(P, paper_case(1))
    a = simulate(P, u, 1.0)
    with pytest.raises(ValueError, match="starts at t0 = 0"):
        concatenate([a, simulate(P, u, 2.0)])
    with pytest.raises(ValueError, match="does not start in the state"):
        concatenate([a, simulate(P, u, 2.0, t0=1.0)])
    with pytest.raises(ValueError, match="different reset"):
        concatenate([a, simulate(P, u, 2.0, t0=1.0, initial_state=a.states[:, -1], reset="impact")])
    with pytest.raises(ValueError, match="non-empty sequence"):
        concatenate([])
    with pytest.raises(ValueError, match=r"t_final must be after t0 = 2\.0"):
        simulate(P, u, 1.0, t0=2.0)


def test_concatenated_sampled_runs_join_their_controller_samples():
    ctrl = _linear_controller(0.01)
    x0 = np.array([0.0, 0.0, 0.2, 0.5, -0.3, 1.0, 0.0, 0.0, 0.0])
    whole = simulate(P, None, 2.0, model="average", initial_state=x0, controller=ctrl)
    a = simulate(P, None, 1.0, model="average", initial_state=x0, controller=ctrl)
    b = simulate(
        P,
        None,
        2.0,
        t0=1.0,
        model="average",
        initial_state=a.states[:, -1],
        controller=ctrl,
        controller_state0=a.controller_samples.states[:, -1],
    )
    joined = concatenate([a, b])
    assert joined.controller_samples.time.size == whole.controller_samples.time.size == 200
    np.testing.assert_allclose(joined.controller_samples.time, whole.controller_samples.time)
    np.testing.assert_allclose(joined.states[:, -1], whole.states[:, -1], rtol=0, atol=1e-9)
    open_loop = simulate(
        P, np.zeros(3), 2.0, t0=1.0, model="average", initial_state=a.states[:, -1]
    )
    assert concatenate([a, open_loop]).controller_samples is None


def test_a_controller_gets_a_read_only_copy_of_the_state():
    """``x[:] = 0`` inside k(t, x) must not reach the integrator (it changed the final state
    by 6.39 and removed every event); the controller is told the state is read-only."""
    u = [6.0, -3.0, 1.0]
    ref = simulate(P, u, 2.0)

    def clobber(t, x):
        x[:] = 0.0
        return np.zeros(3)

    with pytest.raises(ValueError, match="read-only"):
        simulate(P, u, 2.0, controller=clobber)
    seen = []

    def keeps(t, x):
        seen.append(x)
        return np.zeros(3)

    res = simulate(P, u, 2.0, controller=keeps)
    np.testing.assert_allclose(res.states[:, -1], ref.states[:, -1], rtol=0, atol=1e-12)
    assert len(res.events) == len(ref.events)
    assert not any(x.flags.writeable for x in seen[:5])


def test_boolean_controller_outputs_are_not_volts():
    with pytest.raises(ValueError, match=r"non-real values \(dtype bool\)"):
        simulate(P, [1.0, 1.0, 1.0], 0.5, controller=lambda t, x: np.array([True, False, True]))


def test_a_controller_with_a_nan_sample_time_is_refused():
    """dt=NaN ran as a continuous controller."""
    ctrl = control.ss(
        [],
        [],
        [],
        np.zeros((3, 3)),
        math.nan,
        inputs=["vx", "vy", "omega"],
        outputs=["u1", "u2", "u3"],
        name="nan_dt",
    )
    with pytest.raises(ValueError, match=r"dt=nan: expected 0 or None"):
        simulate(P, [1.0, 1.0, 1.0], 0.5, controller=ctrl)


def test_a_sample_time_beyond_the_work_budget_is_refused_before_allocating():
    import tracemalloc

    law = control.nlsys(None, lambda t, x, u, p: np.zeros(3), inputs=["vx"], outputs=3, dt=1e-9)
    tracemalloc.start()
    try:
        with pytest.raises(SimulationError, match=r"sample time dt = 1e-09 s gives 3e\+10 samples"):
            simulate(P, np.zeros(3), 30.0, controller=law)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6  # the 3e10-sample grid (240 GB) was never allocated
