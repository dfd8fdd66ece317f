"""The compiled core against the interpreted (reference) core: same events, same states.

Each case runs both cores on the same output grid. The event sequences (kind, wheel, modes)
must be identical, event times and states agree within 1e-9 (both cores follow the same
algorithm; they differ only in floating-point summation order).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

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
from omni_analysis.control.tracking import computed_torque
from omni_analysis.simulation import Budgets, Tolerances

from .helpers import assert_same_run, random_design, run_both_cores

P = RobotParameters.paper()
TOL = 1e-9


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
    ref, fast = run_both_cores(P, paper_case(case), t_final, reset=reset, sliding=sliding)
    assert len(ref.events) > 50 and ref.sliding  # the cases switch and slide
    assert_same_run(ref, fast)


@pytest.mark.parametrize("n_wheels", [3, 4, 5, 6])
@pytest.mark.parametrize("seed", [0, 1])
def test_random_designs_angles_resets_and_sliding_models_match(n_wheels, seed):
    rng = np.random.default_rng(100 * n_wheels + seed)
    params = random_design(rng, n_wheels)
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
    assert_same_run(*run_both_cores(params, ref_motion, 8.0, **kw))


@pytest.mark.parametrize("model", ["average", "mode:5", "constant:0.27"])
def test_fixed_models_match(model):
    assert_same_run(*run_both_cores(P, paper_case(2), 20.0, model=model))


def test_a_constant_radius_model_at_the_average_radius_is_the_average_model():
    avg = simulate(P, paper_case(1), 10.0, model="average")
    const = simulate(P, paper_case(1), 10.0, model=f"constant:{P.L_average!r}")
    assert const.model == f"constant:{P.L_average:g}"
    np.testing.assert_array_equal(const.states, avg.states)
    other = simulate(P, paper_case(1), 10.0, model="constant:0.3")
    np.testing.assert_array_equal(other.contact_radius, 0.3)
    for bad in ("constant:", "constant:abc", "constant:-0.1", "constant:inf"):
        with pytest.raises(ValueError, match="constant"):
            simulate(P, paper_case(1), 1.0, model=bad)


def test_line_reference_constant_and_sampled_voltages_match():
    line = LineReference((0.0, 0.0, 0.3), (0.2, -0.1, 0.5))
    assert_same_run(*run_both_cores(P, line, 6.0, wheel_angles=(0.1, 0.2, 0.3)))
    assert_same_run(*run_both_cores(P, np.array([2.0, -1.0, 0.5]), 4.0))
    grid = np.linspace(0.0, 4.0, 41)
    volts = np.vstack([3 * np.sin(grid), np.cos(2 * grid), np.full_like(grid, -1.0)])
    ref = simulate(P, volts, 4.0, timepts=grid, core="python")
    fast = simulate(P, volts, 4.0, timepts=grid, core="compiled")
    assert_same_run(ref, fast)


def test_steps_onto_declared_breakpoints_and_a_late_start_like_the_reference():
    u = inverse_dynamics_input(P, paper_case(1))
    assert_same_run(
        *run_both_cores(
            P, u, 12.0, t0=2.0, breakpoints=[3.3, 7.1], tolerances=Tolerances(max_step=0.5)
        )
    )


def test_budget_failures_raise_the_reference_core_errors():
    for kw, kind in (
        ({"budgets": Budgets(max_events=5)}, SimulationError),
        ({"budgets": Budgets(max_steps=40)}, SimulationError),
        ({"budgets": Budgets(zeno_events=3, zeno_window=1.0)}, ZenoError),
    ):
        with pytest.raises(kind) as expected:
            simulate(P, paper_case(1), 30.0, core="python", **kw)
        with pytest.raises(kind) as got:
            simulate(P, paper_case(1), 30.0, core="compiled", **kw)
        assert str(got.value) == str(expected.value)


@pytest.mark.parametrize("model", ["average", "switching"])
@pytest.mark.parametrize("dt", [None, 0.01])
def test_computed_torque_in_the_loop_matches_continuous_and_sampled(model, dt):
    ref = paper_case(1)
    x0 = ref.initial_state(np.zeros(3))
    x0[0] += 0.05  # start 5 cm off: the law works, and saturates at first
    ctrl = computed_torque(P, ref, model=model, dt=dt)
    ref_run, fast = run_both_cores(P, None, 12.0, initial_state=x0, controller=ctrl, saturation=5.0)
    # The clipped voltage has kinks inside steps: there each core is ~2e-9 off a converged
    # (rtol=1e-13) run, so the cores agree to integration accuracy (1e-8), not round-off.
    assert_same_run(ref_run, fast, tol=10 * TOL)
    # the voltage is the law of the state: its gains (tens of V per m or m/s) scale the
    # state's difference
    np.testing.assert_allclose(fast.inputs, ref_run.inputs, rtol=0, atol=200 * TOL)
    np.testing.assert_allclose(fast.feedforward, ref_run.feedforward, rtol=0, atol=TOL)
    assert ref_run.time_saturated > 0.0
    assert fast.time_saturated == pytest.approx(ref_run.time_saturated, abs=TOL)
    if dt is None:
        assert fast.controller_samples is None and ref_run.controller_samples is None
    else:
        a, b = ref_run.controller_samples, fast.controller_samples
        np.testing.assert_allclose(b.time, a.time, rtol=0, atol=1e-12)
        np.testing.assert_allclose(b.outputs, a.outputs, rtol=0, atol=200 * TOL)
        assert b.states.shape == a.states.shape == (0, a.time.size)


def test_tracking_a_line_with_four_wheels_matches():
    params = RobotParameters.paper(psi=np.deg2rad([45, 135, 225, 315]))
    line = LineReference((0.0, 0.0, 0.0), (0.2, 0.1, 0.4))
    x0 = line.initial_state(np.zeros(4))
    x0[1] -= 0.03
    ctrl = computed_torque(params, line, model="switching", dt=0.02)
    ref_run, fast = run_both_cores(params, line, 6.0, initial_state=x0, controller=ctrl)
    assert_same_run(ref_run, fast)
    np.testing.assert_allclose(fast.inputs, ref_run.inputs, rtol=0, atol=20 * TOL)


def test_auto_takes_the_compiled_core_only_where_it_applies():
    assert simulate(P, paper_case(1), 1.0).stats["compiled"] == 1
    assert simulate(P, paper_case(1), 1.0, saturation=12.0).stats["compiled"] == 1
    ct = computed_torque(P, paper_case(1), dt=0.01)
    assert simulate(P, None, 1.0, controller=ct).stats["compiled"] == 1
    assert simulate(P, lambda t: np.ones(3), 1.0).stats["compiled"] == 0
    ctrl = simulate(P, paper_case(1), 1.0, controller=lambda t, x: np.zeros(3))
    assert ctrl.stats["compiled"] == 0
    enc = computed_torque(P, paper_case(1), model="switching", dt=0.01, encoder_counts=4096)
    assert simulate(P, None, 1.0, controller=enc).stats["compiled"] == 0


def test_compiled_core_refuses_what_it_cannot_run_and_unknown_cores():
    with pytest.raises(ValueError, match="user's callable"):
        simulate(P, lambda t: np.ones(3), 1.0, core="compiled")
    with pytest.raises(ValueError, match="a Python callable k"):
        simulate(P, paper_case(1), 1.0, core="compiled", controller=lambda t, x: np.zeros(3))
    other = computed_torque(P.replace(m=20.0), paper_case(1))
    with pytest.raises(ValueError, match="for these parameters"):
        simulate(P, None, 1.0, core="compiled", controller=other)
    with pytest.raises(ValueError, match="1 GiB"):
        simulate(P, paper_case(1), 1.0, core="compiled", budgets=Budgets(max_steps=10**9))
    with pytest.raises(ValueError, match="core must be 'auto', 'compiled' or 'python'"):
        simulate(P, paper_case(1), 1.0, core="numba")


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    n_wheels=st.integers(3, 5),
    seed=st.integers(0, 10**6),
    reset=st.sampled_from(["continuous", "impact"]),
    sliding=st.sampled_from(["equivalent", "filippov"]),
    sampled=st.booleans(),
)
def test_property_random_robots_and_voltages_give_the_same_run(
    n_wheels, seed, reset, sliding, sampled
):
    rng = np.random.default_rng(seed)
    params = random_design(rng, n_wheels)
    if sampled:  # a random piecewise-linear voltage on a 0.25 s grid
        grid = np.linspace(0.0, 3.0, 13)
        volts = rng.uniform(-8.0, 8.0, (n_wheels, grid.size))
        kw = {"timepts": grid}
    else:
        volts, kw = rng.uniform(-8.0, 8.0, n_wheels), {}
    kw.update(reset=reset, sliding=sliding, wheel_angles=rng.uniform(-2.0, 2.0, n_wheels))
    try:
        ref = simulate(params, volts, 3.0, core="python", **kw)
    except SimulationError as exc:
        with pytest.raises(type(exc)) as caught:
            simulate(params, volts, 3.0, core="compiled", **kw)
        assert str(caught.value) == str(exc)
        return
    fast = simulate(params, volts, 3.0, core="compiled", **kw)
    if "timepts" not in kw:  # compare on a common grid (the steps differ at round-off)
        grid = np.linspace(0.0, 3.0, 61)
        ref = simulate(params, volts, 3.0, core="python", timepts=grid, **kw)
        fast = simulate(params, volts, 3.0, core="compiled", timepts=grid, **kw)
    assert_same_run(ref, fast)


def test_is_cached_tells_a_cold_cache_from_a_warm_one(tmp_path):
    import subprocess
    import sys

    code = "from omni_analysis.simulation._compiled import is_cached; print(is_cached())"
    env = {**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    cold = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert cold.stdout.strip() == "False", cold.stderr
    from omni_analysis.simulation._compiled import is_cached

    simulate(P, paper_case(1), 0.1)  # this process's cache is warm
    assert is_cached()


def test_core_cache_key_covers_every_kernel_source():
    """The cache stamp hashes the kernels' files: each named source exists, and every kernel
    file is named (a renamed file would otherwise leave a stale cache in place)."""
    from pathlib import Path

    from omni_analysis.simulation import _compiled

    here = Path(_compiled.__file__).parent
    # bridge and controllers pack arrays; user_functions makes the cfuncs passed to the core
    # as values (the core's type names their signature, not their file); resumable drives
    # the loop from Python
    python_side = {"__init__", "bridge", "controllers", "resumable", "user_functions"}
    kernels = {p.stem for p in here.glob("*.py")} - python_side
    assert set(_compiled._SOURCES) == kernels
    # the step-size controller's constants live in the shared _dop853.py, also hashed
    assert {p.name for p in _compiled.core_sources()} == {f"{k}.py" for k in kernels} | {
        "_dop853.py"
    }
    assert all(p.exists() for p in _compiled.core_sources())


def _raise_as_numba_cache_does():
    """An UnpicklingError raised from a frame of numba's caching module, as a corrupt cache
    file makes numba raise on every run."""
    import pickle

    code = compile(
        "raise pickle.UnpicklingError('invalid load key')", "numba/core/caching.py", "exec"
    )
    exec(code, {"pickle": pickle})


def test_an_unreadable_core_cache_is_removed_and_the_run_goes_on(monkeypatch):
    import omni_analysis.simulation._compiled.bridge as bridge

    expected = simulate(P, paper_case(1), 1.0)
    real, calls, removed = bridge.run, [], []

    def run_once_corrupt(*args):
        calls.append(1)
        if len(calls) == 1:
            _raise_as_numba_cache_does()
        return real(*args)

    monkeypatch.setattr(bridge, "run", run_once_corrupt)
    monkeypatch.setattr(bridge, "remove_cache", lambda: removed.append(1))
    with pytest.warns(
        RuntimeWarning, match="cache was unreadable .*UnpicklingError.* compiled again"
    ):
        res = simulate(P, paper_case(1), 1.0)
    assert removed == [1] and len(calls) == 2 and res.stats["compiled"] == 1
    np.testing.assert_array_equal(res.states, expected.states)


def test_other_errors_of_the_core_are_not_taken_for_a_corrupt_cache(monkeypatch):
    import omni_analysis.simulation._compiled.bridge as bridge

    def broken(*args):
        raise ValueError("something else")

    monkeypatch.setattr(bridge, "run", broken)
    monkeypatch.setattr(bridge, "remove_cache", lambda: pytest.fail("the cache was removed"))
    with pytest.raises(ValueError, match="something else"):
        simulate(P, paper_case(1), 1.0)


@pytest.mark.slow
def test_a_corrupt_cache_file_on_disk_is_recompiled(tmp_path):
    """A copy of the package whose cached machine code of loop.run is garbage: every run
    raised UnpicklingError; now the first one says so, recompiles and succeeds."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    import omni_analysis

    copy = tmp_path / "omni_analysis"
    shutil.copytree(Path(omni_analysis.__file__).parent, copy)
    cached = sorted((copy / "simulation" / "_compiled" / "__pycache__").glob("loop.run-*.nbc"))
    if not cached:
        pytest.skip("the compiled core is not cached here")
    for path in cached:  # every signature cached here: the run below loads one of them
        path.write_bytes(b"\xb4 not a pickle")
    code = "import omni_analysis as oa; print(oa.simulate(oa.RobotParameters.paper(), "
    code += "oa.paper_case(1), 1.0).stats['compiled'])"
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=600,
        env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"},
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr[-1500:]
    assert done.stdout.strip() == "1" and "cache was unreadable" in done.stderr


def test_the_python_api_announces_a_compile(monkeypatch):
    """A user's first oa.simulate sat 47 s with no word while the core compiled."""
    import omni_analysis.simulation._compiled as compiled
    from omni_analysis.simulation import CoreCompileWarning

    monkeypatch.setattr(compiled, "_ANNOUNCED", [])
    monkeypatch.setattr(compiled, "is_cached", lambda: False)  # as on a fresh machine
    with pytest.warns(CoreCompileWarning, match="compiling the simulator core"):
        simulate(P, paper_case(1), 0.1)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(P, paper_case(1), 0.1)  # once per process


def test_read_only_arrays_run_the_same_compiled_core_without_compiling_it_again():
    # numba types a read-only array apart from a writeable one: a read-only time grid or
    # voltage table must not cost another minute of compilation (nor another cache entry)
    from omni_analysis.simulation._compiled.loop import run

    robot = RobotParameters.paper()
    grid = np.linspace(0.0, 2.0, 21)
    table = np.tile(np.array([[3.0], [-2.0], [1.0]]), (1, grid.size))
    first = simulate(robot, table, 2.0, timepts=grid, core="compiled")
    compiled = len(run.signatures)
    frozen_grid, frozen_table = grid.copy(), table.copy()
    frozen_grid.flags.writeable = frozen_table.flags.writeable = False
    again = simulate(robot, frozen_table, 2.0, timepts=frozen_grid, core="compiled")
    assert len(run.signatures) == compiled
    assert np.array_equal(again.states, first.states)
