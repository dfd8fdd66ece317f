"""What the velocity-feedback certificate says about one closed-loop run of the cascade law.

Along a run of :func:`omni_analysis.control.tracking.cascade_tracking` the velocity error
``e = V_c - V`` obeys ``e' = (A - B_s K) e + w`` exactly (docs/model.md §12), with ``A`` in
the convex hull of the mode's vertex Jacobians while ``V`` and ``V_c`` stay in the box, and

    w = V_c' - f_s(V_c, u_ff) - B_s (u - u_ff - K e) - (f_L(V, u) - f_s(V, u)),

where ``s`` is the corner mode nearest the plant's radii ``L`` (``L*`` while a wheel slides),
``u`` the applied voltage (held, saturated) and ``u_ff`` the law's feedforward. Everything that
is not the ideal continuous loop — the feedforward's model error, the zero-order hold,
saturation, sliding — is in ``w``. With the certificate's ``(P, lambda)``,

    ||e(t)||_P <= exp(-lambda t) ||e(0)||_P + int_0^t exp(-lambda (t - s)) ||w(s)||_P ds,

and the pose error ``e_q' = -k_p e_q + R(theta) e`` adds ``int exp(-k_p (t - s)) |e| ds``.
:func:`cascade_bound` evaluates these with the run's own ``w`` on its output grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._repr import short_repr
from ..control.synthesis import VelocityFeedback
from ..control.tracking import CascadeLaw
from ..model.dynamics import velocity_derivatives
from ..model.parameters import RobotParameters
from ..model.references import Reference
from ..simulation.results import SimulationResult
from .bound import _mass

__all__ = ["ROUND_OFF", "CascadeBound", "cascade_bound"]

#: Errors below this (m, rad, m/s, rad/s) are numerical zero: a loop whose bound is 0 (the
#: switching-aware feedforward, continuous) still shows round-off.
ROUND_OFF = 1e-9


@dataclass(frozen=True)
class CascadeBound:
    """The certificate's bounds along one run, next to the errors the run shows.

    Attributes
    ----------
    decay_rate : float
        Certified rate of the velocity loop [1/s].
    in_box : bool
        ``V`` and ``V_c`` stayed in the certificate's box (the bounds need it).
    velocity_bound, velocity_measured : tuple of float
        Largest ``|e_vx|, |e_vy|`` [m/s], ``|e_omega|`` [rad/s]: bound and measured.
    position_bound, position_measured : float
        Largest position error [m].
    heading_bound, heading_measured : float
        Largest heading error [rad].
    feedforward_max : float
        Largest ``|u_ff,i|`` over the run [V]: with the certificate's ``u_bar`` the applied
        voltage stays within ``feedforward_max + u_bar`` while ``e`` is in the ellipsoid.
    """

    __repr__ = short_repr

    decay_rate: float
    in_box: bool
    velocity_bound: tuple[float, float, float]
    velocity_measured: tuple[float, float, float]
    position_bound: float
    position_measured: float
    heading_bound: float
    heading_measured: float
    feedforward_max: float = 0.0

    @property
    def holds(self) -> bool:
        """Every measured error is within its bound (up to ``ROUND_OFF``)."""
        pairs = [
            *zip(self.velocity_measured, self.velocity_bound, strict=True),
            (self.position_measured, self.position_bound),
            (self.heading_measured, self.heading_bound),
        ]
        return all(m <= b + ROUND_OFF for m, b in pairs)

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Rate, bounds and measured errors.
        """
        return {
            "decay_rate": self.decay_rate,
            "in_box": self.in_box,
            "velocity_bound": list(self.velocity_bound),
            "velocity_measured": list(self.velocity_measured),
            "position_bound": self.position_bound,
            "position_measured": self.position_measured,
            "heading_bound": self.heading_bound,
            "heading_measured": self.heading_measured,
            "feedforward_max": self.feedforward_max,
            "holds": self.holds,
        }


def _input_matrices(robot: RobotParameters, L: np.ndarray) -> np.ndarray:
    """``M2(L)^-1 p2 J(L)^T`` (T, 3, N): how the voltages enter eq. (9) at each time."""
    J, M = _mass(robot, L)
    return np.linalg.solve(M, robot.p2 * J.transpose(0, 2, 1))


def _convolve(t: np.ndarray, drive: np.ndarray, rate: float, start: float) -> np.ndarray:
    """``b' = -rate b + drive`` exactly per interval, each taking its larger end value."""
    dt = np.diff(t)
    peak = np.maximum(drive[1:], drive[:-1])
    decay = np.exp(-rate * dt)
    b = np.empty(t.size)
    b[0] = start
    for k in range(dt.size):
        b[k + 1] = decay[k] * b[k] + peak[k] * (1.0 - decay[k]) / rate
    return b


def cascade_bound(
    robot: RobotParameters,
    result: SimulationResult,
    reference: Reference,
    feedback: VelocityFeedback,
    *,
    kp: float = 5.0,
    model: str = "average",
) -> CascadeBound:
    """Evaluate the velocity-loop certificate along a closed-loop run of the cascade law.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    result : SimulationResult
        A run of ``cascade_tracking(params, reference, feedback.K, kp=kp, model=model)``.
    reference : Reference
        Its reference.
    feedback : VelocityFeedback
        The verified certificate whose ``K`` the run used.
    kp : float
        The law's pose-error gain [1/s].
    model : {"average", "switching"}
        The law's feedforward.

    Returns
    -------
    CascadeBound
        Bounds from the run's own ``w`` and the measured errors.
    """
    if not feedback.verified:
        raise ValueError("cascade_bound needs a verified velocity-feedback certificate")
    law = CascadeLaw(robot, reference, model, feedback.K, kp)
    keep = np.concatenate([result.time[1:] != result.time[:-1], [True]])
    t = result.time[keep]
    X, U, Lr = result.states[:, keep], result.inputs[:, keep], result.contact_radius[:, keep]
    lo, hi = robot.D_in, robot.D_out
    P, lam = feedback.P, feedback.decay_rate
    Vc, Vc_dot, u_ff = law.commands(t, X[:6], Lr)
    V, u, L = X[3:6].T, U.T, Lr.T
    corner = np.where(L - lo <= hi - L, lo, hi)
    e_T = Vc - V
    B = _input_matrices(robot, corner)
    at_corner = velocity_derivatives(robot, corner, V, u)
    slide = velocity_derivatives(robot, L, V, u) - at_corner
    fb = u - u_ff - e_T @ feedback.K.T  # applied minus the ideal continuous law
    w = (
        Vc_dot
        - velocity_derivatives(robot, corner, Vc, u_ff)
        - np.einsum("tij,tj->ti", B, fb)
        - slide
    )
    wP = np.sqrt(np.maximum(np.einsum("ti,ij,tj->t", w, P, w), 0.0))
    e, Vcs = e_T.T, Vc.T
    start = math.sqrt(float(e[:, 0] @ P @ e[:, 0]))
    eP = _convolve(t, wP, lam, start)
    Pinv = np.linalg.inv(P)
    comp = np.sqrt(np.diag(Pinv))[:, None] * eP
    planar = math.sqrt(float(np.linalg.eigvalsh(Pinv[:2, :2])[-1])) * eP
    eq = reference.pose(t) - X[:3]
    eq[2] = (eq[2] + math.pi) % (2.0 * math.pi) - math.pi
    heading = _convolve(t, comp[2], kp, abs(float(eq[2, 0])))
    position = _convolve(t, planar, kp, float(np.hypot(eq[0, 0], eq[1, 0])))
    box = feedback.box
    in_box = bool(np.all(box.contains(X[3:6].T)) and np.all(box.contains(Vcs.T)))
    return CascadeBound(
        lam,
        in_box,
        (float(comp[0].max()), float(comp[1].max()), float(comp[2].max())),
        (float(np.abs(e[0]).max()), float(np.abs(e[1]).max()), float(np.abs(e[2]).max())),
        float(position.max()),
        float(np.hypot(eq[0], eq[1]).max()),
        float(heading.max()),
        float(np.abs(eq[2]).max()),
        float(np.abs(u_ff).max()),
    )
