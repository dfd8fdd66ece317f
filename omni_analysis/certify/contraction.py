"""Contraction of the velocity dynamics on a velocity box: one ``P`` for every vertex.

A verified certificate with rate ``lambda > 0`` on a box ``K`` proves (docs/model.md §12):
for any two solutions ``V1, V2`` of the same mode's (or of the average model's) velocity
dynamics, driven by the same input ``u(t)``, that stay in ``K``,
``||V1(t) - V2(t)||_P <= exp(-lambda t) ||V1(0) - V2(0)||_P``. With ``which="modes"`` the same
holds when both follow the same switching signal that does not depend on the state, or the
same time-varying convex combination of the modes. It is not a statement about two robots
whose wheels switch at different moments: there the modes differ, and the bound of
:mod:`.bound` applies instead.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..lmi.certificate import verify_certificate
from ..lmi.common import common_lyapunov, max_common_decay_rate
from ..lmi.invariance import default_box, valid_from
from ..lmi.search import bisect_largest, check_limit, check_tolerance
from ..model.parameters import RobotParameters
from ..model.velocity_box import VelocityBox, vertex_jacobians
from .continuum import continuum_contraction

__all__ = [
    "ContractionCertificate",
    "ContractionMap",
    "contraction_certificate",
    "contraction_map",
    "largest_certified_box",
]

PROVES = {
    "modes": (
        "contraction on the box of every contact mode's velocity dynamics, in one metric P: "
        "two solutions under the same input and the same state-independent switching signal "
        "(or convex combination of the modes) that stay in the box approach each other at "
        "rate lambda"
    ),
    "average": (
        "contraction on the box of the average model's velocity dynamics: two of its "
        "solutions under the same input that stay in the box approach each other at rate "
        "lambda"
    ),
    "continuum": (
        "contraction on the box of the velocity dynamics with any contact radii in "
        "[D_in, D_out] (every mode and every equivalent radius of a sliding wheel), in one "
        "metric P: two solutions under the same input and the same radii at each instant "
        "(a state-independent radius signal) that stay in the box approach each other at "
        "rate lambda"
    ),
}


@dataclass(frozen=True)
class ContractionCertificate:
    """A verified (or not) contraction metric of the velocity dynamics on a box.

    Attributes
    ----------
    box : VelocityBox
        The box.
    which : str
        ``"modes"`` (every contact mode) or ``"average"``.
    decay_rate : float
        Certified contraction rate ``lambda`` [1/s] (``-inf`` if none).
    P : ndarray or None
        The metric (moving-frame velocity coordinates, m/s and rad/s).
    verified : bool
        ``eigvalsh`` of ``P`` and of ``J^T P + P J + 2 lambda P`` at every vertex Jacobian
        confirmed the inequalities (relative margin ``VERIFY_TOL``) and ``lambda > 0``.
    max_eig_lmi : float
        Largest eigenvalue of ``J^T P + P J + 2 lambda P`` over the vertices (< 0).
    n_vertices : int
        Vertex Jacobians checked.
    n_solves : int
        LMI solves.
    proves : str
        What the certificate proves, in words.
    valid_from : str
        Along which trajectories it holds (:func:`omni_analysis.lmi.valid_from`).
    box_invariant : bool
        The box holds a verified invariant velocity ellipsoid.
    multiplier : ndarray or None
        For ``which="continuum"``: the Finsler multiplier ``G`` (6 x 3) of the proof.
    """

    __repr__ = short_repr

    box: VelocityBox
    which: str
    decay_rate: float
    P: np.ndarray | None
    verified: bool
    max_eig_lmi: float
    n_vertices: int
    n_solves: int
    proves: str
    valid_from: str = ""
    box_invariant: bool = False
    multiplier: np.ndarray | None = None

    @property
    def condition_number(self) -> float:
        """``cond(P)`` (``nan`` without a metric)."""
        if self.P is None:
            return math.nan
        e = np.linalg.eigvalsh(self.P)
        return float(e[-1] / e[0])


def _which(which: str) -> str:
    if which not in PROVES:
        raise ValueError(f"which must be one of {tuple(PROVES)}; got {which!r}")
    return which


def contraction_certificate(
    robot: RobotParameters,
    box: VelocityBox | None = None,
    *,
    which: str = "modes",
    tol: float = 1e-4,
    warm_start: np.ndarray | None = None,
) -> ContractionCertificate:
    """The largest common contraction rate of the vertex Jacobians of a box, verified.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox, optional
        Default :func:`omni_analysis.lmi.default_box` (around the invariant ellipsoid).
    which : {"modes", "average", "continuum"}
        Every contact mode, the average model alone, or every radius set in
        ``[D_in, D_out]^N`` (equivalent-radius sliding too: Finsler LMIs, :mod:`.continuum`).
    tol : float
        Relative tolerance of the rate.
    warm_start : ndarray, optional
        A metric to start from (e.g. a neighbouring box's).

    Returns
    -------
    ContractionCertificate
        Verified only when the independent eigenvalue check at every vertex passes with a
        positive rate.

    Examples
    --------
    >>> from omni_analysis.certify import contraction_certificate
    >>> cert = contraction_certificate(RobotParameters.paper())  # every mode, the default box
    >>> cert.verified, f"{cert.decay_rate:.0f}"  # about 11.6-11.7 1/s, by the processor
    (True, '12')
    """
    box = default_box(robot) if box is None else box
    if _which(which) == "continuum":
        return _continuum_certificate(robot, box, tol)
    mats = vertex_jacobians(robot, box, which)
    invariant, where = valid_from(robot, box)
    res = max_common_decay_rate(mats, tol=tol, warm_start=warm_start)
    cert = res.certificate
    if cert is None or cert.P is None or not (res.decay_rate > 0):
        return ContractionCertificate(
            box,
            which,
            res.decay_rate,
            None,
            False,
            math.nan,
            len(mats),
            res.n_solves,
            PROVES[which],
            where,
            invariant,
        )
    ok, _, lmis = verify_certificate(mats, cert.P, res.decay_rate, balancing=cert.balancing)
    return ContractionCertificate(
        box,
        which,
        float(res.decay_rate),
        cert.P,
        bool(ok and cert.verified),
        float(max(lmis)),
        len(mats),
        res.n_solves,
        PROVES[which],
        where,
        invariant,
    )


def _continuum_certificate(
    robot: RobotParameters, box: VelocityBox, tol: float
) -> ContractionCertificate:
    """``which="continuum"``: the Finsler LMIs of :mod:`.continuum`, bisected below the
    corners' rate (a smaller set of radii contracts at least as fast)."""
    corners = contraction_certificate(robot, box, which="modes", tol=tol)
    upper = corners.decay_rate if corners.verified else 0.0
    rate, P, G, ok, worst, n_vertices, solves = continuum_contraction(
        robot, box, upper=max(upper, 0.0), tol=tol
    )
    invariant, where = valid_from(robot, box)
    return ContractionCertificate(
        box, "continuum", rate, P, bool(ok and rate > 0), worst, n_vertices,
        solves + corners.n_solves, PROVES["continuum"], where, invariant, G,
    )  # fmt: skip


def largest_certified_box(
    robot: RobotParameters,
    box: VelocityBox | None = None,
    *,
    which: str = "modes",
    min_rate: float = 0.0,
    tol: float = 1e-3,
    max_factor: float = 64.0,
) -> tuple[float, ContractionCertificate]:
    """The largest multiple ``s * box`` on which a rate ``> min_rate`` is certified.

    Bisection on ``s`` (relative ``tol``), after doubling from 1 up to ``max_factor``; each
    step is one feasibility solve at rate ``min_rate``, and the box found gets a full
    certificate (its largest rate) at the end.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox, optional
        The shape of the box (its ``v_bar : w_bar`` ratio); default
        :func:`omni_analysis.lmi.default_box`.
    which : {"modes", "average"}
        As in :func:`contraction_certificate`.
    min_rate : float
        Rate to certify [1/s], >= 0.
    tol : float
        Relative tolerance of ``s``.
    max_factor : float
        Largest ``s`` tried.

    Returns
    -------
    tuple
        ``(s, certificate on s * box)``, the certificate verified with a rate above
        ``min_rate``. ``s = 0`` when not even the smallest box tried is certified so: the
        certificate is then that box's, unverified or with a rate of at most ``min_rate``.
    """
    box = default_box(robot) if box is None else box
    if not isinstance(box, VelocityBox):
        raise ValueError(f"box must be a VelocityBox (see default_box); got {type(box).__name__}")
    min_rate = check_limit("min_rate", min_rate, 0.0, "1/s")
    tol = check_tolerance("tol", tol)
    max_factor = check_limit("max_factor", max_factor, 1.0)

    if _which(which) == "continuum":
        raise ValueError(
            "largest_certified_box takes which='modes' or 'average' (the continuum "
            "certificate is contraction_certificate(..., which='continuum'))"
        )

    def ok(s: float) -> bool:
        # one feasibility solve: a verified common function at rate min_rate (every LMI
        # strictly negative) proves a rate above min_rate
        mats = vertex_jacobians(robot, box.scaled(s), _which(which))
        return common_lyapunov(mats, decay_rate=min_rate).verified

    lo, hi = 0.0, 1.0
    found = ok(1.0)
    while found and hi < max_factor:  # grow while certified (at most log2(max_factor) times)
        lo, hi = hi, min(2.0 * hi, max_factor)
        found = ok(hi)
    if found:  # certified up to max_factor
        return hi, contraction_certificate(robot, box.scaled(hi), which=which)
    lo, hi = bisect_largest(ok, lo, hi, tol, floor=1e-3)
    best = contraction_certificate(robot, box.scaled(lo), which=which) if lo > 0 else None
    if best is None or not (best.verified and best.decay_rate > min_rate):
        return 0.0, contraction_certificate(robot, box.scaled(hi), which=which)
    return lo, best


@dataclass(frozen=True)
class ContractionMap(Plottable):
    """Certified contraction rate against the box's ``v_bar`` and ``w_bar``.

    Figure: ``.plot()`` draws ``"map"``.

    Attributes
    ----------
    v_bars : ndarray
        Velocity bounds [m/s] (columns).
    w_bars : ndarray
        Rotation-rate bounds [rad/s] (rows).
    decay_rate : ndarray, shape (len(w_bars), len(v_bars))
        Verified rate [1/s]; ``nan`` where none was certified.
    which : str
        ``"modes"`` or ``"average"``.
    n_solves : int
        LMI solves.
    """

    __repr__ = short_repr

    v_bars: np.ndarray
    w_bars: np.ndarray
    decay_rate: np.ndarray
    which: str
    n_solves: int


def contraction_map(
    robot: RobotParameters,
    v_bars: Sequence[float] | np.ndarray,
    w_bars: Sequence[float] | np.ndarray,
    *,
    which: str = "modes",
    tol: float = 1e-3,
) -> ContractionMap:
    """Certified contraction rate of each box ``(v_bar, w_bar)`` of a grid.

    Each box is warm-started from its left neighbour's metric (else the one below).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    v_bars, w_bars : sequence of float
        Grid of bounds [m/s], [rad/s] (at most 64 values each).
    which : {"modes", "average"}
        As in :func:`contraction_certificate`.
    tol : float
        Relative tolerance of each rate.

    Returns
    -------
    ContractionMap
        The verified rate of every box of the grid.
    """
    vs = np.asarray(v_bars, dtype=float)
    ws = np.asarray(w_bars, dtype=float)
    for name, arr in (("v_bars", vs), ("w_bars", ws)):
        if arr.ndim != 1 or not 0 < arr.size <= 64 or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be a 1-D array of 1 to 64 finite values")
    rate = np.full((ws.size, vs.size), np.nan)
    metrics: dict[tuple[int, int], np.ndarray] = {}
    n = 0
    for i, w in enumerate(ws):
        for j, v in enumerate(vs):
            near = metrics.get((i, j - 1), metrics.get((i - 1, j)))
            c = contraction_certificate(
                robot, VelocityBox(float(v), float(w)), which=which, tol=tol, warm_start=near
            )
            n += c.n_solves
            if c.verified and c.P is not None:
                rate[i, j] = c.decay_rate
                metrics[i, j] = c.P
    return ContractionMap(vs, ws, rate, _which(which), n)
