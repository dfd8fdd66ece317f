"""A region of attraction of the cascade tracking law along a circle, with the model mismatch
as a bounded disturbance.

The continuous cascade law (:func:`omni_analysis.control.cascade_tracking`, average-model
feedforward) commands ``V_c = R(theta)^T (q_ref' + k_p e_q)`` and applies
``u = u_ff + K (V_c - V)``. With the plant's radii ``L(t)`` (any mode, Filippov or
equivalent-radius sliding) the velocity error ``e = V_c - V`` obeys exactly

    e' = (A_L - B_L K) e + w,    w = -(f_L(V_c, u_ff) - f_avg(V_c, u_ff)),

because the feedforward makes the average model follow ``V_c``: the mismatch is the
perturbation ``g`` at the *commanded* velocity and feedforward, not at the plant's state, so
the feedback's own voltage does not enter it. If ``A_L - B_L K`` contracts at rate ``lambda``
in ``P`` for every radius (Finsler LMIs on the feedback's box), the set

    Omega = { ||e||_P <= r_e,  ||e_p|| <= r_p,  |e_theta| <= r_theta }

with ``r_p >= sqrt(lambda_max((P^-1)_xy)) r_e / k_p`` and ``r_theta >= sqrt((P^-1)_33) r_e /
k_p`` is never left when ``sup_Omega ||w||_P < lambda r_e``, the velocities stay in the box
and the voltage within ``u_max`` there (docs/model.md §15, Theorem 5). Along a circle every
quantity in ``Omega`` lies in boxes around the reference's arcs; ``w`` is separately affine in
each coordinate of ``(V_c, V_c')``, so its largest norm is at the boxes' vertices (radii
between grid points: Lemma 5's remainder).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._repr import short_repr
from ..control.synthesis import VelocityFeedback
from ..lmi.conic import Affine, LMIProgram
from ..lmi.finsler import check_finsler, common_scale, radius_vertices
from ..lmi.search import bisect_largest
from ..model.parameters import RobotParameters
from ..model.references import CircleReference
from .continuum import _constraint, _theta
from .reference_bound import _arc_ranges, _check, _perturbation_samples

__all__ = ["CascadeRegion", "cascade_region", "closed_loop_continuum_rate"]

#: the largest factor on the pose radii searched beyond their smallest invariant values
MAX_POSE_FACTOR = 64.0
#: radii per wheel of the search (the region found is then bounded again on ``grid``)
SEARCH_GRID = 3

PROVES = (
    "invariance of the set for the continuous cascade law with the average model's "
    "feedforward: from any initial pose error within (position, heading) radius and velocity "
    "error with ||e||_P <= velocity radius, the errors stay in the set for all time, the "
    "velocities in the feedback's box and the voltages within u_max (no saturation) and the "
    "feedback within its u_bar, for every initial wheel angle, every switching and sliding "
    "(continuous reset); and lim sup ||e||_P <= ultimate"
)


@dataclass(frozen=True)
class CascadeRegion:
    """A certified invariant region of the cascade law's errors around a circle.

    Attributes
    ----------
    reference : CircleReference
        The circle tracked.
    kp : float
        The pose gain [1/s].
    P, K : ndarray
        The feedback's metric and gain (:class:`VelocityFeedback`).
    decay_rate : float
        The closed loop's contraction rate for every radius in ``[D_in, D_out]^N`` on the
        feedback's box [1/s] (Finsler LMIs, verified with ``eigvalsh``).
    velocity_radius : float
        ``r_e``: velocity errors ``e = V_c - V`` with ``e^T P e <= r_e^2``.
    position_radius, heading_radius : float
        ``r_p`` [m] and ``r_theta`` [rad].
    perturbation : float
        Proven ``sup ||w||_P`` over the region.
    voltage : float
        Proven largest ``|u_i|`` over the region [V].
    ultimate : float
        ``perturbation / decay_rate``: ``lim sup ||e||_P`` from inside the region.
    verified : bool
        Every condition of the theorem held and the contraction was verified.
    intervals, grid : int
        Arcs of the phase and radii per wheel of the sampling.
    """

    __repr__ = short_repr

    reference: CircleReference
    kp: float
    P: np.ndarray
    K: np.ndarray
    decay_rate: float
    velocity_radius: float
    position_radius: float
    heading_radius: float
    perturbation: float
    voltage: float
    ultimate: float
    verified: bool
    intervals: int
    grid: int

    @property
    def velocity_extents(self) -> tuple[float, float, float]:
        """Largest ``|e_vx|, |e_vy|`` [m/s] and ``|e_omega|`` [rad/s] in the region."""
        s = np.sqrt(np.diag(np.linalg.inv(self.P))) * self.velocity_radius
        return float(s[0]), float(s[1]), float(s[2])

    @property
    def proves(self) -> str:
        """What a verified region proves, in words."""
        return PROVES if self.verified else "nothing (not verified)"

    def contains(self, pose_error: np.ndarray, velocity_error: np.ndarray) -> bool:
        """Whether ``(e_q, e)`` lies in the region.

        Parameters
        ----------
        pose_error : array_like, shape (3,)
            ``q_ref - q`` [m, m, rad].
        velocity_error : array_like, shape (3,)
            ``V_c - V`` [m/s, m/s, rad/s].

        Returns
        -------
        bool
            Inside (boundary included).
        """
        eq, e = np.asarray(pose_error, dtype=float), np.asarray(velocity_error, dtype=float)
        return bool(
            math.hypot(eq[0], eq[1]) <= self.position_radius
            and abs(eq[2]) <= self.heading_radius
            and float(e @ self.P @ e) <= self.velocity_radius**2
        )

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Radii, extents, the conditions' values, what it proves.
        """
        return {
            "reference": self.reference.name,
            "verified": self.verified,
            "proves": self.proves,
            "kp": self.kp,
            "decay_rate": self.decay_rate,
            "velocity_radius": self.velocity_radius,
            "velocity_extents": list(self.velocity_extents),
            "position_radius": self.position_radius,
            "heading_radius": self.heading_radius,
            "perturbation": self.perturbation,
            "voltage": self.voltage,
            "ultimate": self.ultimate,
            "intervals": self.intervals,
            "grid": self.grid,
        }


def closed_loop_continuum_rate(
    robot: RobotParameters, feedback: VelocityFeedback, *, tol: float = 1e-3
) -> float:
    """The largest rate at which ``A_L - B_L K`` contracts in the feedback's ``P`` for every
    radius set and velocity of its box (Finsler LMIs with a free multiplier, as Lemma 4 with
    ``C + p2 J^T K`` in place of ``C``), verified with ``eigvalsh``; ``-inf`` if none.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    feedback : VelocityFeedback
        ``P``, ``K`` and the box.
    tol : float
        Relative tolerance of the rate.

    Returns
    -------
    float
        The rate [1/s].
    """
    P, K = feedback.P, feedback.K
    constraints = []
    for l_, sigma in radius_vertices(robot):
        J = np.column_stack([robot.directions, l_])
        for V in feedback.box.vertices():
            C = _constraint(robot, l_, sigma, V)  # [C, M2] of the open loop (Lemma 4)
            C[:, :3] += robot.p2 * J.T @ K
            constraints.append(C)
    constraints = common_scale(constraints)
    margin = 1e-7 * float(np.linalg.norm(P, 2))

    def accept(rate: float) -> bool:
        prog = LMIProgram()
        G = prog.matrix(6, 3)
        theta = Affine.constant(_theta(P, rate))
        for C in constraints:
            GC = G @ C
            prog.psd(-(theta + GC + GC.T) - Affine.constant(margin * np.eye(6)))
        prog.minimize(Affine.constant(0.0, (1, 1)))
        sol = prog.solve()
        return sol.x is not None and check_finsler(_theta(P, rate), G.value(sol.x), constraints)[0]

    if not accept(0.0):
        return -math.inf
    lo, _ = bisect_largest(accept, 0.0, feedback.decay_rate, tol)
    return lo


_RATES: dict[tuple[object, ...], float] = {}


def _rate_of(robot: RobotParameters, feedback: VelocityFeedback) -> float:
    """:func:`closed_loop_continuum_rate`, once per process for each robot and feedback."""
    key = (robot, feedback.P.tobytes(), feedback.K.tobytes(), feedback.box)
    if key not in _RATES:
        if len(_RATES) >= 16:
            _RATES.clear()
        _RATES[key] = closed_loop_continuum_rate(robot, feedback)
    return _RATES[key]


def _times(
    a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Interval product."""
    c = np.stack([a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]])
    return c.min(axis=0), c.max(axis=0)


def _region_boxes(
    reference: CircleReference, spread: np.ndarray, r_e: float, r_p: float, r_th: float,
    kp: float, intervals: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Per arc of the phase, boxes of ``V_c``, ``V_c'`` and ``V`` over the region:
    ``(lo, hi)`` of ``(V_c, V_c')`` (arcs, 6) and of ``V`` (arcs, 3)."""
    s, beta = reference.radius * reference.alpha, reference.beta
    a = reference.radius * reference.alpha**2
    # body-frame reference velocity and acceleration: s (cos, sin) chi and a (-sin, cos) chi
    rows = np.array([[0.0, s, 0.0], [0.0, 0.0, s], [0.0, 0.0, -a], [0.0, a, 0.0]])
    lo, hi = _arc_ranges(rows, intervals)
    n = intervals
    spread_xy, e = float(spread[3]), spread[:3] * r_e
    # V_c = (R(e_theta) V_ref_xy + k_p R^T e_p, beta + k_p e_theta); |R(d) v - v| <= |d| |v|
    dv = r_th * abs(s) + kp * r_p
    vc_lo = np.column_stack([lo[:, 0] - dv, lo[:, 1] - dv, np.full(n, beta - kp * r_th)])
    vc_hi = np.column_stack([hi[:, 0] + dv, hi[:, 1] + dv, np.full(n, beta + kp * r_th)])
    v_lo, v_hi = vc_lo - e, vc_hi + e
    # V_c' = R(e_theta) a_ref + k_p (-k_p R^T e_p + e_xy) + omega (V_c_y, -V_c_x),
    # omega_c' = k_p (-k_p e_theta + e_omega)
    da = r_th * a + kp * (kp * r_p + spread_xy * r_e)
    w = (v_lo[:, 2], v_hi[:, 2])
    wy = _times(w, (vc_lo[:, 1], vc_hi[:, 1]))
    wx = _times(w, (-vc_hi[:, 0], -vc_lo[:, 0]))
    dw = kp * (kp * r_th + e[2])
    d_lo = np.column_stack([lo[:, 2] - da + wy[0], lo[:, 3] - da + wx[0], np.full(n, -dw)])
    d_hi = np.column_stack([hi[:, 2] + da + wy[1], hi[:, 3] + da + wx[1], np.full(n, dw)])
    return np.hstack([vc_lo, d_lo]), np.hstack([vc_hi, d_hi]), v_lo, v_hi


def _feedforward(robot: RobotParameters, Vc: np.ndarray, Vd: np.ndarray) -> np.ndarray:
    """The law's average-model feedforward ``u_ff`` at rows of ``V_c``, ``V_c'`` (eq. 9)."""
    J = np.column_stack([robot.directions, np.full(robot.n_wheels, robot.L_average)])
    JtJ = J.T @ J
    M = np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * JtJ
    wrench = Vd @ M.T + robot.p1 * Vc @ JtJ.T
    wrench[:, 0] -= robot.m * Vc[:, 2] * Vc[:, 1]
    wrench[:, 1] += robot.m * Vc[:, 2] * Vc[:, 0]
    return np.asarray(np.linalg.lstsq(robot.p2 * J.T, wrench.T, rcond=None)[0].T)


@dataclass(frozen=True)
class _Conditions:
    """Theorem 5's quantities on one candidate region."""

    perturbation: float
    voltage: float
    in_box: bool

    def hold(self, rate: float, r_e: float, u_max: float) -> bool:
        return self.in_box and self.perturbation < rate * r_e and self.voltage <= u_max


def _conditions(
    robot: RobotParameters, feedback: VelocityFeedback, reference: CircleReference,
    r_e: float, r_p: float, r_th: float, kp: float, intervals: int, grid: int,
) -> _Conditions:  # fmt: skip
    """``sup ||w||_P``, the largest voltage and the box condition over one region."""
    P, K = feedback.P, feedback.K
    Pinv = np.linalg.inv(P)
    spread = np.append(np.sqrt(np.diag(Pinv)), math.sqrt(np.linalg.eigvalsh(Pinv[:2, :2])[-1]))
    lo, hi, v_lo, v_hi = _region_boxes(reference, spread, r_e, r_p, r_th, kp, intervals)
    box = feedback.box
    extremes = np.abs(np.vstack([lo[:, :3], hi[:, :3], v_lo, v_hi]))
    in_box = bool(extremes[:, :2].max() <= box.v_bar and extremes[:, 2].max() <= box.w_bar)
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=6)))
    X = (lo[:, None, :] * (1.0 - corners) + hi[:, None, :] * corners).reshape(-1, 6)
    Vc, Vd = X[:, :3], X[:, 3:]
    u_ff = _feedforward(robot, Vc, Vd)
    feedback_peak = np.sqrt(np.einsum("ja,ab,jb->j", K, Pinv, K)) * r_e  # |K_j e| on the set
    voltage = float((np.abs(u_ff).max(axis=0) + feedback_peak).max())
    if not in_box or voltage > feedback.box.u_max:  # fails already: skip the costly part
        return _Conditions(math.inf, voltage, in_box)
    g, rem = _perturbation_samples(robot, Vc, u_ff, "continuum", grid)
    w = math.sqrt(float(np.einsum("ij,jk,ik->i", g, P, g).max()))
    w += math.sqrt(float(np.linalg.eigvalsh(P)[-1])) * rem
    return _Conditions(w, voltage, in_box)


def cascade_region(
    robot: RobotParameters,
    reference: CircleReference,
    feedback: VelocityFeedback,
    *,
    kp: float = 5.0,
    intervals: int = 64,
    grid: int = 5,
    tol: float = 1e-2,
) -> CascadeRegion:
    """The largest region of Theorem 5 (docs/model.md §15) for the cascade law along a circle.

    The velocity radius ``r_e`` is the largest in ``(0, 1]`` (at most 1 keeps the feedback
    within the synthesis's ``u_bar``) whose region, with the pose radii at their smallest
    invariant values, meets every condition; the pose radii are then scaled up as far as the
    conditions allow (at most :data:`MAX_POSE_FACTOR`).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : CircleReference
        The circle tracked.
    feedback : VelocityFeedback
        A verified velocity feedback (:func:`omni_analysis.control.synthesize_velocity_feedback`).
    kp : float
        The law's pose gain [1/s] (:func:`omni_analysis.control.cascade_tracking`).
    intervals : int
        Arcs of the circle's phase.
    grid : int
        Radii per wheel of the reported bounds (the search uses :data:`SEARCH_GRID`, whose
        larger remainder accepts only regions the finer grid accepts too).
    tol : float
        Relative tolerance of the radii.

    Returns
    -------
    CascadeRegion
        The region; ``verified`` False (radii 0) when no region meets the conditions.
    """
    _check(robot, reference, "continuum", intervals, grid)
    if not isinstance(feedback, VelocityFeedback) or not feedback.verified:
        raise ValueError("feedback must be a verified VelocityFeedback")
    if not (isinstance(kp, (int, float)) and math.isfinite(kp) and kp > 0):
        raise ValueError(f"kp must be a finite positive gain [1/s]; got {kp!r}")
    rate = _rate_of(robot, feedback)
    Pinv = np.linalg.inv(feedback.P)
    s_xy = math.sqrt(float(np.linalg.eigvalsh(Pinv[:2, :2])[-1])) / kp
    s_th = math.sqrt(float(Pinv[2, 2])) / kp
    u_max = feedback.box.u_max

    def check(r_e: float, factor: float, on_grid: int) -> _Conditions:
        return _conditions(
            robot, feedback, reference, r_e, factor * s_xy * r_e, factor * s_th * r_e, kp,
            intervals, on_grid,
        )  # fmt: skip

    def ok(r_e: float, factor: float = 1.0) -> bool:
        # the search on the coarsest grid (a larger remainder: what it accepts is proven)
        return rate > 0 and check(r_e, factor, SEARCH_GRID).hold(rate, r_e, u_max)

    r_e = _largest_velocity_radius(ok, tol)
    if r_e == 0.0:
        nothing = CascadeRegion(
            reference, float(kp), feedback.P, feedback.K, rate, 0.0, 0.0, 0.0, math.inf,
            math.inf, math.inf, False, intervals, grid,
        )  # fmt: skip
        return nothing
    factor = 1.0
    if ok(r_e, MAX_POSE_FACTOR):
        factor = MAX_POSE_FACTOR
    else:
        factor, _ = bisect_largest(lambda f: ok(r_e, f), 1.0, MAX_POSE_FACTOR, tol)
    final = check(r_e, factor, grid)  # the reported bound on the finer grid
    return CascadeRegion(
        reference, float(kp), feedback.P, feedback.K, rate, r_e, factor * s_xy * r_e,
        factor * s_th * r_e, final.perturbation, final.voltage, final.perturbation / rate,
        final.hold(rate, r_e, u_max), intervals, grid,
    )  # fmt: skip


def _largest_velocity_radius(ok: Callable[[float], bool], tol: float) -> float:
    """The largest ``r_e`` in ``(0, 1]`` that ``ok`` accepts: 1 if it does, else from the
    largest accepted point of a scan, by bisection toward the next rejected one; 0 if none.

    The accepted radii form an interval (``sup ||w||_P`` grows about linearly with ``r_e``,
    slower than ``lambda r_e`` where anything is accepted), so a scan finds a point of it.
    """
    if ok(1.0):
        return 1.0
    scan = [k / 16.0 for k in range(15, 0, -1)]
    for r in scan:
        if ok(r):
            lo, _ = bisect_largest(ok, r, r + 1.0 / 16.0, tol)
            return lo
    return 0.0
