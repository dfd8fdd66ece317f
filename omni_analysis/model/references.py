"""Reference motions with analytic derivatives, and the open-loop inverse-dynamics input.

A reference gives the world-frame pose ``q(t) = (x, y, theta)`` and its first two derivatives
analytically; :meth:`Reference.body_velocity` gives ``V_M(t) = R(theta)^T q_dot`` and
:meth:`Reference.body_acceleration` its derivative. :func:`inverse_dynamics_input` solves
eq. (9) (or (11) for the average model) for the voltages that make a model follow the reference
exactly: ``u = B2^+ (M2 V_dot + C2 V)`` — the open-loop input of the paper's Section IV
(docs/model.md §9).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .contact import ContactMode, contact_mode
from .dynamics import moving_frame_matrices
from .parameters import RobotParameters

__all__ = [
    "CircleReference",
    "InverseDynamicsInput",
    "LineReference",
    "Reference",
    "inverse_dynamics_input",
    "paper_case",
]


def _time(t: float | np.ndarray) -> np.ndarray:
    arr = np.asarray(t, dtype=float)
    if arr.ndim > 1:
        raise ValueError(f"time must be a scalar or a 1-D array [s]; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("time must be finite [s]")
    return arr


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a real number; got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return out


def _vector(name: str, value: Sequence[float], size: int) -> tuple[float, ...]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} has the wrong shape; expected ({size},) instead of {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; got {arr.tolist()}")
    return tuple(float(v) for v in arr)


class Reference(abc.ABC):
    """A reference motion ``q(t) = (x, y, theta)`` with analytic derivatives (world frame).

    Each method takes a scalar time [s] (returns shape (3,)) or a 1-D array of times (returns
    shape (3, len(t))).
    """

    name: str

    @abc.abstractmethod
    def pose(self, t: float | np.ndarray) -> np.ndarray:
        """``q(t) = (x, y, theta)`` [m, m, rad].

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        ndarray, shape (3,) or (3, len(t))
            The pose.
        """

    @abc.abstractmethod
    def pose_rate(self, t: float | np.ndarray) -> np.ndarray:
        """``q_dot(t)`` [m/s, m/s, rad/s].

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        ndarray, shape (3,) or (3, len(t))
            The world-frame pose rate.
        """

    @abc.abstractmethod
    def pose_acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """``q_ddot(t)`` [m/s², m/s², rad/s²].

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        ndarray, shape (3,) or (3, len(t))
            The world-frame pose acceleration.
        """

    def body_velocity(self, t: float | np.ndarray) -> np.ndarray:
        """``V_M(t) = R(theta)^T q_dot`` [m/s, m/s, rad/s], the moving-frame velocity.

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        ndarray, shape (3,) or (3, len(t))
            The moving-frame velocity.
        """
        theta = self.pose(t)[2]
        qd = self.pose_rate(t)
        c, s = np.cos(theta), np.sin(theta)
        return np.array([c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1], qd[2]])

    def body_acceleration(self, t: float | np.ndarray) -> np.ndarray:
        """``d/dt V_M(t)`` [m/s², m/s², rad/s²].

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        ndarray, shape (3,) or (3, len(t))
            The rate of the moving-frame velocity.
        """
        theta = self.pose(t)[2]
        qd = self.pose_rate(t)
        qdd = self.pose_acceleration(t)
        c, s = np.cos(theta), np.sin(theta)
        vx = c * qd[0] + s * qd[1]
        vy = -s * qd[0] + c * qd[1]
        w = qd[2]
        return np.array(
            [c * qdd[0] + s * qdd[1] + w * vy, -s * qdd[0] + c * qdd[1] - w * vx, qdd[2]]
        )

    def body_motion(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(V_M(t), d/dt V_M(t))`` together (what the inverse dynamics needs).

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        tuple of ndarray
            The moving-frame velocity and its rate, each of shape (3,) or (3, len(t)).
        """
        return self.body_velocity(t), self.body_acceleration(t)

    def pose_derivatives(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q_dot, q_ddot)`` at one time ``t`` (what a tracking controller needs).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        tuple of ndarray, shape (3,) each
            Pose, its rate and its acceleration in the world frame.
        """
        return self.pose(t), self.pose_rate(t), self.pose_acceleration(t)

    def initial_state(
        self, wheel_angles: Sequence[float] | np.ndarray, t: float = 0.0
    ) -> np.ndarray:
        """State ``(q(t), V_M(t), phi)`` of the systems at time ``t``, with given shaft angles.

        Parameters
        ----------
        wheel_angles : array_like, shape (N,)
            Shaft angles [rad].
        t : float
            Time [s] (default 0).

        Returns
        -------
        ndarray, shape (6 + N,)
            The state on the reference.
        """
        phi = np.asarray(wheel_angles, dtype=float).reshape(-1)
        if not np.all(np.isfinite(phi)):
            raise ValueError("wheel_angles must be finite [rad]")
        return np.concatenate([self.pose(float(t)), self.body_velocity(float(t)), phi])


@dataclass(frozen=True)
class CircleReference(Reference):
    """Circle with constant rotation rate (the paper's Section IV references).

    ``x = cx + r cos(alpha t + phase)``, ``y = cy + r sin(alpha t + phase)``,
    ``theta = theta0 + beta t``.

    Parameters
    ----------
    radius : float
        Circle radius ``r`` [m] (> 0).
    alpha : float
        Angular rate along the circle [rad/s].
    beta : float
        Rotation rate of the robot [rad/s].
    center : tuple of float
        Circle centre ``(cx, cy)`` [m].
    phase : float
        Angle on the circle at ``t = 0`` [rad].
    theta0 : float
        Heading at ``t = 0`` [rad].
    name : str
        Label for plots and reports.

    Examples
    --------
    >>> ref = CircleReference(1.0, np.pi / 15, np.pi / 10)
    >>> ref.pose(0.0).tolist()
    [1.0, 0.0, 0.0]
    """

    radius: float
    alpha: float
    beta: float
    center: tuple[float, float] = (0.0, 0.0)
    phase: float = 0.0
    theta0: float = 0.0
    name: str = field(default="circle")

    def __post_init__(self) -> None:
        r = _finite("radius", self.radius)
        if r <= 0.0:
            raise ValueError(f"radius must be positive [m]; got {self.radius!r}")
        object.__setattr__(self, "radius", r)
        for key in ("alpha", "beta", "phase", "theta0"):
            object.__setattr__(self, key, _finite(key, getattr(self, key)))
        object.__setattr__(self, "center", _vector("center", self.center, 2))

    def _angle(self, t: np.ndarray) -> np.ndarray:
        return self.alpha * t + self.phase

    def pose_derivatives(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q_dot, q_ddot)`` at one time, in closed form (scalar fast path).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        tuple of ndarray, shape (3,) each
            Pose, its rate and its acceleration in the world frame.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError("time must be finite [s]")
        a = self.alpha * t + self.phase
        c, s = math.cos(a), math.sin(a)
        r, al = self.radius, self.alpha
        return (
            np.array([self.center[0] + r * c, self.center[1] + r * s, self.theta0 + self.beta * t]),
            np.array([-r * al * s, r * al * c, self.beta]),
            np.array([-r * al * al * c, -r * al * al * s, 0.0]),
        )

    def pose(self, t: float | np.ndarray) -> np.ndarray:
        t = _time(t)
        a = self._angle(t)
        return np.array(
            [
                self.center[0] + self.radius * np.cos(a),
                self.center[1] + self.radius * np.sin(a),
                self.theta0 + self.beta * t,
            ]
        )

    def pose_rate(self, t: float | np.ndarray) -> np.ndarray:
        t = _time(t)
        a = self._angle(t)
        ra = self.radius * self.alpha
        return np.array([-ra * np.sin(a), ra * np.cos(a), np.full_like(t, self.beta)])

    def pose_acceleration(self, t: float | np.ndarray) -> np.ndarray:
        t = _time(t)
        a = self._angle(t)
        ra2 = self.radius * self.alpha**2
        return np.array([-ra2 * np.cos(a), -ra2 * np.sin(a), np.zeros_like(t)])

    def body_motion(self, t: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(V_M(t), d/dt V_M(t))`` in closed form.

        ``V_M`` has speed ``r*alpha`` and turns at ``alpha - beta`` in the moving frame.

        Parameters
        ----------
        t : float or ndarray
            Time(s) [s].

        Returns
        -------
        tuple of ndarray
            The moving-frame velocity and its rate, each of shape (3,) or (3, len(t)).
        """
        t = _time(t)
        # direction of travel in the moving frame: (alpha t + phase + pi/2) - theta(t)
        chi = (self.alpha - self.beta) * t + (self.phase + 0.5 * math.pi - self.theta0)
        c, s = np.cos(chi), np.sin(chi)
        speed = self.radius * self.alpha
        turn = speed * (self.alpha - self.beta)
        V = np.array([speed * c, speed * s, np.full_like(t, self.beta)])
        Vd = np.array([-turn * s, turn * c, np.zeros_like(t)])
        return V, Vd

    @property
    def period(self) -> float:
        """Time for one circle ``2*pi/|alpha|`` [s] (``inf`` when ``alpha == 0``)."""
        return math.inf if self.alpha == 0.0 else 2.0 * math.pi / abs(self.alpha)


@dataclass(frozen=True)
class LineReference(Reference):
    """Straight line at constant world velocity, with constant rotation rate.

    ``q(t) = start + rate * t``.

    Parameters
    ----------
    start : tuple of float
        Pose at ``t = 0``, ``(x, y, theta)`` [m, m, rad].
    rate : tuple of float
        Constant ``q_dot = (x_dot, y_dot, theta_dot)`` [m/s, m/s, rad/s].
    name : str
        Label for plots and reports.

    Examples
    --------
    >>> LineReference((0, 0, 0), (0.5, 0, 0)).pose(2.0).tolist()
    [1.0, 0.0, 0.0]
    """

    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = field(default="line")

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _vector("start", self.start, 3))
        object.__setattr__(self, "rate", _vector("rate", self.rate, 3))

    def pose(self, t: float | np.ndarray) -> np.ndarray:
        t = _time(t)
        return np.array([s + r * t for s, r in zip(self.start, self.rate, strict=True)])

    def pose_rate(self, t: float | np.ndarray) -> np.ndarray:
        t = _time(t)
        return np.array([np.full_like(t, r) for r in self.rate])

    def pose_acceleration(self, t: float | np.ndarray) -> np.ndarray:
        t = _time(t)
        return np.zeros((3, *t.shape))


def paper_case(case: int) -> CircleReference:
    """The paper's open-loop references (Section IV): a 1 m circle in 30 s.

    Case 1: ``alpha = pi/15``, ``beta = pi/10`` rad/s; Case 2: ``beta = pi/5`` rad/s. Both start
    at the pose ``(1 m, 0, 0)``.

    Parameters
    ----------
    case : {1, 2}
        The paper's case number.

    Returns
    -------
    CircleReference
        The reference of that case.

    Examples
    --------
    >>> ref = paper_case(2)
    >>> round(ref.beta, 6), round(ref.period, 6)
    (0.628319, 30.0)
    """
    betas = {1: math.pi / 10.0, 2: math.pi / 5.0}
    if isinstance(case, bool) or case not in betas:
        raise ValueError(f"paper case must be 1 or 2; got {case!r}")
    return CircleReference(1.0, math.pi / 15.0, betas[case], name=f"case {case}")


@dataclass(frozen=True)
class InverseDynamicsInput:
    """Motor voltages that make ``model`` follow ``reference`` exactly: ``u(t)`` [V].

    Call with a scalar time (returns shape (N,)) or a 1-D array (returns (N, len(t))); the
    array form is vectorised. With more than three wheels the voltages are the least-norm
    solution ``B2^+ (...)`` (``B2`` has full row rank, so the motion is still exact).
    Built by :func:`inverse_dynamics_input`.

    Attributes
    ----------
    reference : Reference
        The reference motion.
    params : RobotParameters
        Robot parameters.
    model : str
        ``"average"`` or ``"mode:K"``.
    radii : tuple of float
        Contact radii the inversion uses [m].
    """

    reference: Reference
    params: RobotParameters
    model: str
    radii: tuple[float, ...]

    def __post_init__(self) -> None:
        # u = B2^+ (M2 V_dot + p1 J^T J V + m omega S V): three constant gains (eq. 9).
        M2, C2_0, B2 = moving_frame_matrices(self.params, self.radii, 0.0)
        B2_pinv = np.linalg.inv(B2) if B2.shape[1] == 3 else np.linalg.pinv(B2)
        S = np.zeros((3, 3))
        S[0, 1], S[1, 0] = -self.params.m, self.params.m
        gains = (B2_pinv @ M2, B2_pinv @ C2_0, B2_pinv @ S)
        object.__setattr__(self, "_gains", gains)
        harmonic = None
        ref = self.reference
        if isinstance(ref, CircleReference):
            # V = (s cos chi, s sin chi, beta), V_dot = s (alpha - beta) (-sin chi, cos chi, 0)
            # with chi linear in t, so u = u0 + uc cos(chi) + us sin(chi) exactly.
            K_acc, K_damp, K_cor = gains
            speed = ref.radius * ref.alpha
            turn = speed * (ref.alpha - ref.beta)
            K_v = K_damp + ref.beta * K_cor
            u0 = K_v[:, 2] * ref.beta
            uc = speed * K_v[:, 0] + turn * K_acc[:, 1]
            us = speed * K_v[:, 1] - turn * K_acc[:, 0]
            phase = ref.phase + 0.5 * math.pi - ref.theta0
            harmonic = (np.column_stack([u0, uc, us]), ref.alpha - ref.beta, phase)
        object.__setattr__(self, "_harmonic", harmonic)

    @property
    def gains(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K_acc, K_damp, K_cor)``: ``u = K_acc Vdot + K_damp V + omega K_cor V``.

        Returns
        -------
        tuple of ndarray, shape (N, 3) each
            The three constant gains of the inversion.
        """
        return self._gains  # type: ignore[attr-defined,no-any-return]

    @property
    def harmonic(self) -> tuple[np.ndarray, float, float] | None:
        """A circle's input in closed form ``(coef, rate, phase)``, else None.

        Returns
        -------
        tuple or None
            ``u(t) = coef @ [1, cos chi, sin chi]`` with ``chi = rate t + phase``; None when
            the reference is not a circle.
        """
        return self._harmonic  # type: ignore[attr-defined,no-any-return]

    def __call__(self, t: float | np.ndarray) -> np.ndarray:
        t_arr = _time(t)
        if t_arr.ndim == 0:
            return self.evaluate(t_arr.reshape(1))[:, 0]
        return self.evaluate(t_arr)

    def evaluate(self, times: np.ndarray) -> np.ndarray:
        """Voltages at a 1-D array of finite times (no checks: the simulator's fast path).

        Parameters
        ----------
        times : ndarray
            Times [s].

        Returns
        -------
        ndarray, shape (N, len(times))
            Motor voltages [V].
        """
        harmonic = self._harmonic  # type: ignore[attr-defined]
        if harmonic is not None:
            coef, rate, phase = harmonic
            chi = rate * times + phase
            return coef @ np.array((np.ones_like(chi), np.cos(chi), np.sin(chi)))
        V, Vd = self.reference.body_motion(times)
        K_acc, K_damp, K_cor = self._gains  # type: ignore[attr-defined]
        return K_acc @ Vd + K_damp @ V + V[2] * (K_cor @ V)


def inverse_dynamics_input(
    robot: RobotParameters, reference: Reference, model: str | int | ContactMode = "average"
) -> InverseDynamicsInput:
    """The open-loop input of the paper's Section IV: inverse dynamics along a reference.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    reference : Reference
        Reference motion (e.g. :func:`paper_case`).
    model : str, int or ContactMode
        ``"average"`` (eq. 11, the paper's choice) or one contact mode (``"mode:K"``, ``K`` or a
        :class:`ContactMode`), whose fixed radii are used in eq. (9).

    Returns
    -------
    InverseDynamicsInput
        A callable ``u(t) -> ndarray (N,)`` of motor voltages [V]. With more than three wheels
        the least-norm voltages that produce the required motion.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> u = inverse_dynamics_input(p, paper_case(1))
    >>> u(0.0).shape
    (3,)
    """
    if not isinstance(reference, Reference):
        raise ValueError(f"reference must be a Reference; got {type(reference).__name__}")
    if not isinstance(robot, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")
    if isinstance(model, str) and model == "average":
        radii = (robot.L_average,) * robot.n_wheels
        label = "average"
    elif isinstance(model, str) and not model.lower().startswith("mode:"):
        raise ValueError(f"model must be 'average' or 'mode:K'; got {model!r}")
    else:
        m = contact_mode(robot, model)
        radii, label = m.radii, f"mode:{m.index}"
    return InverseDynamicsInput(reference, robot, label, tuple(radii))
