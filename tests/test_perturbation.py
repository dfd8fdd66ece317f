"""The perturbation term g(t) of eq. (12) and its worst-case bound."""

import numpy as np
import pytest

from omni_analysis import RobotParameters, contact_modes, moving_frame_matrices, rotation
from omni_analysis.studies.perturbation import perturbation_bound, perturbation_study

P = RobotParameters.paper()


@pytest.fixture(scope="module")
def study2(paper_studies):
    return paper_studies[2]


def test_g_is_the_world_frame_acceleration_difference(study2):
    """Independently: q_ddot of the detailed model (eq. 10) minus f(t) of eq. (12)."""
    tr = perturbation_study(study2)
    d = study2.detailed
    La = (P.L_average,) * 3
    for k in np.linspace(0, d.time.size - 1, 25).astype(int):
        th, V, u = d.states[2, k], d.states[3:6, k], d.inputs[:, k]
        qd = rotation(th) @ V

        def qdd(radii, th=th, qd=qd, u=u):
            from omni_analysis import world_frame_matrices

            M, C, B = world_frame_matrices(P, radii, th, qd[2])
            return np.linalg.solve(M, B @ u - C @ qd)

        np.testing.assert_allclose(
            tr.g[:, k], qdd(d.contact_radius[:, k]) - qdd(La), rtol=1e-9, atol=1e-12
        )
    np.testing.assert_allclose(tr.norm, np.linalg.norm(tr.g, axis=0))


def test_bound_is_never_below_the_measured_value(study2):
    for grid in (2, 5):
        b = perturbation_bound(P, grid=grid)
        tr = perturbation_study(study2, b)
        assert np.all(tr.bound >= tr.norm)
        assert tr.bound_ratio >= 1.0
    # and at random states, inputs and modes, far from the paper's cases
    rng = np.random.default_rng(3)
    b = perturbation_bound(P, grid=2)
    La = np.full(3, P.L_average)
    for _ in range(200):
        V = rng.normal(size=3) * [1.0, 1.0, 5.0]
        u = rng.normal(size=3) * 12
        m = contact_modes(P)[rng.integers(8)]

        def rate(L, V=V, u=u):
            M2, C2, B2 = moving_frame_matrices(P, L, V[2])
            return np.linalg.solve(M2, B2 @ u - C2 @ V)

        g = np.linalg.norm(rate(m.radii) - rate(La))
        assert g <= b(np.hypot(V[0], V[1]), V[2], np.linalg.norm(u)) * (1 + 1e-12)


def test_bound_arguments_and_plot(study2):
    with pytest.raises(ValueError, match="grid must be an integer >= 2"):
        perturbation_bound(P, grid=1)
    b = perturbation_bound(P)
    assert b.radii.shape == (125, 3)
    assert np.all(np.diff(b.velocity_gain(np.linspace(0, 10, 11))) >= 0)
    fig = perturbation_study(study2, b).plot()
    axes = fig.get_axes()
    assert len(axes) == 2 and all(a.get_ylabel() for a in axes)
    assert "[s]" in axes[-1].get_xlabel()


@pytest.mark.parametrize("sliding", ["equivalent", "filippov"])
def test_trace_uses_the_vector_field_of_the_sliding_model(sliding):
    """on a Filippov result the trace evaluated eq. (9) at L*.

    The detailed rate behind g must be the derivative of the simulated velocity itself:
    compared with central differences of V(t) on a 50 us grid while wheel 3 slides, away from
    every event. The two sliding models' rates differ there by 3e-4 or more.
    """
    from omni_analysis import LineReference, inverse_dynamics_input, simulate
    from omni_analysis.model.dynamics import filippov_velocity_derivative, velocity_derivative

    p = RobotParameters.paper()
    ref = LineReference((0.0, 0.0, 0.0), (0.125, 0.0, 0.5))  # wheel 3 slides near t = 6 s
    grid = np.concatenate([[0.0], np.linspace(6.3, 6.6, 6001)])
    res = simulate(p, inverse_dynamics_input(p, ref), 6.6, sliding=sliding, timepts=grid)
    assert res.sliding_model == sliding
    other = velocity_derivative if sliding == "filippov" else filippov_velocity_derivative
    trace = perturbation_study(res)
    La = np.full(3, p.L_average)
    events = np.array([e.time for e in res.events])
    checked = 0
    for k in range(1, res.time.size - 1, 3):
        t_prev, t_next = res.time[k - 1], res.time[k + 1]
        if res.mode[k] != 0 or t_prev < 6.3 or np.any((events >= t_prev) & (events <= t_next)):
            continue
        V, u, L = res.states[3:6, k], res.inputs[:, k], res.contact_radius[:, k]
        detailed = rotation(res.states[2, k]).T @ trace.g[:, k] + velocity_derivative(p, La, V, u)
        fd = (res.states[3:6, k + 1] - res.states[3:6, k - 1]) / (t_next - t_prev)
        np.testing.assert_allclose(detailed, fd, rtol=0, atol=2e-6)
        assert np.abs(other(p, L, V, u) - fd).max() > 1e-4  # the check can tell them apart
        checked += 1
    assert checked > 100
