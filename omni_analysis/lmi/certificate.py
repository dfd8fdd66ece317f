"""Lyapunov certificates and their independent check (``eigvalsh``, original coordinates).

Conventions (docs/model.md §10): a decay rate ``alpha`` means ``A^T P + P A <= -2*alpha*P``, so
``||x(t)|| <= k exp(-alpha t) ||x0||``. A certificate is ``verified`` only when
:func:`verify_certificate` (``numpy.linalg.eigvalsh`` of ``P`` and of every
``A_i^T P + P A_i + 2*alpha*P``, under an exact power-of-two congruence) confirms the
inequalities by a relative margin; the solver's word alone proves nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .._repr import short_repr

__all__ = ["VERIFY_TOL", "LyapunovCertificate", "verify_certificate"]

# Relative margin of the independent eigenvalue check (``verify_certificate``): about 4500 eps,
# far above the round-off of forming and diagonalising an LMI of the sizes used here.
VERIFY_TOL = 1e-12
#: Smallest accepted ``tol`` per state: about 20 ``eps``, the round-off of ``eigvalsh`` of a
#: sum of products of unit-norm matrices, so that round-off alone never passes a check.
TOL_FLOOR_PER_STATE = 5e-15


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
        cvxpy's status (``"optimal"``, ``"infeasible"``, ``"optimal_inaccurate"``, ...),
        ``"solver_error: ..."``, or ``"unverifiable"`` when no ``P`` could pass the relative
        check (a mode's stability margin is below it; nothing was solved).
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

    __repr__ = short_repr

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
        """JSON-ready fields (without ``P``).

        Returns
        -------
        dict
            Status, verification, decay rate, margins and condition number.
        """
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
            "verification_relative_margin": VERIFY_TOL,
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

    Examples
    --------
    >>> A = [np.array([[-1.0, 0.0], [0.0, -2.0]])]
    >>> ok, margin, _ = verify_certificate(A, np.eye(2), 0.5)
    >>> ok
    True
    """
    if not (isinstance(decay_rate, int | float | np.number) and math.isfinite(decay_rate)):
        raise ValueError(f"decay_rate must be a finite rate [1/s]; got {decay_rate!r}")
    if decay_rate < 0:
        raise ValueError(
            f"decay_rate must be >= 0 [1/s]; got {decay_rate!r} (a negative rate proves no "
            "stability)"
        )
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be finite and positive; got {tol!r}")
    mats = _matrices(A_list)
    n = mats[0].shape[0]
    floor = TOL_FLOOR_PER_STATE * n
    if tol < floor:
        raise ValueError(
            f"tol must be at least {floor:.1e} for {n} states: a smaller margin is below the "
            f"round-off of eigvalsh and could pass a matrix that is not a certificate; got {tol!r}"
        )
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
    stack = np.stack(mats)
    PA = Ps @ stack
    lmis = tuple(
        float(v)
        for v in np.linalg.eigvalsh(PA.transpose(0, 2, 1) + PA + 2.0 * decay_rate * Ps).max(axis=1)
    )
    normA = float(np.linalg.norm(stack, 2, axis=(1, 2)).max()) + abs(decay_rate)
    ok = bool(eP.min() > tol * normP and all(v < -tol * normP * normA for v in lmis))
    return ok, float(eP.min()), lmis
