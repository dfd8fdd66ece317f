"""LMI certificates with known answers, checked independently."""

import numpy as np
import pytest
import scipy.linalg

from omni_analysis.lmi import common_lyapunov, max_common_decay_rate, verify_certificate
from omni_analysis.lmi.dwell import average_dwell_time, minimum_dwell_time

# Hurwitz pair without a common quadratic Lyapunov function.
A1 = np.array([[-0.1, 1.0], [-2.0, -0.1]])
A2 = np.array([[-0.1, 2.0], [-1.0, -0.1]])


@pytest.mark.parametrize("solver", ["CLARABEL", "SCS"])
def test_pair_without_common_function_is_infeasible(solver):
    assert np.all(np.linalg.eigvals(A1).real < 0) and np.all(np.linalg.eigvals(A2).real < 0)
    cert = common_lyapunov([A1, A2], solver=solver)
    assert not cert.verified and not cert.stable
    assert "infeasible" in cert.status
    assert max_common_decay_rate([A1, A2], solver=solver).decay_rate == -np.inf


def test_commuting_hurwitz_matrices_are_feasible():
    rng = np.random.default_rng(0)
    T = rng.normal(size=(3, 3))
    B = T @ np.diag([-1.0, -2.0, -0.5]) @ np.linalg.inv(T)
    mats = [B, 2 * B + B @ B / 10, B @ B @ B / 5 + 3 * B]  # polynomials in B commute
    assert all(np.all(np.linalg.eigvals(A).real < 0) for A in mats)
    cert = common_lyapunov(mats)
    assert cert.feasible and cert.verified and cert.status == "optimal"
    for A in mats:  # independent check here, again
        assert np.linalg.eigvalsh(A.T @ cert.P + cert.P @ A).max() < 0
    assert np.linalg.eigvalsh(cert.P).min() > 0


@pytest.mark.parametrize("backend", ["direct", "cvxpy"])
@pytest.mark.parametrize("seed", range(4))
def test_single_matrix_decay_rate_is_its_spectral_abscissa(seed, backend):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(4, 4))
    A -= (np.linalg.eigvals(A).real.max() + rng.uniform(0.3, 2.0)) * np.eye(4)
    res = max_common_decay_rate([A], tol=1e-6, backend=backend)
    abscissa = -np.linalg.eigvals(A).real.max()
    assert res.verified
    # bisection to 1e-6; the explicit margins and the solver's accuracy cost a few 1e-6 more
    np.testing.assert_allclose(res.decay_rate, abscissa, rtol=1e-5)
    assert res.decay_rate <= abscissa
    ok, _, lmis = verify_certificate([A], res.certificate.P, res.decay_rate)
    assert ok and max(lmis) < 0  # in the original coordinates, without the balancing


def test_common_decay_rate_is_the_slowest_for_diagonal_modes():
    mats = [np.diag([-1.0, -3.0]), np.diag([-2.0, -0.7]), np.diag([-5.0, -4.0])]
    res = max_common_decay_rate(mats)
    np.testing.assert_allclose(res.decay_rate, 0.7, rtol=1e-5)  # P = I certifies 0.7


def test_non_hurwitz_mode_reported_unstable():
    unstable = np.array([[0.05, 1.0], [0.0, -1.0]])
    cert = common_lyapunov([np.diag([-1.0, -1.0]), unstable])
    assert not cert.verified and not cert.feasible
    res = max_common_decay_rate([np.diag([-1.0, -1.0]), unstable])
    assert res.decay_rate == -np.inf and not res.verified and res.upper_bound < 0


def test_requested_decay_rate_above_the_achievable_is_not_verified():
    A = np.diag([-1.0, -2.0])
    assert common_lyapunov([A], decay_rate=0.9).verified
    assert not common_lyapunov([A], decay_rate=1.1).verified


def test_clarabel_and_scs_agree():
    rng = np.random.default_rng(5)
    base = -np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    mats = [base + 0.05 * rng.normal(size=(3, 3)) for _ in range(4)]
    a = max_common_decay_rate(mats, tol=1e-4, solver="CLARABEL")
    b = max_common_decay_rate(mats, tol=1e-4, solver="SCS")
    assert a.verified and b.verified
    np.testing.assert_allclose(a.decay_rate, b.decay_rate, rtol=5e-3)


def test_badly_scaled_modes():
    """States in very different units: scaling keeps the solver honest."""
    S = np.diag([1.0, 1e4, 1e-3])
    rng = np.random.default_rng(2)
    base = -np.eye(3) + 0.2 * rng.normal(size=(3, 3))
    mats = [S @ (base + 0.05 * rng.normal(size=(3, 3))) @ np.linalg.inv(S) for _ in range(3)]
    unscaled = [np.linalg.inv(S) @ A @ S for A in mats]
    from omni_analysis.lmi.certificate import _scaling

    d = np.diag(_scaling(mats)[0])
    assert np.all(np.log2(d) == np.round(np.log2(d)))  # powers of two: exact congruence
    a = max_common_decay_rate(mats, tol=1e-5)
    b = max_common_decay_rate(unscaled, tol=1e-5)
    assert a.verified and b.verified
    np.testing.assert_allclose(a.decay_rate, b.decay_rate, rtol=1e-4)


def test_dwell_time_bounds_for_the_pair_without_common_function():
    adt = average_dwell_time([A1, A2])
    assert adt.verified and np.isfinite(adt.bound) and adt.bound > 0
    for A, P in zip([A1, A2], adt.P, strict=True):
        assert np.linalg.eigvalsh(A.T @ P + P @ A + 2 * adt.lambda0 * P).max() < 0
    mu = max(
        scipy.linalg.eigh(adt.P[0], adt.P[1], eigvals_only=True).max(),
        scipy.linalg.eigh(adt.P[1], adt.P[0], eigvals_only=True).max(),
    )
    np.testing.assert_allclose(adt.mu, mu, rtol=1e-9)
    np.testing.assert_allclose(adt.bound, np.log(mu) / (2 * adt.lambda0))
    mdt = minimum_dwell_time([A1, A2])
    assert mdt.verified and 0 < mdt.bound < np.inf
    T = mdt.bound
    for i, Ai in enumerate([A1, A2]):
        E = scipy.linalg.expm(Ai * T)
        Pj = mdt.P[1 - i]
        assert np.linalg.eigvalsh(E.T @ Pj @ E - mdt.P[i]).max() < 0
    # with a common function, no dwell time is needed
    assert minimum_dwell_time([np.diag([-1.0, -2.0]), np.diag([-2.0, -1.0])]).bound == 0.0


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (([],), {}, "at least one matrix"),
        (([np.eye(2), np.eye(3)],), {}, r"A_list\[1\] has the wrong shape; expected \(2, 2\)"),
        (([np.ones((2, 3))],), {}, "wrong shape"),
        (([np.array([[np.nan, 0], [0, -1]])],), {}, "must be finite"),
        (([-np.eye(2)],), {"solver": "MOSEK"}, "solver must be one of"),
        (([-np.eye(2)],), {"margin": 0.0}, "margin must be finite and positive"),
        (([-np.eye(2)],), {"decay_rate": np.inf}, "decay_rate must be finite"),
    ],
)
def test_bad_arguments(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        common_lyapunov(*args, **kwargs)


# --- no false certificates ------------------------------------------------------------------


@pytest.mark.parametrize(
    "call",
    [
        lambda m: common_lyapunov([A1, A2], margin=m),
        lambda m: max_common_decay_rate([A1, A2], margin=m),
        lambda m: average_dwell_time([A1, A2], margin=m),
        lambda m: minimum_dwell_time([A1, A2], margin=m),
    ],
    ids=["common_lyapunov", "max_common_decay_rate", "average_dwell_time", "minimum_dwell_time"],
)
@pytest.mark.parametrize("margin", [-1.0, 0.0, np.nan, -np.inf])
def test_non_positive_margin_is_rejected_everywhere(call, margin):
    with pytest.raises(ValueError, match="margin must be finite and positive"):
        call(margin)


def test_negative_requested_rate_is_rejected_not_called_stable():
    unstable = np.diag([0.5, -1.0])
    with pytest.raises(ValueError, match="decay_rate must be >= 0"):
        common_lyapunov([unstable], decay_rate=-1.0)
    cert = common_lyapunov([unstable])
    assert not cert.verified and not cert.stable


def test_stable_means_verified_at_a_non_negative_rate():
    cert = common_lyapunov([np.diag([-1.0, -2.0])], decay_rate=0.0)
    assert cert.verified and cert.stable and max(cert.max_eig_lmi) < 0


@pytest.mark.parametrize("seed", range(6))
def test_verified_agrees_with_verify_certificate_on_the_returned_P(seed):
    """``verified`` is decided in the original coordinates, so the user's check agrees."""
    rng = np.random.default_rng(seed)
    S = np.diag(10.0 ** rng.uniform(-3, 3, size=3))  # badly scaled states
    base = -np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    mats = [S @ (base + 0.1 * rng.normal(size=(3, 3))) @ np.linalg.inv(S) for _ in range(3)]
    res = max_common_decay_rate(mats, tol=1e-4)
    for rate in (0.0, 0.5 * max(res.decay_rate, 0.0), res.decay_rate, res.upper_bound * 1.01):
        if not np.isfinite(rate) or rate < 0:
            continue
        cert = common_lyapunov(mats, decay_rate=rate)
        if cert.P is None:
            assert not cert.verified
            continue
        ok, min_eig, lmis = verify_certificate(mats, cert.P, rate, balancing=cert.balancing)
        assert cert.verified == (ok and cert.status == "optimal")
        assert cert.min_eig_P == min_eig and cert.max_eig_lmi == lmis
        # the balancing is an exact congruence: checking the balanced matrices by hand agrees
        D = np.diag(cert.balancing)
        balanced = [np.linalg.inv(D) @ A @ D for A in mats]
        assert verify_certificate(balanced, D @ cert.P @ D, rate)[0] == ok
    if res.verified:
        c = res.certificate
        assert verify_certificate(mats, c.P, res.decay_rate, balancing=c.balancing)[0]


def test_well_scaled_certificates_verify_in_the_original_coordinates():
    rng = np.random.default_rng(11)
    base = -np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    mats = [base + 0.1 * rng.normal(size=(3, 3)) for _ in range(3)]
    res = max_common_decay_rate(mats, tol=1e-4)
    assert res.verified
    assert verify_certificate(mats, res.certificate.P, res.decay_rate)[0]  # no balancing


def test_verify_certificate_rejects_bad_input():
    with pytest.raises(ValueError, match="P must be a finite"):
        verify_certificate([A1], np.eye(3), 0.0)
    with pytest.raises(ValueError, match="tol must be finite and positive"):
        verify_certificate([A1], np.eye(2), 0.0, tol=0.0)
    with pytest.raises(ValueError, match="powers of two"):
        verify_certificate([A1], np.eye(2), 0.0, balancing=[1.0, 3.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(decay_rate=0.0, tol=1e-300), "tol must be at least"),
        (dict(decay_rate=-2.0), "decay_rate must be >= 0"),
        (dict(decay_rate=float("nan")), "decay_rate must be a finite rate"),
        (dict(decay_rate=float("inf")), "decay_rate must be a finite rate"),
        (dict(decay_rate="1"), "decay_rate must be a finite rate"),
    ],
)
def test_verify_certificate_refuses_edge_arguments(kwargs, match):
    """At these arguments the check passed unstable systems (an eigenvalue exactly 0, or
    diag(1, -1) with a negative rate) or returned NaN."""
    with pytest.raises(ValueError, match=match):
        verify_certificate([np.diag([0.0, -1.0])], np.eye(2), **kwargs)


def test_a_zero_eigenvalue_is_never_verified():
    ok, _, lmi = verify_certificate([np.diag([0.0, -1.0])], np.eye(2), 0.0)
    assert not ok and max(lmi) == 0.0
    ok, _, _ = verify_certificate([np.diag([1.0, -1.0])], np.eye(2), 0.0)
    assert not ok


def test_matrices_beyond_double_precision_are_unverifiable_not_infeasible():
    # stable (P = I proves it exactly), but the modes' margin 1e-8 is below the check's
    # relative margin 1e-12 * ||A|| = 1e-4: no P can pass, whatever the solver does
    A = np.diag([-1e-8, -1e8])
    cert = common_lyapunov([A])
    assert cert.status == "unverifiable" and not cert.verified
    rng = np.random.default_rng(0)
    for _ in range(50):  # the impossibility the status claims, on random P > 0
        M = rng.normal(size=(2, 2))
        P = M @ M.T + np.diag(10.0 ** rng.uniform(-8, 8, 2))
        assert not verify_certificate([A], P, 0.0)[0]
    res = max_common_decay_rate([A])
    assert res.decay_rate == -np.inf and res.upper_bound == pytest.approx(1e-8)


def test_a_wide_but_checkable_spread_is_still_certified():
    res = max_common_decay_rate([np.diag([-1e-3, -1e5])])
    assert res.verified and res.decay_rate == pytest.approx(1e-3, rel=1e-4)
    # the search stops below the rate no P could be verified at, never above the spectral bound
    assert res.decay_rate <= res.upper_bound == pytest.approx(1e-3)
