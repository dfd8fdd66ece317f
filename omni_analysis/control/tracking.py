"""Tracking controllers for the robot: computed torque, with or without the switching.

:func:`computed_torque` returns a python-control ``NonlinearIOSystem`` (continuous, or sampled
with ``dt``) that drives the robot along a :class:`~omni_analysis.model.references.Reference`. It
reads the plant's outputs by name and outputs the motor voltages ``u1..uN``, so it plugs into
``simulate(..., controller=...)`` and into ``control.interconnect``.

The law is feedback linearisation of eq. (9) in the world frame (docs/model.md §2):

- the pose error ``e = q_ref − q`` (heading error wrapped to ``(−π, π]``) and its rate
  ``ė = q̇_ref − R(θ) V`` are world-frame quantities, so the gains mean the same at **any
  heading**;
- the commanded world acceleration ``a = q̈_ref + K_d ė + K_p e`` becomes the body
  acceleration ``V̇ = R(θ)ᵀ (a − Ṙ(θ, ω) V)`` and the voltages ``u = B2⁺ (M2 V̇ + C2(ω) V)``;
- ``model="average"`` evaluates ``M2, C2, B2`` at the average radius (what a designer who
  ignores the switching would do); ``model="switching"`` at the contact radii the encoders
  imply, ``L_i(φ_i)``, and the equivalent radius ``L*`` while a wheel slides — the plant's
  outputs ``L1..LN`` — the switching compensation the paper suggests. With exact measurements
  it makes every pose error obey ``ë + K_d ė + K_p e = 0`` on the switched robot. A sampled
  controller with ``encoder_counts`` reads the shaft angles quantised instead, and takes a wheel
  within half a count of a switching angle to slide (``L*``, clipped to ``[D_in, D_out]``).

Reading the radii signal rather than the angles keeps the continuous closed loop smooth between
the plant's events (the law changes exactly when the plant's mode does), so the integrator
locates the switches instead of grinding through a law that jumps inside its steps.

The gains come from LQR on that linear error dynamics (:func:`tracking_gains`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import control
import numpy as np

from ..model.contact import check_shaft_angles, contact_radius
from ..model.parameters import RobotParameters
from ..model.references import Reference
from ..model.systems import input_names

__all__ = ["TrackingGains", "cascade_tracking", "computed_torque", "tracking_gains"]

MODELS = ("average", "switching")


class TrackingGains:
    """Proportional and derivative gains of the world-frame pose error, per axis.

    Parameters
    ----------
    kp : array_like, shape (3,)
        ``K_p`` for x, y, theta [1/s^2].
    kd : array_like, shape (3,)
        ``K_d`` for x, y, theta [1/s].
    """

    def __init__(self, kp: Sequence[float] | np.ndarray, kd: Sequence[float] | np.ndarray) -> None:
        kp_arr = np.asarray(kp, dtype=float).reshape(-1)
        kd_arr = np.asarray(kd, dtype=float).reshape(-1)
        for name, arr in (("kp", kp_arr), ("kd", kd_arr)):
            if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
                raise ValueError(
                    f"{name} must be 3 finite positive gains (x, y, theta); got {arr.tolist()}"
                )
        self.kp, self.kd = kp_arr, kd_arr

    @property
    def poles(self) -> np.ndarray:
        """Poles of ``ë + K_d ė + K_p e = 0`` per axis, shape (3, 2) [1/s].

        Returns
        -------
        ndarray
            The two roots of ``s^2 + K_d s + K_p`` for each axis.
        """
        return np.array([np.roots([1.0, d, p]) for p, d in zip(self.kp, self.kd, strict=True)])

    def __repr__(self) -> str:
        return f"TrackingGains(kp={self.kp.tolist()}, kd={self.kd.tolist()})"


def tracking_gains(
    position: float = 0.01,
    speed: float = 0.05,
    acceleration: float = 1.0,
    heading: float = 0.02,
    rate: float = 0.2,
    angular_acceleration: float = 5.0,
) -> TrackingGains:
    """LQR gains of the error dynamics ``ë = v`` per axis, with Bryson's weights.

    Each axis is a double integrator (the error dynamics once the robot is linearised); the
    weights are the acceptable error, error rate and commanded acceleration.

    Parameters
    ----------
    position, speed, acceleration : float
        Acceptable x/y error [m], its rate [m/s], and the acceleration correction [m/s^2].
    heading, rate, angular_acceleration : float
        The same for theta [rad], [rad/s], [rad/s^2].

    Returns
    -------
    TrackingGains
        ``K_p``, ``K_d`` for (x, y, theta).

    Examples
    --------
    >>> gains = tracking_gains(position=0.01)
    >>> bool(np.all(gains.poles.real < 0))
    True
    """
    values = (position, speed, acceleration, heading, rate, angular_acceleration)
    if not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in values):
        raise ValueError(f"the weights must be finite and positive; got {values}")
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    gains = []
    for e, de, a in ((position, speed, acceleration), (heading, rate, angular_acceleration)):
        K, _, _ = control.lqr(A, B, np.diag([1.0 / e**2, 1.0 / de**2]), np.array([[1.0 / a**2]]))
        gains.append(np.asarray(K).reshape(-1))
    (kp_t, kd_t), (kp_r, kd_r) = gains
    return TrackingGains([kp_t, kp_t, kp_r], [kd_t, kd_t, kd_r])


def _wrap(angle: float) -> float:
    return math.remainder(angle, 2.0 * math.pi)


def _wrench(
    p: RobotParameters,
    dirs: np.ndarray,
    M1: np.ndarray,
    L: np.ndarray,
    Vdot: np.ndarray,
    V: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """``J`` (N, 3) and ``M2 Vdot + C2(V[2]) V`` of eq. (9) with contact radii ``L``.

    ``M2 = M1 + p0 J^T J``, ``C2 = m omega S + p1 J^T J``; ``B2 u = p2 J^T u`` must equal it.
    """
    J = np.empty((dirs.shape[0], 3))
    J[:, :2] = dirs
    J[:, 2] = L
    JtJ = J.T @ J
    wrench = M1 * Vdot + JtJ @ (p.p0 * Vdot + p.p1 * V)
    wrench[0] -= p.m * V[2] * V[1]
    wrench[1] += p.m * V[2] * V[0]
    return J, wrench


class _Law:
    """The computed-torque law; a callable ``u(t, measurements)``."""

    def __init__(
        self,
        robot: RobotParameters,
        reference: Reference,
        model: str,
        gains: TrackingGains,
        encoder_counts: int | None,
    ) -> None:
        self.p, self.ref, self.model, self.gains = robot, reference, model, gains
        self.dirs = np.asarray(robot.directions)
        self.N = robot.n_wheels
        self.La = np.full(self.N, robot.L_average)
        self.w = robot.sector_width
        self.quantum = None if encoder_counts is None else 2.0 * math.pi / encoder_counts
        self.M1 = np.array([robot.m, robot.m, robot.Iv])

    def radii(self, phi: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Contact radii from the measured shaft angles (``L*`` on a switching angle)."""
        if self.quantum is not None:
            phi = np.round(phi / self.quantum) * self.quantum
        check_shaft_angles(phi)
        L = np.asarray(contact_radius(self.p, phi), dtype=float)
        # a wheel on a switching angle (within the measurement's resolution) slides: L*
        k = np.round(phi / self.w - 0.5)
        boundary = (k + 0.5) * self.w
        tol = 0.5 * self.quantum if self.quantum is not None else 1e-12 * np.maximum(1.0, abs(phi))
        on = np.abs(phi - boundary) <= tol
        if np.any(on) and V[2] != 0.0:
            L_star = -(self.dirs[on] @ V[:2]) / V[2]
            L[on] = np.clip(L_star, self.p.D_in, self.p.D_out)
        return L

    def __call__(self, t: float, meas: np.ndarray) -> np.ndarray:
        """Voltages from the measurements ``(x, y, theta, vx, vy, omega[, L or phi])``."""
        g, p = self.gains, self.p
        th, vx, vy, w = float(meas[2]), float(meas[3]), float(meas[4]), float(meas[5])
        c, s = math.cos(th), math.sin(th)
        q_ref, qd_ref, qdd_ref = self.ref.pose_derivatives(t)
        # world-frame error and its rate (q_dot = R(theta) V)
        e = q_ref - meas[:3]
        e[2] = _wrap(float(e[2]))
        de = qd_ref - np.array([c * vx - s * vy, s * vx + c * vy, w])
        a = qdd_ref + g.kd * de + g.kp * e
        # q_ddot = R V_dot + R_dot V, with R_dot V = omega (-(s vx + c vy), c vx - s vy, 0)
        ax, ay = a[0] + w * (s * vx + c * vy), a[1] - w * (c * vx - s * vy)
        Vdot = np.array([c * ax + s * ay, -s * ax + c * ay, a[2]])
        V = meas[3:6]
        if self.model == "average":
            L = self.La
        elif self.quantum is None:
            L = meas[6 : 6 + self.N]  # the plant's contact radii (L* while sliding)
        else:
            L = self.radii(meas[6 : 6 + self.N], V)  # from the quantised shaft angles
        J, wrench = _wrench(p, self.dirs, self.M1, L, Vdot, V)
        # B2 u = p2 J^T u = wrench
        if self.N == 3:
            try:
                return np.linalg.solve(J.T, wrench) / p.p2
            except np.linalg.LinAlgError:  # radii that are no contact (e.g. all zero)
                pass
        return np.linalg.lstsq(p.p2 * J.T, wrench, rcond=None)[0]  # least-norm voltages


def computed_torque(
    robot: RobotParameters,
    reference: Reference,
    *,
    model: str = "average",
    gains: TrackingGains | None = None,
    dt: float | None = None,
    encoder_counts: int | None = None,
    name: str | None = None,
) -> control.NonlinearIOSystem:
    """A computed-torque tracking controller for ``reference`` as a python-control system.

    Parameters
    ----------
    robot : RobotParameters
        The robot the controller is designed for.
    reference : Reference
        The motion to track (pose, rate and acceleration as functions of time).
    model : {"average", "switching"}
        Radii in the inverse dynamics: the average radius, or the contact radii (the plant's
        outputs ``L1..LN``: ``L_i(phi_i)``, and ``L*`` while a wheel slides).
    gains : TrackingGains, optional
        Pose-error gains; default :func:`tracking_gains` (LQR, Bryson's weights).
    dt : float, optional
        Sample time [s] of a discrete-time (zero-order hold) controller; default continuous.
    encoder_counts : int, optional
        Counts per shaft turn of the encoders a sampled switching controller reads: it then
        takes ``phi1..phiN``, quantised, and classifies the contact itself.
    name : str, optional
        System name (default ``"ct_average"`` or ``"ct_switching"``).

    Returns
    -------
    control.NonlinearIOSystem
        Static (no states); inputs ``x, y, theta, vx, vy, omega`` (and ``L1..LN``, or
        ``phi1..phiN`` with encoders, for the switching model), outputs ``u1..uN``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> ctrl = computed_torque(p, paper_case(1), model="switching")
    >>> ctrl.input_labels[-1], ctrl.output_labels
    ('L3', ['u1', 'u2', 'u3'])
    """
    _check_law_arguments(robot, reference, model)
    gains = tracking_gains() if gains is None else gains
    if not isinstance(gains, TrackingGains):
        raise ValueError(f"gains must be TrackingGains; got {type(gains).__name__}")
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive sample time [s]; got {dt!r}")
    if encoder_counts is not None:
        if isinstance(encoder_counts, bool) or not isinstance(encoder_counts, int):
            raise ValueError(f"encoder_counts must be an integer >= 2; got {encoder_counts!r}")
        if encoder_counts < 2:
            raise ValueError(f"encoder_counts must be an integer >= 2; got {encoder_counts!r}")
        if dt is None or model != "switching":
            raise ValueError(
                "encoder_counts needs a sampled (dt > 0) switching controller: a quantised "
                "angle in a continuous law would jump inside the integrator's steps"
            )
    law = _Law(robot, reference, model, gains, encoder_counts)
    compiled = {
        "law": "computed_torque",
        "kp": gains.kp.copy(),
        "kd": gains.kd.copy(),
        "encoder_counts": encoder_counts,
    }
    signal = "phi" if encoder_counts is not None else "L"
    return _law_system(law, robot, reference, model, signal, dt, name or f"ct_{model}", compiled)


def _check_law_arguments(params: object, reference: object, model: object) -> None:
    """The arguments every tracking law shares: a robot, a reference, a known model."""
    if not isinstance(params, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(params).__name__}")
    if not isinstance(reference, Reference):
        raise ValueError(f"reference must be a Reference; got {type(reference).__name__}")
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}; got {model!r}")


def _law_system(
    law: object,
    robot: RobotParameters,
    reference: Reference,
    model: str,
    signal: str,
    dt: float | None,
    name: str,
    compiled: Mapping[str, object],
) -> control.NonlinearIOSystem:
    """A static python-control system around a law ``u(t, measurements)``.

    Its inputs are the pose and velocity, and ``signal1..N`` (contact radii or shaft angles)
    for the switching model; ``compiled_law`` holds what the compiled core needs (plain data).
    """
    N = robot.n_wheels
    inputs = ["x", "y", "theta", "vx", "vy", "omega"]
    if model == "switching":
        inputs += [f"{signal}{i + 1}" for i in range(N)]

    def output(t: float, x: np.ndarray, u: np.ndarray, p: object = None) -> np.ndarray:
        return law(float(t), np.asarray(u, dtype=float))  # type: ignore[operator]

    system = control.nlsys(
        None,
        output,
        inputs=inputs,
        outputs=input_names(N),
        dt=0 if dt is None else float(dt),
        name=name,
    )
    system.compiled_law = {"params": robot, "reference": reference, "model": model, **compiled}
    return system


class CascadeLaw:
    """Velocity command from the pose error, then feedforward plus velocity feedback."""

    def __init__(
        self,
        robot: RobotParameters,
        reference: Reference,
        model: str,
        K: np.ndarray,
        kp: float,
    ) -> None:
        self.p, self.ref, self.model, self.K, self.kp = robot, reference, model, K, kp
        self.dirs = np.asarray(robot.directions)
        self.N = robot.n_wheels
        self.La = np.full(self.N, robot.L_average)
        self.M1 = np.array([robot.m, robot.m, robot.Iv])

    def command(
        self, t: float, meas: np.ndarray, radii: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(V_c, V_c_dot, u_ff)`` at ``t`` for the pose and velocity in ``meas``.

        ``radii`` are the plant's contact radii (used by the switching-aware feedforward).
        """
        p = self.p
        th, w = float(meas[2]), float(meas[5])
        c, s = math.cos(th), math.sin(th)
        V = meas[3:6]
        q_ref, qd_ref, qdd_ref = self.ref.pose_derivatives(t)
        e = q_ref - meas[:3]
        e[2] = _wrap(float(e[2]))
        world = qd_ref + self.kp * e  # commanded world velocity
        qd = np.array([c * V[0] - s * V[1], s * V[0] + c * V[1], w])
        world_rate = qdd_ref + self.kp * (qd_ref - qd)
        Rt = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        Vc = Rt @ world
        # d/dt (R^T w) = -omega S R^T w + R^T w_dot
        Vc_dot = Rt @ world_rate + w * np.array([Vc[1], -Vc[0], 0.0])
        L = self.La if self.model == "average" else radii
        # feedforward: f_L(Vc, u_ff) = Vc_dot, i.e. B2 u_ff = M2 Vc_dot + C2(omega_c) Vc
        J, wrench = _wrench(p, self.dirs, self.M1, L, Vc_dot, Vc)
        u_ff = np.linalg.lstsq(p.p2 * J.T, wrench, rcond=None)[0]
        return Vc, Vc_dot, u_ff

    def commands(
        self, t: np.ndarray, X: np.ndarray, radii: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`command` along a run: ``t`` (T,), poses and velocities ``X`` (6, T),
        contact radii (N, T); returns ``V_c``, ``V_c_dot`` (T, 3) and ``u_ff`` (T, N)."""
        p = self.p
        c, s, w = np.cos(X[2]), np.sin(X[2]), X[5]
        e = self.ref.pose(t) - X[:3]
        e[2] -= 2.0 * math.pi * np.round(e[2] / (2.0 * math.pi))  # math.remainder, batched
        qd_ref = self.ref.pose_rate(t)
        world = qd_ref + self.kp * e
        qd = np.array([c * X[3] - s * X[4], s * X[3] + c * X[4], w])
        world_rate = self.ref.pose_acceleration(t) + self.kp * (qd_ref - qd)
        Vc = np.column_stack([c * world[0] + s * world[1], c * world[1] - s * world[0], world[2]])
        Vc_dot = np.column_stack(
            [
                c * world_rate[0] + s * world_rate[1] + w * Vc[:, 1],
                c * world_rate[1] - s * world_rate[0] - w * Vc[:, 0],
                world_rate[2],
            ]
        )
        L = np.broadcast_to(self.La, (t.size, self.N)) if self.model == "average" else radii.T
        J = np.empty((t.size, self.N, 3))
        J[:, :, :2] = self.dirs
        J[:, :, 2] = L
        JtJ = J.transpose(0, 2, 1) @ J
        wrench = self.M1 * Vc_dot + np.einsum("tij,tj->ti", JtJ, p.p0 * Vc_dot + p.p1 * Vc)
        wrench[:, 0] -= p.m * Vc[:, 2] * Vc[:, 1]
        wrench[:, 1] += p.m * Vc[:, 2] * Vc[:, 0]
        # the least-norm solution, as lstsq gives it one time at a time
        u_ff = np.einsum("tij,tj->ti", np.linalg.pinv(p.p2 * J.transpose(0, 2, 1)), wrench)
        return Vc, Vc_dot, u_ff

    def __call__(self, t: float, meas: np.ndarray) -> np.ndarray:
        Vc, _, u_ff = self.command(t, meas, meas[6 : 6 + self.N])
        return u_ff + self.K @ (Vc - meas[3:6])


def cascade_tracking(
    robot: RobotParameters,
    reference: Reference,
    K: Sequence[Sequence[float]] | np.ndarray,
    *,
    kp: float = 5.0,
    model: str = "average",
    dt: float | None = None,
    name: str | None = None,
) -> control.NonlinearIOSystem:
    """A cascade tracking controller: pose error to a velocity command, velocity feedback ``K``.

    ``V_c = R(θ)ᵀ (q̇_ref + k_p e)`` with the world-frame pose error ``e`` (so the pose error
    obeys ``ė = −k_p e + R(θ) (V_c − V)`` exactly, at any heading), the feedforward that makes
    the chosen model follow ``V_c``, and ``u = u_ff + K (V_c − V)``. ``K`` typically comes from
    :func:`omni_analysis.control.synthesize_velocity_feedback`, whose certificate covers the
    velocity loop (docs/model.md §12).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference
        The motion to track.
    K : array_like, shape (N, 3)
        Velocity feedback [V per (m/s, m/s, rad/s)].
    kp : float
        Pose-error gain [1/s], > 0.
    model : {"average", "switching"}
        Radii of the feedforward: the average radius, or the plant's contact radii.
    dt : float, optional
        Sample time [s] of a zero-order-hold version; default continuous.
    name : str, optional
        System name (default ``"cascade_average"`` or ``"cascade_switching"``).

    Returns
    -------
    control.NonlinearIOSystem
        Static; inputs ``x, y, theta, vx, vy, omega`` (and ``L1..LN`` for the switching
        model), outputs ``u1..uN``.

    Examples
    --------
    >>> from omni_analysis.control import cascade_tracking
    >>> p, ref = RobotParameters.paper(), paper_case(2)
    >>> law = cascade_tracking(p, ref, 20.0 * np.eye(3), kp=5.0, dt=0.01)  # a python-control system
    >>> res = simulate(p, None, 2.0, initial_state=ref.initial_state((0, 0, 0)), controller=law)
    >>> bool(np.abs(res.states[:2, -1] - ref.pose(2.0)[:2]).max() < 0.01)
    True
    """
    _check_law_arguments(robot, reference, model)
    N = robot.n_wheels
    gain = np.asarray(K, dtype=float)
    if gain.shape != (N, 3) or not np.all(np.isfinite(gain)):
        raise ValueError(f"K must be a finite ({N}, 3) matrix; got shape {gain.shape}")
    if not (isinstance(kp, (int, float)) and math.isfinite(kp) and kp > 0):
        raise ValueError(f"kp must be a finite positive gain [1/s]; got {kp!r}")
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive sample time [s]; got {dt!r}")
    law = CascadeLaw(robot, reference, model, gain, float(kp))
    compiled = {"law": "cascade", "kp": float(kp), "K": gain.copy()}
    return _law_system(law, robot, reference, model, "L", dt, name or f"cascade_{model}", compiled)
