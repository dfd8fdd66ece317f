"""Shared helpers for the tests: random valid parameters and designs, tolerances, the
comparison of the compiled and the interpreted simulator cores."""

import contextlib
import logging
import math

import numpy as np

from omni_analysis import RobotParameters, simulate

TOL = 1e-9


def random_parameters(rng: np.random.Generator, **changes) -> RobotParameters:
    """The paper's robot with every scalar scaled by a random factor in [0.5, 2] (D_in < D_out)."""
    base = RobotParameters.paper()
    values = {}
    for name in ("m", "Iv", "R", "I0", "kt", "kb", "n", "b0", "Ra"):
        values[name] = getattr(base, name) * rng.uniform(0.5, 2.0)
    d_in = base.D_in * rng.uniform(0.5, 2.0)
    values["D_in"] = d_in
    values["D_out"] = d_in * rng.uniform(1.05, 2.0)
    values.update(changes)
    return base.replace(**values)


def assert_close_rel(actual, expected, rtol=1e-12):
    """Relative agreement, with an absolute floor at rtol times the largest entry."""
    expected = np.asarray(expected, dtype=float)
    scale = max(float(np.max(np.abs(expected))), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


def random_design(rng, n_wheels):
    """A random N-wheel design: wheel directions, radii and mass (every mode regular)."""
    while True:
        psi = np.sort(rng.uniform(0.0, 2.0 * math.pi, n_wheels))
        d_in = rng.uniform(0.12, 0.25)
        try:
            return RobotParameters.paper(
                psi=psi, D_in=d_in, D_out=d_in * rng.uniform(1.2, 1.8), m=rng.uniform(10, 30)
            )
        except ValueError:  # a mode with a singular J_M: draw again
            continue


def run_both_cores(params, inputs, t_final, **kw):
    """The same simulation on the interpreted and on the compiled core, on a 301-point grid."""
    grid = np.linspace(kw.pop("t0", 0.0), t_final, 301)
    ref = simulate(params, inputs, t_final, core="python", timepts=grid, **kw)
    fast = simulate(params, inputs, t_final, core="compiled", timepts=grid, **kw)
    return ref, fast


def assert_same_run(ref, fast, tol=TOL):
    """The compiled run ``fast`` has the events, states and radii of the interpreted ``ref``."""
    assert ref.stats["compiled"] == 0 and fast.stats["compiled"] == 1
    assert [(e.kind, e.wheel, e.mode_before, e.mode_after) for e in fast.events] == [
        (e.kind, e.wheel, e.mode_before, e.mode_after) for e in ref.events
    ]
    if ref.events:
        times = np.array([[e.time for e in r.events] for r in (ref, fast)])
        np.testing.assert_allclose(times[1], times[0], rtol=0, atol=tol)
        angles = np.array([[e.angle for e in r.events] for r in (ref, fast)])
        np.testing.assert_array_equal(angles[1], angles[0])
    assert fast.time.shape == ref.time.shape
    np.testing.assert_allclose(fast.time, ref.time, rtol=0, atol=tol)
    np.testing.assert_allclose(fast.states, ref.states, rtol=0, atol=tol)
    np.testing.assert_allclose(fast.contact_radius, ref.contact_radius, rtol=0, atol=tol)
    np.testing.assert_array_equal(fast.mode, ref.mode)
    assert [(s.wheel, s.angle) for s in fast.sliding] == [(s.wheel, s.angle) for s in ref.sliding]
    assert fast.sliding_model == ref.sliding_model and fast.reset == ref.reset


@contextlib.contextmanager
def dask_local_client():
    """A Dask client of two single-threaded worker processes on any free port, the cluster
    closed after; skips the test without ``distributed``."""
    import pytest

    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # any free port: never collide with a running Dask
            silence_logs=logging.CRITICAL,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client
