"""A lean Dormand–Prince 8(5,3) step with dense output, for the hybrid simulator's hot loop.

The Butcher tableau, error estimators and dense-output coefficients are those of
:class:`scipy.integrate.DOP853` (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.10), read from
SciPy's own coefficient file (``scipy/integrate/_ivp/dop853_coefficients.py``, numpy only),
so that a simulation does not import all of ``scipy.integrate`` (half a second); where that
file is not found, from the class's attributes. A test checks the two agree bit for bit. What
is ours: the right-hand side gets the input at every stage time from one vectorised
evaluation per step, there is no per-step object churn, and the dense output (three extra
stages) is built only for steps in which an event may lie.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np

__all__ = [
    "ERROR_EXPONENT",
    "MAX_GROWTH",
    "MAX_SHRINK",
    "SAFETY",
    "STAGE_NODES",
    "DenseStep",
    "Workspace",
    "dense_step",
    "error_norm",
    "rk_step",
]

_N_STAGES = 12


def _coefficient_file() -> ModuleType | None:
    """SciPy's DOP853 coefficient module, loaded without importing ``scipy.integrate``."""
    spec = importlib.util.find_spec("scipy")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations)))
    path = path / "integrate" / "_ivp" / "dop853_coefficients.py"
    if not path.is_file():
        return None
    loader = importlib.util.spec_from_file_location("_omni_dop853_coefficients", path)
    if loader is None or loader.loader is None:
        return None
    module = importlib.util.module_from_spec(loader)
    loader.loader.exec_module(module)
    return module


def _tableau() -> tuple[np.ndarray, ...]:
    """``A, B, C, E3, E5, D, A_EXTRA, C_EXTRA`` as :class:`scipy.integrate.DOP853` has them."""
    c = _coefficient_file()
    n = _N_STAGES
    if c is not None and c.A.shape == (16, 16):
        parts = (c.A[:n, :n], c.A[n, :n], c.C[:n], c.E3, c.E5, c.D, c.A[n + 1 :], c.C[n + 1 :])
    else:  # pragma: no cover - another SciPy layout: the class itself
        from scipy.integrate import DOP853 as d

        parts = (d.A, d.B, d.C, d.E3, d.E5, d.D, d.A_EXTRA, d.C_EXTRA)
    return tuple(np.array(x, dtype=float) for x in parts)


_A, _B, _C, _E3, _E5, _D, _A_EXTRA, _C_EXTRA = _tableau()

# The step-size controller of both simulator cores (the interpreted one and the compiled one
# read these; the compiled core's cache key covers this file): after a step with error norm
# ``err``, the next step is ``h * min(MAX_GROWTH, SAFETY * err**ERROR_EXPONENT)`` if accepted
# (no growth right after a rejection) and ``h * max(MAX_SHRINK, SAFETY * err**ERROR_EXPONENT)``
# if rejected (Hairer, Nørsett & Wanner, II.4, for an 8th-order method).
SAFETY = 0.9
MAX_GROWTH = 10.0
MAX_SHRINK = 0.2
ERROR_EXPONENT = -1.0 / 8.0

#: Fractions of a step at which the main stages and the end point evaluate the input.
STAGE_NODES = np.concatenate([_C, [1.0]])
_A_EXTRA_ROWS = [np.ascontiguousarray(_A_EXTRA[k, : _N_STAGES + 1 + k]) for k in range(3)]

Rhs = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


_C_LIST = [float(c) for c in _C]


# Row s (< 12) gives stage s's argument and row 12 the solution, as coefficients of
# [y, K_0, ..., K_11] once scaled by h (column 0, the coefficient of y, is reset to 1).
_A_AUG = np.zeros((_N_STAGES + 1, _N_STAGES + 1))
_A_AUG[:_N_STAGES, 1:] = _A
_A_AUG[_N_STAGES, 1:] = _B
_E53 = np.vstack([_E5, _E3])


class Workspace:
    """Scratch for one integration: ``W = [y; K]`` with the stages ``K`` (16, n) below ``y``."""

    __slots__ = ("K", "K_main", "W", "W_rows")

    def __init__(self, n: int) -> None:
        self.W = np.empty((17, n))
        self.K = self.W[1:]
        self.W_rows = [self.W[: s + 1] for s in range(17)]
        self.K_main = self.K[: _N_STAGES + 1]


def rk_step(
    rhs: Rhs, t: float, y: np.ndarray, f: np.ndarray, h: float, U: np.ndarray, ws: Workspace
) -> tuple[np.ndarray, np.ndarray]:
    """One DOP853 step from ``(t, y)`` with ``f = rhs(t, y, U[:, 0])``.

    ``U`` holds the input at ``t + STAGE_NODES * h`` (columns); the stages land in
    ``ws.K`` (row 12 = ``f_new``). Returns ``(y_new, f_new)``.
    """
    W, rows = ws.W, ws.W_rows
    hA = h * _A_AUG
    hA[:, 0] = 1.0
    W[0] = y
    W[1] = f
    C = _C_LIST
    for s in range(1, _N_STAGES):
        W[s + 1] = rhs(t + C[s] * h, hA[s, : s + 1] @ rows[s], U[:, s])
    y_new = hA[_N_STAGES] @ rows[_N_STAGES]
    f_new = rhs(t + h, y_new, U[:, _N_STAGES])
    W[_N_STAGES + 1] = f_new
    return y_new, f_new


def error_norm(ws: Workspace, h: float, scale: np.ndarray) -> float:
    """Hairer's combined 5th/3rd-order error estimate, RMS-scaled by ``scale``."""
    err = (_E53 @ ws.K_main) / scale
    e5, e3 = (err * err).sum(axis=1).tolist()
    denominator = e5 + 0.01 * e3
    if denominator == 0.0:  # both zero, or 0.01 * e3 underflowed (then e5 is 0): no error
        return 0.0  # (as SciPy's DOP853, which divides only where the denominator is > 0)
    return abs(h) * e5 / math.sqrt(denominator * scale.size)


class DenseStep:
    """The 7th-order continuous extension of one accepted step on ``[t0, t0 + h]``."""

    __slots__ = ("F", "h", "t0", "y0")

    def __init__(self, t0: float, h: float, y0: np.ndarray, F: np.ndarray) -> None:
        self.t0, self.h, self.y0, self.F = t0, h, y0, F

    def __call__(self, t: float) -> np.ndarray:
        """State at time ``t`` (scalar) inside the step."""
        x = (t - self.t0) / self.h
        y = np.zeros_like(self.y0)
        for i, row in enumerate(self.F[::-1]):
            y += row
            y *= x if i % 2 == 0 else 1.0 - x
        return y + self.y0

    def scalar(self, c: np.ndarray, c0: float) -> Callable[[float], float]:
        """The linear functional ``c @ y(t) + c0`` of the extension, as a fast scalar function."""
        coef = (self.F[::-1] @ c).tolist()
        base = float(c @ self.y0 + c0)
        t0, h = self.t0, self.h

        def g(t: float) -> float:
            x = (t - t0) / h
            xm = 1.0 - x
            acc = 0.0
            for i, a in enumerate(coef):
                acc = (acc + a) * (x if i % 2 == 0 else xm)
            return acc + base

        return g

    def many(self, ts: np.ndarray) -> np.ndarray:
        """States at the times ``ts`` (1-D), shape (n, len(ts))."""
        x = ((np.asarray(ts, dtype=float) - self.t0) / self.h)[:, None]
        y = np.zeros((x.shape[0], self.y0.size))
        for i, row in enumerate(self.F[::-1]):
            y += row
            y *= x if i % 2 == 0 else 1.0 - x
        return (y + self.y0).T


def dense_step(
    rhs: Rhs,
    t0: float,
    h: float,
    y0: np.ndarray,
    y1: np.ndarray,
    f0: np.ndarray,
    f1: np.ndarray,
    ws: Workspace,
    u_at: Callable[[np.ndarray], np.ndarray],
) -> DenseStep:
    """Build the continuous extension of the step whose stages are in ``ws`` (3 more stages)."""
    K = ws.K
    times = t0 + _C_EXTRA * h
    U = u_at(times)
    for k in range(3):
        s = _N_STAGES + 1 + k
        K[s] = rhs(float(times[k]), y0 + h * (_A_EXTRA_ROWS[k] @ K[:s]), U[:, k])
    F = np.empty((7, y0.size))
    dy = y1 - y0
    F[0] = dy
    F[1] = h * f0 - dy
    F[2] = 2.0 * dy - h * (f1 + f0)
    F[3:] = h * (_D @ K)
    return DenseStep(t0, h, y0, F)
