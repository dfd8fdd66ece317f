"""Eq. (9) derived symbolically from eqs. (5)-(8), and eq. (10) from (9) with (1)-(2)."""

import numpy as np
import pytest
import sympy as sp

import omni_analysis.model.dynamics as dynamics
from omni_analysis import (
    average_matrices,
    moving_frame_matrices,
    rigid_body_matrices,
    rotation,
    rotation_rate,
    velocity_derivative,
    wheel_jacobian,
    world_frame_matrices,
)

from .helpers import assert_close_rel, random_parameters

m, Iv, R, I0, kt, kb, n, b0, Ra = sp.symbols("m I_v R I_0 k_t k_b n b_0 R_a", positive=True)


def derive_eq9(n_wheels: int, psi=None):
    """Eliminate T between (5) and (6) with (7)-(8); return M2, the C2*V expression, B2."""
    V = sp.Matrix(sp.symbols(f"v0:{3}"))
    Vd = sp.Matrix(sp.symbols(f"vd0:{3}"))
    u = sp.Matrix(sp.symbols(f"u0:{n_wheels}"))
    L = sp.symbols(f"L0:{n_wheels}", positive=True)
    if psi is None:
        psi = sp.symbols(f"psi0:{n_wheels}")
    J = sp.Matrix([[sp.cos(psi[i]), sp.sin(psi[i]), L[i]] for i in range(n_wheels)])  # eq. (7)
    omega_motor = n * J * V / R  # eq. (8)
    omega_motor_dot = n * J * Vd / R
    # eq. (6): I0 w_dot + (b0 + kt kb/Ra) w + (R/n) T = (kt/Ra) u, solved for T.
    T = (n / R) * (kt / Ra * u - I0 * omega_motor_dot - (b0 + kt * kb / Ra) * omega_motor)
    M1 = sp.diag(m, m, Iv)
    w = V[2]
    C1 = sp.Matrix([[0, -m * w, 0], [m * w, 0, 0], [0, 0, 0]])
    E = M1 * Vd + C1 * V - J.T * T  # eq. (5), B1 = J^T
    M2 = E.jacobian(Vd)
    B2 = -E.jacobian(u)
    C2V = sp.expand(E - M2 * Vd + B2 * u)
    return dict(V=V, Vd=Vd, u=u, L=L, psi=psi, M2=M2, B2=B2, C2V=C2V)


def test_paper_printed_form_of_eq9():
    """The derivation reproduces the matrices printed in the paper for psi = 120°, 240°, 0°."""
    psi = (2 * sp.pi / 3, 4 * sp.pi / 3, 0)
    d = derive_eq9(3, psi)
    L1, L2, L3 = d["L"]
    p0 = n**2 * I0 / R**2
    p1 = n**2 / R**2 * (b0 + kt * kb / Ra)
    p2 = n * kt / (R * Ra)
    a = -(L1 + L2 - 2 * L3) / 2
    b = sp.sqrt(3) / 2 * (L1 - L2)
    M2_paper = sp.Matrix(
        [
            [sp.Rational(3, 2) * p0 + m, 0, p0 * a],
            [0, sp.Rational(3, 2) * p0 + m, p0 * b],
            [p0 * a, p0 * b, p0 * (L1**2 + L2**2 + L3**2) + Iv],
        ]
    )
    w = d["V"][2]
    C2_paper = sp.Matrix(
        [
            [sp.Rational(3, 2) * p1, -m * w, p1 * a],
            [m * w, sp.Rational(3, 2) * p1, p1 * b],
            [p1 * a, p1 * b, p1 * (L1**2 + L2**2 + L3**2)],
        ]
    )
    B2_paper = p2 * sp.Matrix(
        [
            [-sp.Rational(1, 2), -sp.Rational(1, 2), 1],
            [sp.sqrt(3) / 2, -sp.sqrt(3) / 2, 0],
            [L1, L2, L3],
        ]
    )
    assert sp.simplify(d["M2"] - M2_paper) == sp.zeros(3, 3)
    assert sp.simplify(d["B2"] - B2_paper) == sp.zeros(3, 3)
    assert sp.simplify(d["C2V"] - C2_paper * d["V"]) == sp.zeros(3, 1)


@pytest.mark.parametrize("n_wheels", [3, 4, 5])
def test_numeric_matrices_equal_symbolic_derivation(n_wheels):
    rng = np.random.default_rng(100 + n_wheels)
    d = derive_eq9(n_wheels)
    syms = [m, Iv, R, I0, kt, kb, n, b0, Ra, *d["L"], *d["psi"], *d["V"]]
    f_M2 = sp.lambdify(syms, d["M2"], "numpy")
    f_B2 = sp.lambdify(syms, d["B2"], "numpy")
    f_C2V = sp.lambdify(syms, d["C2V"], "numpy")
    for _ in range(5):
        psi = np.sort(rng.uniform(0, 2 * np.pi, n_wheels))
        params = random_parameters(rng, psi=tuple(psi))
        L = rng.choice([params.D_in, params.D_out], n_wheels)
        V = rng.normal(size=3)
        vals = [
            params.m,
            params.Iv,
            params.R,
            params.I0,
            params.kt,
            params.kb,
            params.n,
            params.b0,
            params.Ra,
            *L,
            *psi,
            *V,
        ]
        M2, C2, B2 = moving_frame_matrices(params, L, V[2])
        assert_close_rel(M2, np.array(f_M2(*vals), dtype=float))
        assert_close_rel(B2, np.array(f_B2(*vals), dtype=float))
        assert_close_rel(C2 @ V, np.array(f_C2V(*vals), dtype=float).reshape(-1))
        # Eq. (5) pieces: M1, C1, B1 = J^T.
        M1, _C1, B1 = rigid_body_matrices(params, L, V[2])
        assert_close_rel(M2 - M1, params.p0 * B1 @ B1.T)
        assert_close_rel(B1, wheel_jacobian(params, L).T)


def test_world_frame_eq10_is_eq9_transformed():
    rng = np.random.default_rng(7)
    for _ in range(20):
        params = random_parameters(rng)
        L = rng.choice([params.D_in, params.D_out], 3)
        theta, V, u = rng.uniform(-4, 4), rng.normal(size=3), rng.normal(size=3) * 5
        Vd = velocity_derivative(params, L, V, u)
        Rm, Rd = rotation(theta), rotation_rate(theta, V[2])
        qd = Rm @ V  # eq. (2)
        qdd = Rm @ Vd + Rd @ V
        M, C, B = world_frame_matrices(params, L, theta, V[2])
        assert_close_rel(M @ qdd + C @ qd, B @ u)
        # and the rotation-rate helper is the derivative of the rotation
        h = 1e-6
        num = (rotation(theta + h * V[2]) - rotation(theta - h * V[2])) / (2 * h)
        np.testing.assert_allclose(Rd, num, atol=1e-8)


def test_average_model_eq11():
    p = random_parameters(np.random.default_rng(3))
    La = (p.D_in + p.D_out) / 2
    M2a, C2a, Ba = average_matrices(p, 0.3, 0.7, frame="moving")
    # The paper's printed M2a, C2a: diagonal, 3 p0 La^2 + Iv and 3 p1 La^2.
    assert_close_rel(M2a, np.diag([1.5 * p.p0 + p.m, 1.5 * p.p0 + p.m, 3 * p.p0 * La**2 + p.Iv]))
    expected_C = np.diag([1.5 * p.p1, 1.5 * p.p1, 3 * p.p1 * La**2])
    expected_C[0, 1], expected_C[1, 0] = -p.m * 0.7, p.m * 0.7
    assert_close_rel(C2a, expected_C)
    assert_close_rel(Ba[2], p.p2 * np.full(3, La))
    Ma, Ca, _ = average_matrices(p, 0.3, 0.7)
    Mw, Cw, _ = world_frame_matrices(p, (La,) * 3, 0.3, 0.7)
    assert_close_rel(Ma, Mw)
    assert_close_rel(Ca, Cw)
    with pytest.raises(ValueError, match="frame must be 'world' or 'moving'"):
        average_matrices(p, 0.0, 0.0, frame="body")


def test_bad_matrix_arguments():
    p = random_parameters(np.random.default_rng(4))
    with pytest.raises(ValueError, match=r"expected \(3,\) instead of \(2,\)"):
        wheel_jacobian(p, (0.2, 0.3))
    with pytest.raises(ValueError, match="contact radii must be finite and positive"):
        wheel_jacobian(p, (0.2, -0.3, 0.2))
    with pytest.raises(ValueError, match="omega must be finite"):
        moving_frame_matrices(p, (0.2, 0.2, 0.2), np.nan)
    with pytest.raises(ValueError, match="theta must be finite"):
        world_frame_matrices(p, (0.2, 0.2, 0.2), np.inf, 0.0)
    with pytest.raises(ValueError, match=r"velocity has the wrong shape; expected \(3,\)"):
        velocity_derivative(p, (0.2, 0.2, 0.2), [0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match=r"input u has the wrong shape; expected \(3,\)"):
        velocity_derivative(p, (0.2, 0.2, 0.2), [0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(ValueError, match="must be finite"):
        velocity_derivative(p, (0.2, 0.2, 0.2), [0, 0, 0], [0, np.nan, 0])


@pytest.mark.parametrize("n_wheels", [4])
def test_batched_velocity_derivatives_equal_the_symbolic_eq9(n_wheels):
    """``velocity_derivatives`` (the analyses' batched eq. (9)) against the sympy derivation
    above, at random radii (also outside [D_in, D_out]), velocities and voltages."""
    rng = np.random.default_rng(20 + n_wheels)
    d = derive_eq9(n_wheels)
    syms = [m, Iv, R, I0, kt, kb, n, b0, Ra, *d["L"], *d["psi"], *d["V"], *d["u"]]
    vdot = sp.lambdify(syms, d["M2"].LUsolve(d["B2"] * d["u"] - d["C2V"]), "numpy")
    psi = np.sort(rng.uniform(0, 2 * np.pi, n_wheels))
    p = random_parameters(rng, psi=tuple(psi))
    T = 4
    L = rng.uniform(0.5 * p.D_in, 1.5 * p.D_out, (T, n_wheels))
    V = rng.normal(size=(T, 3))
    U = rng.uniform(-24, 24, (T, n_wheels))
    got = dynamics.velocity_derivatives(p, L, V, U)
    assert got.shape == (T, 3)
    consts = [p.m, p.Iv, p.R, p.I0, p.kt, p.kb, p.n, p.b0, p.Ra]
    for k in range(T):
        want = np.array(vdot(*consts, *L[k], *psi, *V[k], *U[k]), dtype=float).ravel()
        assert_close_rel(got[k], want, 1e-10)
    with pytest.raises(ValueError, match=rf"expected radii \(T, {n_wheels}\)"):
        dynamics.velocity_derivatives(p, L[:, :2], V, U)
    with pytest.raises(ValueError, match="must be finite"):
        dynamics.velocity_derivatives(p, L, V * np.nan, U)
