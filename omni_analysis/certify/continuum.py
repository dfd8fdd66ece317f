"""Contraction of the velocity dynamics for every contact radius in ``[D_in, D_out]^N``.

The vertex argument of docs/model.md §12 needs the Jacobian affine in what varies; with the
radius between the corners (equivalent-radius sliding) it is not: ``J_L = -M2(L)^-1 C(L, V)``.
Written as ``C(L, V) delta + M2(L) y = 0`` for ``y = J_L delta``, the data are affine in
``l = L``, ``sigma = sum L_k^2`` and ``V`` together, and ``(l, sigma)`` lies in the polytope of
docs/model.md §13. By Finsler's lemma, ``delta^T (J_L^T P + P J_L + 2 lambda P) delta < 0`` for
every ``delta != 0`` follows from

    [[2 lambda P, P], [P, 0]] + G [C, M2] + [C, M2]^T G^T < 0

with one multiplier ``G`` (6 x 3), and the left-hand side is affine in ``(l, sigma, V)``:
its vertices cover every radius set and every velocity of the box (Lemma 4, docs/model.md
§12). :func:`continuum_contraction` maximises ``lambda`` by bisection and verifies the result
with ``eigvalsh`` at every vertex.
"""

from __future__ import annotations

import math

import numpy as np

from ..lmi.certificate import VERIFY_TOL
from ..lmi.conic import Affine, LMIProgram
from ..lmi.finsler import check_finsler, common_scale, radius_gram, radius_vertices
from ..lmi.search import bisect_largest
from ..model.parameters import RobotParameters
from ..model.velocity_box import VelocityBox

__all__ = [
    "MAX_CONTINUUM_WHEELS",
    "continuum_constraints",
    "continuum_contraction",
    "verify_continuum",
]

#: Most wheels the continuum certificate takes (its LMIs: ``2^(N+1)`` radius vertices times
#: the box's 8 vertices).
MAX_CONTINUUM_WHEELS = 6

_S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
_E3 = np.array([0.0, 0.0, 1.0])


def _constraint(robot: RobotParameters, l_: np.ndarray, sigma: float, V: np.ndarray) -> np.ndarray:
    """``[C(l, sigma, V), M2(l, sigma)]`` (3 x 6): ``C delta + M2 y = 0`` for ``y = J_L delta``,
    ``C = p1 J^T J + m omega S + m (S V) e3^T`` (the Jacobian's numerator, docs/model.md §12)."""
    JtJ, M = radius_gram(robot, l_, sigma)
    C = robot.p1 * JtJ + robot.m * V[2] * _S + robot.m * np.outer(_S @ V, _E3)
    return np.concatenate([C, M], axis=1)


def continuum_constraints(robot: RobotParameters, box: VelocityBox) -> list[np.ndarray]:
    """The Finsler constraints of contraction at every vertex of the radius polytope and the
    box, all divided by one number (their largest entry): the same null spaces, and still
    affine in the vertex data.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox
        The velocities.

    Returns
    -------
    list of ndarray, each (3, 6)
        ``[C, M2] / scale`` at the ``2^(N+1) * 8`` vertices.
    """
    return common_scale(
        [_constraint(robot, l_, s, V) for l_, s in radius_vertices(robot) for V in box.vertices()]
    )


def _theta(P: np.ndarray, rate: float) -> np.ndarray:
    T = np.zeros((6, 6))
    T[:3, :3] = 2.0 * rate * P
    T[:3, 3:] = P
    T[3:, :3] = P
    return T


def verify_continuum(
    constraints: list[np.ndarray], P: np.ndarray, G: np.ndarray, rate: float
) -> tuple[bool, float]:
    """``eigvalsh`` of ``P`` and of every vertex LMI: ``(verified, largest eigenvalue)``.

    Parameters
    ----------
    constraints : list of ndarray
        The vertex constraints (:func:`continuum_constraints`).
    P, G : ndarray
        The metric and the multiplier.
    rate : float
        The contraction rate [1/s].

    Returns
    -------
    tuple of (bool, float)
        Every LMI negative by the relative margin ``VERIFY_TOL`` and ``P > 0``, and the
        largest eigenvalue found.
    """
    P = 0.5 * (P + P.T)
    eP = np.linalg.eigvalsh(P)
    if eP[0] <= VERIFY_TOL * eP[-1]:
        return False, math.inf
    return check_finsler(_theta(P, rate), G, constraints)


def _feasible(constraints: list[np.ndarray], rate: float) -> tuple[np.ndarray, np.ndarray] | None:
    """``P >= I`` and ``G`` with every vertex LMI ``<= -1e-7 I`` at ``rate``, or None."""
    prog = LMIProgram()
    P = prog.symmetric(3)
    G = prog.matrix(6, 3)
    prog.psd(P - Affine.constant(np.eye(3)))
    zero = Affine.constant(np.zeros((3, 3)))
    theta = Affine.block([[P * (2.0 * rate), P], [P, zero]])
    for C in constraints:
        GC = G @ C
        prog.psd(-(theta + GC + GC.T) - Affine.constant(1e-7 * np.eye(6)))
    prog.minimize(Affine(np.einsum("ab,kab->k", np.eye(3), P.coef)[:, None, None]))
    sol = prog.solve()
    if sol.x is None:
        return None
    Pv, Gv = P.value(sol.x), G.value(sol.x)
    return 0.5 * (Pv + Pv.T), Gv


def continuum_contraction(
    robot: RobotParameters, box: VelocityBox, *, upper: float, tol: float = 1e-3
) -> tuple[float, np.ndarray | None, np.ndarray | None, bool, float, int, int]:
    """The largest rate at which every radius set's velocity dynamics contract on ``box``.

    Parameters
    ----------
    robot : RobotParameters
        The robot (at most :data:`MAX_CONTINUUM_WHEELS` wheels).
    box : VelocityBox
        The velocities.
    upper : float
        A rate the search need not exceed [1/s] (the corners' rate bounds it).
    tol : float
        Relative tolerance of the rate.

    Returns
    -------
    tuple
        ``(rate, P, G, verified, max_eig, vertices, solves)``; rate ``-inf`` and ``P`` None
        when not even rate 0 is certified.
    """
    if robot.n_wheels > MAX_CONTINUUM_WHEELS:
        raise ValueError(
            f"the continuum certificate takes at most {MAX_CONTINUUM_WHEELS} wheels "
            f"(MAX_CONTINUUM_WHEELS); this robot has {robot.n_wheels}"
        )
    constraints = continuum_constraints(robot, box)
    solves, best = 0, None

    def attempt(rate: float) -> bool:
        nonlocal solves, best
        solves += 1
        found = _feasible(constraints, rate)
        if found is None or not verify_continuum(constraints, *found, rate)[0]:
            return False
        best = (rate, *found)
        return True

    if not attempt(0.0):
        return -math.inf, None, None, False, math.inf, len(constraints), solves
    bisect_largest(attempt, 0.0, float(upper), tol)
    assert best is not None
    rate, P, G = best
    ok, worst = verify_continuum(constraints, P, G, rate)
    return rate, P, G, ok, worst, len(constraints), solves
