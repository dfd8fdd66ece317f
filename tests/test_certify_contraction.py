"""Polytopic certificates: each claim checked by a computation that does not use the LMI."""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.certify.bound import (
    _rates,
    box_perturbation_bound,
    error_bound,
    perturbation_samples,
)
from omni_analysis.certify.contraction import (
    contraction_certificate,
    contraction_map,
    largest_certified_box,
)
from omni_analysis.control.synthesis import synthesize_velocity_feedback
from omni_analysis.lmi import default_box
from omni_analysis.model.dynamics import filippov_velocity_derivative, velocity_derivative
from omni_analysis.model.linearization import linearize_mode
from omni_analysis.model.velocity_box import VelocityBox, jacobian, vertex_jacobians
from omni_analysis.studies.error_bound import error_bound_study
from omni_analysis.studies.open_loop import open_loop_study

from .figure_checks import readable

P_PAPER = oa.RobotParameters.paper()


@pytest.fixture(scope="module")
def certs():
    box = default_box(P_PAPER)
    return (
        box,
        contraction_certificate(P_PAPER, box, which="modes"),
        contraction_certificate(P_PAPER, box, which="average"),
    )


def test_jacobian_is_the_analytic_linearisation_and_a_finite_difference():
    rng = np.random.default_rng(0)
    for mode in oa.contact_modes(P_PAPER):
        V = rng.uniform(-1, 1, 3)
        J = jacobian(P_PAPER, mode.radii, V)
        np.testing.assert_allclose(J, linearize_mode(P_PAPER, mode, velocity=V).A, rtol=1e-12)
        u = rng.uniform(-10, 10, 3)
        h = 1e-6
        fd = np.column_stack(
            [
                (
                    velocity_derivative(P_PAPER, mode.radii, V + h * e, u)
                    - velocity_derivative(P_PAPER, mode.radii, V - h * e, u)
                )
                / (2 * h)
                for e in np.eye(3)
            ]
        )
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6)


def test_jacobian_is_affine_in_the_velocity():
    """The fact the vertex argument rests on: J(a V1 + (1-a) V2) = a J(V1) + (1-a) J(V2)."""
    rng = np.random.default_rng(1)
    L = oa.contact_modes(P_PAPER)[5].radii
    V1, V2 = rng.normal(size=3), rng.normal(size=3)
    for a in (0.0, 0.3, 1.0):
        np.testing.assert_allclose(
            jacobian(P_PAPER, L, a * V1 + (1 - a) * V2),
            a * jacobian(P_PAPER, L, V1) + (1 - a) * jacobian(P_PAPER, L, V2),
            rtol=1e-12,
            atol=1e-12,
        )


def test_certificates_verify_and_hold_inside_the_box(certs):
    """Independent check at random interior points and random convex mixtures of modes."""
    box, modes, average = certs
    assert modes.verified and average.verified
    assert modes.n_vertices == 64 and average.n_vertices == 8
    assert 0 < modes.decay_rate <= average.decay_rate * 1.001
    rng = np.random.default_rng(2)
    lim = np.array([box.v_bar, box.v_bar, box.w_bar])
    mode_radii = [m.radii for m in oa.contact_modes(P_PAPER)]
    for _ in range(200):
        V = rng.uniform(-1, 1, 3) * lim
        w = rng.dirichlet(np.ones(len(mode_radii)))
        J = sum(wk * jacobian(P_PAPER, L, V) for wk, L in zip(w, mode_radii, strict=True))
        P, lam = modes.P, modes.decay_rate
        assert np.linalg.eigvalsh(J.T @ P + P @ J + 2 * lam * P).max() < 0
        Ja = jacobian(P_PAPER, (P_PAPER.L_average,) * 3, V)
        P, lam = average.P, average.decay_rate
        assert np.linalg.eigvalsh(Ja.T @ P + P @ Ja + 2 * lam * P).max() < 0


def test_two_solutions_of_one_mode_contract_at_the_certified_rate(certs):
    """Simulated: ||V1 - V2||_P <= exp(-lambda t) ||V1(0) - V2(0)||_P under the same input."""
    box, modes, _ = certs
    t = np.linspace(0.0, 2.0, 201)

    def u(time):
        return np.array([3.0 * np.sin(2 * time), -2.0, 1.5 * np.cos(time)])

    for model in ("mode:3", "mode:6"):
        runs = [
            oa.simulate(
                P_PAPER,
                u,
                2.0,
                model=model,
                initial_state=[0.0, 0.0, 0.0, *V0, 0.0, 0.0, 0.0],
                timepts=t,
                core="python",
            )
            for V0 in ((0.3, -0.2, 1.0), (-0.2, 0.25, -1.5))
        ]
        V1, V2 = runs[0].states[3:6], runs[1].states[3:6]
        assert np.all(box.contains(V1.T)) and np.all(box.contains(V2.T))
        d = V1 - V2
        dist = np.sqrt(np.einsum("im,ij,jm->m", d, modes.P, d))
        predicted = np.exp(-modes.decay_rate * (runs[0].time - runs[0].time[0])) * dist[0]
        # up to the integration error (rtol 1e-9 of the states, measured in P)
        assert np.all(dist <= predicted * (1 + 1e-6) + 1e-7 * dist[0])
        assert dist[-1] < 1e-6 * dist[0]  # and it really does contract


def test_largest_box_is_certified_and_its_double_is_not():
    base = default_box(P_PAPER)
    s, cert = largest_certified_box(P_PAPER, base, which="modes", min_rate=1.0, tol=1e-2)
    assert cert.verified and cert.decay_rate > 1.0 and s > 1.0
    np.testing.assert_allclose(cert.box.v_bar, s * base.v_bar)
    beyond = contraction_certificate(P_PAPER, base.scaled(s * 1.05), which="modes")
    assert not (beyond.verified and beyond.decay_rate > 1.0)


def test_contraction_map_falls_with_the_box():
    m = contraction_map(P_PAPER, [0.5, 4.0, 8.0], [1.0, 20.0], which="modes")
    assert readable(m.plot(box=default_box(P_PAPER))) == []
    assert m.decay_rate.shape == (2, 3)
    finite = m.decay_rate[np.isfinite(m.decay_rate)]
    assert finite.size >= 3
    assert m.decay_rate[0, 0] >= np.nanmax(m.decay_rate) * 0.999  # the smallest box is fastest


def test_perturbation_bound_covers_random_points_radii_and_sliding():
    box = VelocityBox(0.5, 1.5, 8.0)
    modes = box_perturbation_bound(P_PAPER, box, radii="modes")
    cont = box_perturbation_bound(P_PAPER, box, radii="continuum", grid=9)
    assert cont.norm_2 >= modes.norm_2
    rng = np.random.default_rng(4)
    La = (P_PAPER.L_average,) * 3
    corners = [m.radii for m in oa.contact_modes(P_PAPER)]
    worst_mode = worst_filippov = worst_cont = 0.0
    for _ in range(3000):
        V = rng.uniform(-1, 1, 3) * [box.v_bar, box.v_bar, box.w_bar]
        u = rng.uniform(-box.u_max, box.u_max, 3)
        fa = velocity_derivative(P_PAPER, La, V, u)
        L = corners[rng.integers(8)]
        worst_mode = max(worst_mode, np.linalg.norm(velocity_derivative(P_PAPER, L, V, u) - fa))
        Lc = rng.uniform(P_PAPER.D_in, P_PAPER.D_out, 3)  # equivalent radii anywhere
        worst_cont = max(worst_cont, np.linalg.norm(velocity_derivative(P_PAPER, Lc, V, u) - fa))
        # Filippov: sliding wheels (strictly inside) take the corner combination
        Lf = np.where(rng.random(3) < 0.5, Lc, np.asarray(L))
        fF = filippov_velocity_derivative(P_PAPER, Lf, V, u)
        worst_filippov = max(worst_filippov, np.linalg.norm(fF - fa))
    assert worst_mode <= modes.norm_2 and worst_filippov <= modes.norm_2
    assert worst_cont <= cont.norm_2
    assert worst_mode > 0.5 * modes.norm_2  # the bound is attained, not just valid


def test_rates_agree_with_the_dynamics_module():
    box = VelocityBox(0.4, 1.0, 5.0)
    L = np.array([[0.2, 0.3, 0.25]])
    V = box.vertices()
    U = np.array(list(itertools.product((-5.0, 5.0), repeat=3)))
    f = _rates(P_PAPER, L, V, U)
    for j, k in ((0, 0), (3, 5), (7, 7)):
        np.testing.assert_allclose(
            f[0, j, k], velocity_derivative(P_PAPER, L[0], V[j], U[k]), rtol=1e-12
        )
    g = perturbation_samples(P_PAPER, box, "modes")
    assert g.shape == (8 * 8 * 8, 3)


def test_taylor_remainder_covers_radii_between_grid_points():
    box = VelocityBox(0.5, 1.5, 8.0)
    grid = 5
    cont = box_perturbation_bound(P_PAPER, box, radii="continuum", grid=grid)
    axis = np.linspace(P_PAPER.D_in, P_PAPER.D_out, grid)
    h = axis[1] - axis[0]
    rng = np.random.default_rng(5)
    for _ in range(500):  # radii off the grid, velocities and inputs at vertices
        Lg = rng.choice(axis, 3)
        L = np.clip(Lg + rng.uniform(-h / 2, h / 2, 3), P_PAPER.D_in, P_PAPER.D_out)
        V = rng.choice([-1, 1], 3) * [box.v_bar, box.v_bar, box.w_bar]
        u = rng.choice([-1, 1], 3) * box.u_max
        diff = np.linalg.norm(
            velocity_derivative(P_PAPER, L, V, u) - velocity_derivative(P_PAPER, Lg, V, u)
        )
        assert diff <= cont.remainder_2


@pytest.fixture(scope="module")
def case_checks():
    out = {}
    for case in (1, 2):
        study = open_loop_study(P_PAPER, case, t_final=10.0)
        chk = error_bound_study(
            P_PAPER, study.detailed, study.average, steps=study.detailed_steps()
        )
        out[case] = (study, chk)
    return out


def test_certified_bound_holds_on_the_paper_cases(case_checks):
    for study, chk in case_checks.values():
        assert chk.bound.verified and chk.holds
        # equivalent-radius sliding needs the radius continuum
        assert chk.radii == ("continuum" if study.detailed.sliding else "modes")
        assert chk.estimate_covers
        for k in ("vx", "vy", "omega", "speed"):
            assert chk.measured[k] <= chk.run_estimate[k] <= chk.bound.components[k].bound
            assert chk.ratio(k) >= 1.0
        assert chk.measured_heading <= chk.run_estimate["heading"] <= chk.heading_bound
        assert readable(chk.plot(name=study.name)) == []
        fig = chk.bound.plot(measured=chk.measured)
        assert readable(fig) == []
        heights = [b.get_height() for b in fig.axes[0].patches]  # certified, then measured
        assert heights == [chk.bound.components[c].bound for c in ("speed", "omega")] + [
            chk.measured[c] for c in ("speed", "omega")
        ]


def test_bound_refuses_what_it_does_not_cover(certs):
    _, modes, _ = certs
    with pytest.raises(ValueError, match="verified contraction certificate of the average"):
        error_bound(P_PAPER, modes)
    with pytest.raises(ValueError, match="the same velocity"):
        study = open_loop_study(P_PAPER, 1, t_final=1.0)
        moved = study.average.states.copy()
        moved[3, 0] += 0.01
        error_bound_study(P_PAPER, study.detailed, replace(study.average, states=moved))
    study = open_loop_study(P_PAPER, 1, t_final=1.0)
    with pytest.raises(ValueError, match="every integrator step"):
        error_bound_study(P_PAPER, study.detailed, study.average)  # a run on a grid
    other = open_loop_study(P_PAPER, 1, t_final=1.0, wheel_angles=[0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="steps must be the same run as detailed"):
        error_bound_study(P_PAPER, study.detailed, study.average, steps=other.detailed_steps())


def test_impact_runs_get_no_certified_verdict_and_an_estimate_with_their_jumps():
    """The box bound does not cover velocity jumps: ``holds`` is None; the run's own g(t)
    plus the jumps gives the estimate."""
    study = open_loop_study(P_PAPER, 2, t_final=10.0, reset="impact")
    assert np.any(np.diff(study.detailed.time) == 0)  # velocity jumps happened
    chk = error_bound_study(P_PAPER, study.detailed, study.average, steps=study.detailed_steps())
    assert chk.reset == "impact" and not chk.box_bound_applies and chk.holds is None
    assert chk.summary()["holds"] is None and chk.estimate_covers
    for k in ("vx", "vy", "omega", "speed"):
        assert chk.measured[k] <= chk.run_estimate[k]


def test_the_run_estimate_does_not_depend_on_the_output_grid():
    """The estimate is computed on the run's steps: two studies on different comparison
    grids give the same number, and the steps are those of the grid runs' trajectory."""
    a = open_loop_study(P_PAPER, 2, t_final=5.0, dt=0.01)
    b = open_loop_study(P_PAPER, 2, t_final=5.0, dt=0.001)
    ca = error_bound_study(P_PAPER, a.detailed, a.average, steps=a.detailed_steps())
    cb = error_bound_study(P_PAPER, b.detailed, b.average, steps=b.detailed_steps(), dt=0.001)
    for k, value in ca.run_estimate.items():
        assert cb.run_estimate[k] == pytest.approx(value, rel=1e-9)
    steps = a.detailed_steps()
    assert steps.every_step and not a.detailed.every_step
    assert steps.stats["n_steps"] == a.detailed.stats["n_steps"]  # the same integration


def test_holds_allows_the_stated_simulation_error_and_says_so():
    """A steady translation has an exact detailed-vs-average error of zero (docs/model.md
    §7) and a bound of round-off size; the runs differ by their integration error, which
    the allowance covers and the summary states."""
    ref = oa.LineReference((0.0, 0.0, 0.0), (0.3, 0.1, 0.0))
    t = np.linspace(0.0, 30.0, 3001)
    det = oa.simulate(P_PAPER, ref, 30.0, timepts=t)
    avg = oa.simulate(P_PAPER, ref, 30.0, timepts=t, model="average")
    chk = error_bound_study(P_PAPER, det, avg, steps=oa.simulate(P_PAPER, ref, 30.0))
    assert chk.holds is True
    allowance = chk.summary()["allowance"]
    assert set(allowance) == {"vx", "vy", "omega", "speed", "heading", "position"}
    for k in ("vx", "vy", "omega", "speed"):
        assert chk.measured[k] <= chk.bound.components[k].bound + allowance[k]
    assert 0.0 < allowance["position"] < 1e-4


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"v_bar": -1.0, "w_bar": 1.0}, "v_bar must be finite and >= 0"),
        ({"v_bar": np.nan, "w_bar": 1.0}, "v_bar must be finite"),
        ({"v_bar": 1.0, "w_bar": 1e9}, "not a physical bound"),
        ({"v_bar": 1.0, "w_bar": 1.0, "u_max": 0.0}, "u_max must be finite and positive"),
        ({"v_bar": "1", "w_bar": 1.0}, "v_bar must be a number"),
    ],
)
def test_bad_boxes(kwargs, match):
    with pytest.raises(ValueError, match=match):
        VelocityBox(**kwargs)


def test_bad_arguments():
    box = VelocityBox(0.5, 1.0)
    with pytest.raises(ValueError, match="which must be"):
        vertex_jacobians(P_PAPER, box, "mode 3")
    with pytest.raises(ValueError, match="radii must be one of"):
        box_perturbation_bound(P_PAPER, box, radii="grid")
    with pytest.raises(ValueError, match="grid must be an integer from 2 to 33"):
        box_perturbation_bound(P_PAPER, box, radii="continuum", grid=100)
    with pytest.raises(ValueError, match="P must be a finite positive definite"):
        box_perturbation_bound(P_PAPER, box, P=-np.eye(3))
    with pytest.raises(ValueError, match="min_rate must be finite"):
        largest_certified_box(P_PAPER, box, min_rate=-1.0)
    with pytest.raises(ValueError, match="v_bars must be a 1-D array"):
        contraction_map(P_PAPER, [], [1.0])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda p: largest_certified_box(p, tol=-1.0), "tol must be a relative tolerance"),
        (lambda p: largest_certified_box(p, tol=0.0), "tol must be a relative tolerance"),
        (lambda p: largest_certified_box(p, max_factor=-5.0), "max_factor must be finite"),
        (lambda p: largest_certified_box(p, max_factor=math.inf), "max_factor must be finite"),
        (lambda p: largest_certified_box(p, min_rate=math.nan), "min_rate must be finite"),
        (lambda p: largest_certified_box(p, box=(1.0, 2.0, 24.0)), "box must be a VelocityBox"),
        (lambda p: synthesize_velocity_feedback(p, tol=0.0), "tol must be a relative tolerance"),
        (lambda p: synthesize_velocity_feedback(p, max_rate=math.nan), "max_rate must be finite"),
    ],
)
def test_certificate_searches_refuse_arguments_that_would_loop_or_mislead(call, match):
    """tol=-1 and tol=0 never ended; max_rate=nan gave a 'verified' 0.999 instead of 42.9;
    max_factor=-5 returned 1.0; max_factor=inf complained about w_bar; a tuple box raised
    AttributeError."""
    with pytest.raises(ValueError, match=match):
        call(P_PAPER)


def test_no_box_at_an_unreachable_rate_is_reported_as_certified():
    s, cert = largest_certified_box(P_PAPER, min_rate=1e9)
    assert s == 0.0
    assert not (cert.verified and cert.decay_rate > 1e9)
