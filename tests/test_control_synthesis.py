"""LMI velocity-feedback synthesis, the cascade tracking law, and both cores running it."""

import itertools

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.control.synthesis import hinf_velocity_feedback, synthesize_velocity_feedback
from omni_analysis.control.tracking import cascade_tracking
from omni_analysis.lmi import VERIFY_TOL, default_box
from omni_analysis.model.references import paper_case
from omni_analysis.model.velocity_box import VelocityBox, jacobian
from omni_analysis.simulation._compiled import refresh
from omni_analysis.studies.closed_loop import pose_error

P_PAPER = oa.RobotParameters.paper()


@pytest.fixture(scope="module")
def gains():
    return synthesize_velocity_feedback(P_PAPER), hinf_velocity_feedback(P_PAPER)


def _pairs(box):
    out = []
    for mode in oa.contact_modes(P_PAPER):
        J = np.column_stack([P_PAPER.directions, mode.radii])
        M = np.diag([P_PAPER.m, P_PAPER.m, P_PAPER.Iv]) + P_PAPER.p0 * J.T @ J
        out.append((mode.radii, np.linalg.solve(M, P_PAPER.p2 * J.T)))
    return out


def test_decay_certificate_checked_here_at_random_points(gains):
    dec, _ = gains
    assert dec.verified and dec.decay_rate > 10.0
    box = dec.box
    rng = np.random.default_rng(0)
    for radii, B in _pairs(box):
        for _ in range(30):  # anywhere in the box, not only the vertices
            V = rng.uniform(-1, 1, 3) * [box.v_bar, box.v_bar, box.w_bar]
            Acl = jacobian(P_PAPER, radii, V) - B @ dec.K
            lmi = Acl.T @ dec.P + dec.P @ Acl + 2 * dec.decay_rate * dec.P
            assert np.linalg.eigvalsh(lmi).max() < 0
    # the input bound on the ellipsoid, and the initial errors inside it
    Pinv = np.linalg.inv(dec.P)
    assert all(np.sqrt(k @ Pinv @ k) <= dec.u_bar for k in dec.K)
    for s in itertools.product((-1, 1), repeat=3):
        e0 = np.array(s) * dec.initial_error
        assert e0 @ dec.P @ e0 <= 1


def test_the_limit_checks_reject_values_just_above_their_limits(gains):
    """The voltage bound and the initial-error box are checked with no tolerance: a gain
    1e-9 (relative) over the bound, or an ellipsoid 1e-9 short of a corner, is rejected."""
    from omni_analysis.control.synthesis import _verify, _vertex_pairs

    dec, _ = gains
    pairs = _vertex_pairs(P_PAPER, dec.box)
    e0 = np.array(dec.initial_error)
    assert _verify(pairs, dec.P, dec.K, dec.decay_rate, np.nan, dec.u_bar, e0)[0]
    Pinv = np.linalg.inv(dec.P)
    largest = max(float(np.sqrt(k @ Pinv @ k)) for k in dec.K)
    at_limit = largest * (1.0 - 1e-12)
    assert _verify(pairs, dec.P, dec.K, dec.decay_rate, np.nan, at_limit, e0)[0] is False
    corner = max(
        float(np.array(s) * e0 @ dec.P @ (np.array(s) * e0))
        for s in itertools.product((-1, 1), repeat=3)
    )
    beyond = e0 * np.sqrt((1.0 + 1e-9) / corner)  # a corner 1e-9 outside the ellipsoid
    assert _verify(pairs, dec.P, dec.K, dec.decay_rate, np.nan, dec.u_bar, beyond)[0] is False
    assert dec.summary()["verification"] == {
        "lmi_relative_margin": VERIFY_TOL,
        "input_bound_tolerance": 0.0,
        "initial_error_tolerance": 0.0,
    }


def test_l2_gain_is_an_upper_bound_of_the_frequency_response(gains):
    """The bounded-real lemma's gamma bounds ||(sI - A_cl)^-1||_inf of every frozen vertex."""
    _, l2 = gains
    assert l2.verified and 0 < l2.gamma < np.inf
    worst = 0.0
    for radii, B in _pairs(l2.box):
        for v in l2.box.vertices():
            Acl = jacobian(P_PAPER, radii, v) - B @ l2.K
            assert np.linalg.eigvals(Acl).real.max() < 0
            for w in np.logspace(-2, 3, 60):
                G = np.linalg.inv(1j * w * np.eye(3) - Acl)
                worst = max(worst, np.linalg.svd(G, compute_uv=False)[0])
    assert worst <= l2.gamma
    assert worst > 0.2 * l2.gamma  # and not absurdly loose


def test_tighter_input_bound_gives_a_slower_certified_rate():
    slow = synthesize_velocity_feedback(P_PAPER, u_bar=1.0, tol=1e-2)
    fast = synthesize_velocity_feedback(P_PAPER, u_bar=6.0, tol=1e-2)
    assert slow.verified and fast.verified
    assert slow.decay_rate < fast.decay_rate
    assert np.abs(slow.K).max() < np.abs(fast.K).max()


@pytest.mark.parametrize("model", ["average", "switching"])
@pytest.mark.parametrize("dt", [None, 0.01])
def test_compiled_and_interpreted_cores_run_the_same_cascade(gains, model, dt):
    dec, _ = gains
    ref = paper_case(2)
    ctrl = cascade_tracking(P_PAPER, ref, dec.K, model=model, dt=dt)
    x0 = ref.initial_state(np.zeros(3))
    kw = dict(initial_state=x0, controller=ctrl, saturation=24.0)
    a = oa.simulate(P_PAPER, None, 8.0, core="compiled", **kw)
    b = oa.simulate(P_PAPER, None, 8.0, core="python", **kw)
    assert a.stats["compiled"] and not b.stats["compiled"]
    assert [(e.kind, e.wheel) for e in a.events] == [(e.kind, e.wheel) for e in b.events]
    np.testing.assert_allclose(a.states[:, -1], b.states[:, -1], rtol=0, atol=1e-8)


def test_cascade_tracks_better_than_the_computed_torque_law_it_is_compared_with(gains):
    dec, _ = gains
    ref = paper_case(2)
    x0 = ref.initial_state(np.zeros(3))
    grid = np.linspace(0.0, 30.0, 1501)
    err = {}
    for name, ctrl in (
        ("cascade", cascade_tracking(P_PAPER, ref, dec.K, model="average", dt=0.01)),
        ("ct", oa.computed_torque(P_PAPER, ref, model="average", dt=0.01)),
    ):
        res = oa.simulate(
            P_PAPER, None, 30.0, initial_state=x0, controller=ctrl, saturation=24.0, timepts=grid
        )
        e = pose_error(ref, res.time, res.states)
        err[name] = np.hypot(e[0], e[1]).max()
    assert err["cascade"] < err["ct"]


def test_stale_core_cache_is_removed_when_a_source_changes(tmp_path):
    (tmp_path / "loop.run-85.py311.nbi").write_text("x")
    (tmp_path / "loop.run-85.py311.1.nbc").write_text("x")
    (tmp_path / "other.thing-1.py311.nbi").write_text("x")  # not the core's: kept
    assert refresh(tmp_path, "abc") is True  # no stamp yet: stale
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "omni_analysis_core.sha256",
        "other.thing-1.py311.nbi",
    ]
    (tmp_path / "laws.law-5.py311.nbi").write_text("x")
    assert refresh(tmp_path, "abc") is False  # same sources: the cache stays
    assert (tmp_path / "laws.law-5.py311.nbi").exists()
    assert refresh(tmp_path, "def") is True
    assert not (tmp_path / "laws.law-5.py311.nbi").exists()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"u_bar": 0.0}, "u_bar must be a finite positive voltage"),
        ({"initial_error": (0.1, 0.1)}, "initial_error must be 3 finite half-widths"),
        ({"initial_error": (0.1, -0.1, 0.1)}, "initial_error must be 3 finite half-widths"),
    ],
)
def test_bad_synthesis_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        synthesize_velocity_feedback(P_PAPER, VelocityBox(0.5, 1.0), **kwargs)


def test_bad_cascade_arguments():
    ref = paper_case(1)
    with pytest.raises(ValueError, match=r"K must be a finite \(3, 3\) matrix"):
        cascade_tracking(P_PAPER, ref, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="kp must be a finite positive gain"):
        cascade_tracking(P_PAPER, ref, np.zeros((3, 3)), kp=0.0)
    with pytest.raises(ValueError, match="decay_rate must be finite and >= 0"):
        hinf_velocity_feedback(P_PAPER, default_box(P_PAPER), decay_rate=-1.0)


def test_cascade_certificate_holds_at_any_heading_and_in_simulation(gains):
    """The pose-and-velocity function decays at its rate in a switching-aware continuous run."""
    from omni_analysis.control.synthesis import cascade_certificate

    dec, _ = gains
    cert = cascade_certificate(P_PAPER, dec, 5.0)
    assert cert.verified and 0 < cert.decay_rate < 5.0
    rng = np.random.default_rng(7)
    for radii, B in _pairs(dec.box)[:3]:  # headings the check did not sample
        for _ in range(5):
            th = rng.uniform(0, 2 * np.pi)
            R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
            V = rng.uniform(-1, 1, 3) * [dec.box.v_bar, dec.box.v_bar, dec.box.w_bar]
            A6 = np.zeros((6, 6))
            A6[:3, :3], A6[:3, 3:] = -5.0 * np.eye(3), R
            A6[3:, 3:] = jacobian(P_PAPER, radii, V) - B @ dec.K
            lmi = A6.T @ cert.P + cert.P @ A6 + 2 * cert.decay_rate * cert.P
            assert np.linalg.eigvalsh(lmi).max() < 0
    # a run starting 3 cm and 0.05 rad off: the function decays at least at the rate
    ref = oa.LineReference(start=(0.0, 0.0, 0.0), rate=(0.1, 0.05, 0.0))
    x0 = ref.initial_state(np.zeros(3))
    x0[0] += 0.03
    x0[2] += 0.05
    ctrl = cascade_tracking(P_PAPER, ref, dec.K, model="switching")
    t = np.linspace(0.0, 1.0, 101)
    res = oa.simulate(P_PAPER, None, 1.0, initial_state=x0, controller=ctrl, timepts=t)
    from omni_analysis.control.tracking import CascadeLaw

    law = CascadeLaw(P_PAPER, ref, "switching", dec.K, 5.0)
    values = []
    for k, tk in enumerate(res.time):
        Vc, _, _ = law.command(float(tk), res.states[:6, k], res.contact_radius[:, k])
        eq = ref.pose_derivatives(float(tk))[0] - res.states[:3, k]
        z = np.concatenate([eq, Vc - res.states[3:6, k]])
        values.append(z @ cert.P @ z)
    values = np.array(values)
    assert not res.sliding  # a slow line: no wheel slides, w = 0
    assert np.all(
        values <= values[0] * np.exp(-2 * cert.decay_rate * res.time) * (1 + 1e-6) + 1e-12
    )


@pytest.mark.parametrize("model", ["average", "switching"])
def test_batched_commands_equal_the_law_one_time_at_a_time(gains, model):
    """``CascadeLaw.commands`` (used by ``cascade_estimate`` along a whole run) gives what the
    law computes at each time, on a run with switches, sliding and headings past pi; with
    four wheels the feedforward is the least-norm solution, as lstsq gives it."""
    from omni_analysis.control.tracking import CascadeLaw

    dec, _ = gains
    for params, ref in ((P_PAPER, paper_case(2)), (_four_wheels(), paper_case(1))):
        K = dec.K if params is P_PAPER else np.zeros((4, 3))
        ctrl = cascade_tracking(params, ref, K, model=model, dt=0.01)
        x0 = ref.initial_state(np.zeros(params.n_wheels))
        res = oa.simulate(params, None, 6.0, initial_state=x0, controller=ctrl, saturation=24.0)
        law = CascadeLaw(params, ref, model, K, 5.0)
        t, X, L = res.time, res.states[:6], res.contact_radius
        batched = law.commands(t, X, L)
        at_each = (law.command(t[k], X[:, k], L[:, k]) for k in range(t.size))
        single = [np.array(c) for c in zip(*at_each, strict=True)]
        assert np.ptp(X[2]) > np.pi or params is not P_PAPER
        for a, b in zip(batched, single, strict=True):
            assert a.shape == b.shape
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()))


def _four_wheels():
    return oa.RobotParameters.paper(psi=np.deg2rad([45, 135, 225, 315]))


def test_the_cascade_estimate_is_computed_on_the_runs_own_steps(gains):
    """A run on a chosen output grid is refused (its steps are not in it); the run at every
    step gives the estimate, which covers the measured errors, and the grid run is the same
    integration (the output grid does not move the steps)."""
    from omni_analysis.certify import cascade_estimate

    dec, _ = gains
    ref = paper_case(2)
    law = cascade_tracking(P_PAPER, ref, dec.K, kp=5.0, model="average", dt=0.01)
    x0 = ref.initial_state(np.zeros(3))
    kwargs = {"initial_state": x0, "controller": law, "saturation": 24.0}
    steps = oa.simulate(P_PAPER, None, 5.0, **kwargs)
    grid = oa.simulate(P_PAPER, None, 5.0, timepts=np.linspace(0.0, 5.0, 51), **kwargs)
    with pytest.raises(ValueError, match="every integrator step"):
        cascade_estimate(P_PAPER, grid, ref, dec)
    assert grid.stats["n_steps"] == steps.stats["n_steps"]
    est = cascade_estimate(P_PAPER, steps, ref, dec)
    assert est.covers and est.in_box
    assert 0.0 < est.position_measured <= est.position_estimate
    summary = est.summary()
    assert summary["covers"] is True and len(summary["allowance"]) == 5


def test_the_cascade_estimate_of_an_exact_loop_is_covered_by_the_stated_error(gains):
    """The switching-aware continuous law makes the error dynamics exactly linear with
    ``w = 0``, started on the reference: the estimate is zero and the measured error is the
    simulator's own, which the allowance (from the run's tolerances) covers; a run at
    looser tolerances has a larger allowance."""
    from omni_analysis.certify import cascade_estimate
    from omni_analysis.simulation import Tolerances

    dec, _ = gains
    ref = paper_case(1)
    law = cascade_tracking(P_PAPER, ref, dec.K, kp=5.0, model="switching")
    x0 = ref.initial_state(np.zeros(3))
    tight = oa.simulate(P_PAPER, None, 5.0, initial_state=x0, controller=law)
    loose = oa.simulate(
        P_PAPER, None, 5.0, initial_state=x0, controller=law, tolerances=Tolerances(rtol=1e-7)
    )
    est = cascade_estimate(P_PAPER, tight, ref, dec, model="switching")
    # round-off: the measured error exceeds the (zero up to round-off) estimate ...
    assert est.position_estimate < 1e-15 < est.position_measured
    assert est.heading_measured > est.heading_estimate
    assert est.covers  # ... and is within the simulator's stated error
    wider = cascade_estimate(P_PAPER, loose, ref, dec, model="switching")
    assert wider.allowance[3] > 10 * est.allowance[3]
