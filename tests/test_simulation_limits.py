"""The simulator at its limits: budgets, Zeno pile-ups, breakpoints, extreme inputs, errors."""

import itertools
import math

import numpy as np
import pytest

from omni_analysis import (
    CircleReference,
    RobotParameters,
    SimulationError,
    inverse_dynamics_input,
    moving_frame_matrices,
    simulate,
)
from omni_analysis.simulation import Budgets

from .helpers import random_parameters

P = RobotParameters.paper()
B = math.pi / 8  # the first switching angle: phi = 0 is an outer (D_out) contact


def _on_surface_state(shaft_rate: float, omega: float) -> list[float]:
    """Wheel 3 (psi = 0) exactly on the switching angle, its outer-sector shaft rate given."""
    vx = shaft_rate * P.R - P.D_out * omega
    return [0.0, 0.0, 0.0, vx, 0.0, omega, 0.0, 0.0, B]


def _sliding_consistent(res, p=P):
    """Every slide starts where both sectors point into the surface and keeps L* inside."""
    for s in res.sliding:
        inside = (res.time >= s.start) & (res.time <= s.end)
        L = res.contact_radius[s.wheel - 1, inside]
        assert np.all((L >= p.D_in - 1e-9) & (L <= p.D_out + 1e-9)), (s, L.min(), L.max())
    for e in res.events:
        if e.kind == "slide_start":
            k = np.nonzero(res.time == e.time)[0][0]
            V = res.states[3:6, k]
            d = np.array(p.directions)[e.wheel - 1]
            below = d @ V[:2] + p.D_out * V[2]  # the wheels start in outer sectors here
            above = d @ V[:2] + p.D_in * V[2]
            rates = sorted((below, above))
            assert rates[0] <= 0.0 <= rates[1], (e, below, above)


@pytest.mark.parametrize("omega", [0.0, 1e-12, 1e-9, 1e-6])
@pytest.mark.parametrize("shaft_rate", [1e-7, 1e-5])
def test_grazing_crossing_right_after_a_switch(omega, shaft_rate):
    """The wheel crosses onto the inner sector at t = 0 and turns back at once: the return
    crossing is located inside the next step, not at its start (a bare ValueError with
    L* = -0.3 m or -inf before the fix, or a slide started from one sector's rate)."""
    res = simulate(
        P, np.array([0.5, 0.5, -1.0]), 0.05, initial_state=_on_surface_state(shaft_rate, omega)
    )
    assert res.time[-1] == 0.05 and np.all(np.isfinite(res.states))
    _sliding_consistent(res)
    kinds = [e.kind for e in res.events]
    assert kinds[0] in ("switch", "slide_start")
    if kinds[0] == "switch":
        # crossed up onto D_in, then back down: two crossings, and no sliding between
        assert kinds[:2] == ["switch", "switch"]
        assert res.events[1].time > 0.0
        assert res.events[1].mode_after == res.events[0].mode_before


def test_slide_exit_at_a_tiny_rotation_rate_does_not_crash():
    """While sliding with omega ~ 1e-6 rad/s, trial stages past the exit put L* far outside
    [D_in, D_out]; the step shrinks instead of raising ValueError."""
    res = simulate(P, np.array([0.5, 0.5, -1.0]), 0.05, initial_state=_on_surface_state(1e-7, 1e-6))
    kinds = [e.kind for e in res.events]
    assert kinds == ["slide_start", "slide_end"]
    _sliding_consistent(res)


def _energy(res, k, robot=P):
    V = res.states[3:6, k]
    return 0.5 * V @ moving_frame_matrices(robot, res.contact_radius[:, k], V[2]).M @ V


def _assert_energy_never_rises_at_an_instant(res, robot=P):
    """At every event time, from each recorded row to the next (0.5 V^T M2(L) V)."""
    for t in sorted({e.time for e in res.events}):
        idx = np.nonzero(res.time == t)[0]
        energy = [_energy(res, k, robot) for k in idx]
        for a, b in itertools.pairwise(energy):
            assert b <= a * (1.0 + 1e-9), (t, energy)


@pytest.mark.parametrize("seed", range(6))
def test_impact_reset_never_raises_kinetic_energy(seed):
    """Property over random runs: 0.5 V^T M2(L) V never increases from one recorded row to the
    next at an event time under the impact reset, including switches while another wheel
    slides (the continuous reset was applied there before the fix, raising the energy by up
    to 28 %)."""
    rng = np.random.default_rng(seed)
    ref = CircleReference(
        10 ** rng.uniform(-1.0, 0.3),
        rng.uniform(0.1, 1.5) * rng.choice([-1, 1]),
        rng.uniform(-3, 3),
    )
    res = simulate(
        P, inverse_dynamics_input(P, ref), 4.0, reset="impact", wheel_angles=rng.uniform(-3, 3, 3)
    )
    assert res.events
    _assert_energy_never_rises_at_an_instant(res)


@pytest.mark.parametrize("core", ["python", "compiled"])
def test_a_switch_that_ends_another_wheels_slide_is_one_instant(core):
    """A random design (seed 15 of the helpers' generator, found by search) where the impact of
    one wheel's switch puts a sliding wheel's L* beyond its exit radius: that slide ends in
    the same update (the impact solved again with the wheel at the radius it leaves at), so
    no row shows L* outside [D_in, D_out] and the energy falls from row to row. Before, a
    middle row held L* = 0.32 > D_out and the energy rose to the next row."""
    rng = np.random.default_rng(15)
    robot = random_parameters(rng)
    ref = CircleReference(
        10 ** rng.uniform(-1.0, 0.3),
        rng.uniform(0.1, 1.5) * rng.choice([-1, 1]),
        rng.uniform(-3, 3),
    )
    u, phi = inverse_dynamics_input(robot, ref), rng.uniform(-3, 3, 3)
    res = simulate(robot, u, 4.0, reset="impact", wheel_angles=phi, core=core)
    both = [
        t
        for t in {e.time for e in res.events}
        if {"switch", "slide_end"} <= {e.kind for e in res.events if e.time == t}
    ]
    assert len(both) == 2
    span = (robot.D_in * (1 - 1e-9), robot.D_out * (1 + 1e-9))
    for t in both:
        rows = np.nonzero(res.time == t)[0]
        assert len(rows) == 2  # before the instant, after all of its events
        L = res.contact_radius[:, rows]
        assert np.all((span[0] <= L) & (L <= span[1])), L
        ended = [e for e in res.events if e.time == t and e.kind == "slide_end"]
        assert all(e.radius_after in (robot.D_in, robot.D_out) for e in ended)
    _assert_energy_never_rises_at_an_instant(res, robot)


def test_impact_applies_while_another_wheel_slides():
    """A switch of one wheel while another slides: the impact map acts (velocity jumps)."""
    found = False
    for seed in range(30):
        rng = np.random.default_rng(seed)
        ref = CircleReference(rng.uniform(0.1, 1.0), rng.uniform(0.2, 1.0), rng.uniform(1.0, 3.0))
        res = simulate(P, inverse_dynamics_input(P, ref), 4.0, reset="impact")
        for s in res.sliding:
            for e in res.events:
                if e.kind == "switch" and e.wheel != s.wheel and s.start < e.time < s.end:
                    idx = np.nonzero(res.time == e.time)[0]
                    jump = np.abs(res.states[3:6, idx[-1]] - res.states[3:6, idx[0]]).max()
                    assert jump > 0.0
                    assert _energy(res, idx[-1]) <= _energy(res, idx[0]) * (1 + 1e-9)
                    found = True
        if found:
            return
    pytest.fail("no switch during another wheel's sliding found in 30 random runs")


# --- hangs and blow-ups: budgets, breakpoints, true messages ------------------------------

PWM_HZ = 10e3


def _pwm(t):
    """A 10 kHz PWM with 30 % duty on three motors (jumps computed in floating point)."""
    t = np.asarray(t, dtype=float)
    on = (t * PWM_HZ - np.floor(t * PWM_HZ)) < 0.3
    v = np.where(on, 12.0, -4.0)
    gains = np.array([1.0, -1.0, 0.5])
    return v * gains[:, None] if t.ndim else v * gains


def _pwm_edges(t_final):
    k = np.arange(round(t_final * PWM_HZ))
    return np.sort(np.concatenate([k / PWM_HZ, (k + 0.3) / PWM_HZ]))


def test_declared_breakpoints_step_onto_pwm_edges():
    """With breakpoints= the integrator needs about one step per PWM phase and few
    rejections, and agrees with an independent phase-by-phase integration (scipy)."""
    from scipy.integrate import solve_ivp

    from omni_analysis import velocity_derivative

    t_final = 0.02
    edges = _pwm_edges(t_final)
    res = simulate(P, _pwm, t_final, model="average", breakpoints=edges)
    assert res.stats["n_rejected"] < 20
    assert res.stats["n_steps"] < 1.2 * edges.size + 20

    La = np.full(3, P.L_average)

    def rhs(t, x, u):
        V = x[3:6]
        c, s = np.cos(x[2]), np.sin(x[2])
        pose = [c * V[0] - s * V[1], s * V[0] + c * V[1], V[2]]
        phi = (np.array(P.directions) @ V[:2] + La * V[2]) / P.R
        return np.concatenate([pose, velocity_derivative(P, La, V, u), phi])

    x = res.states[:, 0].copy()
    knots = np.concatenate([edges, [t_final]])
    for a, b in itertools.pairwise(knots):
        u = _pwm(0.5 * (a + b))  # constant on each phase
        x = solve_ivp(rhs, (a, b), x, args=(u,), rtol=1e-12, atol=1e-14, method="DOP853").y[:, -1]
    np.testing.assert_allclose(res.states[:, -1], x, rtol=0, atol=1e-9)


def test_undeclared_pwm_still_finishes_within_the_work_budget():
    with pytest.warns(RuntimeWarning, match="breakpoints="):  # most steps rejected
        res = simulate(P, _pwm, 0.005, model="average")
    assert res.time[-1] == 0.005


def test_accumulating_discontinuities_raise_instead_of_hanging():
    """sign(sin(1/(1-t))) jumps infinitely often before t = 1: the work budget ends it with
    the time reached and a hint (it ran > 300 s before)."""

    def chirp(t):
        t = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            v = np.nan_to_num(np.sign(np.sin(1.0 / (1.0 - t))))
        gains = np.array([6.0, -6.0, 3.0])
        return v * gains[:, None] if t.ndim else v * gains

    with pytest.raises(SimulationError, match=r"max_steps=5000 exhausted at t = 0\.9") as info:
        simulate(P, chirp, 1.0, budgets=Budgets(max_steps=5_000))
    assert "breakpoints=" in str(info.value)


def test_huge_voltages_hit_the_event_budget():
    """u = (1e6, -1e6, 1e6) V switched millions of times (> 600 s, growing memory before).
    The runaway guard stops it first; with the guard off the event budget still does."""
    u = np.array([1e6, -1e6, 1e6])
    with pytest.raises(SimulationError, match=r"runaway at t = "):
        simulate(P, u, 1.0, budgets=Budgets(max_events=2000))
    no_guard = Budgets(max_events=2000, max_back_emf=math.inf)
    with pytest.raises(SimulationError, match=r"event budget max_events=2000 exhausted at t = "):
        simulate(P, u, 1.0, budgets=no_guard)


def test_turning_point_on_a_surface_is_a_touch_not_a_zeno_loop():
    """u = (1e5, -1e5, 1e5) V: a wheel reaches a switching angle at its turning point with
    L* = 0.2000000000000193 vs D_in = 0.2; slide start and end alternated at one instant and
    a ZenoError claimed "without sliding". Now it is a grazing touch and the run goes on."""
    no_guard = Budgets(max_back_emf=math.inf)  # 1e5 V is far beyond the runaway guard
    res = simulate(P, np.array([1e5, -1e5, 1e5]), 0.006, budgets=no_guard)
    assert res.time[-1] == 0.006
    _sliding_consistent_any(res)


def _sliding_consistent_any(res, p=P):
    for s in res.sliding:
        inside = (res.time >= s.start) & (res.time <= s.end)
        L = res.contact_radius[s.wheel - 1, inside]
        assert np.all((L >= p.D_in - 1e-9) & (L <= p.D_out + 1e-9))
    times = [e.time for e in res.events]
    assert times == sorted(times)


# --- small API edges -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("inputs", "match"),
    [
        (lambda t: np.array([1.0, 1.0, 1j]), r"complex values \(dtype complex128\) at t = 0"),
        (lambda t: "volts", r"non-numeric values \(dtype <U5\)"),
        (lambda t: np.ones((3, 1)), r"wrong shape; expected \(3,\) instead of \(3, 1\)"),
        (
            lambda t: np.ones(3) * (1.0 + (1j if np.ndim(t) == 0 and t > 0.05 else 0.0)),
            r"complex values .* at t = 0\.05",
        ),
    ],
)
def test_input_callable_defects_are_named(inputs, match):
    with pytest.raises(ValueError, match=match):
        simulate(P, inputs, 0.2)


def test_result_repr_is_one_short_line_and_eq_is_identity():
    res = simulate(P, inverse_dynamics_input(P, CircleReference(1.0, 0.2, 0.3)), 2.0)
    text = repr(res)
    assert "\n" not in text and len(text) < 200
    assert text.startswith("<SimulationResult model='detailed' t_final=2 s, ")
    assert f"{len(res.events)} events" in text and "modes visited" in text
    other = simulate(P, inverse_dynamics_input(P, CircleReference(1.0, 0.2, 0.3)), 2.0)
    assert res == res and res != other  # identity: no elementwise array comparison


def test_an_impact_that_pushes_a_sliding_wheel_off_its_surface_ends_the_slide_at_once():
    """Found by fuzzing: wheel 1 switches (impact reset) while wheel 3 slides and the impact
    moves wheel 3's L* beyond D_out; the slide went on with L* = 0.372 > D_out = 0.366."""
    p = RobotParameters.from_dict(
        {
            "m": 60.74358569737595,
            "Iv": 1.3023949677153217,
            "R": 0.05836716443985121,
            "D_in": 0.20111068747342797,
            "D_out": 0.36630397865675535,
            "I0": 8.441047535110027e-06,
            "kt": 0.04668143585590592,
            "kb": 0.02704330556282888,
            "n": 46.369067325963385,
            "b0": 8.313681364820873e-05,
            "Ra": 0.6828955028754856,
        }
    )
    u = np.array([-611.2443531738628, 461.145021378744, -148.8524574607376])
    angles = [-3.5342917352885173, 1.9634954084936207, 8.246680715673207]
    res = simulate(p, u, 0.08, wheel_angles=angles, reset="impact")
    slid = [s for s in res.sliding if s.wheel == 3]
    assert slid
    for s in slid:
        inside = (res.time > s.start) & (res.time < s.end)
        L = res.contact_radius[2, inside]
        assert np.all((L >= p.D_in - 1e-9) & (L <= p.D_out + 1e-9)), (s, L.max())
    switch = next(e for e in res.events if e.kind == "switch" and e.wheel == 1 and e.time > 0.067)
    ends = [e for e in res.events if e.kind == "slide_end" and e.wheel == 3]
    assert any(e.time == switch.time for e in ends), "the slide ends at the impact"


@pytest.mark.parametrize("core", ["python", "compiled"])
def test_a_runaway_stops_at_once_naming_the_cause(core):
    """Inputs no motor takes (1e5 V): the runaway guard stops the run within the first second,
    names the speed and the likely causes (it ran to the event budget before, blaming only
    'very large inputs'); math.inf turns the guard off."""
    with pytest.raises(SimulationError, match=r"runaway at t = .* unstable controller") as err:
        simulate(P, np.full(3, 1e5), 10.0, core=core)
    t = float(str(err.value).split("runaway at t = ")[1].split(" s")[0])
    emf = float(str(err.value).split("back-EMF could reach ")[1].split(" V")[0])
    assert 0.0 < t < 1.0 and emf > 2400.0
    res = simulate(P, np.full(3, 1e5), 0.01, core=core, budgets=Budgets(max_back_emf=math.inf))
    assert res.time[-1] == 0.01


def test_both_cores_stop_a_runaway_at_the_same_step():
    stops = []
    for core in ("python", "compiled"):
        with pytest.raises(SimulationError) as err:
            simulate(P, np.full(3, 1e5), 10.0, core=core)
        text = str(err.value)
        stops.append((text.split(" s of ")[0], text.split("back-EMF could reach ")[1]))
    assert stops[0] == stops[1]  # the same time (9 digits) and back-EMF (4 digits)


def test_an_unstable_python_control_controller_is_stopped_as_a_runaway():
    control = pytest.importorskip("control")
    positive = control.ss(
        [], [], [], 50.0 * np.ones((3, 3)), inputs=["vx", "vy", "omega"], outputs=3
    )
    with pytest.raises(SimulationError, match=r"runaway at t = 0\.0"):
        simulate(P, np.ones(3), 30.0, controller=positive)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, True, "24"])
def test_the_runaway_guard_takes_a_positive_voltage(bad):
    with pytest.raises(ValueError, match="max_back_emf must be"):
        Budgets(max_back_emf=bad)


def test_an_undeclared_pwm_warns_to_declare_its_breakpoints():
    """A 10 kHz PWM without breakpoints=: most steps are rejected hunting for the jumps (it ran
    24 s silently); the warning names breakpoints=, and with them the run is quiet."""
    import warnings

    f = 10e3

    def pwm(t):
        on = (np.asarray(t) * f) % 1.0 < 0.5
        return np.where(on, 12.0, 0.0) * np.ones((3, *np.shape(t)))

    with pytest.warns(RuntimeWarning, match=r"rejected \d+ steps and accepted \d+.*breakpoints="):
        res = simulate(P, pwm, 0.02)
    assert res.stats["n_rejected"] > res.stats["n_steps"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(P, pwm, 0.02, breakpoints=np.arange(1, 400) / (2 * f))
