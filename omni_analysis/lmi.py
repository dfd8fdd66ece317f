"""Common quadratic Lyapunov functions by LMIs (cvxpy, Clarabel), verified.

Conventions (docs/model.md §10): a decay rate ``alpha`` means ``A^T P + P A <= -2*alpha*P``, so
``||x(t)|| <= k exp(-alpha t) ||x0||``. Dwell-time bounds from one function per mode are in
:mod:`omni_analysis.dwell`.

cvxpy has no strict LMIs, so every inequality carries an explicit margin. The problem is
scaled first: a diagonal similarity balances the states (``m/s`` and ``rad/s`` rows of very
different size) and the matrices are divided by their largest norm, so badly scaled modes do
not fool the solver. A certificate is ``verified`` only when :func:`verify_certificate`
(``numpy.linalg.eigvalsh`` of the returned ``P`` and of every ``A_i^T P + P A_i + 2*alpha*P``,
under the exact power-of-two congruence returned with it) confirms the inequalities by a
relative margin; infeasible, inaccurate and failed solves are reported as such, never as
stable. A margin <= 0 and a negative requested decay rate are rejected: they prove nothing.
"""

from __future__ import annotations

import functools
import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg

__all__ = [
    "DecayRateResult",
    "LyapunovCertificate",
    "common_lyapunov",
    "max_common_decay_rate",
    "verify_certificate",
]

SOLVERS = ("CLARABEL", "SCS")
# SCS is a first-order method: ask for tight tolerances so that it can certify margins.
_SOLVER_OPTIONS: dict[str, dict[str, float]] = {
    "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000},
}
# Relative margin of the independent eigenvalue check (``verify_certificate``): about 4500 eps,
# far above the round-off of forming and diagonalising an LMI of the sizes used here.
VERIFY_TOL = 1e-12


def _check_margin(margin: float) -> float:
    """The solver's strictness margin: finite and positive (a margin <= 0 proves nothing)."""
    if isinstance(margin, bool) or not isinstance(margin, (int, float, np.integer, np.floating)):
        raise ValueError(f"margin must be a positive number; got {margin!r}")
    if not (math.isfinite(margin) and margin > 0):
        raise ValueError(f"margin must be finite and positive; got {margin!r}")
    return float(margin)


def _matrices(A_list: Sequence[np.ndarray] | np.ndarray) -> list[np.ndarray]:
    try:
        mats = [np.asarray(A, dtype=float) for A in A_list]
    except (TypeError, ValueError) as exc:
        raise ValueError("A_list must be a sequence of square matrices") from exc
    if not mats:
        raise ValueError("A_list must hold at least one matrix")
    n = mats[0].shape[0] if mats[0].ndim == 2 else -1
    for k, A in enumerate(mats):
        if A.ndim != 2 or A.shape != (n, n):
            raise ValueError(
                f"A_list[{k}] has the wrong shape; expected ({n}, {n}) instead of {A.shape}"
            )
        if not np.all(np.isfinite(A)):
            raise ValueError(f"A_list[{k}] must be finite")
    return mats


def _solver(name: str) -> str:
    if not isinstance(name, str) or name.upper() not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}; got {name!r}")
    return name.upper()


def _scaling(mats: list[np.ndarray]) -> tuple[np.ndarray, float]:
    """Diagonal similarity ``D`` balancing the matrices, and the norm scale ``s``."""
    n = mats[0].shape[0]
    total = sum(np.abs(A) for A in mats) + 1e-300 * np.eye(n)
    _, (scale_vec, _) = scipy.linalg.matrix_balance(total, permute=False, separate=True)
    D = np.diag(scale_vec)
    Dinv = np.diag(1.0 / scale_vec)
    s = max(np.linalg.norm(Dinv @ A @ D, 2) for A in mats)
    return D, float(s) if s > 0 else 1.0


@dataclass(frozen=True)
class LyapunovCertificate:
    """The outcome of a common-quadratic-Lyapunov LMI, checked independently.

    Attributes
    ----------
    feasible : bool
        The solver reported an optimal (not inaccurate) solution.
    verified : bool
        The solver reported ``"optimal"`` and
        ``verify_certificate(A_list, P, decay_rate, balancing=balancing)`` (``eigvalsh``,
        relative margin ``VERIFY_TOL``) confirms ``P > 0`` and every
        ``A_i^T P + P A_i + 2*alpha*P < 0`` for the returned ``P``. Only a verified
        certificate proves anything, and only of the matrices given.
    status : str
        cvxpy's status (``"optimal"``, ``"infeasible"``, ``"optimal_inaccurate"``, ...) or
        ``"solver_error: ..."``.
    P : ndarray or None
        The Lyapunov matrix (unscaled), or None without a solution.
    decay_rate : float
        The ``alpha`` asked for [1/s], >= 0.
    min_eig_P : float
        Smallest eigenvalue of ``P`` (``nan`` without a solution), in the coordinates of
        ``balancing`` (the original ones where it is all ones).
    max_eig_lmi : tuple of float
        Largest eigenvalue of each ``A_i^T P + P A_i + 2*alpha*P`` (must be < 0), likewise.
    condition_number : float
        ``cond(P)``, likewise.
    solver : str
        Solver used.
    solve_time : float
        Wall time of the solve [s].
    balancing : ndarray
        The diagonal ``d`` (powers of two) of the similarity the solver worked in:
        ``D^-1 A_i D`` and ``D P D`` with ``D = diag(d)``, an exact congruence.
    """

    feasible: bool
    verified: bool
    status: str
    P: np.ndarray | None
    decay_rate: float
    min_eig_P: float
    max_eig_lmi: tuple[float, ...]
    condition_number: float
    solver: str
    solve_time: float
    balancing: np.ndarray

    @property
    def stable(self) -> bool:
        """Verified with ``decay_rate >= 0`` (at rate 0 every LMI is strictly negative).

        It proves exponential stability of every ``x' = A_i x`` and of arbitrary switching
        among them, for the matrices given (for linearisations: of those linear models).
        """
        return self.verified and self.decay_rate >= 0.0

    def summary(self) -> dict[str, object]:
        """JSON-ready fields (without ``P``)."""
        return {
            "feasible": self.feasible,
            "verified": self.verified,
            "status": self.status,
            "decay_rate": self.decay_rate,
            "min_eig_P": self.min_eig_P,
            "max_eig_lmi": list(self.max_eig_lmi),
            "condition_number": self.condition_number,
            "solver": self.solver,
            "solve_time": self.solve_time,
            "balancing": self.balancing.tolist(),
        }


def verify_certificate(
    A_list: Sequence[np.ndarray],
    P: np.ndarray,
    decay_rate: float,
    tol: float = VERIFY_TOL,
    *,
    balancing: Sequence[float] | np.ndarray | None = None,
) -> tuple[bool, float, tuple[float, ...]]:
    """Independent check with ``eigvalsh``: ``P > 0`` and every ``A_i^T P + P A_i + 2 alpha P < 0``.

    Eigenvalues must clear zero by ``tol`` relative to ``||P||`` (and ``||P|| (||A|| + |alpha|)``
    for the LMIs): well above the round-off of forming and diagonalising the matrices (a few
    ``n * eps`` of those norms), so that round-off cannot pass a marginal certificate. This is
    the definition of ``verified`` in :class:`LyapunovCertificate`.

    Without ``balancing`` the check runs in the coordinates of ``A_list``. With it (a diagonal
    ``d`` of powers of two, as returned in ``LyapunovCertificate.balancing``) it checks
    ``D^-1 A_i D`` and ``D P D``, ``D = diag(d)``: those products are exact in floating point,
    so this is the same inequality, congruent bit for bit, only better conditioned when the
    states have very different units. For well-scaled problems (the robot's) ``d`` is all ones.

    Parameters
    ----------
    A_list : sequence of ndarray
        The matrices.
    P : ndarray
        Candidate Lyapunov matrix, in the coordinates of ``A_list``.
    decay_rate : float
        ``alpha`` [1/s].
    tol : float
        Relative margin, > 0.
    balancing : array_like of powers of two, optional
        Exact diagonal congruence to check in.

    Returns
    -------
    ok : bool
        Every inequality holds by the margin.
    min_eig_P : float
        Smallest eigenvalue of ``(P + P^T)/2`` (of ``D P D`` with a balancing).
    max_eig_lmi : tuple of float
        Largest eigenvalue of each ``A_i^T P + P A_i + 2 alpha P`` (balanced likewise).
    """
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be finite and positive; got {tol!r}")
    mats = _matrices(A_list)
    n = mats[0].shape[0]
    Ps = np.asarray(P, dtype=float)
    if Ps.shape != (n, n) or not np.all(np.isfinite(Ps)):
        raise ValueError(f"P must be a finite ({n}, {n}) matrix; got shape {Ps.shape}")
    Ps = 0.5 * (Ps + Ps.T)
    if balancing is not None:
        d = np.asarray(balancing, dtype=float)
        exponents = np.log2(d) if d.shape == (n,) and np.all(d > 0) else None
        if exponents is None or not np.all(exponents == np.round(exponents)):
            raise ValueError(
                f"balancing must be ({n},) positive powers of two (an exact congruence); got {d!r}"
            )
        mats = [A * (d[None, :] / d[:, None]) for A in mats]
        Ps = Ps * np.outer(d, d)
    eP = np.linalg.eigvalsh(Ps)
    normP = max(float(np.max(np.abs(eP))), 1e-300)
    lmis = tuple(
        float(np.linalg.eigvalsh(A.T @ Ps + Ps @ A + 2.0 * decay_rate * Ps).max()) for A in mats
    )
    normA = max(np.linalg.norm(A, 2) for A in mats) + abs(decay_rate)
    ok = bool(eP.min() > tol * normP and all(v < -tol * normP * normA for v in lmis))
    return ok, float(eP.min()), lmis


@dataclass
class _CompiledLMI:
    """``P >= I``, ``P <= t I``, ``A_i^T P + P A_i + 2 alpha P <= -margin I``, min ``t``.

    The matrices ``A_i`` and ``alpha`` are DPP parameters, so one compiled problem serves
    every set of ``k`` matrices of size ``n`` (an envelope map re-solves it at each point).
    """

    problem: cp.Problem
    P: cp.Variable
    alpha: cp.Parameter
    A: tuple[cp.Parameter, ...]
    loaded: object = None  # the _CommonLMI whose matrices the parameters hold


@functools.lru_cache(maxsize=16)
def _compiled(n: int, k: int, margin: float) -> _CompiledLMI:
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    alpha = cp.Parameter()
    A = tuple(cp.Parameter((n, n)) for _ in range(k))
    eye = np.eye(n)
    cons = [P >> eye, P << t * eye]
    cons += [Ai.T @ P + P @ Ai + 2.0 * alpha * P << -margin * eye for Ai in A]
    return _CompiledLMI(cp.Problem(cp.Minimize(t), cons), P, alpha, A)


class _CommonLMI:
    """The scaled common-Lyapunov problem of one set of matrices; ``alpha`` varies.

    ``D`` (powers of two, from LAPACK's balancing) makes ``D^-1 A D`` and ``D^T P D`` exact
    in floating point, so checking the inequalities in these balanced coordinates is an exact
    congruence of checking them for the original matrices — and far better conditioned.
    """

    def __init__(self, mats: list[np.ndarray], margin: float) -> None:
        self.mats = mats
        self.D, self.s = _scaling(mats)
        self.Dinv = np.diag(1.0 / np.diag(self.D))
        self.balanced = [self.Dinv @ A @ self.D for A in mats]
        self.lmi = _compiled(mats[0].shape[0], len(mats), margin)
        self.margin = margin

    def _load(self) -> None:
        """Put this set's scaled matrices into the shared compiled problem (once)."""
        if self.lmi.loaded is self:
            return
        for par, A in zip(self.lmi.A, self.balanced, strict=True):
            par.value = A / self.s
        self.lmi.loaded = self

    def certificate(
        self, Pb: np.ndarray, alpha: float, status: str, solver: str, elapsed: float
    ) -> LyapunovCertificate:
        """The certificate of the balanced solution ``Pb``, checked in original coordinates."""
        feasible = status == cp.OPTIMAL
        P = self.Dinv @ Pb @ self.Dinv  # exact: powers of two
        balancing = np.diag(self.D).copy()
        ok, min_eig, lmis = verify_certificate(self.mats, P, alpha, balancing=balancing)
        eP = np.linalg.eigvalsh(Pb)
        return LyapunovCertificate(
            feasible,
            feasible and ok,
            status,
            P,
            alpha,
            min_eig,
            lmis,
            float(eP.max() / eP.min()) if eP.min() > 0 else math.inf,
            solver,
            elapsed,
            balancing,
        )

    def solve(self, alpha: float, solver: str) -> LyapunovCertificate:
        self._load()
        self.lmi.alpha.value = alpha / self.s
        t0 = time.perf_counter()
        try:
            _solve(self.lmi.problem, solver)
            status = str(self.lmi.problem.status)
        except cp.error.SolverError as exc:
            status = f"solver_error: {exc}"
        elapsed = time.perf_counter() - t0
        P_scaled = self.lmi.P.value
        if P_scaled is None or status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return LyapunovCertificate(
                False,
                False,
                status,
                None,
                alpha,
                math.nan,
                (),
                math.nan,
                solver,
                elapsed,
                np.diag(self.D).copy(),
            )
        return self.certificate(0.5 * (P_scaled + P_scaled.T), alpha, status, solver, elapsed)

    def jump(self, cert: LyapunovCertificate) -> tuple[float, LyapunovCertificate]:
        """The largest rate the certificate's ``P`` proves, backed off to a verified margin.

        For fixed ``P`` the best ``alpha`` of mode i is the smallest eigenvalue of the pencil
        ``(-(A_i^T P + P A_i), 2P)``; the minimum over the modes, less the verification margin,
        is checked like any other certificate.
        """
        assert cert.P is not None
        Pb = self.D @ cert.P @ self.D
        rates = [
            float(scipy.linalg.eigh(-(A.T @ Pb + Pb @ A), 2.0 * Pb, eigvals_only=True).min())
            for A in self.balanced
        ]
        back_off = self.margin * self.s / np.linalg.eigvalsh(Pb).min()
        alpha = min(rates) - back_off
        if alpha <= cert.decay_rate:
            return cert.decay_rate, cert
        jumped = self.certificate(Pb, alpha, cert.status, cert.solver, cert.solve_time)
        if not jumped.verified:
            return cert.decay_rate, cert
        return alpha, jumped


def common_lyapunov(
    A_list: Sequence[np.ndarray] | np.ndarray,
    *,
    decay_rate: float = 0.0,
    margin: float = 1e-6,
    solver: str = "CLARABEL",
) -> LyapunovCertificate:
    """Find ``P > 0`` with ``A_i^T P + P A_i + 2*alpha*P < 0`` for every ``A_i``.

    Parameters
    ----------
    A_list : sequence of (n, n) arrays
        The subsystem matrices (e.g. the eight contact modes).
    decay_rate : float
        Required common decay rate ``alpha`` >= 0 [1/s] (``docs/model.md`` §10 convention).
    margin : float
        Strictness margin in the scaled problem (``P >= I``, LMIs ``<= -margin*I``), > 0.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.

    Returns
    -------
    LyapunovCertificate
            ``verified`` only after an independent eigenvalue check in the original coordinates.

    Examples
    --------
    >>> cert = common_lyapunov([np.diag([-1.0, -2.0]), np.diag([-3.0, -1.0])])
    >>> cert.verified
    True
    """
    mats = _matrices(A_list)
    if not (np.isfinite(decay_rate)):
        raise ValueError(f"decay_rate must be finite [1/s]; got {decay_rate!r}")
    if decay_rate < 0:
        raise ValueError(
            f"decay_rate must be >= 0 [1/s]; got {decay_rate!r} (a negative rate would bound "
            "growth, not prove stability)"
        )
    margin = _check_margin(margin)
    return _CommonLMI(mats, margin).solve(float(decay_rate), _solver(solver))


@dataclass(frozen=True)
class DecayRateResult:
    """The largest common decay rate found by bisection.

    Attributes
    ----------
    decay_rate : float
        Largest ``alpha`` [1/s] with a verified certificate (``-inf`` if none, not even 0).
    upper_bound : float
        Smallest ``alpha`` found infeasible (or the spectral bound ``min_i -max Re eig A_i``).
    certificate : LyapunovCertificate or None
        The verified certificate at ``decay_rate``.
    n_solves : int
        Number of LMI solves.
    solve_time : float
        Total wall time [s].
    """

    decay_rate: float
    upper_bound: float
    certificate: LyapunovCertificate | None
    n_solves: int
    solve_time: float

    @property
    def verified(self) -> bool:
        """A common quadratic Lyapunov function with this decay rate was verified."""
        return self.certificate is not None and self.certificate.verified


def max_common_decay_rate(
    A_list: Sequence[np.ndarray] | np.ndarray,
    *,
    tol: float = 1e-6,
    margin: float = 1e-7,
    solver: str = "CLARABEL",
    max_iter: int = 100,
) -> DecayRateResult:
    """Largest common decay rate, by bisection on one compiled problem (DPP parameter).

    The upper end starts at ``min_i (-max Re eig A_i)``, which no common function can beat;
    the lower end at 0 (a common Lyapunov function at all). Each step re-solves the compiled
    problem with a new ``alpha``; only verified certificates move the lower end.

    Parameters
    ----------
    A_list : sequence of (n, n) arrays
        The subsystem matrices.
    tol : float
        Relative tolerance on the rate (stop when ``hi - lo <= tol * hi``).
    margin : float
        Strictness margin in the scaled problem.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.
    max_iter : int
        Bisection steps at most.

    Returns
    -------
    DecayRateResult
        The largest verified rate (``-inf`` when not even rate 0 is certified), the bracket's
        upper end and the certificate.

    Examples
    --------
    >>> res = max_common_decay_rate([np.diag([-1.0, -2.0])])
    >>> bool(abs(res.decay_rate - 1.0) < 1e-5)
    True
    """
    mats = _matrices(A_list)
    solver = _solver(solver)
    margin = _check_margin(margin)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be finite and positive; got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer; got {max_iter!r}")
    t0 = time.perf_counter()
    hi = min(-float(np.linalg.eigvals(A).real.max()) for A in mats)
    lmi = _CommonLMI(mats, margin)
    n = 0
    if hi <= 0:  # some mode is not Hurwitz: no decay rate, not even 0
        return DecayRateResult(-math.inf, hi, None, 0, time.perf_counter() - t0)
    cert = lmi.solve(0.0, solver)
    n += 1
    if not cert.verified:
        return DecayRateResult(-math.inf, 0.0, None, n, time.perf_counter() - t0)
    lo, best = lmi.jump(cert)
    while hi - lo > tol * hi and n < max_iter:
        mid = 0.5 * (lo + hi)
        cert = lmi.solve(mid, solver)
        n += 1
        if cert.verified:
            # the P found at ``mid`` usually certifies a larger rate: jump to it (checked)
            lo, best = lmi.jump(cert)
        else:
            hi = mid
    return DecayRateResult(lo, max(hi, lo), best, n, time.perf_counter() - t0)


def _solve(prob: cp.Problem, solver: str) -> None:
    """Solve; cvxpy's "may be inaccurate" warning is dropped, the status says it."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")
        prob.solve(solver=solver, **_SOLVER_OPTIONS.get(solver, {}))


def _solve_ok(prob: cp.Problem, solver: str) -> bool:
    try:
        _solve(prob, solver)
    except cp.error.SolverError:
        return False
    return prob.status == cp.OPTIMAL
