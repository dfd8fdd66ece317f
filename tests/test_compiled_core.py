"""The compiled core against the interpreted (reference) core: same events, same states.

Each case runs both cores on the same output grid. The event sequences (kind, wheel, modes)
must be identical, event times and states agree within 1e-9 (both cores follow the same
algorithm; they differ only in floating-point summation order).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from omni_analysis import (
    CircleReference,
    LineReference,
    RobotParameters,
    SimulationError,
    ZenoError,
    inverse_dynamics_input,
    paper_case,
    simulate,
)

P = RobotParameters.paper()
TOL = 1e-9


def _both(params, inputs, t_final, **kw):
    grid = np.linspace(kw.pop("t0", 0.0), t_final, 301)
    ref = simulate(params, inputs, t_final, core="python", timepts=grid, **kw)
    fast = simulate(params, inputs, t_final, core="compiled", timepts=grid, **kw)
    return ref, fast


def _assert_same(ref, fast):
    assert ref.stats["compiled"] == 0 and fast.stats["compiled"] == 1
    assert [(e.kind, e.wheel, e.mode_before, e.mode_after) for e in fast.events] == [
        (e.kind, e.wheel, e.mode_before, e.mode_after) for e in ref.events
    ]
    if ref.events:
        times = np.array([[e.time for e in r.events] for r in (ref, fast)])
        np.testing.assert_allclose(times[1], times[0], rtol=0, atol=TOL)
        angles = np.array([[e.angle for e in r.events] for r in (ref, fast)])
        np.testing.assert_array_equal(angles[1], angles[0])
    assert fast.time.shape == ref.time.shape
    np.testing.assert_allclose(fast.time, ref.time, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.states, ref.states, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.contact_radius, ref.contact_radius, rtol=0, atol=TOL)
    np.testing.assert_array_equal(fast.mode, ref.mode)
    assert [(s.wheel, s.angle) for s in fast.sliding] == [(s.wheel, s.angle) for s in ref.sliding]
    assert fast.sliding_model == ref.sliding_model and fast.reset == ref.reset


@pytest.mark.parametrize("case", [1, 2])
@pytest.mark.parametrize(
    ("reset", "sliding", "t_final"),
    [
        ("continuous", "equivalent", 30.0),
        ("impact", "equivalent", 15.0),
        ("continuous", "filippov", 15.0),
        ("impact", "filippov", 20.0),
    ],
)
def test_paper_cases_match_the_reference_core(case, reset, sliding, t_final):
    ref, fast = _both(P, paper_case(case), t_final, reset=reset, sliding=sliding)
    assert len(ref.events) > 50 and ref.sliding  # the cases switch and slide
    _assert_same(ref, fast)


def _random_design(rng, n_wheels):
    while True:
        psi = np.sort(rng.uniform(0.0, 2.0 * math.pi, n_wheels))
        d_in = rng.uniform(0.12, 0.25)
        try:
            return RobotParameters.paper(
                psi=psi, D_in=d_in, D_out=d_in * rng.uniform(1.2, 1.8), m=rng.uniform(10, 30)
            )
        except ValueError:  # a mode with a singular J_M: draw again
            continue


@pytest.mark.parametrize("n_wheels", [3, 4, 5, 6])
@pytest.mark.parametrize("seed", [0, 1])
def test_random_designs_angles_resets_and_sliding_models_match(n_wheels, seed):
    rng = np.random.default_rng(100 * n_wheels + seed)
    params = _random_design(rng, n_wheels)
    ref_motion = CircleReference(
        rng.uniform(0.5, 1.5), rng.uniform(0.1, 0.4), rng.uniform(-0.6, 0.6), phase=1.0
    )
    kw = {
        "wheel_angles": rng.uniform(-3.0, 3.0, n_wheels),
        "reset": ("continuous", "impact")[seed],
        "sliding": ("equivalent", "filippov")[(seed + n_wheels) % 2],
    }
    try:
        ref = simulate(params, ref_motion, 8.0, core="python", **kw)
    except SimulationError as exc:  # then the compiled core must fail the same way
        with pytest.raises(type(exc)) as caught:
            simulate(params, ref_motion, 8.0, core="compiled", **kw)
        assert str(caught.value) == str(exc)
        return
    assert ref.events
    _assert_same(*_both(params, ref_motion, 8.0, **kw))


@pytest.mark.parametrize("model", ["average", "mode:5"])
def test_fixed_models_match(model):
    _assert_same(*_both(P, paper_case(2), 20.0, model=model))


def test_line_reference_constant_and_sampled_voltages_match():
    line = LineReference((0.0, 0.0, 0.3), (0.2, -0.1, 0.5))
    _assert_same(*_both(P, line, 6.0, wheel_angles=(0.1, 0.2, 0.3)))
    _assert_same(*_both(P, np.array([2.0, -1.0, 0.5]), 4.0))
    grid = np.linspace(0.0, 4.0, 41)
    volts = np.vstack([3 * np.sin(grid), np.cos(2 * grid), np.full_like(grid, -1.0)])
    ref = simulate(P, volts, 4.0, timepts=grid, core="python")
    fast = simulate(P, volts, 4.0, timepts=grid, core="compiled")
    _assert_same(ref, fast)


def test_steps_onto_declared_breakpoints_and_a_late_start_like_the_reference():
    u = inverse_dynamics_input(paper_case(1), P)
    _assert_same(*_both(P, u, 12.0, t0=2.0, breakpoints=[3.3, 7.1], max_step=0.5))


def test_budget_failures_raise_the_reference_core_errors():
    for kw, kind in (
        ({"max_events": 5}, SimulationError),
        ({"max_steps": 40}, SimulationError),
        ({"zeno_events": 3, "zeno_window": 1.0}, ZenoError),
    ):
        with pytest.raises(kind) as expected:
            simulate(P, paper_case(1), 30.0, core="python", **kw)
        with pytest.raises(kind) as got:
            simulate(P, paper_case(1), 30.0, core="compiled", **kw)
        assert str(got.value) == str(expected.value)


def test_auto_takes_the_compiled_core_only_where_it_applies():
    assert simulate(P, paper_case(1), 1.0).stats["compiled"] == 1
    assert simulate(P, lambda t: np.ones(3), 1.0).stats["compiled"] == 0
    ctrl = simulate(P, paper_case(1), 1.0, controller=lambda t, x: np.zeros(3))
    assert ctrl.stats["compiled"] == 0


def test_compiled_core_refuses_what_it_cannot_run_and_unknown_cores():
    with pytest.raises(ValueError, match="user's callable"):
        simulate(P, lambda t: np.ones(3), 1.0, core="compiled")
    with pytest.raises(ValueError, match="controller or saturation"):
        simulate(P, paper_case(1), 1.0, core="compiled", saturation=12.0)
    with pytest.raises(ValueError, match="1 GiB"):
        simulate(P, paper_case(1), 1.0, core="compiled", max_steps=10**9)
    with pytest.raises(ValueError, match="core must be 'auto', 'compiled' or 'python'"):
        simulate(P, paper_case(1), 1.0, core="numba")
