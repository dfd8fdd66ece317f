"""One error component's certified bound: the metric SDP that makes it smallest.

For a perturbation ``g`` known through samples whose convex hull holds every value it takes
(up to a Euclidean remainder), and a contraction proven by vertex Jacobians or by Finsler
LMIs, an LMI finds the metric ``P`` that makes ``sup ||g||_P * sqrt(lambda_max(E^T P^-1 E))
/ lambda`` smallest for the component's selector ``E``; a golden-section search picks the
rate ``lambda`` (docs/model.md §12). Every number is recomputed from the ``P`` found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..lmi.certificate import verify_certificate
from ..lmi.conic import Affine, LMIProgram
from ..lmi.search import golden_section
from .continuum import verify_continuum

__all__ = [
    "FINSLER_MARGIN",
    "TARGETS",
    "UNITS",
    "ComponentBound",
    "best_component",
    "extreme_samples",
    "pose_bounds",
]

#: the Finsler LMIs of :func:`best_component` are solved this far (times ``trace P``) below 0
FINSLER_MARGIN = 1e-6

TARGETS = {"vx": (0,), "vy": (1,), "omega": (2,), "speed": (0, 1)}
UNITS = {"vx": "m/s", "vy": "m/s", "omega": "rad/s", "speed": "m/s"}


@dataclass(frozen=True)
class ComponentBound:
    """A certified bound of one error component, with the metric and rate that prove it.

    Attributes
    ----------
    name : str
        ``"vx"``, ``"vy"`` [m/s], ``"omega"`` [rad/s] or ``"speed"`` (``||(e_vx, e_vy)||``).
    bound : float
        ``sup |component|`` as ``t -> inf`` (from a zero initial error).
    decay_rate : float
        The rate ``lambda`` [1/s] at which the average model contracts in ``P``.
    P : ndarray
        The metric.
    g_bound_P : float
        ``sup ||g||_P`` (vertex maximum, plus the remainder for ``"continuum"``).
    verified : bool
        ``eigvalsh`` confirmed the contraction LMIs at every vertex of the box.
    """

    name: str
    bound: float
    decay_rate: float
    P: np.ndarray
    g_bound_P: float
    verified: bool

    def at(self, t: np.ndarray) -> np.ndarray:
        """The bound at times ``t`` [s]: ``(1 - exp(-lambda t)) * bound``.

        Parameters
        ----------
        t : ndarray
            Times [s] from the start of the runs.

        Returns
        -------
        ndarray
            Bounds, one per time.
        """
        return (1.0 - np.exp(-self.decay_rate * np.asarray(t, dtype=float))) * self.bound


def pose_bounds(
    components: dict[str, ComponentBound], t: np.ndarray, speed: float
) -> tuple[np.ndarray, np.ndarray]:
    """Heading and position bounds at times ``t`` from the ``omega`` and ``speed`` bounds.

    ``|e_theta(t)| <= int_0^t b_omega (1 - exp(-lambda s)) ds`` and ``||e_p(t)|| <= int_0^t
    (b_speed (1 - exp(-lambda s)) + speed |e_theta(s)|) ds`` (``R(a) - R(b)`` has norm at
    most ``|a - b|``).

    Parameters
    ----------
    components : dict of str to ComponentBound
        With ``"omega"`` and ``"speed"``.
    t : ndarray
        Times [s] from the start of the run.
    speed : float
        A bound of the average run's speed [m/s].

    Returns
    -------
    tuple of ndarray
        ``(heading bound [rad], position bound [m])``.
    """
    t = np.asarray(t, dtype=float)
    w, v = components["omega"], components["speed"]

    def ramp(lam: float) -> np.ndarray:  # int_0^t (1 - e^{-lam s}) ds
        return t - (1.0 - np.exp(-lam * t)) / lam

    lam = w.decay_rate
    ramp2 = t**2 / 2.0 - t / lam + (1.0 - np.exp(-lam * t)) / lam**2  # int_0^t ramp
    heading = w.bound * ramp(lam)
    position = v.bound * ramp(v.decay_rate) + speed * w.bound * ramp2
    return heading, position


def _spread(P: np.ndarray, name: str) -> float:
    """``max |component|`` over ``e^T P e <= 1``: ``sqrt(lambda_max(E^T P^-1 E))``."""
    E = np.eye(3)[:, list(TARGETS[name])]
    return math.sqrt(float(np.linalg.eigvalsh(E.T @ np.linalg.inv(P) @ E)[-1]))


def extreme_samples(samples: np.ndarray) -> np.ndarray:
    """The samples that are vertices of their convex hull (the maximum of any convex
    function over the samples is attained at one of them).

    Parameters
    ----------
    samples : ndarray, shape (k, 3)
        Points.

    Returns
    -------
    ndarray
        The hull's vertices (all the samples when there are at most 64 or the set is flat).
    """
    if len(samples) <= 64:
        return samples
    try:
        from scipy.spatial import ConvexHull

        return samples[ConvexHull(samples).vertices]
    except Exception:  # degenerate (flat) sample sets: keep them all
        return samples


def _component(
    name: str,
    mats: list[np.ndarray],
    g: np.ndarray,
    rem: float,
    lam: float,
    finsler: list[np.ndarray] | None = None,
) -> tuple[float, np.ndarray] | None:
    """Smallest certified bound of one component at contraction rate ``lam``, and its P.

    The contraction is proven by the vertex Jacobians ``mats`` or, when ``finsler`` is
    given, by Finsler LMIs at those constraints (every radius in ``[D_in, D_out]^N``,
    :mod:`.continuum`).
    """
    idx = TARGETS[name]
    E = np.eye(3)[:, list(idx)]
    scale = max(float(np.abs(g).max()), 1e-300)
    prog = LMIProgram()
    P = prog.symmetric(3)
    t = prog.scalar()
    if finsler is None:
        for A in mats:
            prog.psd(-(A.T @ P + P @ A + P * (2.0 * lam)))
    else:
        G = prog.matrix(6, 3)
        theta = Affine.block([[P * (2.0 * lam), P], [P, Affine.constant(np.zeros((3, 3)))]])
        # a margin relative to P's own size, so that the eigvalsh check passes at any scale
        trace = Affine(np.einsum("ab,kab->k", np.eye(3), P.coef)[:, None, None])
        margin = trace.times_identity(6) * FINSLER_MARGIN
        for C in finsler:
            GC = G @ C
            prog.psd(-(theta + GC + GC.T) - margin)
    prog.psd(P - 1e-9 * np.eye(3))
    for gj in g / scale:  # g^T P g <= 1, scaled
        prog.nonneg(Affine.constant(1.0, (1, 1)) - (gj[None, :] @ P) @ gj[:, None])
    m = len(idx)
    prog.psd(Affine.block([[t.times_identity(m), Affine.constant(E.T)], [Affine.constant(E), P]]))
    prog.minimize(t)
    sol = prog.solve()
    if sol.status != "optimal" or sol.x is None:
        return None
    Pv = P.value(sol.x)
    Pv = 0.5 * (Pv + Pv.T)
    if finsler is None:
        proven = verify_certificate(mats, Pv, lam)[0]
    else:
        proven = verify_continuum(finsler, Pv, G.value(sol.x), lam)[0]
    if not proven:
        return None
    g_P = math.sqrt(float(np.einsum("ij,jk,ik->i", g, Pv, g).max()))
    g_P += math.sqrt(float(np.linalg.eigvalsh(Pv)[-1])) * rem
    return g_P * _spread(Pv, name) / lam, Pv


def best_component(
    name: str,
    mats: list[np.ndarray],
    g: np.ndarray,
    rem: float,
    lam_max: float,
    finsler: list[np.ndarray] | None = None,
    bracket: tuple[float, float] | None = None,
    steps: int = 7,
) -> tuple[ComponentBound, int]:
    """Golden-section search of the rate for one component's smallest certified bound.

    Parameters
    ----------
    name : str
        A key of ``TARGETS``.
    mats : list of ndarray
        Vertex Jacobians whose common contraction proves the bound (unused with
        ``finsler``).
    g : ndarray, shape (k, 3)
        Samples of the perturbation whose convex hull holds every value it takes, up to
        ``rem`` (Euclidean).
    rem : float
        The remainder.
    lam_max : float
        A rate the search need not exceed [1/s].
    finsler : list of ndarray, optional
        Finsler constraints (:mod:`.continuum`) proving contraction for every radius.
    bracket : tuple of float, optional
        The rates searched [1/s]; default ``(0.02, 0.98) * lam_max``.
    steps : int
        Golden-section steps (each one more solve, after the first two).

    Returns
    -------
    tuple of (ComponentBound, int)
        The bound (``inf`` and unverified if no rate gave one) and the solves it took.
    """
    cache: dict[float, tuple[float, np.ndarray] | None] = {}

    def value(lam: float) -> float:
        if lam not in cache:
            cache[lam] = _component(name, mats, g, rem, lam, finsler)
        found = cache[lam]
        return math.inf if found is None else found[0]

    lo, hi = (0.02 * lam_max, 0.98 * lam_max) if bracket is None else bracket
    golden_section(value, lo, hi, steps)
    best = min(cache, key=value)
    found = cache[best]
    if found is None:
        return ComponentBound(name, math.inf, best, np.eye(3), math.inf, False), len(cache)
    bound, P = found
    return ComponentBound(name, bound, best, P, bound * best / _spread(P, name), True), len(cache)
