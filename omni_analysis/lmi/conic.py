"""Small LMI programs handed straight to Clarabel (no modelling layer in the hot loop).

An affine matrix expression is a dense stack of coefficient matrices, one per scalar unknown
plus the constant term; an LMI ``F(x) >= 0`` becomes one positive-semidefinite cone of
Clarabel in its packed form (upper triangle by columns, off-diagonal entries times
``sqrt(2)``). Building a program of the sizes met here (a few symmetric ``n x n`` unknowns,
``n <= 12``, a few dozen LMIs) takes tens of microseconds to a millisecond, so a bisection or
a map over an operating envelope rebuilds it at every step and pays little more than
Clarabel's own solve. cvxpy states the same problems (``backend="cvxpy"`` in
:mod:`omni_analysis.lmi.common`) and the tests compare the two.

Statuses use cvxpy's names (``"optimal"``, ``"infeasible"``, ``"optimal_inaccurate"``,
``"solver_error: ..."``), so callers treat both backends alike.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.sparse

__all__ = ["Affine", "LMIProgram", "ProgramSolution", "pack", "unpack"]

_SQRT2 = math.sqrt(2.0)

#: cvxpy's names of the two statuses that carry a solution (``cvxpy.OPTIMAL``, ...)
OPTIMAL = "optimal"
OPTIMAL_INACCURATE = "optimal_inaccurate"

# cvxpy's names for Clarabel's statuses (the map of cvxpy's own Clarabel interface)
_STATUS = {
    "Solved": OPTIMAL,
    "AlmostSolved": OPTIMAL_INACCURATE,
    "PrimalInfeasible": "infeasible",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
}

# Programs of these sizes converge in 10-40 interior-point iterations; the budgets only stop a
# pathological solve, which is then reported as "user_limit", never as a solution.
MAX_ITER = 500
TIME_LIMIT_S = 60.0


@functools.lru_cache(maxsize=64)
def _triu(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clarabel's packing order (upper triangle, by columns): rows, columns, scale."""
    rows = np.concatenate([np.arange(j + 1) for j in range(n)])
    cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
    return rows, cols, np.where(rows == cols, 1.0, _SQRT2)


@functools.lru_cache(maxsize=64)
def _basis(n: int) -> np.ndarray:
    """The symmetric matrices whose packed vectors are the unit vectors (read-only)."""
    m = n * (n + 1) // 2
    out = np.stack([unpack(e, n) for e in np.eye(m)])
    out.flags.writeable = False
    return out


def pack(S: np.ndarray) -> np.ndarray:
    """Clarabel's packed vector of symmetric matrices (the last two axes).

    Parameters
    ----------
    S : ndarray, shape (..., n, n)
        Symmetric matrices.

    Returns
    -------
    ndarray, shape (..., n (n + 1) / 2)
        Upper triangles by columns, off-diagonal entries times ``sqrt(2)``.

    Examples
    --------
    >>> from omni_analysis.lmi.conic import pack, unpack
    >>> S = np.array([[1.0, 2.0], [2.0, 3.0]])
    >>> np.array_equal(unpack(pack(S), 2), S)
    True
    """
    rows, cols, scale = _triu(S.shape[-1])
    return S[..., rows, cols] * scale


def unpack(v: np.ndarray, n: int) -> np.ndarray:
    """The symmetric ``n x n`` matrix of a packed vector (inverse of :func:`pack`).

    Parameters
    ----------
    v : ndarray, shape (n (n + 1) / 2,)
        Packed vector.
    n : int
        Size.

    Returns
    -------
    ndarray, shape (n, n)
        The symmetric matrix.

    Examples
    --------
    >>> from omni_analysis.lmi.conic import pack, unpack
    >>> float(unpack(pack(np.eye(3)), 3).trace())
    3.0
    """
    rows, cols, scale = _triu(n)
    S = np.zeros((n, n))
    vals = v / scale
    S[rows, cols] = vals
    S[cols, rows] = vals
    return S


@dataclass(frozen=True)
class Affine:
    """An affine matrix expression ``C[0] + sum_k x_k C[k + 1]`` in the program's unknowns.

    Attributes
    ----------
    coef : ndarray, shape (1 + n_unknowns, rows, cols)
        The constant term, then one coefficient matrix per scalar unknown (shorter stacks are
        padded with zeros when combined).
    """

    coef: np.ndarray
    # numpy defers ``M @ X``, ``M + X`` with an array ``M`` to this class's reflected operators
    __array_ufunc__ = None

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the expression."""
        return self.coef.shape[1], self.coef.shape[2]

    @staticmethod
    def constant(M: np.ndarray | float, shape: tuple[int, int] | None = None) -> Affine:
        """A constant expression (a scalar times the identity when ``shape`` is given)."""
        arr = np.asarray(M, dtype=float)
        if arr.ndim == 0:
            assert shape is not None
            arr = arr * np.eye(*shape)
        return Affine(arr[None, :, :].copy())

    def _lift(self, other: Affine | np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        o = other if isinstance(other, Affine) else Affine.constant(other, self.shape)
        a, b = self.coef, o.coef
        if a.shape[0] < b.shape[0]:
            a = np.concatenate([a, np.zeros((b.shape[0] - a.shape[0], *a.shape[1:]))])
        elif b.shape[0] < a.shape[0]:
            b = np.concatenate([b, np.zeros((a.shape[0] - b.shape[0], *b.shape[1:]))])
        return a, b

    def __add__(self, other: Affine | np.ndarray | float) -> Affine:
        a, b = self._lift(other)
        return Affine(a + b)

    def __sub__(self, other: Affine | np.ndarray | float) -> Affine:
        a, b = self._lift(other)
        return Affine(a - b)

    def __neg__(self) -> Affine:
        return Affine(-self.coef)

    def __mul__(self, scalar: float) -> Affine:
        return Affine(self.coef * float(scalar))

    __rmul__ = __mul__

    def __radd__(self, other: np.ndarray | float) -> Affine:
        return self + other

    def __rsub__(self, other: np.ndarray | float) -> Affine:
        return -self + other

    def __matmul__(self, M: np.ndarray) -> Affine:
        return Affine(self.coef @ np.asarray(M, dtype=float))

    def __rmatmul__(self, M: np.ndarray) -> Affine:
        return Affine(np.einsum("ij,kjl->kil", np.asarray(M, dtype=float), self.coef))

    def times_identity(self, n: int) -> Affine:
        """A ``1 x 1`` expression times the ``n x n`` identity.

        Parameters
        ----------
        n : int
            Size of the identity.

        Returns
        -------
        Affine
            The ``n x n`` expression.
        """
        if self.shape != (1, 1):
            raise ValueError(f"times_identity needs a 1 x 1 expression; got {self.shape}")
        return Affine(self.coef[:, 0, 0][:, None, None] * np.eye(n))

    @property
    def T(self) -> Affine:
        """The transpose."""
        return Affine(self.coef.transpose(0, 2, 1))

    def value(self, x: np.ndarray) -> np.ndarray:
        """The expression's value at the unknowns ``x``.

        Parameters
        ----------
        x : ndarray
            Values of all the program's unknowns.

        Returns
        -------
        ndarray
            The matrix the expression takes.
        """
        k = self.coef.shape[0] - 1
        return self.coef[0] + np.tensordot(x[:k], self.coef[1:], axes=1)

    @staticmethod
    def block(rows: Sequence[Sequence[Affine]]) -> Affine:
        """The block matrix ``[[X11, X12, ...], ...]`` of expressions."""
        depth = max(X.coef.shape[0] for row in rows for X in row)
        padded = [
            [np.concatenate([X.coef, np.zeros((depth - X.coef.shape[0], *X.shape))]) for X in r]
            for r in rows
        ]
        return Affine(np.concatenate([np.concatenate(r, axis=2) for r in padded], axis=1))


@dataclass
class ProgramSolution:
    """The outcome of :meth:`LMIProgram.solve`.

    Attributes
    ----------
    status : str
        cvxpy's name of the status (``"optimal"``, ``"infeasible"``, ...).
    x : ndarray or None
        The unknowns (None without a solution).
    objective : float
        The objective's value (``nan`` without a solution).
    solve_time : float
        Wall time of building and solving [s].
    iterations : int
        Interior-point iterations.
    """

    status: str
    x: np.ndarray | None
    objective: float
    solve_time: float
    iterations: int


@dataclass
class LMIProgram:
    """Unknowns (symmetric matrices, general matrices, scalars), LMIs, a linear objective.

    Minimises ``c^T x`` subject to ``F_j(x) >= 0`` (positive semidefinite) for every LMI and
    ``g(x) >= 0`` for every scalar inequality, with Clarabel. Symmetric unknowns are stored in
    the packed basis (so each LMI is exact in them, with no symmetry constraints).

    Attributes
    ----------
    n_unknowns : int
        Scalar unknowns so far (each new unknown extends the vector ``x``).
    """

    n_unknowns: int = 0
    _lmis: list[Affine] = field(default_factory=list)
    _scalars: list[np.ndarray] = field(default_factory=list)
    _objective: dict[int, float] = field(default_factory=dict)

    def _new(self, count: int) -> int:
        start = self.n_unknowns
        self.n_unknowns += count
        return start

    def symmetric(self, n: int) -> Affine:
        """A symmetric ``n x n`` unknown, as an expression.

        Parameters
        ----------
        n : int
            Size of the matrix.

        Returns
        -------
        Affine
            ``sum_k x_k E_k`` over the packed basis ``E_k``.
        """
        m = n * (n + 1) // 2
        start = self._new(m)
        coef = np.zeros((start + m + 1, n, n))
        coef[start + 1 :] = _basis(n)
        return Affine(coef)

    def matrix(self, rows: int, cols: int) -> Affine:
        """A general ``rows x cols`` unknown.

        Parameters
        ----------
        rows : int
            Number of rows.
        cols : int
            Number of columns.

        Returns
        -------
        Affine
            Its entries, one unknown each (row-major).
        """
        start = self._new(rows * cols)
        coef = np.zeros((start + rows * cols + 1, rows, cols))
        r, c = np.divmod(np.arange(rows * cols), cols)
        coef[start + 1 + np.arange(rows * cols), r, c] = 1.0
        return Affine(coef)

    def scalar(self) -> Affine:
        """A scalar unknown, as a ``1 x 1`` expression.

        Returns
        -------
        Affine
            The unknown.
        """
        start = self._new(1)
        coef = np.zeros((start + 2, 1, 1))
        coef[start + 1, 0, 0] = 1.0
        return Affine(coef)

    def psd(self, F: Affine) -> None:
        """Add the LMI ``F >= 0`` (``F`` is symmetrised).

        Parameters
        ----------
        F : Affine
            A square expression.
        """
        rows, cols = F.shape
        if rows != cols:
            raise ValueError(f"an LMI needs a square expression; got {F.shape}")
        self._lmis.append(Affine(0.5 * (F.coef + F.coef.transpose(0, 2, 1))))

    def nonneg(self, g: Affine) -> None:
        """Add the scalar inequality ``g >= 0`` (a ``1 x 1`` expression).

        Parameters
        ----------
        g : Affine
            The ``1 x 1`` expression.
        """
        if g.shape != (1, 1):
            raise ValueError(f"a scalar inequality needs a 1 x 1 expression; got {g.shape}")
        self._scalars.append(g.coef[:, 0, 0])

    def minimize(self, objective: Affine) -> None:
        """Set the objective: a ``1 x 1`` expression (its constant is dropped).

        Parameters
        ----------
        objective : Affine
            The ``1 x 1`` expression to minimise.
        """
        if objective.shape != (1, 1):
            raise ValueError(f"the objective must be a 1 x 1 expression; got {objective.shape}")
        self._objective = {k: float(v) for k, v in enumerate(objective.coef[1:, 0, 0]) if v != 0.0}

    @property
    def lmis(self) -> list[Affine]:
        """The LMIs ``F_j(x) >= 0`` added so far (symmetrised)."""
        return list(self._lmis)

    @property
    def inequalities(self) -> list[np.ndarray]:
        """The scalar inequalities ``g_0 + sum_k x_k g_k >= 0`` as coefficient vectors."""
        return list(self._scalars)

    def objective_vector(self) -> np.ndarray:
        """The objective's coefficients ``c`` (``c^T x`` is minimised).

        Returns
        -------
        ndarray, shape (n_unknowns,)
            The coefficients.
        """
        q = np.zeros(self.n_unknowns)
        for k, v in self._objective.items():
            q[k] = v
        return q

    def _data(self) -> tuple[scipy.sparse.csc_matrix, np.ndarray, list[object]]:
        nv = self.n_unknowns
        blocks_a, blocks_b, cones = [], [], []
        if self._scalars:
            G = np.zeros((len(self._scalars), nv + 1))
            for i, g in enumerate(self._scalars):
                G[i, : g.size] = g
            blocks_a.append(-G[:, 1:])
            blocks_b.append(G[:, 0])
            cones.append(clarabel.NonnegativeConeT(len(self._scalars)))
        for F in self._lmis:
            coef = F.coef
            packed = pack(coef)  # (1 + k, m)
            a = np.zeros((packed.shape[1], nv))
            a[:, : packed.shape[0] - 1] = -packed[1:].T
            blocks_a.append(a)
            blocks_b.append(packed[0])
            cones.append(clarabel.PSDTriangleConeT(F.shape[0]))
        A = scipy.sparse.csc_matrix(np.vstack(blocks_a))
        return A, np.concatenate(blocks_b), cones

    def solve(self) -> ProgramSolution:
        """Solve with Clarabel (default tolerances, iteration and time budgets).

        Returns
        -------
        ProgramSolution
            Status, unknowns, objective, time and iterations.
        """
        t0 = time.perf_counter()
        nv = self.n_unknowns
        q = self.objective_vector()
        A, b, cones = self._data()
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.max_iter = MAX_ITER
        settings.time_limit = TIME_LIMIT_S
        try:
            solver = clarabel.DefaultSolver(
                scipy.sparse.csc_matrix((nv, nv)), q, A, b, cones, settings
            )
            sol = solver.solve()
        except Exception as exc:
            return ProgramSolution(
                f"solver_error: {exc}", None, math.nan, time.perf_counter() - t0, 0
            )
        except BaseException as exc:
            # Clarabel's Rust panics arrive as pyo3's PanicException, a BaseException: that
            # one is the solver's failure. Anything else (Ctrl-C, the command line's
            # termination, SystemExit) is not, and goes on up.
            if type(exc).__name__ != "PanicException":
                raise
            return ProgramSolution(
                f"solver_error: {exc}", None, math.nan, time.perf_counter() - t0, 0
            )
        name = str(sol.status).split(".")[-1]
        status = _STATUS.get(name, f"solver_error: {name}")
        x = np.asarray(sol.x, dtype=float)
        has_x = status in ("optimal", "optimal_inaccurate") and bool(np.all(np.isfinite(x)))
        return ProgramSolution(
            status,
            x if has_x else None,
            float(q @ x) if has_x else math.nan,
            time.perf_counter() - t0,
            int(sol.iterations),
        )
