"""Shared helpers for the tests: random valid parameters, tolerances."""

import numpy as np

from omni_analysis import RobotParameters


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
