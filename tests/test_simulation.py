"""The event-accurate hybrid simulator against independent computations."""

import math

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from omni_analysis import (
    CircleReference,
    LineReference,
    RobotParameters,
    SimulationError,
    ZenoError,
    average_system,
    contact_modes,
    inverse_dynamics_input,
    mode_system,
    moving_frame_matrices,
    paper_case,
    simulate,
    switched_system,
    wheel_jacobian,
)
from omni_analysis.simulation import Budgets, Tolerances

P = RobotParameters.paper()
W = math.pi / 4


@pytest.fixture(scope="module")
def case1():
    return simulate(P, inverse_dynamics_input(P, paper_case(1)), 30.0)


@pytest.fixture(scope="module")
def case2():
    return simulate(P, inverse_dynamics_input(P, paper_case(2)), 30.0)


def _event_slices(res):
    """Indices (left, right) of each event in the output grid, in event order."""
    idx = []
    k = 0
    for e in res.events:
        while not (res.time[k] == e.time and res.time[k + 1] == e.time):
            k += 1
        idx.append((k, k + 1))
        k += 1
    return idx


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_grid_holds_every_event_and_t_final(case, request):
    res = request.getfixturevalue(case)
    assert res.time[0] == 0.0 and res.time[-1] == 30.0
    assert np.all(np.diff(res.time) >= 0.0)
    ev_times = [e.time for e in res.events]
    for t in ev_times:
        assert np.count_nonzero(res.time == t) >= 2
    assert len(res.events) > 100
    assert res.states.shape == (9, res.time.size)
    assert res.contact_radius.shape == (3, res.time.size)
    assert res.inputs.shape == (3, res.time.size)


@pytest.mark.parametrize("case", ["case1", "case2"])
def test_events_land_on_switching_angles(case, request):
    res = request.getfixturevalue(case)
    for e, (left, right) in zip(res.events, _event_slices(res), strict=True):
        k = e.angle / W - 0.5
        assert abs(k - round(k)) < 1e-12, "event angle is a switching angle (k + 1/2) pi/4"
        # the left limit comes from the integrator's continuous extension, not snapped
        assert abs(res.states[5 + e.wheel, left] - e.angle) < 1e-10
        assert res.states[5 + e.wheel, right] == e.angle
        if e.kind == "switch":
            assert {e.radius_before, e.radius_after} == {P.D_in, P.D_out}
            assert e.mode_before != e.mode_after or 0 in (e.mode_before, e.mode_after)


def test_hybrid_solution_equals_single_mode_between_events(case1):
    """Between events the detailed solution is one mode's, integrated independently here."""
    res = case1
    u = inverse_dynamics_input(P, paper_case(1))
    slices = _event_slices(res)
    checked = 0
    for k in range(0, len(res.events) - 1, 7):
        e0, e1 = res.events[k], res.events[k + 1]
        m = res.mode[slices[k][1]]
        if m == 0 or e1.time - e0.time < 1e-3:
            continue
        sys = mode_system(P, int(m))
        x0 = res.states[:, slices[k][1]]
        sol = solve_ivp(
            lambda t, x, sys=sys: sys.dynamics(t, x, u(t)),
            (e0.time, e1.time),
            x0,
            method="DOP853",
            rtol=1e-12,
            atol=1e-14,
        )
        np.testing.assert_allclose(sol.y[:, -1], res.states[:, slices[k + 1][0]], atol=1e-8)
        assert np.all(res.mode[slices[k][1] : slices[k + 1][0] + 1] == m)
        checked += 1
    assert checked >= 20


@pytest.mark.parametrize("case", [1, 2])
def test_default_tolerances_converge_to_1e8(case, request):
    res = request.getfixturevalue(f"case{case}")
    u = inverse_dynamics_input(P, paper_case(case))
    tight = simulate(P, u, 30.0, tolerances=Tolerances(rtol=1e-13, atol=1e-15))
    assert [(e.kind, e.wheel) for e in res.events] == [(e.kind, e.wheel) for e in tight.events]
    dt = np.array([e.time for e in res.events]) - np.array([e.time for e in tight.events])
    assert np.max(np.abs(dt)) < 1e-8
    np.testing.assert_allclose(res.states[:, -1], tight.states[:, -1], rtol=0, atol=1e-8)


def _sliding_case():
    # Constant world velocity 0.125 m/s along x while rotating at 0.5 rad/s: wheel 3's
    # translational speed 0.125 cos(theta) dwells in the window (-D_out w, -D_in w) =
    # (-0.15, -0.10) m/s for about 2.5 s around theta = pi.
    ref = LineReference((0.0, 0.0, 0.0), (0.125, 0.0, 0.5))
    return ref, inverse_dynamics_input(P, ref)


def test_sliding_holds_wheel_on_boundary_with_equivalent_radius():
    _ref, u = _sliding_case()
    res = simulate(P, u, 10.0)
    slides = [s for s in res.sliding if s.wheel == 3]
    assert slides, "wheel 3 must slide in this constructed case"
    for s in slides:
        inside = (res.time > s.start) & (res.time < s.end)
        assert inside.sum() > 3
        np.testing.assert_array_equal(res.states[8, inside], s.angle)
        L = res.contact_radius[2, inside]
        assert np.all((L >= P.D_in - 1e-12) & (L <= P.D_out + 1e-12))
        vx, vy, w = res.states[3:6, inside]
        np.testing.assert_allclose(L, -(1.0 * vx + 0.0 * vy) / w, rtol=1e-12)
        assert np.all(res.mode[inside] == 0)
    ends = res.events_of("slide_end", wheel=3)
    assert ends
    for e in ends:
        assert min(abs(e.radius_before - P.D_in), abs(e.radius_before - P.D_out)) < 1e-8
        assert e.radius_after in (P.D_in, P.D_out)
        assert abs(e.radius_before - e.radius_after) < 1e-8


def _chatter(sys, u, x, t0, t1, h):
    """Explicit midpoint steps of the discontinuous model: chatters on sliding surfaces."""
    for k in range(round((t1 - t0) / h)):
        t = t0 + k * h
        k1 = sys.dynamics(t, x, u(t))
        x = x + h * sys.dynamics(t + h / 2, x + h / 2 * k1, u(t + h / 2))
    return x


def test_filippov_sliding_is_the_limit_of_fine_chattering():
    """Ever finer fixed-step chattering of the discontinuous model converges to the Filippov
    continuation (an independent check of sliding entry and exit), and the equivalent-radius
    continuation of docs/model.md §6 is a different solution: eq. (9) is nonlinear in L."""
    _ref, u = _sliding_case()
    t0, t1 = 5.3, 6.7
    x0 = simulate(P, u, t0).states[:, -1]  # just before wheel 3 begins to slide

    def shifted(t):
        return u(np.asarray(t) + t0)

    fil = simulate(P, shifted, t1 - t0, initial_state=x0, sliding="filippov")
    equ = simulate(P, shifted, t1 - t0, initial_state=x0, sliding="equivalent")
    assert any(s.wheel == 3 for s in fil.sliding) and any(s.wheel == 3 for s in equ.sliding)
    sys = switched_system(P)
    errs = []
    for h in (4e-4, 2e-4):
        x = _chatter(sys, u, x0.copy(), t0, t1, h)
        errs.append(np.abs(x[:6] - fil.states[:6, -1]).max())
    assert errs[1] < 0.6 * errs[0], errs
    assert errs[1] < 2e-4, errs
    assert np.abs(equ.states[:6, -1] - fil.states[:6, -1]).max() > 10 * errs[1]


def test_power_balance_within_a_mode(case2):
    """d/dt(1/2 V^T M2 V) = V^T (B2 u - C2 V) along the solution, checked in integral form."""
    res = case2
    sl = _event_slices(res)
    k = int(np.argmax(np.diff([e.time for e in res.events])))
    t0, t1 = res.events[k].time, res.events[k + 1].time
    mode = contact_modes(P)[int(res.mode[sl[k][1]]) - 1]
    u = inverse_dynamics_input(P, paper_case(2))
    ts = np.linspace(t0, t1, 2001)[1:-1]
    fine = simulate(P, u, 30.0, timepts=ts)
    V = fine.states[3:6, np.isin(fine.time, ts)]
    U = u(ts)
    M2 = moving_frame_matrices(P, mode, 0.0).M
    energy = 0.5 * np.einsum("it,ij,jt->t", V, M2, V)
    power = np.array(
        [
            V[:, j]
            @ (
                moving_frame_matrices(P, mode, V[2, j]).B @ U[:, j]
                - moving_frame_matrices(P, mode, V[2, j]).C @ V[:, j]
            )
            for j in range(ts.size)
        ]
    )
    from scipy.integrate import simpson

    work = simpson(power, x=ts)
    assert abs(energy[-1] - energy[0]) > 1e-6
    np.testing.assert_allclose(energy[-1] - energy[0], work, rtol=1e-7)


def test_average_and_fixed_mode_models():
    ref = paper_case(2)
    u = inverse_dynamics_input(P, ref)
    avg = simulate(P, u, 10.0, model="average")
    assert avg.events == () and avg.model == "average"
    np.testing.assert_allclose(avg.states[:3], ref.pose(avg.time), atol=1e-8)
    # python-control on the same average system for 0.5 s (it holds the input linearly between
    # the samples, so the same sampled input is simulated here too)
    T = np.linspace(0.0, 0.5, 251)
    resp = control.input_output_response(
        average_system(P),
        T,
        u(T),
        avg.states[:, 0],
        solve_ivp_kwargs=dict(rtol=1e-11, atol=1e-13, method="DOP853"),
    )
    sampled = simulate(P, u(T), 0.5, model="average", timepts=T, initial_state=avg.states[:, 0])
    np.testing.assert_allclose(resp.states[:, -1], sampled.states[:, -1], atol=1e-8)
    k = np.searchsorted(avg.time, 2.0)
    np.testing.assert_allclose(avg.states[:3, k], ref.pose(avg.time[k]), atol=1e-8)
    m3 = simulate(P, u, 2.0, model="mode:3")
    sys = mode_system(P, 3)
    sol = solve_ivp(
        lambda t, x: sys.dynamics(t, x, u(t)),
        (0, 2.0),
        m3.states[:, 0],
        rtol=1e-12,
        atol=1e-14,
        method="DOP853",
    )
    np.testing.assert_allclose(m3.states[:, -1], sol.y[:, -1], atol=1e-9)
    assert np.all(m3.contact_radius[:, 0] == contact_modes(P)[2].radii)
    assert np.all(m3.mode == 3)


def test_impact_reset_is_momentum_consistent():
    u = inverse_dynamics_input(P, paper_case(1))
    res = simulate(P, u, 5.0, reset="impact")
    switches = res.events_of("switch")
    assert switches
    sl = [s for s, e in zip(_event_slices(res), res.events, strict=True) if e.kind == "switch"]
    for left, right in sl[:10]:
        Lm, Lp = res.contact_radius[:, left], res.contact_radius[:, right]
        Vm, Vp = res.states[3:6, left], res.states[3:6, right]
        M1 = np.diag([P.m, P.m, P.Iv])
        lhs = moving_frame_matrices(P, Lp, 0.0).M @ Vp
        rhs = M1 @ Vm + P.p0 * wheel_jacobian(P, Lp).T @ (wheel_jacobian(P, Lm) @ Vm)
        np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-14)
        assert np.linalg.norm(Vp - Vm) > 0
    cont = simulate(P, u, 5.0)
    assert np.linalg.norm(cont.states[:3, -1] - res.states[:3, -1]) > 1e-6


def test_array_input_equals_callable():
    T = np.linspace(0.0, 3.0, 31)
    U = np.vstack([2.0 * np.sin(T), np.cos(2 * T), 0.5 + 0 * T])
    a = simulate(P, U, 3.0, timepts=T, wheel_angles=(0.1, 0.2, 0.3))
    b = simulate(
        P,
        lambda t: np.array([np.interp(t, T, r) for r in U]),
        3.0,
        wheel_angles=(0.1, 0.2, 0.3),
        tolerances=Tolerances(max_step=0.1),
    )
    assert set(T) <= set(a.time.tolist())
    np.testing.assert_allclose(a.states[:, -1], b.states[:, -1], atol=1e-8)
    c = simulate(P, [1.0, -1.0, 0.5], 1.0)
    np.testing.assert_allclose(c.inputs[:, -1], [1.0, -1.0, 0.5])


def test_four_wheels():
    p4 = RobotParameters.paper(psi=tuple(np.deg2rad([45, 135, 225, 315])))
    u = inverse_dynamics_input(p4, paper_case(2))
    res = simulate(p4, u, 5.0)
    assert res.states.shape[0] == 10 and res.contact_radius.shape[0] == 4
    assert set(res.mode.tolist()) <= set(range(0, 17))
    assert len(res.switch_counts) == 4 and sum(res.switch_counts) > 10


def test_time_response_and_summary(case1):
    resp = case1.to_time_response()
    assert isinstance(resp, control.TimeResponseData)
    assert resp.output_labels[-3:] == ["L1", "L2", "L3"]
    assert resp.state_labels[:6] == ["x", "y", "theta", "vx", "vy", "omega"]
    np.testing.assert_array_equal(resp.outputs[9:], case1.contact_radius)
    s = case1.summary()
    assert s["switch_counts"] == list(case1.switch_counts)
    assert s["sliding_episodes"] == len(case1.sliding)
    np.testing.assert_allclose(case1.dwell_times.sum(), 30.0)
    assert np.all(case1.dwell_times >= 0)
    np.testing.assert_array_equal(case1.state("phi2"), case1.states[7])
    with pytest.raises(ValueError, match="unknown state 'z'"):
        case1.state("z")
    with pytest.raises(ValueError, match="unknown event kind"):
        case1.events_of("crash")
    with pytest.raises(ValueError):
        case1.time[0] = 1.0  # read-only


def test_zeno_guard_raises_instead_of_hanging():
    u = inverse_dynamics_input(P, paper_case(1))
    with pytest.raises(ZenoError, match=r"3 events \(switch x3; wheels \[.*\]\) within"):
        simulate(P, u, 30.0, budgets=Budgets(zeno_events=3, zeno_window=10.0))
    with pytest.raises(SimulationError, match="work budget max_steps=50 exhausted at t = "):
        simulate(P, u, 30.0, budgets=Budgets(max_steps=50))


def _nan_after_one(t):
    return np.array([1.0, 1.0, np.nan if t > 1.0 else 1.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(t_final=-1.0), "t_final must be finite and positive"),
        (dict(t_final=0.0), "t_final must be finite and positive"),
        (dict(t_final=math.nan), "t_final must be finite and positive"),
        (dict(t_final="10"), "t_final must be a number"),
        (dict(inputs=np.ones(4)), r"input array has the wrong shape; expected \(3,\)"),
        (dict(inputs=lambda t: np.ones(2)), r"input u\(t\) has the wrong shape; expected \(3,\)"),
        (dict(inputs=_nan_after_one), r"input u\(t\) is not finite at t = 1\."),
        (dict(inputs=[1.0, np.inf, 0.0]), "input values must be finite"),
        (dict(inputs=np.ones((3, 5))), "needs timepts"),
        (dict(inputs="volts"), "inputs must be a callable"),
        (dict(model="exact"), "model must be 'detailed', 'average', 'constant:L' or 'mode:K'"),
        (dict(model="mode:9"), r"mode number must be in 1\.\.8"),
        (dict(reset="elastic"), "reset must be 'continuous' or 'impact'"),
        (dict(sliding="utkin"), "sliding must be 'equivalent' or 'filippov'"),
        (dict(wheel_angles=(0.0, 0.0)), r"wheel_angles has the wrong shape; expected \(3,\)"),
        (dict(wheel_angles=(0.0, math.nan, 0.0)), "wheel_angles must be finite"),
        (dict(initial_state=np.zeros(6)), r"initial_state has the wrong shape; expected \(9,\)"),
        (dict(initial_state=np.zeros(9), wheel_angles=(0, 0, 0)), "either initial_state"),
        (dict(tolerances={"rtol": 1e-9}), "tolerances must be a Tolerances"),
        (dict(budgets=(100, 10)), "budgets must be a Budgets"),
        (dict(timepts=[0.0, 2.0, 1.0]), "strictly increasing"),
        (dict(timepts=[0.0, 20.0]), r"timepts must lie in \[t0, t_final\] = \[0, 2\] s"),
        (dict(params=[("m", 40.0)]), "params must be a dict of the robot's fields"),
        (dict(params={"m": -1.0}), "m must be"),
        (dict(breakpoints=[0.5, math.nan]), "breakpoints must be finite"),
        (dict(breakpoints="soon"), "breakpoints must be"),
        (dict(wheel_angles=(0.0, 1e12, 0.0)), "reduce them modulo"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = dict(inputs=[1.0, 1.0, 1.0], t_final=2.0)
    args.update(kwargs)
    inputs, t_final = args.pop("inputs"), args.pop("t_final")
    with pytest.raises(ValueError, match=match):
        simulate(P, inputs, t_final, **args)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        (lambda: Tolerances(rtol=0.0), "rtol must be finite and positive"),
        (lambda: Tolerances(rtol=1e-16), "rtol must be at least 1e-14"),
        (lambda: Tolerances(atol=math.nan), "atol must be finite and positive"),
        (lambda: Tolerances(max_step=0.0), "max_step must be positive"),
        (lambda: Tolerances(rtol="1e-9"), "rtol must be a number"),
        (lambda: Budgets(max_steps=0), "max_steps must be an integer >= 1"),
        (lambda: Budgets(max_events=2.5), "max_events must be an integer >= 1"),
        (lambda: Budgets(zeno_events=1), "zeno_events must be an integer >= 2"),
        (lambda: Budgets(zeno_window=-1.0), "zeno_window must be finite and positive"),
    ],
)
def test_bad_option_groups(options, match):
    with pytest.raises(ValueError, match=match):
        options()


def test_params_overrides_the_robot_as_in_python_control():
    u = [6.0, -3.0, 1.0]  # translates (equal voltages only turn the robot: m would not show)
    heavy = simulate(P, u, 1.0, params={"m": 40.0})
    same = simulate(P.replace(m=40.0), u, 1.0)
    light = simulate(P, u, 1.0)
    np.testing.assert_array_equal(heavy.states, same.states)
    assert np.abs(heavy.states[:, -1] - light.states[:, -1]).max() > 1e-3


def test_input_built_for_other_parameters_rejected():
    u = inverse_dynamics_input(P.replace(m=40.0), paper_case(1))
    with pytest.raises(ValueError, match="built for other robot parameters"):
        simulate(P, u, 1.0)
    with pytest.raises(ValueError, match="robot must be a RobotParameters"):
        simulate({"m": 1.0}, u, 1.0)  # type: ignore[arg-type]


@pytest.mark.parametrize("sliding", ["equivalent", "filippov"])
def test_two_wheels_slide_at_once(sliding):
    # Spinning on a 0.5 m circle at 0.6 rad/s with constant body velocity: wheels 1 and 2
    # have d·v = -0.25 omega, inside their window. Started exactly on a switching angle they
    # slide from t = 0 (both events are due at the first instant).
    ref = CircleReference(0.5, 0.6, 0.6, phase=-math.pi / 2)
    u = inverse_dynamics_input(P, ref)
    res = simulate(P, u, 2.0, wheel_angles=(math.pi / 8, math.pi / 8, 0.0), sliding=sliding)
    first = res.events[:2]
    assert [(e.time, e.kind) for e in first] == [(0.0, "slide_start")] * 2
    assert {e.wheel for e in first} == {1, 2}
    s1 = next(s for s in res.sliding if s.wheel == 1)
    s2 = next(s for s in res.sliding if s.wheel == 2)
    end = min(s1.end, s2.end)
    assert end > 0.1
    both = (res.time > 0.0) & (res.time < end)
    np.testing.assert_array_equal(res.states[6:8, both], math.pi / 8)
    L = res.contact_radius[:2, both]
    assert np.all((L >= P.D_in) & (L <= P.D_out))
    assert np.all(res.mode[both] == 0)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    radius=st.floats(0.2, 2.0),
    alpha=st.floats(-1.0, 1.0),
    beta=st.floats(-2.0, 2.0),
    angles=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    scale=st.floats(0.5, 2.0),
)
def test_random_motions_finish_consistently(radius, alpha, beta, angles, scale):
    """Random references, wheel angles and robots: the simulation ends, and its events and
    sliding intervals are consistent (never hangs: the Zeno guard and step budget stand by)."""
    p = P.replace(m=P.m * scale, D_out=P.D_in * (1.1 + scale / 2))
    ref = CircleReference(radius, alpha, beta)
    res = simulate(p, inverse_dynamics_input(p, ref), 2.0, wheel_angles=angles)
    assert res.time[-1] == 2.0 and np.all(np.diff(res.time) >= 0)
    assert np.all(np.isfinite(res.states))
    w = p.sector_width
    for e in res.events:
        k = e.angle / w - 0.5
        assert abs(k - round(k)) < 1e-9
    for s in res.sliding:
        inside = (res.time > s.start) & (res.time < s.end)
        np.testing.assert_array_equal(res.states[5 + s.wheel, inside], s.angle)
        L = res.contact_radius[s.wheel - 1, inside]
        assert np.all((L >= p.D_in - 1e-9) & (L <= p.D_out + 1e-9))


def test_the_integrators_tableau_is_scipys_bit_for_bit():
    """Read from SciPy's coefficient file (not importing scipy.integrate): the same numbers as
    the scipy.integrate.DOP853 class."""
    from scipy.integrate import DOP853

    from omni_analysis.simulation import _dop853 as rk

    for ours, theirs in [
        (rk._A, DOP853.A),
        (rk._B, DOP853.B),
        (rk._C, DOP853.C),
        (rk._E3, DOP853.E3),
        (rk._E5, DOP853.E5),
        (rk._D, DOP853.D),
        (rk._A_EXTRA, DOP853.A_EXTRA),
        (rk._C_EXTRA, DOP853.C_EXTRA),
    ]:
        np.testing.assert_array_equal(ours, theirs)


def test_an_open_loop_simulation_imports_neither_python_control_nor_scipy_integrate():
    import subprocess
    import sys

    code = (
        "import sys, omni_analysis as oa; "
        "oa.simulate(oa.RobotParameters.paper(), oa.paper_case(1), 1.0); "
        "print(sorted(m for m in ('control', 'matplotlib', 'scipy.signal', 'scipy.integrate') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-1000:]
    assert out.stdout.strip() == "[]"


def test_sample_picks_the_right_limit_at_an_event_and_refuses_other_times():
    from omni_analysis.simulation.results import sample

    grid = np.linspace(0.0, 2.0, 201)
    res = simulate(P, paper_case(1), 2.0, timepts=grid)
    X = sample(res, grid)
    for j, t in enumerate(grid[::20]):  # independent: the last row recorded at each time
        last = np.nonzero(res.time == t)[0][-1]
        np.testing.assert_array_equal(X[:, 20 * j], res.states[:, last])
    with pytest.raises(ValueError, match=r"time 0\.0055 s is not an output time"):
        sample(res, [0.0, 0.0055])
    with pytest.raises(ValueError, match="not an output time"):
        sample(res, [-1.0])


def test_the_compiled_cores_event_table_reads_as_the_python_cores_tuple():
    a = simulate(P, paper_case(2), 8.0, core="compiled")
    b = simulate(P, paper_case(2), 8.0, core="python")
    assert type(a.events).__name__ == "EventTable" and isinstance(b.events, tuple)
    assert len(a.events) == len(b.events) and a.switch_counts == b.switch_counts
    assert [(e.kind, e.wheel) for e in a.events] == [(e.kind, e.wheel) for e in b.events]
    assert [(s.wheel, s.angle) for s in a.sliding] == [(s.wheel, s.angle) for s in b.sliding]
    np.testing.assert_allclose(a.mode_change_times, b.mode_change_times, atol=1e-8)
    assert [m for *_, m in a.mode_segments] == [m for *_, m in b.mode_segments]
    assert a.events == tuple(a.events) and a.events[-1] == tuple(a.events)[-1]
