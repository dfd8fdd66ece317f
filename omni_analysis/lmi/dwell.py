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

import numpy as np
import scipy.linalg

from .._repr import short_repr
from .certificate import _check_margin, _matrices, _scaling
from .common import _cvxpy, _solve_ok, _solver, common_lyapunov
from .conic import Affine, LMIProgram

__all__ = ["RELAXATIONS", "DwellTimeResult", "average_dwell_time", "minimum_dwell_time"]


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

    __repr__ = short_repr

    kind: str
    bound: float
    verified: bool
    P: tuple[np.ndarray, ...]
    mu: float
    lambda0: float
    convention: str
    n_solves: int


RELAXATIONS = ("pairwise", "box")


def average_dwell_time(
    A_list: Sequence[np.ndarray] | np.ndarray,
    *,
    lambda0: Sequence[float] | None = None,
    relaxation: str = "pairwise",
    solver: str = "CLARABEL",
    margin: float = 1e-7,
) -> DwellTimeResult:
    """Average-dwell-time bound ``ln(mu)/(2 lambda0)`` from one Lyapunov matrix per mode.

    For a rate ``lambda0`` it finds ``P_i`` with ``A_i^T P_i + P_i A_i <= -2 lambda0 P_i`` and
    the smallest ``mu`` it can certify:

    - ``relaxation="pairwise"``: ``P_i <= mu P_j`` for every ordered pair (Hespanha–Morse as
      stated; ``M (M - 1)`` LMIs, bilinear in ``mu``, so ``mu`` is bisected, each bracket
      starting from the previous rate's ``mu``);
    - ``relaxation="box"``: ``I <= P_i <= mu I`` (``M`` LMIs, linear in ``mu``: one solve per
      rate). It implies ``P_i <= mu P_j``, so it is more conservative, and far cheaper for
      many modes.

    Either way the reported ``mu`` is recomputed from the ``P_i`` found (largest generalised
    eigenvalue of every pair), never taken from the solver. Without ``lambda0`` the rate is
    searched: four rates spread up to 95 % of the slowest mode's decay rate, then a
    golden-section search of ``ln(mu)/(2 lambda0)`` around the best of them (8 more rates).
    With ``lambda0`` given, each value is tried and the smallest bound kept.

    Parameters
    ----------
    A_list : sequence of (n, n) arrays
        The subsystem matrices.
    lambda0 : sequence of float, optional
        Candidate decay rates [1/s].
    relaxation : {"pairwise", "box"}
        How ``V_p <= mu V_q`` is imposed.
    solver : {"CLARABEL", "SCS"}
        ``"CLARABEL"`` runs the direct Clarabel programs; ``"SCS"`` the same through cvxpy.
    margin : float
        Strictness margin, > 0.

    Returns
    -------
    DwellTimeResult
        The smallest verified bound over the rates tried (``inf``, unverified, if none).
    """
    mats = _matrices(A_list)
    solver = _solver(solver)
    margin = _check_margin(margin)
    if relaxation not in RELAXATIONS:
        raise ValueError(f"relaxation must be one of {RELAXATIONS}; got {relaxation!r}")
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
    search = _ADTSearch(mats, relaxation, solver, margin)
    if rates_given is not None:
        for l0 in rates_given:
            search.evaluate(float(l0))
    else:
        search.golden(rate)
    best = search.best
    if best is None:
        return DwellTimeResult(
            "average", math.inf, False, (), math.nan, math.nan, conv, search.n_solves
        )
    bound, l0, Pu, mu = best
    return DwellTimeResult("average", bound, True, Pu, mu, l0, conv, search.n_solves)


class _ADTSearch:
    """Rates ``lambda0`` tried so far, the best verified bound, and the solves used."""

    def __init__(self, mats: list[np.ndarray], relaxation: str, solver: str, margin: float):
        self.mats = mats
        self.relaxation = relaxation
        self.solver = solver
        self.margin = margin
        D, s = _scaling(mats)
        self.Dinv = np.linalg.inv(D)
        self.s = s
        self.scaled = [self.Dinv @ A @ D / s for A in mats]
        self.n_solves = 0
        self.best: tuple[float, float, tuple[np.ndarray, ...], float] | None = None
        self.mu_hint = 2.0
        self.tried: dict[float, float] = {}

    def evaluate(self, l0: float) -> float:
        """The verified bound at rate ``l0`` (``inf`` if none); updates :attr:`best`."""
        if l0 in self.tried:
            return self.tried[l0]
        found = self._box(l0) if self.relaxation == "box" else self._pairwise(l0)
        bound = math.inf
        if found is not None:
            Pu = tuple(self.Dinv.T @ (0.5 * (P + P.T)) @ self.Dinv for P in found)
            ok, mu_true = _verify_multiple(self.mats, Pu, l0)
            if ok:
                bound = math.log(mu_true) / (2.0 * l0) if mu_true > 1 else 0.0
                if self.best is None or bound < self.best[0]:
                    self.best = (bound, l0, Pu, mu_true)
        self.tried[l0] = bound
        return bound

    def golden(self, rate: float) -> None:
        """Coarse rates, then a golden-section search around the best of them."""
        grid = [f * rate for f in (0.1, 0.35, 0.65, 0.95)]
        bounds = [self.evaluate(g) for g in grid]
        k = int(np.argmin(bounds))
        if not math.isfinite(bounds[k]):
            return
        a = grid[k - 1] if k > 0 else 0.02 * rate
        b = grid[k + 1] if k + 1 < len(grid) else 0.98 * rate
        ratio = (math.sqrt(5.0) - 1.0) / 2.0
        c, d = b - ratio * (b - a), a + ratio * (b - a)
        fc, fd = self.evaluate(c), self.evaluate(d)
        for _ in range(6):
            if fc <= fd:
                b, d, fd = d, c, fc
                c = b - ratio * (b - a)
                fc = self.evaluate(c)
            else:
                a, c, fc = c, d, fd
                d = a + ratio * (b - a)
                fd = self.evaluate(d)

    def _program(self, l0: float, mu: float | None) -> tuple[LMIProgram, list[Affine], Affine]:
        n = self.mats[0].shape[0]
        eye = np.eye(n)
        prog = LMIProgram()
        Ps = [prog.symmetric(n) for _ in self.scaled]
        mu_var = prog.scalar()
        lam = l0 / self.s
        for A, P in zip(self.scaled, Ps, strict=True):
            prog.psd(P - eye)
            prog.psd(-(A.T @ P + P @ A + P * (2.0 * lam)) - self.margin * eye)
        if mu is None:  # box: P_i <= mu I, mu minimised
            for P in Ps:
                prog.psd(mu_var.times_identity(n) - P)
            prog.minimize(mu_var)
        else:
            for i, Pi in enumerate(Ps):
                for j, Pj in enumerate(Ps):
                    if i != j:
                        prog.psd(Pj * mu - Pi)
        return prog, Ps, mu_var

    def _solve(self, l0: float, mu: float | None) -> list[np.ndarray] | None:
        prog, Ps, _ = self._program(l0, mu)
        self.n_solves += 1
        if self.solver == "CLARABEL":
            sol = prog.solve()
            if sol.status != "optimal" or sol.x is None:
                return None
            return [P.value(sol.x) for P in Ps]
        return _solve_with_cvxpy(prog, Ps, self.solver)

    def _box(self, l0: float) -> list[np.ndarray] | None:
        return self._solve(l0, None)

    def _pairwise(self, l0: float) -> list[np.ndarray] | None:
        """Bisection on ``mu`` (relative 1e-4), the bracket grown from the last ``mu``."""
        lo, hi = 1.0, max(self.mu_hint, 1.0 + 1e-3)
        found = None
        for _ in range(40):  # grow hi until feasible (or give up)
            found = self._solve(l0, hi)
            if found is not None:
                break
            lo, hi = hi, hi * 2.0
        if found is None:
            return None
        while hi - lo > 1e-4 * hi:
            mid = 0.5 * (lo + hi)
            f = self._solve(l0, mid)
            if f is not None:
                hi, found = mid, f
            else:
                lo = mid
        self.mu_hint = hi
        return found


def _solve_with_cvxpy(prog: LMIProgram, Ps: list[Affine], solver: str) -> list[np.ndarray] | None:
    """The same program through cvxpy (for solvers other than Clarabel)."""
    cp = _cvxpy()
    x = cp.Variable(prog.n_unknowns)
    cons = []
    for F in prog.lmis:
        k = F.coef.shape[0] - 1
        expr = F.coef[0] + sum(x[i] * F.coef[i + 1] for i in range(k) if np.any(F.coef[i + 1]))
        cons.append(expr >> 0)
    for g in prog.inequalities:
        cons.append(g[0] + sum(x[i] * g[i + 1] for i in range(g.size - 1)) >= 0)
    problem = cp.Problem(cp.Minimize(prog.objective_vector() @ x), cons)
    if not _solve_ok(problem, solver) or x.value is None:
        return None
    return [P.value(np.asarray(x.value)) for P in Ps]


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

    Examples
    --------
    >>> A = [np.diag([-1.0, -2.0]), np.diag([-2.0, -1.0])]  # a common P = I exists
    >>> minimum_dwell_time(A).bound
    0.0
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
        cp = _cvxpy()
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
