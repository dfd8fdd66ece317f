"""Common quadratic Lyapunov functions by LMIs (Clarabel, directly or through cvxpy), verified.

Conventions (docs/model.md §10): a decay rate ``alpha`` means ``A^T P + P A <= -2*alpha*P``, so
``||x(t)|| <= k exp(-alpha t) ||x0||``. Dwell-time bounds from one function per mode are in
:mod:`omni_analysis.lmi.dwell`.

Solvers have no strict LMIs, so every inequality carries an explicit margin. The problem is
scaled first: a diagonal similarity balances the states (``m/s`` and ``rad/s`` rows of very
different size) and the matrices are divided by their largest norm, so badly scaled modes do
not fool the solver. A certificate is ``verified`` only when :func:`verify_certificate`
(``numpy.linalg.eigvalsh`` of the returned ``P`` and of every ``A_i^T P + P A_i + 2*alpha*P``,
under the exact power-of-two congruence returned with it) confirms the inequalities by a
relative margin; infeasible, inaccurate and failed solves are reported as such, never as
stable. Where the matrices' own stability margins lie below that relative margin (eigenvalues
spread over more orders of magnitude than double precision can check), no ``P`` could be
verified: the status says ``"unverifiable"`` instead of calling the problem infeasible.
A margin <= 0 and a negative requested decay rate are rejected: they prove nothing.
"""

from __future__ import annotations

import functools
import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .._repr import short_repr
from .certificate import (
    VERIFY_TOL,
    LyapunovCertificate,
    _check_margin,
    _matrices,
    _scaling,
    verify_certificate,
)
from .conic import OPTIMAL, OPTIMAL_INACCURATE, Affine, LMIProgram

if TYPE_CHECKING:
    import cvxpy as cp

__all__ = ["BACKENDS", "SOLVERS", "DecayRateResult", "common_lyapunov", "max_common_decay_rate"]

SOLVERS = ("CLARABEL", "SCS")
BACKENDS = ("direct", "cvxpy")
# SCS is a first-order method: ask for tight tolerances so that it can certify margins.
_SOLVER_OPTIONS: dict[str, dict[str, float]] = {
    "SCS": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000},
}


# cond(P) cap of the bisection's feasibility problems (scaled coordinates, P >= I)
CENTRAL_COND_CAP = 1e6
#: status of a rate no ``P`` can be verified at in double precision (:func:`verifiable_rate`)
UNVERIFIABLE = "unverifiable"


def verifiable_rate(mats: Sequence[np.ndarray], tol: float = VERIFY_TOL) -> float:
    """The rate below which a certificate could pass :func:`verify_certificate` at all.

    For an eigenvector ``v`` of ``A`` with eigenvalue ``lambda``,
    ``v* (A^T P + P A + 2 alpha P) v = 2 (Re lambda + alpha) v* P v >= 2 (Re lambda + alpha) ||P||``
    (with ``|v| = 1``), so the LMI's largest eigenvalue is at least ``2 (Re lambda + alpha) ||P||``
    whatever ``P`` is. The check asks for at most ``-tol ||P|| (||A|| + alpha)``: no ``P`` passes
    unless ``2 (a - alpha) > tol (||A|| + alpha)`` for every mode, ``a = -max Re lambda``. The
    bound is returned; a rate at or above it is unverifiable (not infeasible).
    """
    norm = float(np.linalg.norm(np.stack(list(mats)), 2, axis=(1, 2)).max())
    a = min(-float(np.linalg.eigvals(A).real.max()) for A in mats)
    return (2.0 * a - tol * norm) / (2.0 + tol)


def _solver(name: str) -> str:
    if not isinstance(name, str) or name.upper() not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}; got {name!r}")
    return name.upper()


def _backend(backend: str | None, solver: str) -> str:
    """``direct`` (Clarabel without a modelling layer) or ``cvxpy``; the default by solver."""
    if backend is None:
        return "direct" if solver == "CLARABEL" else "cvxpy"
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS} or None; got {backend!r}")
    if backend == "direct" and solver != "CLARABEL":
        raise ValueError(f"backend 'direct' runs Clarabel only; use backend='cvxpy' for {solver}")
    return backend


@dataclass
class _CompiledLMI:
    """``P >= I``, ``P <= t I``, ``A_i^T P + P A_i + 2 alpha P <= -margin I``, min ``t``.

    The matrices ``A_i`` and ``alpha`` are DPP parameters, so one compiled cvxpy problem
    serves every set of ``k`` matrices of size ``n``.
    """

    problem: cp.Problem
    P: cp.Variable
    alpha: cp.Parameter
    A: tuple[cp.Parameter, ...]
    loaded: object = None  # the _CommonLMI whose matrices the parameters hold


def _cvxpy() -> ModuleType:
    """cvxpy, imported on first use: only the ``backend="cvxpy"`` path and SCS need it."""
    import cvxpy

    return cvxpy


@functools.lru_cache(maxsize=16)
def _compiled(n: int, k: int, margin: float) -> _CompiledLMI:
    cp = _cvxpy()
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

    ``central=True`` (the bisection's form, direct backend) drops the objective and only caps
    ``cond(P)``: the interior-point method then ends near the centre of the feasible set, so
    the ``P`` found at a rate usually proves a clearly larger one (:meth:`jump`), while the
    ``P`` of least condition number sits on the boundary and proves no more than asked.

    The same problem is stated twice: for Clarabel directly (:mod:`.conic`; the Lyapunov
    operator of each matrix is formed once, and only ``2 alpha P`` changes between solves)
    and as one compiled cvxpy problem (any cvxpy solver; the reference path).
    """

    def __init__(
        self, mats: list[np.ndarray], margin: float, backend: str, *, central: bool = False
    ) -> None:
        self.central = central
        self.mats = mats
        self.D, self.s = _scaling(mats)
        self.Dinv = np.diag(1.0 / np.diag(self.D))
        self.balanced = [self.Dinv @ A @ self.D for A in mats]
        self.norm = float(np.linalg.norm(np.stack(mats + self.balanced), 2, axis=(1, 2)).max())
        self.margin = margin
        self.backend = backend
        # checked in the balanced coordinates (the eigenvalues are the same, the norms smaller)
        self.ceiling = verifiable_rate(self.balanced)
        n = mats[0].shape[0]
        if backend == "cvxpy":
            self.lmi = _compiled(n, len(mats), margin)
        else:
            # Lyapunov operators A^T X + X A of the scaled matrices, on the packed basis of P
            # P is the first unknown of every program _solve_direct builds, so these stacks
            # line up with its unknowns
            P = LMIProgram().symmetric(n)
            self._lyapunov = [(A.T / self.s) @ P + P @ (A / self.s) for A in self.balanced]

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
        feasible = status == OPTIMAL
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

    def _solve_direct(self, alpha_scaled: float) -> tuple[str, np.ndarray | None]:
        n = self.mats[0].shape[0]
        prog = LMIProgram()
        P = prog.symmetric(n)
        t = prog.scalar()
        eye = np.eye(n)
        prog.psd(P - eye)
        prog.psd(t.times_identity(n) - P)
        for lyap in self._lyapunov:
            prog.psd(-(lyap + P * (2.0 * alpha_scaled)) - self.margin * eye)
        if self.central:
            prog.nonneg(Affine.constant(CENTRAL_COND_CAP, (1, 1)) - t)
        else:
            prog.minimize(t)
        sol = prog.solve()
        return sol.status, None if sol.x is None else P.value(sol.x)

    def _solve_cvxpy(self, alpha_scaled: float, solver: str) -> tuple[str, np.ndarray | None]:
        self._load()
        self.lmi.alpha.value = alpha_scaled
        cp = _cvxpy()
        try:
            _solve(self.lmi.problem, solver)
            status = str(self.lmi.problem.status)
        except cp.error.SolverError as exc:
            return f"solver_error: {exc}", None
        value = self.lmi.P.value
        return status, None if value is None else np.array(value)

    def solve(self, alpha: float, solver: str) -> LyapunovCertificate:
        t0 = time.perf_counter()
        if alpha >= self.ceiling:
            return self._unsolved(UNVERIFIABLE, alpha, solver, 0.0)
        if self.backend == "direct":
            status, P_scaled = self._solve_direct(alpha / self.s)
        else:
            status, P_scaled = self._solve_cvxpy(alpha / self.s, solver)
        elapsed = time.perf_counter() - t0
        if P_scaled is None or status not in (OPTIMAL, OPTIMAL_INACCURATE):
            return self._unsolved(status, alpha, solver, elapsed)
        return self.certificate(0.5 * (P_scaled + P_scaled.T), alpha, status, solver, elapsed)

    def _unsolved(
        self, status: str, alpha: float, solver: str, elapsed: float
    ) -> LyapunovCertificate:
        balancing = np.diag(self.D).copy()
        return LyapunovCertificate(
            False, False, status, None, alpha, math.nan, (), math.nan, solver, elapsed, balancing
        )

    def rate_of(self, P: np.ndarray, solver: str) -> tuple[float, LyapunovCertificate | None]:
        """The largest rate a given ``P`` (original coordinates) proves, verified, if any."""
        start = self.certificate(self.D @ P @ self.D, 0.0, OPTIMAL, solver, 0.0)
        if not start.verified:
            return 0.0, None
        return self.jump(start)

    def jump(self, cert: LyapunovCertificate) -> tuple[float, LyapunovCertificate]:
        """The largest rate the certificate's ``P`` proves, backed off to a verified margin.

        For fixed ``P`` the best ``alpha`` of mode i is the smallest eigenvalue of the pencil
        ``(-(A_i^T P + P A_i), 2P)``; the minimum over the modes, less the verification margin,
        is checked like any other certificate.
        """
        assert cert.P is not None
        Pb = self.D @ cert.P @ self.D
        # pencil (-(A^T P + P A), 2 P) through P = L L^T: eigenvalues of -L^-1 (.) L^-T / 2
        Linv = np.linalg.inv(np.linalg.cholesky(Pb))
        PA = Pb @ np.stack(self.balanced)
        lyap = PA.transpose(0, 2, 1) + PA
        rates = np.linalg.eigvalsh(-0.5 * (Linv @ lyap @ Linv.T)).min(axis=1)
        # Back off by the solver's margin, and by enough for the eigenvalue check to clear its
        # relative margin in both the balanced and the original coordinates.
        eb, eo = np.linalg.eigvalsh(Pb), np.linalg.eigvalsh(cert.P)
        cond = max(eb[-1] / eb[0], eo[-1] / max(eo[0], 1e-300))
        best = float(rates.min())
        size = self.norm + abs(best)
        back_off = max(self.margin * self.s / eb[0], 4.0 * VERIFY_TOL * cond * size)
        alpha = best - back_off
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
    backend: str | None = None,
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
        The solver.
    backend : {"direct", "cvxpy"}, optional
        ``"direct"`` hands the program to Clarabel without a modelling layer (the default
        for Clarabel; 2-3x faster per solve); ``"cvxpy"`` states it in cvxpy (the default
        for SCS, and the reference path).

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
    solver = _solver(solver)
    lmi = _CommonLMI(mats, margin, _backend(backend, solver))
    return lmi.solve(float(decay_rate), solver)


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

    __repr__ = short_repr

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
    warm_start: np.ndarray | None = None,
    backend: str | None = None,
) -> DecayRateResult:
    """Largest common decay rate, by bisection on ``alpha`` with certified jumps.

    The upper end starts at ``min_i (-max Re eig A_i)``, which no common function can beat;
    the lower end at 0 (a common Lyapunov function at all). Each step solves the problem at a
    new ``alpha``; only verified certificates move the lower end, and a verified ``P`` moves
    it at once to the largest rate that ``P`` itself proves (checked again).

    ``warm_start`` (e.g. the certificate ``P`` of a neighbouring point of a map) is checked
    first: the largest rate it proves for these matrices, if any, is the first lower end, and
    the search then steps up from it by ``tol`` (doubling, never past the middle of the
    bracket). It changes where the search looks, never what counts as certified.

    Parameters
    ----------
    A_list : sequence of (n, n) arrays
        The subsystem matrices.
    tol : float
        Relative tolerance on the rate (stop when ``hi - lo <= tol * hi``).
    margin : float
        Strictness margin in the scaled problem.
    solver : {"CLARABEL", "SCS"}
        The solver.
    max_iter : int
        Solves at most.
    warm_start : (n, n) array, optional
        A candidate Lyapunov matrix in the coordinates of ``A_list``.
    backend : {"direct", "cvxpy"}, optional
        As in :func:`common_lyapunov`.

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
    backend = _backend(backend, solver)
    margin = _check_margin(margin)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be finite and positive; got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer; got {max_iter!r}")
    n_states = mats[0].shape[0]
    if warm_start is not None:
        warm_start = np.asarray(warm_start, dtype=float)
        if warm_start.shape != (n_states, n_states) or not np.all(np.isfinite(warm_start)):
            raise ValueError(
                f"warm_start must be a finite ({n_states}, {n_states}) matrix or None; "
                f"got shape {warm_start.shape}"
            )
    t0 = time.perf_counter()
    hi = min(-float(np.linalg.eigvals(A).real.max()) for A in mats)
    if hi <= 0:  # some mode is not Hurwitz: no decay rate, not even 0
        return DecayRateResult(-math.inf, hi, None, 0, time.perf_counter() - t0)
    lmi = _CommonLMI(mats, margin, backend, central=True)
    # a probe at or above lmi.ceiling is unverifiable (no solve) and lowers the bracket
    lo, best, n = _bracket(lmi, solver, hi, tol, max_iter, warm_start)
    if best is None:  # rate 0 infeasible, or unverifiable (then only the spectral bound is known)
        upper = hi if lmi.ceiling <= 0 else 0.0
        return DecayRateResult(-math.inf, upper, None, n, time.perf_counter() - t0)
    return DecayRateResult(lo, max(hi, lo), best, n, time.perf_counter() - t0)


def _bracket(
    lmi: _CommonLMI,
    solver: str,
    hi: float,
    tol: float,
    max_iter: int,
    warm_start: np.ndarray | None,
) -> tuple[float, LyapunovCertificate | None, int]:
    """The search of :func:`max_common_decay_rate`: ``(rate, certificate, solves)``."""
    lo, best, n = 0.0, None, 0
    if warm_start is not None:
        lo, best = lmi.rate_of(0.5 * (warm_start + warm_start.T), solver)
    guided = best is not None
    probe = min(lo * (1.0 + tol), 0.5 * (lo + hi)) if guided else 0.0
    step = tol * lo
    while n < max_iter and not (best is not None and hi - lo <= tol * hi):
        cert = lmi.solve(probe, solver)
        n += 1
        if cert.verified:
            # the P found at ``probe`` usually certifies a larger rate: jump to it (checked)
            lo, best = lmi.jump(cert)
        elif probe <= 0.0:
            return -math.inf, None, n  # not even a common Lyapunov function
        else:
            hi = probe
        mid = 0.5 * (lo + hi)
        if guided:
            step *= 2.0
            probe = min(lo + step, mid) if cert.verified else max(hi - step, mid)
        else:
            probe = mid
    return lo, best, n


def _solve(prob: cp.Problem, solver: str) -> None:
    """Solve; cvxpy's "may be inaccurate" warning is dropped, the status says it."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")
        prob.solve(solver=solver, **_SOLVER_OPTIONS.get(solver, {}))


def _solve_ok(prob: cp.Problem, solver: str) -> bool:
    try:
        _solve(prob, solver)
    except _cvxpy().error.SolverError:
        return False
    return prob.status == OPTIMAL
