"""The velocity bound along a circle's input, checked by other means: dense phase samples,
random radii, an interpolation computed by scipy, eigvalsh at random points, and detailed
runs from random wheel angles."""

import json
import math

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

import omni_analysis as oa
from omni_analysis.certify.reference_bound import (
    _arc_ranges,
    _interpolation_remainder,
    reference_error_bound,
    reference_samples,
)
from omni_analysis.model.dynamics import velocity_derivatives
from omni_analysis.model.references import inverse_dynamics_input
from omni_analysis.model.velocity_box import jacobian
from omni_analysis.simulation.results import sample

from .figure_checks import readable

P_PAPER = oa.RobotParameters.paper()
HORIZON = 30.0


@pytest.fixture(scope="module")
def case1_bound():
    # 16 arcs: a coarser cover of the phase than the default, proven all the same
    return reference_error_bound(P_PAPER, oa.paper_case(1), intervals=16)


def _on_reference(ref, chi):
    """``V_ref`` and the input at phases ``chi`` straight from the reference's own
    ``body_motion`` and the inverse dynamics (not the harmonic form the bound uses)."""
    rate = ref.alpha - ref.beta
    t = (chi - (ref.phase + 0.5 * math.pi - ref.theta0)) / rate
    V, _ = ref.body_motion(t)
    return V.T, inverse_dynamics_input(P_PAPER, ref)(t).T


def test_arc_ranges_are_the_ranges_of_each_harmonic():
    rows = np.array([[0.3, 1.0, -2.0], [-1.0, 0.0, 0.5], [2.0, -0.7, 0.0]])
    lo, hi = _arc_ranges(rows, 16)
    edges = np.linspace(0.0, 2.0 * math.pi, 17)
    for k in range(16):
        x = np.linspace(edges[k], edges[k + 1], 20001)
        values = rows[:, :1] + rows[:, 1:2] * np.cos(x) + rows[:, 2:3] * np.sin(x)
        assert np.all(values.min(axis=1) >= lo[k] - 1e-12)
        assert np.all(values.max(axis=1) <= hi[k] + 1e-12)
        np.testing.assert_allclose(values.min(axis=1), lo[k], atol=1e-7)
        np.testing.assert_allclose(values.max(axis=1), hi[k], atol=1e-7)


def test_the_phase_boxes_hold_the_reference_and_its_input():
    ref = oa.paper_case(2)
    V, U = reference_samples(P_PAPER, ref, 32)
    Vr, Ur = _on_reference(ref, np.linspace(0.0, 2.0 * math.pi, 5001))
    pts = np.column_stack([V[:, :2], U]).reshape(32, -1, 2 + 3)
    ref_pts = np.column_stack([Vr[:, :2], Ur])
    chi = np.mod(np.linspace(0.0, 2.0 * math.pi, 5001), 2.0 * math.pi)
    arc = np.minimum((chi / (2.0 * math.pi) * 32).astype(int), 31)
    lo, hi = pts.min(axis=1), pts.max(axis=1)
    assert np.all(ref_pts >= lo[arc] - 1e-9) and np.all(ref_pts <= hi[arc] + 1e-9)
    np.testing.assert_allclose(V[:, 2], ref.beta)


def test_the_interpolation_remainder_covers_the_radii_between_grid_points():
    """scipy's multilinear interpolation of the rates on the grid against the rates at
    random radii: the difference is below the proven remainder."""
    ref = oa.paper_case(1)
    V, U = reference_samples(P_PAPER, ref, 8)
    V, U = V[::7], U[::7]
    axis = np.linspace(P_PAPER.D_in, P_PAPER.D_out, 3)
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    f = np.array(
        [velocity_derivatives(P_PAPER, np.broadcast_to(L, (len(V), 3)), V, U) for L in grid]
    )
    f_max = np.linalg.norm(f, axis=2).max(axis=0)
    rem = _interpolation_remainder(P_PAPER, V, U, f_max, float(axis[1] - axis[0]))
    interp = RegularGridInterpolator((axis, axis, axis), f.reshape(3, 3, 3, len(V), 3))
    rng = np.random.default_rng(0)
    worst = 0.0
    for L in rng.uniform(P_PAPER.D_in, P_PAPER.D_out, (300, 3)):
        exact = velocity_derivatives(P_PAPER, np.broadcast_to(L, (len(V), 3)), V, U)
        worst = max(worst, float(np.linalg.norm(exact - interp(L)[0], axis=1).max()))
    assert 0.0 < worst <= rem
    assert rem < 50.0 * worst  # proven, and not vacuous


def test_the_perturbation_bound_covers_random_phases_and_radii(case1_bound):
    ref = case1_bound.reference
    rng = np.random.default_rng(1)
    V, U = _on_reference(ref, rng.uniform(0.0, 2.0 * math.pi, 4000))
    L = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, (4000, 3))
    g = velocity_derivatives(P_PAPER, L, V, U) - velocity_derivatives(
        P_PAPER, np.full((4000, 3), P_PAPER.L_average), V, U
    )
    for comp in case1_bound.components.values():
        g_P = np.sqrt(np.einsum("ij,jk,ik->i", g, comp.P, g))
        assert g_P.max() <= comp.g_bound_P


def test_every_radius_set_contracts_in_each_metric_at_random_points(case1_bound):
    box = case1_bound.box
    rng = np.random.default_rng(2)
    for comp in case1_bound.components.values():
        for _ in range(500):
            L = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, 3)
            V = rng.uniform(-1.0, 1.0, 3) * [box.v_bar, box.v_bar, box.w_bar]
            A = jacobian(P_PAPER, tuple(L), V)
            top = np.linalg.eigvalsh(A.T @ comp.P + comp.P @ A + 2.0 * comp.decay_rate * comp.P)
            assert top[-1] < 0.0


def test_the_box_holds_the_reference_plus_the_bounds(case1_bound):
    b, ref = case1_bound, case1_bound.reference
    assert b.verified and b.consistent and b.radii == "continuum"
    c = b.components
    assert set(c) == {"speed", "omega"}  # the planar speed bounds v_x and v_y too
    assert ref.radius * ref.alpha + c["speed"].bound <= b.box.v_bar
    assert abs(ref.beta) + c["omega"].bound <= b.box.w_bar


def _errors(robot, ref, phi, t):
    det = oa.simulate(robot, ref, HORIZON, wheel_angles=phi, timepts=t)
    avg = oa.simulate(robot, ref, HORIZON, model="average", timepts=t)
    e = sample(det, t)[3:6] - sample(avg, t)[3:6]
    allowance = det.stated_accuracy()[3:6] + avg.stated_accuracy()[3:6]
    return e, allowance, sample(det, t)[3:6]


def test_runs_from_random_wheel_angles_stay_within_the_bound_and_the_box(case1_bound):
    b, ref = case1_bound, case1_bound.reference
    t = np.linspace(0.0, HORIZON, 3001)
    rng = np.random.default_rng(3)
    for _ in range(8):
        phi = rng.uniform(0.0, 4.0 * math.pi / P_PAPER.switches_per_turn, 3)
        e, allowance, V = _errors(P_PAPER, ref, phi, t)
        c = b.components
        assert np.all(np.abs(e[2]) <= c["omega"].at(t) + allowance[2])
        assert np.all(np.hypot(e[0], e[1]) <= c["speed"].at(t) + math.hypot(*allowance[:2]))
        assert np.abs(V[:2]).max() <= b.box.v_bar and np.abs(V[2]).max() <= b.box.w_bar


@pytest.mark.slow
@pytest.mark.parametrize("case", [1, 2])
def test_the_bound_is_within_three_times_the_worst_of_64_wheel_angle_draws(case):
    """The bound against the Monte-Carlo worst case over initial wheel angles (uniform over
    one period of the contact law), per component."""
    b = reference_error_bound(P_PAPER, oa.paper_case(case))
    t = np.linspace(0.0, HORIZON, 3001)
    rng = np.random.default_rng(0)
    worst = dict.fromkeys(("omega", "speed"), 0.0)
    for _ in range(64):
        phi = rng.uniform(0.0, 4.0 * math.pi / P_PAPER.switches_per_turn, 3)
        e, _, _ = _errors(P_PAPER, oa.paper_case(case), phi, t)
        worst["omega"] = max(worst["omega"], float(np.abs(e[2]).max()))
        worst["speed"] = max(worst["speed"], float(np.hypot(e[0], e[1]).max()))
    for name, measured in worst.items():
        assert measured <= b.components[name].bound <= 3.0 * measured, name


def test_filippov_corners_only_give_a_smaller_bound_than_every_radius(case1_bound):
    modes = reference_error_bound(P_PAPER, oa.paper_case(1), intervals=16, radii="modes")
    assert modes.verified and modes.remainder == 0.0 and modes.grid == 2
    for name, comp in modes.components.items():
        assert comp.bound < case1_bound.components[name].bound


def test_the_bound_plots_per_component(case1_bound):
    fig = case1_bound.plot(measured={"speed": 0.01, "omega": 0.1})
    assert readable(fig) == [] and "along the circle's input" in fig.get_suptitle()
    assert [b.get_height() for b in fig.axes[0].patches][:2] == [
        case1_bound.components["speed"].bound,
        case1_bound.components["omega"].bound,
    ]


def test_the_summary_is_strict_json(case1_bound):
    text = json.dumps(case1_bound.summary(), allow_nan=False)
    back = json.loads(text)
    assert back["verified"] is True and back["bounds"]["omega"] > 0.0
    assert "every initial wheel angle" in back["proves"]


def test_the_pose_bounds_integrate_the_velocity_bounds(case1_bound):
    heading, position = case1_bound.pose_at(np.array([0.0, HORIZON]))
    w = case1_bound.components["omega"]
    assert heading[0] == 0.0 and position[0] == 0.0
    assert heading[1] <= w.bound * HORIZON
    assert heading[1] > w.bound * (HORIZON - 1.0 / w.decay_rate) * 0.999


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"reference": oa.LineReference(rate=(0.1, 0.0, 0.0))}, "CircleReference"),
        ({"radii": "every"}, "radii"),
        ({"intervals": 4}, "intervals"),
        ({"intervals": 2.5}, "intervals"),
        ({"grid": 1}, "grid"),
        ({"intervals": 4096, "grid": 33}, "fewer intervals"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, match):
    args = {"reference": oa.paper_case(1), **kwargs}
    with pytest.raises(ValueError, match=match):
        reference_error_bound(P_PAPER, **args)
