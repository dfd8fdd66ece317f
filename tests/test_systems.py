"""The nlsys models against eqs. (2), (7), (9) written out independently here."""

import math

import control
import numpy as np
import pytest

from omni_analysis import (
    RobotParameters,
    average_system,
    contact_modes,
    input_names,
    mode_system,
    output_names,
    state_names,
    switched_system,
)

from .helpers import assert_close_rel, random_parameters

SQ3 = math.sqrt(3.0)


def paper_rhs(x, u, L, p):
    """Eqs. (2), (9), (7) for the paper's three wheels, entries typed from the paper."""
    L1, L2, L3 = L
    p0, p1, p2 = (
        p.n**2 * p.I0 / p.R**2,
        p.n**2 / p.R**2 * (p.b0 + p.kt * p.kb / p.Ra),
        p.n * p.kt / (p.R * p.Ra),
    )
    th, vx, vy, w = x[2], x[3], x[4], x[5]
    a = -(L1 + L2 - 2 * L3) / 2
    b = SQ3 / 2 * (L1 - L2)
    M2 = np.array(
        [
            [1.5 * p0 + p.m, 0, p0 * a],
            [0, 1.5 * p0 + p.m, p0 * b],
            [p0 * a, p0 * b, p0 * (L1**2 + L2**2 + L3**2) + p.Iv],
        ]
    )
    C2 = np.array(
        [
            [1.5 * p1, -p.m * w, p1 * a],
            [p.m * w, 1.5 * p1, p1 * b],
            [p1 * a, p1 * b, p1 * (L1**2 + L2**2 + L3**2)],
        ]
    )
    B2 = p2 * np.array([[-0.5, -0.5, 1.0], [SQ3 / 2, -SQ3 / 2, 0.0], [L1, L2, L3]])
    JM = np.array([[-0.5, SQ3 / 2, L1], [-0.5, -SQ3 / 2, L2], [1.0, 0.0, L3]])
    V = np.array([vx, vy, w])
    qd = np.array([math.cos(th) * vx - math.sin(th) * vy, math.sin(th) * vx + math.cos(th) * vy, w])
    Vd = np.linalg.solve(M2, B2 @ u - C2 @ V)
    return np.concatenate([qd, Vd, JM @ V / p.R])


def random_state(rng, n_wheels=3):
    return np.concatenate(
        [
            rng.normal(size=2),
            rng.uniform(-7, 7, 1),
            rng.normal(size=2) * 0.5,
            rng.normal(size=1),
            rng.uniform(-20, 20, n_wheels),
        ]
    )


@pytest.mark.parametrize("mode", range(1, 9))
def test_mode_systems_equal_paper_equations(mode):
    rng = np.random.default_rng(mode)
    for _ in range(10):
        p = random_parameters(rng)
        sys = mode_system(p, mode)
        L = contact_modes(p)[mode - 1].radii
        x, u = random_state(rng), rng.normal(size=3) * 12
        assert_close_rel(sys.dynamics(0.0, x, u), paper_rhs(x, u, L, p))
        y = sys.output(0.0, x, u)
        assert_close_rel(y, np.concatenate([x, L]))


def test_params_mechanism_overrides_and_validates():
    rng = np.random.default_rng(11)
    p = RobotParameters.paper()
    q = random_parameters(rng)
    sys = mode_system(p, 3)
    x, u = random_state(rng), rng.normal(size=3)
    override = {k: v for k, v in q.to_dict().items() if k != "psi"}
    L = contact_modes(q)[2].radii
    assert_close_rel(sys.dynamics(0.0, x, u, params=override), paper_rhs(x, u, L, q))
    # defaults are back afterwards
    assert_close_rel(sys.dynamics(0.0, x, u), paper_rhs(x, u, contact_modes(p)[2].radii, p))
    with pytest.raises(ValueError, match="parameter m must be finite and positive"):
        sys.dynamics(0.0, x, u, params={"m": -1.0})
    with pytest.raises(ValueError, match="D_in must be smaller than D_out"):
        sys.dynamics(0.0, x, u, params={"D_in": 0.5})


def test_average_and_switched_systems():
    rng = np.random.default_rng(5)
    for _ in range(20):
        p = random_parameters(rng)
        x, u = random_state(rng), rng.normal(size=3) * 12
        La = (p.D_in + p.D_out) / 2
        assert_close_rel(average_system(p).dynamics(0, x, u), paper_rhs(x, u, (La,) * 3, p))
        # the switched model picks L_i from the paper's sector inequalities
        L = []
        for phi in x[6:]:
            k = math.floor((phi + math.pi / 8) / (math.pi / 2))
            r = phi - k * math.pi / 2  # in [-pi/8, 3pi/8)
            L.append(p.D_out if -math.pi / 8 < r <= math.pi / 8 else p.D_in)
        sw = switched_system(p)
        assert_close_rel(sw.dynamics(0, x, u), paper_rhs(x, u, L, p))
        assert_close_rel(sw.output(0, x, u)[-3:], L)


def test_signal_names():
    p = RobotParameters.paper()
    for sys in (mode_system(p, 2), average_system(p), switched_system(p)):
        assert sys.state_labels == ["x", "y", "theta", "vx", "vy", "omega", "phi1", "phi2", "phi3"]
        assert sys.input_labels == ["u1", "u2", "u3"]
        assert sys.output_labels == output_names(3)
        assert isinstance(sys, control.NonlinearIOSystem)
    assert state_names(4)[-1] == "phi4" and input_names(4)[-1] == "u4"


def generic_rhs(x, u, L, p):
    """Eq. (9) for any N, summed wheel by wheel (no matrix products from the package)."""
    N = len(L)
    V = x[3:6]
    rows = [np.array([math.cos(a), math.sin(a), L[i]]) for i, a in enumerate(p.psi)]
    JtJ = sum(np.outer(r, r) for r in rows)
    S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    p0 = p.n**2 * p.I0 / p.R**2
    p1 = p.n**2 / p.R**2 * (p.b0 + p.kt * p.kb / p.Ra)
    p2 = p.n * p.kt / (p.R * p.Ra)
    M2 = np.diag([p.m, p.m, p.Iv]) + p0 * JtJ
    C2 = p.m * V[2] * S + p1 * JtJ
    force = sum(p2 * u[i] * rows[i] for i in range(N))
    th = x[2]
    qd = [
        math.cos(th) * V[0] - math.sin(th) * V[1],
        math.sin(th) * V[0] + math.cos(th) * V[1],
        V[2],
    ]
    return np.concatenate([qd, np.linalg.solve(M2, force - C2 @ V), [r @ V / p.R for r in rows]])


@pytest.mark.parametrize("psi_deg", [(45, 135, 225, 315), (0, 90, 180, 270), (10, 100, 200, 300)])
def test_four_wheels(psi_deg):
    rng = np.random.default_rng(sum(psi_deg))
    p = random_parameters(rng, psi=tuple(np.deg2rad(psi_deg)))
    modes = contact_modes(p)
    assert len(modes) == 16
    for mode in modes:
        sys = mode_system(p, mode)
        assert sys.nstates == 10 and sys.ninputs == 4 and sys.noutputs == 14
        x, u = random_state(rng, 4), rng.normal(size=4) * 12
        assert_close_rel(sys.dynamics(0, x, u), generic_rhs(x, u, mode.radii, p))
    # the three-wheel generic form agrees with the paper's typed form too
    p3 = random_parameters(rng)
    x, u = random_state(rng), rng.normal(size=3)
    assert_close_rel(generic_rhs(x, u, (0.2, 0.3, 0.2), p3), paper_rhs(x, u, (0.2, 0.3, 0.2), p3))


def test_wrong_shapes_raise():
    p = RobotParameters.paper()
    for sys in (mode_system(p, 1), average_system(p), switched_system(p)):
        with pytest.raises(ValueError, match=r"state has the wrong shape; expected \(9,\)"):
            sys.dynamics(0.0, np.zeros(8), np.zeros(3))
        with pytest.raises(ValueError, match=r"input has the wrong shape; expected \(3,\)"):
            sys.dynamics(0.0, np.zeros(9), np.zeros(4))
    with pytest.raises(ValueError, match="robot must be a RobotParameters"):
        average_system({"m": 1.0})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"mode number must be in 1\.\.8"):
        mode_system(p, 12)


def test_works_with_input_output_response():
    """A single mode simulated by python-control equals scipy on the typed-out equations."""
    from scipy.integrate import solve_ivp

    p = RobotParameters.paper()
    sys = mode_system(p, 6)
    T = np.linspace(0, 1.0, 51)
    U = np.vstack([np.sin(T) * 3, np.cos(T) * 2, np.ones_like(T)])
    x0 = np.zeros(9)
    resp = control.input_output_response(
        sys, T, U, x0, solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12)
    )
    L = contact_modes(p)[5].radii

    def f(t, x):
        # python-control interpolates U linearly between the time points
        return paper_rhs(x, np.array([np.interp(t, T, row) for row in U]), L, p)

    ref = solve_ivp(f, (0, 1.0), x0, t_eval=T, rtol=1e-10, atol=1e-12, max_step=0.02)
    np.testing.assert_allclose(resp.states, ref.y, atol=1e-8)
    assert resp.outputs.shape == (12, 51)
