"""Linearised modes against python-control's numerical tools and the non-rotating LTI models."""

import control
import numpy as np
import pytest

from omni_analysis import RobotParameters, contact_modes, mode_system, moving_frame_matrices
from omni_analysis.model.linearization import (
    linearize_mode,
    nonrotating_lti,
    trim_input,
    velocity_jacobians,
)

from .helpers import random_parameters

P = RobotParameters.paper()


@pytest.mark.parametrize("mode", [1, 4, 6, 8])
@pytest.mark.parametrize("V0", [(0.2, -0.1, 0.5), (0.0, 0.3, -1.2), (0.0, 0.0, 0.0)])
def test_analytic_jacobians_match_control_linearize(mode, V0):
    p = random_parameters(np.random.default_rng(mode))
    lin = linearize_mode(p, mode, velocity=V0)
    u0 = lin.operating_point.inputs
    x0 = np.concatenate([[0.3, -0.2, 0.7], V0, [0.1, 0.2, 0.3]])
    sys = mode_system(p, mode)
    # the trim holds the velocity exactly
    np.testing.assert_allclose(sys.dynamics(0.0, x0, u0)[3:6], 0.0, atol=1e-12)
    num = control.linearize(sys, x0, u0, eps=1e-7)
    np.testing.assert_allclose(lin.A, num.A[3:6, 3:6], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(lin.B, num.B[3:6], rtol=1e-6, atol=1e-6)
    assert lin.state_labels == ["vx", "vy", "omega"] and lin.input_labels == ["u1", "u2", "u3"]
    np.testing.assert_allclose(lin.operating_point.states, V0)
    # the arrays-only form (the envelope map's) against python-control's numerical Jacobian
    A, B = velocity_jacobians(p, mode, V0)
    np.testing.assert_allclose(A, num.A[3:6, 3:6], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(B, num.B[3:6], rtol=1e-6, atol=1e-6)


@pytest.mark.filterwarnings("ignore:number of constraints")
def test_trim_matches_find_operating_point():
    V0 = np.array([0.25, 0.1, 0.8])
    sys = mode_system(P, 3)
    x0 = np.concatenate([[0.0, 0.0, 0.4], V0, [0.0, 0.0, 0.0]])
    op = control.find_operating_point(
        sys, x0, np.zeros(3), state_indices=list(range(9)), deriv_indices=[3, 4, 5]
    )
    np.testing.assert_allclose(trim_input(P, 3, V0), op.inputs, rtol=1e-8, atol=1e-10)


def test_nonrotating_models():
    for m in contact_modes(P):
        v = nonrotating_lti(P, m)
        M2, C2, B2 = moving_frame_matrices(P, m, 0.0)
        np.testing.assert_allclose(v.A, -np.linalg.solve(M2, C2))
        np.testing.assert_allclose(v.B, np.linalg.solve(M2, B2))
        # equals the rotating linearisation at rest
        np.testing.assert_allclose(v.A, linearize_mode(P, m).A, atol=1e-12)
        # translational rows independent of L (docs/model.md §7), coupling terms not
        assert np.all(np.linalg.eigvals(v.A).real < 0)
    full = nonrotating_lti(P, "average", form="full", heading=0.3)
    assert full.state_labels == ["x", "y", "theta", "vx", "vy", "omega"]
    np.testing.assert_allclose(
        full.A[:2, 3:5], [[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]]
    )
    # the LTI model reproduces the nonlinear mode exactly while omega stays 0
    sys = mode_system(P, 5)
    lti = nonrotating_lti(P, 5, form="full")
    x = np.array([0.1, 0.2, 0.0, 0.3, -0.2, 0.0, 0.0, 0.0, 0.0])
    u = np.array([1.0, -1.0, 0.0])
    np.testing.assert_allclose(sys.dynamics(0.0, x, u)[:6], lti.A @ x[:6] + lti.B @ u, atol=1e-12)


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"velocity has the wrong shape; expected \(3,\)"):
        linearize_mode(P, 1, velocity=(0.1, 0.2))
    with pytest.raises(ValueError, match="velocity must be finite"):
        linearize_mode(P, 1, velocity=(0.1, np.nan, 0.0))
    with pytest.raises(ValueError, match="form must be 'velocity' or 'full'"):
        nonrotating_lti(P, 1, form="pose")
    with pytest.raises(ValueError, match=r"mode number must be in 1\.\.8"):
        linearize_mode(P, 0)
