"""References (analytic derivatives) and the inverse-dynamics open-loop input."""

import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from omni_analysis import (
    CircleReference,
    LineReference,
    RobotParameters,
    average_system,
    inverse_dynamics_input,
    mode_system,
    paper_case,
    rotation,
)

from .helpers import random_parameters

REFS = [
    paper_case(1),
    paper_case(2),
    CircleReference(0.7, -0.3, 0.5, center=(0.2, -1.0), phase=0.4, theta0=-1.0),
    LineReference((1.0, 2.0, 0.3), (0.2, -0.1, 0.4)),
]


def _sympy_reference(ref):
    t = sp.symbols("t")
    if isinstance(ref, CircleReference):
        a = ref.alpha * t + ref.phase
        q = [
            ref.center[0] + ref.radius * sp.cos(a),
            ref.center[1] + ref.radius * sp.sin(a),
            ref.theta0 + ref.beta * t,
        ]
    else:
        q = [s + r * t for s, r in zip(ref.start, ref.rate, strict=True)]
    return t, sp.Matrix(q)


@pytest.mark.parametrize("ref", REFS, ids=lambda r: r.name)
def test_derivatives_match_sympy(ref):
    t, q = _sympy_reference(ref)
    ts = np.linspace(0.0, 12.0, 7)
    for order, method in enumerate([ref.pose, ref.pose_rate, ref.pose_acceleration]):
        f = sp.lambdify(t, q.diff(t, order) if order else q, "numpy")
        expected = np.column_stack([np.array(f(tk), dtype=float).reshape(-1) for tk in ts])
        np.testing.assert_allclose(method(ts), expected, atol=1e-13)
        np.testing.assert_allclose(method(ts[3]), expected[:, 3], atol=1e-13)
    # body frame: V = R^T q_dot, and its derivative by central differences
    for tk in ts:
        V = ref.body_velocity(tk)
        np.testing.assert_allclose(V, rotation(ref.pose(tk)[2]).T @ ref.pose_rate(tk), atol=1e-14)
        h = 1e-5
        Vd = (ref.body_velocity(tk + h) - ref.body_velocity(tk - h)) / (2 * h)
        np.testing.assert_allclose(ref.body_acceleration(tk), Vd, atol=1e-8)


def test_paper_cases():
    for case, beta in [(1, math.pi / 10), (2, math.pi / 5)]:
        ref = paper_case(case)
        assert ref.pose(0.0).tolist() == [1.0, 0.0, 0.0]
        assert ref.radius == 1.0 and ref.alpha == math.pi / 15 and ref.beta == beta
        np.testing.assert_allclose(ref.period, 30.0)
        np.testing.assert_allclose(ref.pose(30.0)[:2], [1.0, 0.0], atol=1e-12)
        # speed along the circle r*alpha
        np.testing.assert_allclose(np.linalg.norm(ref.body_velocity(4.0)[:2]), math.pi / 15)
    with pytest.raises(ValueError, match="paper case must be 1 or 2; got 3"):
        paper_case(3)


def _track(sys, u, ref, t_final, wheel_angles=(0.0, 0.0, 0.0)):
    x0 = ref.initial_state(wheel_angles)
    sol = solve_ivp(
        lambda t, x: sys.dynamics(t, x, u(t)),
        (0.0, t_final),
        x0,
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
    )
    return sol


@pytest.mark.parametrize("case", [1, 2])
def test_average_model_follows_reference_under_its_inverse_dynamics(case):
    p = RobotParameters.paper()
    ref = paper_case(case)
    u = inverse_dynamics_input(p, ref)
    sol = _track(average_system(p), u, ref, 10.0)
    ts = np.linspace(0, 10.0, 21)
    np.testing.assert_allclose(sol.sol(ts)[:3], ref.pose(ts), atol=1e-8)
    np.testing.assert_allclose(sol.sol(ts)[3:6], ref.body_velocity(ts), atol=1e-8)


def test_mode_inverse_and_four_wheel_least_norm():
    rng = np.random.default_rng(2)
    p = random_parameters(rng)
    ref = REFS[2]
    u = inverse_dynamics_input(p, ref, model="mode:5")
    assert u.model == "mode:5" and u.radii == (p.D_out, p.D_in, p.D_in)
    sol = _track(mode_system(p, 5), u, ref, 3.0)
    np.testing.assert_allclose(sol.y[:3, -1], ref.pose(3.0), atol=1e-8)
    p4 = RobotParameters.paper(psi=tuple(np.deg2rad([30, 120, 210, 300])))
    u4 = inverse_dynamics_input(p4, ref, model=16)
    U = u4(np.linspace(0, 3, 4))
    assert U.shape == (4, 4)
    sol = _track(mode_system(p4, 16), u4, ref, 3.0, (0.0,) * 4)
    np.testing.assert_allclose(sol.y[:3, -1], ref.pose(3.0), atol=1e-8)
    # least norm: orthogonal to the null space of B2
    from omni_analysis import moving_frame_matrices

    _, _, B2 = moving_frame_matrices(p4, u4.radii, ref.body_velocity(1.0)[2])
    null = np.linalg.svd(B2)[2][3:]
    np.testing.assert_allclose(null @ u4(1.0), 0.0, atol=1e-10)


def test_vectorised_input_matches_scalar_calls():
    p = RobotParameters.paper()
    u = inverse_dynamics_input(p, paper_case(2))
    ts = np.linspace(0, 30, 13)
    U = u(ts)
    assert U.shape == (3, 13)
    for k, tk in enumerate(ts):
        np.testing.assert_allclose(U[:, k], u(tk), rtol=1e-14)
    assert u(np.array([])).shape == (3, 0)


def test_bad_reference_arguments():
    with pytest.raises(ValueError, match="radius must be positive"):
        CircleReference(0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="alpha must be finite"):
        CircleReference(1.0, math.nan, 1.0)
    with pytest.raises(ValueError, match=r"center has the wrong shape; expected \(2,\)"):
        CircleReference(1.0, 1.0, 1.0, center=(0, 0, 0))
    with pytest.raises(ValueError, match=r"rate has the wrong shape; expected \(3,\)"):
        LineReference((0, 0, 0), (1, 0))
    with pytest.raises(ValueError, match="time must be finite"):
        paper_case(1).pose(math.inf)
    with pytest.raises(ValueError, match="time must be a scalar or a 1-D array"):
        paper_case(1).pose(np.zeros((2, 2)))
    p = RobotParameters.paper()
    with pytest.raises(ValueError, match="model must be 'average' or 'mode:K'"):
        inverse_dynamics_input(p, paper_case(1), model="detailed")
    with pytest.raises(ValueError, match="reference must be a Reference"):
        inverse_dynamics_input(p, lambda t: t)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="robot must be a RobotParameters"):
        inverse_dynamics_input({"m": 1}, paper_case(1))  # type: ignore[arg-type]


@pytest.mark.parametrize("ref", REFS, ids=lambda r: r.name)
def test_inverse_dynamics_solves_eq9_directly(ref):
    """u(t) = B2^-1 (M2 V_dot + C2(omega) V) evaluated from the matrices, at a few times."""
    from omni_analysis import moving_frame_matrices

    p = random_parameters(np.random.default_rng(9))
    u = inverse_dynamics_input(p, ref)
    for t in (0.0, 1.3, 7.7, 29.0):
        V, Vd = ref.body_velocity(t), ref.body_acceleration(t)
        M2, C2, B2 = moving_frame_matrices(p, u.radii, V[2])
        np.testing.assert_allclose(
            u(t), np.linalg.solve(B2, M2 @ Vd + C2 @ V), rtol=1e-11, atol=1e-11
        )
