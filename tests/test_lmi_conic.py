"""The direct Clarabel path of the LMIs against cvxpy and known answers."""

import numpy as np
import pytest

import omni_analysis as oa
from omni_analysis.lmi import common_lyapunov, conic, max_common_decay_rate, verify_certificate
from omni_analysis.lmi.conic import Affine, LMIProgram, pack, unpack
from omni_analysis.lmi.dwell import average_dwell_time
from omni_analysis.model.linearization import linearize_mode, nonrotating_lti


def test_packing_round_trip_and_inner_product():
    rng = np.random.default_rng(0)
    S = rng.normal(size=(5, 5))
    S += S.T
    T = rng.normal(size=(5, 5))
    T += T.T
    np.testing.assert_allclose(unpack(pack(S), 5), S, rtol=1e-15)  # sqrt(2) both ways
    # the packing is an isometry: <S, T> = trace(S T)
    np.testing.assert_allclose(pack(S) @ pack(T), np.trace(S @ T), rtol=1e-13)


def test_largest_eigenvalue_as_an_sdp():
    """min t s.t. t I - M >= 0 is lambda_max(M)."""
    rng = np.random.default_rng(1)
    M = rng.normal(size=(4, 4))
    M += M.T
    prog = LMIProgram()
    t = prog.scalar()
    prog.psd(t.times_identity(4) - M)
    prog.minimize(t)
    sol = prog.solve()
    assert sol.status == "optimal"
    np.testing.assert_allclose(sol.objective, np.linalg.eigvalsh(M).max(), rtol=1e-7)


def test_schur_complement_block_lmi_and_general_unknowns():
    """min t s.t. [[t, x^T], [x, I]] >= 0 with x = K b fixed by K = given: t = |K b|^2."""
    K0 = np.array([[1.0, 2.0], [-0.5, 0.3], [0.2, 0.1]])
    b = np.array([0.7, -1.1])
    prog = LMIProgram()
    K = prog.matrix(3, 2)
    t = prog.scalar()
    x = K @ b[:, None]  # (3, 1)
    prog.psd(Affine.block([[t, x.T], [x, Affine.constant(np.eye(3))]]))
    for r in range(3):  # pin K to K0 with two inequalities per entry
        for c in range(2):
            e = np.zeros((3, 1))
            e[r] = 1.0
            entry = (e.T @ K) @ np.eye(2)[:, [c]]
            prog.nonneg(entry - K0[r, c])
            prog.nonneg(-entry + K0[r, c])
    prog.minimize(t)
    sol = prog.solve()
    assert sol.status == "optimal"
    np.testing.assert_allclose(K.value(sol.x), K0, atol=1e-7)
    np.testing.assert_allclose(sol.objective, np.sum((K0 @ b) ** 2), rtol=1e-6)


def test_infeasible_program_is_reported_infeasible():
    prog = LMIProgram()
    P = prog.symmetric(2)
    prog.psd(P - np.eye(2))
    prog.psd(-P)  # P >= I and P <= 0
    assert prog.solve().status == "infeasible"


def test_iteration_budget_is_a_failure_not_a_solution(monkeypatch):
    monkeypatch.setattr(conic, "MAX_ITER", 1)
    A = np.array([[-1.0, 3.0], [0.0, -2.0]])
    cert = common_lyapunov([A])
    assert cert.status == "user_limit" and not cert.verified and cert.P is None


@pytest.mark.parametrize(
    ("expr", "match"),
    [
        (lambda p: p.psd(p.matrix(2, 3)), "square expression"),
        (lambda p: p.nonneg(p.symmetric(2)), "1 x 1 expression"),
        (lambda p: p.minimize(p.symmetric(2)), "1 x 1 expression"),
    ],
)
def test_program_shapes_are_checked(expr, match):
    with pytest.raises(ValueError, match=match):
        expr(LMIProgram())


@pytest.fixture(scope="module")
def robot_sets():
    p = oa.RobotParameters.paper()
    modes = oa.contact_modes(p)
    nonrot = [np.asarray(nonrotating_lti(p, m).A) for m in modes]
    rotating = [
        np.asarray(linearize_mode(p, m, velocity=(0.3 * np.cos(d), 0.3 * np.sin(d), 2.0)).A)
        for m in modes
        for d in (0.0, np.pi / 2)
    ]
    return nonrot, rotating


def test_backends_agree_on_the_robot(robot_sets):
    for mats in robot_sets:
        a = max_common_decay_rate(mats, tol=1e-6, backend="direct")
        b = max_common_decay_rate(mats, tol=1e-6, backend="cvxpy")
        assert a.verified and b.verified
        np.testing.assert_allclose(a.decay_rate, b.decay_rate, rtol=1e-5)
        # the central feasibility problems need fewer solves than min-cond bisection
        assert a.n_solves < b.n_solves
        ok, _, _ = verify_certificate(mats, a.certificate.P, a.decay_rate)
        assert ok


def test_warm_start_from_a_neighbour_gives_the_same_rate_with_fewer_solves(robot_sets):
    p = oa.RobotParameters.paper()
    modes = oa.contact_modes(p)
    near = [np.asarray(linearize_mode(p, m, velocity=(0.3, 0.0, 2.2)).A) for m in modes]
    here = [np.asarray(linearize_mode(p, m, velocity=(0.3, 0.0, 2.0)).A) for m in modes]
    cold = max_common_decay_rate(here, tol=1e-4)
    neighbour = max_common_decay_rate(near, tol=1e-4)
    warm = max_common_decay_rate(here, tol=1e-4, warm_start=neighbour.certificate.P)
    assert warm.verified
    np.testing.assert_allclose(warm.decay_rate, cold.decay_rate, rtol=2e-4)
    assert warm.n_solves < cold.n_solves
    # a useless warm start (not a Lyapunov matrix) changes nothing but the path
    bad = max_common_decay_rate(here, tol=1e-4, warm_start=-np.eye(3))
    np.testing.assert_allclose(bad.decay_rate, cold.decay_rate, rtol=2e-4)
    with pytest.raises(ValueError, match=r"warm_start must be a finite \(3, 3\) matrix"):
        max_common_decay_rate(here, warm_start=np.eye(2))


def test_backend_choice_is_checked():
    with pytest.raises(ValueError, match="backend must be one of"):
        common_lyapunov([-np.eye(2)], backend="mosek")
    with pytest.raises(ValueError, match="runs Clarabel only"):
        common_lyapunov([-np.eye(2)], solver="SCS", backend="direct")


A1 = np.array([[-0.1, 1.0], [-2.0, -0.1]])
A2 = np.array([[-0.1, 2.0], [-1.0, -0.1]])


def test_box_relaxation_is_never_better_than_pairwise_and_both_verify():
    pair = average_dwell_time([A1, A2], lambda0=[0.05, 0.097], relaxation="pairwise")
    box = average_dwell_time([A1, A2], lambda0=[0.05, 0.097], relaxation="box")
    assert pair.verified and box.verified
    # box implies pairwise; the true mu of the box's P_i is recomputed, so the two can agree
    assert box.bound >= pair.bound * (1 - 1e-3)
    assert box.n_solves == 2 and pair.n_solves > 2


def test_dwell_time_search_and_scs_through_cvxpy_agree():
    a = average_dwell_time([A1, A2], relaxation="box")
    b = average_dwell_time([A1, A2], relaxation="box", solver="SCS")
    assert a.verified and b.verified
    np.testing.assert_allclose(a.bound, b.bound, rtol=2e-2)
    with pytest.raises(ValueError, match="relaxation must be one of"):
        average_dwell_time([A1, A2], relaxation="diagonal")


def test_a_termination_during_a_solve_is_not_a_solver_error(monkeypatch):
    """Only the solver's own failures become a status; a signal's exception goes on up."""
    import clarabel

    from omni_analysis.lmi import conic

    class Terminated(BaseException):  # what the command line raises on SIGTERM
        pass

    class PanicException(BaseException):  # pyo3's Rust panic, as Clarabel raises it
        pass

    prog = conic.LMIProgram()
    P = prog.symmetric(2)
    prog.psd(P)
    for raised, escapes in (
        (Terminated(), True),
        (KeyboardInterrupt(), True),
        (PanicException("boom"), False),
        (ValueError("bad data"), False),
    ):

        def solver(*args, exc=raised):
            raise exc

        monkeypatch.setattr(clarabel, "DefaultSolver", solver)
        if escapes:
            with pytest.raises(type(raised)):
                prog.solve()
        else:
            assert prog.solve().status.startswith("solver_error")
