"""A user's controllers for the paper's robot on Case 2, as a control engineer writes them.

Imported by ``bench_user_controllers.py`` and, by name, by the worker processes of its
Monte-Carlo sweep (``user_controllers:lqr_factory``).

- :func:`lqr_gain`: a discrete LQR (10 ms) of the average model without rotation
  (``nonrotating_lti(..., form="full")`` sampled with ``control.c2d``, ``control.dlqr``);
- :func:`lqr_nlsys`: it as a python-control ``nlsys(None, outfcn, dt=0.01)`` acting on the
  pose and velocity error in the body frame (optionally adding the reference's feedforward
  sampled at the same instants, so that the controller gives the whole voltage);
- :func:`lqr_numba`: the same law as a ``numba.njit`` ``k(t, x)`` with Case 2's reference in
  closed form (compiled once per process);
- :func:`filtered_damping`: a continuous ``control.ss`` controller (a first-order filter of the
  body velocities fed back through a gain).
"""

from __future__ import annotations

import functools
from typing import Any

import control as ct
import numba
import numpy as np

import omni_analysis as oa

DT = 0.01
P = oa.RobotParameters.paper()
CASE2 = oa.paper_case(2)


@functools.cache
def lqr_gain(dt: float = DT) -> np.ndarray:
    """The LQR gain K (N x 6): ``u = K e`` on the body-frame error ``(pose, velocity)``."""
    plant = ct.c2d(oa.nonrotating_lti(P, "average", form="full"), dt)
    K, _, _ = ct.dlqr(plant.A, plant.B, np.diag([400.0, 400.0, 100.0, 1.0, 1.0, 1.0]), np.eye(3))
    return np.asarray(K)


def body_error(reference: oa.Reference, t: float, x: np.ndarray) -> np.ndarray:
    """``(R(theta)^T (p_ref - p), theta_ref - theta, v_ref - v)`` at time ``t``."""
    q, qd = reference.pose(np.array([t]))[:, 0], reference.pose_rate(np.array([t]))[:, 0]
    c, s = np.cos(x[2]), np.sin(x[2])
    ex, ey = q[0] - x[0], q[1] - x[1]
    eth = np.remainder(q[2] - x[2] + np.pi, 2.0 * np.pi) - np.pi
    vb = (c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2])  # reference velocity, body
    return np.array(
        [c * ex + s * ey, -s * ex + c * ey, eth, vb[0] - x[3], vb[1] - x[4], vb[2] - x[5]]
    )


def lqr_nlsys(
    reference: oa.Reference = CASE2, with_feedforward: bool = False
) -> ct.NonlinearIOSystem:
    """The LQR as a discrete-time python-control system (its output in Python)."""
    K = lqr_gain()
    u_ff = oa.inverse_dynamics_input(P, reference)

    def outfcn(t, x, u, params):  # type: ignore[no-untyped-def]
        volts = K @ body_error(reference, t, u)
        return volts + u_ff(np.array([t]))[:, 0] if with_feedforward else volts

    names = oa.state_names(P.n_wheels)[:6]
    return ct.nlsys(None, outfcn, inputs=names, outputs=P.n_wheels, dt=DT, name="lqr")


def velocity_feedback_nlsys() -> ct.NonlinearIOSystem:
    """A plain 100 Hz state feedback ``nlsys(None, outfcn, dt=0.01)``: the LQR's velocity
    columns on the body velocities (no reference inside: the cheapest Python controller)."""
    K = lqr_gain()[:, 3:]

    def outfcn(t, x, u, params):  # type: ignore[no-untyped-def]
        return -K @ u

    return ct.nlsys(None, outfcn, inputs=["vx", "vy", "omega"], outputs=3, dt=DT, name="sf")


def lqr_factory(robot: oa.RobotParameters, reference: oa.Reference) -> ct.NonlinearIOSystem:
    """The sweep's factory: the LQR on top of the task's feedforward."""
    return lqr_nlsys(reference)


# Case 2 in closed form for the numba law (a circle about the origin, turning while it goes)
_R, _ALPHA, _BETA = CASE2.radius, CASE2.alpha, CASE2.beta
_K = np.ascontiguousarray(lqr_gain())


@numba.njit(cache=True)
def lqr_numba(t, x):  # type: ignore[no-untyped-def]
    """The LQR of Case 2 as a numba ``k(t, x)``, evaluated continuously."""
    a = _ALPHA * t
    q0, q1, q2 = _R * np.cos(a), _R * np.sin(a), _BETA * t
    d0, d1 = -_R * _ALPHA * np.sin(a), _R * _ALPHA * np.cos(a)
    c, s = np.cos(x[2]), np.sin(x[2])
    ex, ey = q0 - x[0], q1 - x[1]
    eth = (q2 - x[2] + np.pi) % (2.0 * np.pi) - np.pi
    e = np.array(
        [c * ex + s * ey, -s * ex + c * ey, eth,
         c * d0 + s * d1 - x[3], -s * d0 + c * d1 - x[4], _BETA - x[5]]
    )  # fmt: skip
    return _K @ e


def lqr_python(t: float, x: np.ndarray) -> np.ndarray:
    """:func:`lqr_numba` as plain Python (its ``py_func``), for the interpreted core."""
    return lqr_numba.py_func(t, x)


def filtered_damping(tau: float = 0.05, gain: float = 2.0) -> ct.StateSpace:
    """A continuous ``control.ss``: the body velocities through ``1/(tau s + 1)``, fed back."""
    K = -gain * oa.wheel_jacobian(P, np.full(P.n_wheels, P.L_average))
    A, B = -np.eye(3) / tau, np.eye(3) / tau
    return ct.ss(A, B, K, np.zeros((3, 3)), inputs=["vx", "vy", "omega"], outputs=3, name="filter")


def numba_factory(robot: oa.RobotParameters, reference: oa.Reference) -> Any:
    """The sweep's factory of the numba LQR (written for Case 2 on the paper's robot)."""
    if robot != P or reference != CASE2:
        raise ValueError("the numba LQR is written for Case 2 on the paper's robot")
    return lqr_numba
