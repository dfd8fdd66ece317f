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
:func:`cascade_estimate` evaluates these with the run's own ``w`` at every integrator step
of the run (each interval taking its larger end value). That is an estimate, not a bound:
``w`` is known at the steps only, not between them. It needs the run's steps
(``SimulationResult.every_step``), so one run gives one number, whatever grid it is plotted on.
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

__all__ = ["CascadeEstimate", "cascade_estimate"]


@dataclass(frozen=True)
class CascadeEstimate:
    """The certificate's estimate along one run, next to the errors the run shows.

    Attributes
    ----------
    decay_rate : float
        Certified rate of the velocity loop [1/s].
    in_box : bool
        ``V`` and ``V_c`` stayed in the certificate's box at every step (the estimate
        needs it).
    velocity_estimate, velocity_measured : tuple of float
        Largest ``|e_vx|, |e_vy|`` [m/s], ``|e_omega|`` [rad/s]: estimate and measured.
    position_estimate, position_measured : float
        Largest position error [m].
    heading_estimate, heading_measured : float
        Largest heading error [rad].
    feedforward_max : float
        Largest ``|u_ff,i|`` over the run [V]: with the certificate's ``u_bar`` the applied
        voltage stays within ``feedforward_max + u_bar`` while ``e`` is in the ellipsoid.
    allowance : tuple of float
        The simulator's stated error of the measured ``e_vx, e_vy, e_omega`` [m/s, m/s,
        rad/s], position [m] and heading [rad]
        (:meth:`~omni_analysis.simulation.SimulationResult.stated_accuracy`):
        :attr:`covers` compares each measured error with its estimate plus this.
    """

    __repr__ = short_repr

    decay_rate: float
    in_box: bool
    velocity_estimate: tuple[float, float, float]
    velocity_measured: tuple[float, float, float]
    position_estimate: float
    position_measured: float
    heading_estimate: float
    heading_measured: float
    feedforward_max: float
    allowance: tuple[float, float, float, float, float]

    @property
    def covers(self) -> bool:
        """Every measured error is within its estimate plus the simulator's stated error."""
        measured = (*self.velocity_measured, self.position_measured, self.heading_measured)
        estimate = (*self.velocity_estimate, self.position_estimate, self.heading_estimate)
        return all(m <= e + a for m, e, a in zip(measured, estimate, self.allowance, strict=True))

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Rate, estimates, measured errors and the allowance :attr:`covers` used.
        """
        return {
            "decay_rate": self.decay_rate,
            "in_box": self.in_box,
            "velocity_estimate": list(self.velocity_estimate),
            "velocity_measured": list(self.velocity_measured),
            "position_estimate": self.position_estimate,
            "position_measured": self.position_measured,
            "heading_estimate": self.heading_estimate,
            "heading_measured": self.heading_measured,
            "feedforward_max": self.feedforward_max,
            "allowance": list(self.allowance),
            "covers": self.covers,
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


def cascade_estimate(
    robot: RobotParameters,
    result: SimulationResult,
    reference: Reference,
    feedback: VelocityFeedback,
    *,
    kp: float = 5.0,
    model: str = "average",
) -> CascadeEstimate:
    """Evaluate the velocity-loop certificate along a closed-loop run of the cascade law.

    The certificate's inequality is evaluated with the run's own mismatch ``w`` at each of
    its integrator steps (module docstring): an estimate of the largest errors, not a bound.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    result : SimulationResult
        A run of ``cascade_tracking(params, reference, feedback.K, kp=kp, model=model)``
        at every integrator step (simulated without ``timepts``).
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
    CascadeEstimate
        Estimates from the run's own ``w`` and the measured errors.

    Examples
    --------
    >>> from omni_analysis.control import cascade_tracking, synthesize_velocity_feedback
    >>> p, ref = RobotParameters.paper(), paper_case(2)
    >>> fb = synthesize_velocity_feedback(p, u_bar=6.0)
    >>> law = cascade_tracking(p, ref, fb.K, kp=5.0)
    >>> res = simulate(p, None, 3.0, initial_state=ref.initial_state((0, 0, 0)), controller=law)
    >>> est = cascade_estimate(p, res, ref, fb)
    >>> est.covers and est.position_measured <= est.position_estimate
    True
    """
    if not feedback.verified:
        raise ValueError("cascade_estimate needs a verified velocity-feedback certificate")
    if not result.every_step:
        raise ValueError(
            "result must hold every integrator step (simulate it without timepts=): the "
            "estimate uses the run's own steps, so that it does not depend on an output grid"
        )
    law = CascadeLaw(robot, reference, model, feedback.K, kp)
    # every row, the two sides of an event or a sample instant too: the interval before it
    # ends on the left value (the hold's largest error), the zero-length one adds nothing
    t = result.time
    X, U, Lr = result.states, result.inputs, result.contact_radius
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
    return CascadeEstimate(
        lam,
        in_box,
        (float(comp[0].max()), float(comp[1].max()), float(comp[2].max())),
        (float(np.abs(e[0]).max()), float(np.abs(e[1]).max()), float(np.abs(e[2]).max())),
        float(position.max()),
        float(np.hypot(eq[0], eq[1]).max()),
        float(heading.max()),
        float(np.abs(eq[2]).max()),
        float(np.abs(u_ff).max()),
        _allowance(result, Vcs, kp),
    )


def _allowance(
    result: SimulationResult, Vc: np.ndarray, kp: float
) -> tuple[float, float, float, float, float]:
    """The run's stated error carried into ``e = V_c - V`` and the pose error.

    The planar part of ``V_c = R(theta)^T (q_ref' + k_p e_q)`` moves by at most ``k_p``
    times a position error plus ``|V_c|`` times a heading error, its rotation rate by
    ``k_p`` times a heading error; ``e``'s allowance is ``V``'s plus those.
    """
    acc = result.stated_accuracy()
    pose, heading = math.hypot(acc[0], acc[1]), float(acc[2])
    size = float(np.hypot(Vc[0], Vc[1]).max()) if Vc.size else 0.0
    planar = kp * pose + size * heading
    return (
        float(acc[3]) + planar,
        float(acc[4]) + planar,
        float(acc[5]) + kp * heading,
        pose,
        heading,
    )
