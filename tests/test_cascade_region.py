"""The cascade law's certified region, checked by other means: eigvalsh at random radii, the
mismatch from the control law's own command at random points of the region, and runs from
its boundary."""

import json
import math

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.certify.attraction import _conditions, cascade_region
from omni_analysis.control import synthesize_velocity_feedback
from omni_analysis.control.tracking import CascadeLaw
from omni_analysis.model.dynamics import velocity_derivatives
from omni_analysis.model.velocity_box import jacobian
from omni_analysis.studies.attraction import region_check

from .figure_checks import readable

P_PAPER = oa.RobotParameters.paper()


@pytest.fixture(scope="module")
def feedback():
    return synthesize_velocity_feedback(P_PAPER)


@pytest.fixture(scope="module")
def regions(feedback):
    # coarser than the default (32 arcs, 3 radii per wheel): a larger proven remainder
    return {
        c: cascade_region(P_PAPER, oa.paper_case(c), feedback, intervals=32, grid=3) for c in (1, 2)
    }


def test_the_closed_loop_contracts_at_random_radii_and_velocities(feedback, regions):
    rate = regions[1].decay_rate  # closed_loop_continuum_rate of the feedback
    assert rate == regions[2].decay_rate  # one feedback, one rate
    assert 0.9 * feedback.decay_rate < rate <= feedback.decay_rate
    P, K, box = feedback.P, feedback.K, feedback.box
    rng = np.random.default_rng(0)
    for _ in range(2000):
        L = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, 3)
        V = rng.uniform(-1.0, 1.0, 3) * [box.v_bar, box.v_bar, box.w_bar]
        J = np.column_stack([P_PAPER.directions, L])
        M = np.diag([P_PAPER.m, P_PAPER.m, P_PAPER.Iv]) + P_PAPER.p0 * J.T @ J
        A = jacobian(P_PAPER, tuple(L), V) - np.linalg.solve(M, P_PAPER.p2 * J.T @ K)
        assert np.linalg.eigvalsh(A.T @ P + P @ A + 2.0 * rate * P)[-1] < 0.0


def _random_point(region, rng):
    """A pose, velocity and time inside the region: errors at random fractions of the radii."""
    ref = region.reference
    t = rng.uniform(0.0, 30.0)
    a, f = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(0.0, 1.0, 3)
    eq = np.array(
        [
            f[0] * region.position_radius * math.cos(a),
            f[0] * region.position_radius * math.sin(a),
            (2.0 * f[1] - 1.0) * region.heading_radius,
        ]
    )
    d = rng.normal(size=3)
    e = np.linalg.solve(np.linalg.cholesky(region.P).T, d / np.linalg.norm(d))
    return t, ref.pose(t) - eq, e * f[2] * region.velocity_radius


def test_the_mismatch_and_the_voltage_are_within_their_bounds_inside_the_region(regions):
    """The control law's own command (not the region's interval boxes) at random points of
    the region and random radii: ``||w||_P`` and ``|u_ff + K e|`` below the proven values."""
    rng = np.random.default_rng(1)
    for region in regions.values():
        law = CascadeLaw(P_PAPER, region.reference, "average", region.K, region.kp)
        worst_w = worst_u = 0.0
        for _ in range(400):
            t, q, e = _random_point(region, rng)
            # V_c depends on the pose only; V_c' and u_ff on the plant's V = V_c - e too
            Vc, _, _ = law.command(t, np.concatenate([q, np.zeros(3)]), np.zeros(3))
            Vc, Vc_dot, u_ff = law.command(t, np.concatenate([q, Vc - e]), np.zeros(3))
            L = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, (1, 3))
            w = Vc_dot - velocity_derivatives(P_PAPER, L, Vc[None], u_ff[None])[0]
            worst_w = max(worst_w, math.sqrt(w @ region.P @ w))
            worst_u = max(worst_u, float(np.abs(u_ff + region.K @ e).max()))
        assert worst_w <= region.perturbation
        assert worst_u <= region.voltage


def test_both_paper_cases_have_a_region_and_it_is_limited_by_the_voltage(regions):
    for region in regions.values():
        assert region.verified and region.velocity_radius == 1.0
        assert region.position_radius > 0.01 and region.heading_radius > 0.05
        assert region.perturbation < region.decay_rate * region.velocity_radius
        assert region.voltage <= 24.0
        assert region.ultimate < region.velocity_radius


def test_a_larger_region_fails_a_condition(regions, feedback):
    region = regions[1]
    bigger = _conditions(
        P_PAPER,
        feedback,
        region.reference,
        region.velocity_radius,
        2.0 * region.position_radius,
        2.0 * region.heading_radius,
        region.kp,
        region.intervals,
        region.grid,
    )
    assert not bigger.hold(region.decay_rate, region.velocity_radius, 24.0)


def test_runs_from_the_boundary_stay_inside(regions):
    for region in regions.values():
        chk = region_check(P_PAPER, region, starts=8, t_final=5.0)
        assert chk.holds and chk.saturated == 0.0
        assert chk.worst["velocity"] >= 1.0 - 1e-9  # the starts are on the boundary
        assert max(chk.final.values()) < 0.5  # and the errors have shrunk
        fig = chk.plot()
        assert readable(fig) == []
        heights = [b.get_height() for b in fig.axes[0].patches[: len(chk.worst)]]
        assert heights == list(chk.worst.values())


def test_the_summary_is_strict_json(regions):
    back = json.loads(json.dumps(regions[2].summary(), allow_nan=False))
    assert back["verified"] is True and back["velocity_radius"] == 1.0
    assert "every initial wheel angle" in back["proves"]


def test_contains_is_the_region(regions):
    region = regions[1]
    assert region.contains([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert not region.contains([region.position_radius * 1.01, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert not region.contains([0.0, 0.0, region.heading_radius * 1.01], [0.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reference": oa.LineReference(rate=(0.1, 0.0, 0.0))}, "CircleReference"),
        ({"kp": 0.0}, "kp"),
        ({"intervals": 3}, "intervals"),
        ({"feedback": "K"}, "VelocityFeedback"),
    ],
)
def test_bad_arguments_are_refused_by_name(feedback, kwargs, match):
    args = {"reference": oa.paper_case(1), "feedback": feedback, **kwargs}
    with pytest.raises(ValueError, match=match):
        cascade_region(P_PAPER, args.pop("reference"), args.pop("feedback"), **args)


def test_region_check_refuses_bad_arguments(regions):
    with pytest.raises(ValueError, match="starts"):
        region_check(P_PAPER, regions[1], starts=0)
    with pytest.raises(ValueError, match="t_final"):
        region_check(P_PAPER, regions[1], t_final=-1.0)
