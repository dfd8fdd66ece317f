"""Finsler's lemma on the radius polytope: the pieces the invariant set and the continuum
contraction share.

The velocity dynamics of eq. (9) depend on the contact radii only through ``l = L`` and
``sigma = sum L_k^2``, affinely; every ``(l, sigma)`` the robot can have lies in a polytope
(``sigma`` between the tangent of ``sum l_k^2`` at the middle radius and its chord,
docs/model.md §13). A quadratic form negative on the null space of an affine constraint
``C(l, sigma, ...)`` at the polytope's vertices is negative on all of it when one multiplier
``G`` makes ``Theta + G C + C^T G^T < 0`` there.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..model.parameters import RobotParameters
from .certificate import VERIFY_TOL

__all__ = ["check_finsler", "common_scale", "radius_gram", "radius_vertices"]


def radius_vertices(
    robot: RobotParameters, radii: str = "continuum"
) -> list[tuple[np.ndarray, float]]:
    """The radii data ``(l, sigma)`` at the vertices of the polytope that holds every radius
    set (docs/model.md §13).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    radii : {"continuum", "modes"}
        ``"continuum"``: ``l`` a corner of ``[D_in, D_out]^N`` and ``sigma`` (standing for
        ``sum l_k^2``) on its chord above or its tangent at the middle radius below;
        ``"modes"``: the corners with ``sigma = sum l_k^2`` exactly.

    Returns
    -------
    list of (ndarray, float)
        ``2^(N+1)`` (``"continuum"``) or ``2^N`` (``"modes"``) vertices.
    """
    a, b = robot.D_in, robot.D_out
    c = 0.5 * (a + b)
    out = []
    for corner in itertools.product((a, b), repeat=robot.n_wheels):
        l_ = np.array(corner)
        if radii == "modes":
            out.append((l_, float(l_ @ l_)))
        else:
            out.append((l_, float(np.sum((a + b) * l_ - a * b))))  # the chord: above
            out.append((l_, float(np.sum(2.0 * c * l_ - c * c))))  # the tangent: below
    return out


def radius_gram(
    robot: RobotParameters, l_: np.ndarray, sigma: float
) -> tuple[np.ndarray, np.ndarray]:
    """``J^T J`` and ``M2`` written with ``sigma`` in place of ``sum l_k^2``: affine in
    ``(l, sigma)``, and the true ones when ``sigma = l @ l``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    l_ : ndarray, shape (N,)
        Contact radii [m].
    sigma : float
        The value standing for ``sum l_k^2`` [m^2].

    Returns
    -------
    tuple of ndarray
        ``(J^T J, M2)``, each (3, 3).
    """
    d = robot.directions
    JtJ = np.zeros((3, 3))
    JtJ[:2, :2] = d.T @ d
    JtJ[:2, 2] = JtJ[2, :2] = d.T @ l_
    JtJ[2, 2] = sigma
    return JtJ, np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * JtJ


def common_scale(constraints: list[np.ndarray]) -> list[np.ndarray]:
    """Finsler constraints all divided by one number, their largest entry: the same null
    spaces, LMIs of order one, and still affine in the vertex data (a scale per vertex
    would break the step from the vertices to the polytope between them).

    Parameters
    ----------
    constraints : list of ndarray
        The constraint matrices at the vertices.

    Returns
    -------
    list of ndarray
        The same, scaled.
    """
    scale = max(float(np.abs(C).max()) for C in constraints)
    return [C / scale for C in constraints]


def check_finsler(
    theta: np.ndarray, G: np.ndarray, constraints: list[np.ndarray]
) -> tuple[bool, float]:
    """``eigvalsh`` of ``theta + G C + C^T G^T`` at every vertex's ``C``.

    Parameters
    ----------
    theta : ndarray
        The quadratic form the proof needs negative on each null space of ``C``.
    G : ndarray
        The Finsler multiplier.
    constraints : list of ndarray
        The constraints at the vertices (:func:`common_scale`).

    Returns
    -------
    tuple of (bool, float)
        Every LMI negative by the relative margin ``VERIFY_TOL``, and the largest
        eigenvalue found.
    """
    worst, ok = -math.inf, True
    normT, normG = float(np.linalg.norm(theta, 2)), float(np.linalg.norm(G, 2))
    for C in constraints:
        F = theta + G @ C + C.T @ G.T
        top = float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])
        worst = max(worst, top)
        ok = ok and top < -VERIFY_TOL * (normT + 2.0 * normG * float(np.linalg.norm(C, 2)))
    return ok, worst
