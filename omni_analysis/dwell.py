"""Dwell-time bounds from multiple quadratic Lyapunov functions (LMIs, verified).

When the modes share no quadratic Lyapunov function (:mod:`omni_analysis.lmi`), switching is
still stable if it is slow enough:

- :func:`average_dwell_time` (Hespanha–Morse): one ``P_i`` per mode with
  ``V_p_dot <= -2 lambda0 V_p`` and ``V_p <= mu V_q``; stable for ``tau_a > ln(mu)/(2 lambda0)``
  (docs/model.md §10);
- :func:`minimum_dwell_time` (Geromel–Colaneri): ``exp(A_i^T T) P_j exp(A_i T) - P_i < 0``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg

from .lmi import _check_margin, _matrices, _scaling, _solve_ok, _solver, common_lyapunov

__all__ = ["DwellTimeResult", "average_dwell_time", "minimum_dwell_time"]


@dataclass(frozen=True)
class DwellTimeResult:
    """A dwell-time bound from multiple Lyapunov functions.

    Attributes
    ----------
    kind : str
        ``"average"`` (Hespanha–Morse) or ``"minimum"`` (Geromel–Colaneri).
    bound : float
        The dwell time [s] above which switching among the modes is stable (``inf`` if none
        was certified).
    verified : bool
        The Lyapunov matrices were checked with ``eigvalsh``.
    P : tuple of ndarray
        One Lyapunov matrix per mode.
    mu, lambda0 : float
        For ``"average"``: ``V_p <= mu V_q`` and ``V_p_dot <= -2 lambda0 V_p``.
    convention : str
        How the bound reads.
    n_solves : int
        LMI solves used.
    """

    kind: str
    bound: float
    verified: bool
    P: tuple[np.ndarray, ...]
    mu: float
    lambda0: float
    convention: str
    n_solves: int


def average_dwell_time(
    A_list: Sequence[np.ndarray] | np.ndarray,
    *,
    lambda0: Sequence[float] | None = None,
    solver: str = "CLARABEL",
    margin: float = 1e-7,
) -> DwellTimeResult:
    """Average-dwell-time bound ``ln(mu)/(2 lambda0)`` from one Lyapunov matrix per mode.

    For each ``lambda0`` on a grid (default: 12 values up to 95 % of the slowest mode's
    rate), finds ``P_i`` with ``A_i^T P_i + P_i A_i <= -2 lambda0 P_i`` minimising ``mu`` with
    ``P_i <= mu P_j`` (a generalised-eigenvalue problem, solved as an LMI in ``mu``), and
    keeps the smallest bound.

    Parameters
    ----------
    A_list : sequence of (n, n) arrays
        The subsystem matrices.
    lambda0 : sequence of float, optional
        Candidate decay rates [1/s].
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.
    margin : float
        Strictness margin, > 0.

    Returns
    -------
    DwellTimeResult
        The smallest verified bound over the ``lambda0`` grid (``inf``, unverified, if none).
    """
    mats = _matrices(A_list)
    solver = _solver(solver)
    margin = _check_margin(margin)
    rates_given = None if lambda0 is None else np.asarray(lambda0, dtype=float).ravel()
    if rates_given is not None and (
        rates_given.size == 0 or not np.all(np.isfinite(rates_given)) or np.any(rates_given <= 0)
    ):
        raise ValueError(
            f"lambda0 must be a non-empty sequence of finite positive rates [1/s]; got {lambda0!r}"
        )
    rate = min(-float(np.linalg.eigvals(A).real.max()) for A in mats)
    conv = "tau_a > ln(mu) / (2 lambda0) with V_dot <= -2 lambda0 V and V_p <= mu V_q"
    if rate <= 0:
        return DwellTimeResult("average", math.inf, False, (), math.nan, math.nan, conv, 0)
    grid = np.linspace(0.08, 0.95, 12) * rate if rates_given is None else rates_given
    D, s = _scaling(mats)
    Dinv = np.linalg.inv(D)
    scaled = [Dinv @ A @ D / s for A in mats]
    n = mats[0].shape[0]
    eye = np.eye(n)
    Ps = [cp.Variable((n, n), symmetric=True) for _ in mats]
    lam = cp.Parameter(nonneg=True)
    # mu * P_j is bilinear: fix the scale with P_i >= I and bisect on mu (a parameter).
    mu_par = cp.Parameter(nonneg=True)
    cons = [P >> eye for P in Ps]
    cons += [
        A.T @ P + P @ A + 2 * lam * P << -margin * eye for A, P in zip(scaled, Ps, strict=True)
    ]
    cons += [Ps[i] << mu_par * Ps[j] for i in range(len(Ps)) for j in range(len(Ps)) if i != j]
    prob = cp.Problem(cp.Minimize(0), cons)
    best: DwellTimeResult | None = None
    n_solves = 0
    for l0 in grid:
        lam.value = float(l0) / s
        lo, hi = 1.0, 2.0
        found = None
        # grow hi until feasible (or give up), then bisect on mu
        for _ in range(40):
            mu_par.value = hi
            n_solves += 1
            if _solve_ok(prob, solver):
                found = [np.array(P.value) for P in Ps]
                break
            lo, hi = hi, hi * 2.0
        if found is None:
            continue
        for _ in range(30):
            if hi - lo <= 1e-4 * hi:
                break
            mid = 0.5 * (lo + hi)
            mu_par.value = mid
            n_solves += 1
            if _solve_ok(prob, solver):
                hi, found = mid, [np.array(P.value) for P in Ps]
            else:
                lo = mid
        Pu = tuple(Dinv.T @ (0.5 * (P + P.T)) @ Dinv for P in found)
        ok, mu_true = _verify_multiple(mats, Pu, float(l0))
        if not ok:
            continue
        bound = math.log(mu_true) / (2.0 * float(l0)) if mu_true > 1 else 0.0
        if best is None or bound < best.bound:
            best = DwellTimeResult("average", bound, True, Pu, mu_true, float(l0), conv, 0)
    if best is None:
        return DwellTimeResult("average", math.inf, False, (), math.nan, math.nan, conv, n_solves)
    return DwellTimeResult(
        best.kind, best.bound, True, best.P, best.mu, best.lambda0, conv, n_solves
    )


def _verify_multiple(
    mats: list[np.ndarray], Ps: tuple[np.ndarray, ...], lambda0: float
) -> tuple[bool, float]:
    """Check each ``P_i > 0``, ``A_i^T P_i + P_i A_i + 2 lambda0 P_i < 0``; return true ``mu``."""
    for A, P in zip(mats, Ps, strict=True):
        e = np.linalg.eigvalsh(P)
        if e.min() <= 0:
            return False, math.nan
        lm = np.linalg.eigvalsh(A.T @ P + P @ A + 2.0 * lambda0 * P).max()
        if lm >= -1e-9 * e.max():
            return False, math.nan
    mu = 1.0
    for i, Pi in enumerate(Ps):
        for j, Pj in enumerate(Ps):
            if i != j:
                # largest generalised eigenvalue of (P_i, P_j): smallest mu with P_i <= mu P_j
                mu = max(mu, float(scipy.linalg.eigh(Pi, Pj, eigvals_only=True).max()))
    return True, mu


def minimum_dwell_time(
    A_list: Sequence[np.ndarray] | np.ndarray,
    *,
    t_max: float | None = None,
    tol: float = 1e-3,
    solver: str = "CLARABEL",
    margin: float = 1e-7,
) -> DwellTimeResult:
    """Geromel–Colaneri minimum dwell time by bisection on ``T``.

    Stability holds for every switching with dwell times ``>= T`` if there are ``P_i > 0``
    with ``A_i^T P_i + P_i A_i < 0`` and ``exp(A_i^T T) P_j exp(A_i T) - P_i < 0`` for all
    ``i != j``.

    Parameters
    ----------
    A_list : sequence of (n, n) arrays
        The subsystem matrices (Hurwitz).
    t_max : float, optional
        Upper end of the search [s]; default ``20/`` the slowest mode's rate.
    tol : float
        Relative tolerance on ``T``.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.
    margin : float
        Strictness margin, > 0.

    Returns
    -------
    DwellTimeResult
        ``bound = 0`` when a common quadratic function exists, ``inf`` (unverified) when none
        was certified up to ``t_max``.
    """
    mats = _matrices(A_list)
    solver = _solver(solver)
    margin = _check_margin(margin)
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0):
        raise ValueError(f"t_max must be finite and positive [s]; got {t_max!r}")
    if not (math.isfinite(tol) and 0 < tol < 1):
        raise ValueError(f"tol must be in (0, 1); got {tol!r}")
    conv = "every switching with dwell time >= T is stable (Geromel-Colaneri)"
    rate = min(-float(np.linalg.eigvals(A).real.max()) for A in mats)
    if rate <= 0:
        return DwellTimeResult("minimum", math.inf, False, (), math.nan, math.nan, conv, 0)
    D, _ = _scaling(mats)
    Dinv = np.linalg.inv(D)
    scaled = [Dinv @ A @ D for A in mats]
    n = mats[0].shape[0]
    eye = np.eye(n)
    hi = 20.0 / rate if t_max is None else float(t_max)
    n_solves = 0

    def attempt(T: float) -> tuple[np.ndarray, ...] | None:
        nonlocal n_solves
        Ps = [cp.Variable((n, n), symmetric=True) for _ in mats]
        norm = max(np.linalg.norm(A, 2) for A in scaled)
        cons = [P >> eye for P in Ps]
        cons += [A.T @ P + P @ A << -margin * norm * eye for A, P in zip(scaled, Ps, strict=True)]
        for i, A in enumerate(scaled):
            E = scipy.linalg.expm(A * T)
            for j, Pj in enumerate(Ps):
                if i != j:
                    cons.append(E.T @ Pj @ E - Ps[i] << -margin * eye)
        prob = cp.Problem(cp.Minimize(0), cons)
        n_solves += 1
        if not _solve_ok(prob, solver):
            return None
        vals = [np.array(P.value) for P in Ps]
        return tuple(Dinv.T @ (0.5 * (V + V.T)) @ Dinv for V in vals)

    # A common quadratic Lyapunov function allows arbitrary switching: no dwell time needed
    # (the Geromel-Colaneri conditions are never met at T = 0 with two or more modes).
    common = common_lyapunov(mats, margin=margin, solver=solver)
    n_solves += 1
    if common.verified:
        assert common.P is not None
        return DwellTimeResult(
            "minimum", 0.0, True, (common.P,) * len(mats), math.nan, math.nan, conv, n_solves
        )
    found = attempt(hi)
    if found is None or not _verify_dwell(mats, found, hi):
        return DwellTimeResult("minimum", math.inf, False, (), math.nan, math.nan, conv, n_solves)
    lo = 0.0
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        f = attempt(mid)
        if f is not None and _verify_dwell(mats, f, mid):
            hi, found = mid, f
        else:
            lo = mid
    return DwellTimeResult("minimum", hi, True, found, math.nan, math.nan, conv, n_solves)


def _verify_dwell(mats: list[np.ndarray], Ps: tuple[np.ndarray, ...], T: float) -> bool:
    for i, (A, P) in enumerate(zip(mats, Ps, strict=True)):
        e = np.linalg.eigvalsh(P)
        if e.min() <= 0 or np.linalg.eigvalsh(A.T @ P + P @ A).max() >= 0:
            return False
        E = scipy.linalg.expm(A * T)
        for j, Pj in enumerate(Ps):
            if i != j and np.linalg.eigvalsh(E.T @ Pj @ E - P).max() >= 0:
                return False
    return True
