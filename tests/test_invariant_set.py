"""The invariant velocity ellipsoid (omni_analysis.lmi.invariance): its proof checked here
by other means, in simulation and at random points, and the default box around it."""

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.lmi import MAX_INVARIANT_WHEELS, default_box, invariant_set
from omni_analysis.model import envelope_box
from omni_analysis.model.dynamics import velocity_derivatives

from .helpers import random_design

P_PAPER = oa.RobotParameters.paper()


@pytest.fixture(scope="module")
def paper_set():
    return invariant_set(P_PAPER)


def test_the_steady_motion_beyond_the_envelope_is_inside_the_invariant_set(paper_set):
    """At u = (24, -24, 0) V the detailed robot settles at v_y = 1.825 m/s: outside the
    average model's steady-motion envelope, inside the invariant ellipsoid and its box."""
    res = oa.simulate(P_PAPER, [24.0, -24.0, 0.0], 3.0, initial_state=np.zeros(9))
    V = res.states[3:6, -1]
    assert V[1] == pytest.approx(1.825, abs=1e-3)
    assert not envelope_box(P_PAPER).contains(V)
    assert paper_set.verified and paper_set.contains(V)
    assert default_box(P_PAPER).contains(res.states[3:6].T).all()
    assert paper_set.box == default_box(P_PAPER)


def test_the_boundary_condition_holds_at_random_points_in_the_original_coordinates(paper_set):
    """Not the vertex LMIs: the conclusion itself, 2 V^T P V' < 0 on the ellipsoid's
    boundary, for random radii anywhere in [D_in, D_out] and random inputs in the box."""
    P = paper_set.P
    rng = np.random.default_rng(1)
    n = 20000
    V = rng.normal(size=(n, 3))
    V /= np.sqrt(np.einsum("ki,ij,kj->k", V, P, V))[:, None]  # onto the boundary
    L = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, (n, 3))
    L[: n // 2] = rng.choice([P_PAPER.D_in, P_PAPER.D_out], (n // 2, 3))  # the modes
    u = rng.choice([-24.0, 24.0], (n, 3)) * rng.uniform(0.8, 1.0, (n, 3))
    rate = 2.0 * np.einsum("ki,ij,kj->k", V, P, velocity_derivatives(P_PAPER, L, V, u))
    assert rate.max() < 0.0


@pytest.mark.parametrize("sliding", ["equivalent", "filippov"])
def test_runs_from_the_boundary_under_extreme_voltages_stay_inside(paper_set, sliding):
    """Bang-bang voltages switched every 50 ms from points on the ellipsoid's boundary: the
    detailed robot (switching, sliding) never leaves it."""
    P = paper_set.P
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 2.0 + 1e-9, 0.05)
    for _ in range(6):
        V0 = rng.normal(size=3)
        V0 /= np.sqrt(V0 @ P @ V0) * (1.0 + 1e-9)
        U = rng.choice([-24.0, 24.0], (3, t.size))
        x0 = np.concatenate([[0.0, 0.0, 0.0], V0, rng.uniform(0, np.pi, 3)])
        res = oa.simulate(P_PAPER, oa.held_input(t, U), 2.0, initial_state=x0, sliding=sliding)
        W = np.einsum("it,ij,jt->t", res.states[3:6], P, res.states[3:6])
        assert W.max() <= 1.0 + 1e-9
        assert len(res.events) > 0


@pytest.mark.slow  # about 20 s: the proof checks 1,024 vertex LMIs
def test_a_four_wheel_design_gets_a_verified_set_that_holds_in_simulation():
    rng = np.random.default_rng(4)
    robot = random_design(rng, 4)
    inv = invariant_set(robot)
    assert inv.verified and inv.n_vertices == 2 ** (4 + 2) * 2**4
    top = np.linalg.solve(inv.P, [0.0, 0.0, 1.0])  # the boundary point of largest omega
    V0 = top / np.sqrt(top[2]) / (1.0 + 1e-9)
    assert V0[2] == pytest.approx(inv.extents[2])
    t = np.arange(0.0, 1.0 + 1e-9, 0.05)
    U = rng.choice([-24.0, 24.0], (4, t.size))
    x0 = np.concatenate([[0.0, 0.0, 0.0], V0, np.zeros(4)])
    res = oa.simulate(robot, oa.held_input(t, U), 1.0, initial_state=x0)
    assert inv.contains(res.states[3:6].T).all()


def test_the_modes_only_set_checks_fewer_vertices_and_both_say_what_they_prove(paper_set):
    modes = invariant_set(P_PAPER, radii="modes")
    assert modes.verified and modes.n_vertices < paper_set.n_vertices
    assert "equivalent-radius sliding" in paper_set.proves
    assert "equivalent-radius" not in modes.proves
    summary = paper_set.summary()
    assert summary["verified"] is True and len(summary["extents"]) == 3


def test_the_set_is_not_far_from_what_the_robot_reaches(paper_set):
    """The ellipsoid must hold every steady motion (the hexagon of wheel-speed limits has its
    corners at w_bar / cos 30 deg = 1.825 m/s, and pure rotation 6.32 rad/s): it is at most
    1.6 times those."""
    vx, vy, w = paper_set.extents
    v_corner = 1.825
    w_rotation = 6.32
    assert v_corner < min(vx, vy) < 1.6 * v_corner
    assert w_rotation < w < 1.6 * w_rotation


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: invariant_set(P_PAPER, radii="all"), "radii must be one of"),
        (lambda: invariant_set(P_PAPER, -1.0), "u_max must be a finite positive voltage"),
        (lambda: invariant_set(P_PAPER, float("nan")), "u_max must be a finite positive"),
        (lambda: invariant_set(P_PAPER, True), "u_max must be a finite positive"),
    ],
)
def test_bad_invariant_set_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_more_wheels_than_the_limit_are_refused_by_name():
    robot = random_design(np.random.default_rng(5), MAX_INVARIANT_WHEELS + 1)
    with pytest.raises(ValueError, match="MAX_INVARIANT_WHEELS"):
        invariant_set(robot)
    with pytest.raises(ValueError, match="MAX_INVARIANT_WHEELS"):
        default_box(robot)
    from omni_analysis.lmi import box_for_certificates

    box, inv = box_for_certificates(robot)
    assert inv is None and box == envelope_box(robot)


def test_every_box_certificate_says_which_trajectories_it_holds_along(paper_set):
    """On the default box a contraction certificate holds from the invariant ellipsoid; on a
    smaller box only while the velocities stay in it, and it says so."""
    from omni_analysis.certify import contraction_certificate

    on_default = contraction_certificate(P_PAPER, which="average")
    assert on_default.box_invariant and "invariant ellipsoid" in on_default.valid_from
    small = contraction_certificate(P_PAPER, envelope_box(P_PAPER), which="average")
    assert not small.box_invariant and "nothing here proves" in small.valid_from


def test_the_feedback_certificate_says_what_keeps_its_velocities_in_the_box():
    from omni_analysis.control import synthesize_velocity_feedback

    fb = synthesize_velocity_feedback(P_PAPER, u_bar=6.0, tol=1e-2)
    assert "invariant ellipsoid" in fb.valid_from
    assert "nothing here proves that V_c" in fb.valid_from
    assert fb.summary()["valid_from"] == fb.valid_from


def test_the_vertex_lmis_hold_inside_the_polytope_they_span(paper_set):
    """The proof's step from the vertices to every radius set: with the verified ``G``, the
    LMI at random points of the polytope (radii data, rotation rate, inputs) is negative,
    and at the radii the robot really has (``sigma = sum L_k^2``) too."""
    from omni_analysis.lmi import invariance

    P, G, alpha, w_bar = paper_set.P, paper_set.G, paper_set.alpha, paper_set.omega_bar
    scale = max(
        float(np.abs(C).max())
        for C in (
            invariance._constraint(P_PAPER, l_, sigma, theta, u)
            for l_, sigma in invariance.radius_vertices(P_PAPER, "continuum")
            for theta in (-w_bar, w_bar)
            for u in invariance._input_vertices(3, 24.0)
        )
    )
    T = invariance._theta(P, alpha)
    rng = np.random.default_rng(3)
    a, b = P_PAPER.D_in, P_PAPER.D_out
    c = 0.5 * (a + b)
    for k in range(3000):
        L = rng.uniform(a, b, 3)
        low, high = np.sum(2 * c * L - c * c), np.sum((a + b) * L - a * b)
        sigma = float(L @ L) if k % 2 else rng.uniform(low, high)
        C = invariance._constraint(
            P_PAPER, L, sigma, rng.uniform(-w_bar, w_bar), rng.uniform(-24.0, 24.0, 3)
        )
        F = T + G @ (C / scale) + (C / scale).T @ G.T
        assert np.linalg.eigvalsh(F)[-1] < 0.0
