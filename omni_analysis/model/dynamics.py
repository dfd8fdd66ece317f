"""Model matrices of the paper: eqs. (1), (5), (7), (9), (10) and (11), for N wheels.

Row i of the kinematic matrix ``J_M`` (eq. 7) is ``[cos(psi_i), sin(psi_i), L_i]``
(docs/model.md §2); ``B1 = J_M^T`` (force and kinematics are power-conjugate). Eliminating the
traction forces ``T`` between (5) and the motor model (6) with ``omega_motor = (n/R) J_M V_M``
(eqs. 7-8) gives eq. (9)::

    M2 = diag(m, m, Iv) + p0 J_M^T J_M
    C2 = m*omega*S + p1 J_M^T J_M        (S = [[0, -1, 0], [1, 0, 0], [0, 0, 0]])
    B2 = p2 J_M^T

All quantities are SI: velocities ``V_M = (vx, vy, omega)`` [m/s, m/s, rad/s] in the moving
frame, inputs ``u`` motor voltages [V].
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .contact import ContactMode
from .parameters import RobotParameters

__all__ = [
    "ModelMatrices",
    "average_matrices",
    "filippov_velocity_derivative",
    "moving_frame_matrices",
    "rigid_body_matrices",
    "rotation",
    "rotation_rate",
    "velocity_derivative",
    "velocity_derivatives",
    "wheel_jacobian",
    "world_frame_matrices",
]

Radii = Sequence[float] | np.ndarray | ContactMode


class ModelMatrices(NamedTuple):
    """``M qdd + C qd = B u`` (or the moving-frame form) as three arrays."""

    M: np.ndarray
    C: np.ndarray
    B: np.ndarray


def _radii_array(radii: Radii, robot: RobotParameters) -> np.ndarray:
    if isinstance(radii, ContactMode):
        radii = radii.radii
    arr = np.asarray(radii, dtype=float)
    if arr.shape != (robot.n_wheels,):
        raise ValueError(
            f"contact radii have the wrong shape; expected ({robot.n_wheels},) "
            f"instead of {arr.shape}"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"contact radii must be finite and positive [m]; got {arr.tolist()}")
    return arr


def _finite_scalar(name: str, value: float) -> float:
    out = float(value)
    if not np.isfinite(out):
        raise ValueError(f"{name} must be finite; got {value!r}")
    return out


def wheel_jacobian(robot: RobotParameters, radii: Radii) -> np.ndarray:
    """Kinematic matrix ``J_M`` of eq. (7), shape (N, 3): ``R*phi_dot = J_M V_M``.

    Parameters
    ----------
    robot : RobotParameters
        Supplies the traction directions ``psi``.
    radii : sequence of float or ContactMode
        Contact radius ``L_i`` of each wheel [m].

    Returns
    -------
    ndarray, shape (N, 3)
        Rows ``[cos psi_i, sin psi_i, L_i]``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> np.round(wheel_jacobian(p, (0.2, 0.2, 0.3)), 4).tolist()
    [[-0.5, 0.866, 0.2], [-0.5, -0.866, 0.2], [1.0, 0.0, 0.3]]
    """
    L = _radii_array(radii, robot)
    return np.column_stack([robot.directions, L])


def rigid_body_matrices(robot: RobotParameters, radii: Radii, omega: float) -> ModelMatrices:
    """Eq. (5): ``M1 Vdot + C1 V = B1 T`` with traction forces ``T`` [N].

    ``M1 = diag(m, m, Iv)``, ``C1 = m*omega*S``, ``B1 = J_M^T``.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    radii : sequence of float or ContactMode
        Contact radius of each wheel [m].
    omega : float
        Rotation rate [rad/s].

    Returns
    -------
    ModelMatrices
        ``M1`` (3, 3), ``C1`` (3, 3), ``B1 = J_M^T`` (3, N).

    Examples
    --------
    >>> mats = rigid_body_matrices(RobotParameters.paper(), (0.2, 0.2, 0.3), 0.0)
    >>> np.diag(mats.M).tolist()
    [33.0, 33.0, 1.35]
    """
    omega = _finite_scalar("omega", omega)
    M1 = np.diag([robot.m, robot.m, robot.Iv])
    C1 = np.zeros((3, 3))
    C1[0, 1] = -robot.m * omega
    C1[1, 0] = robot.m * omega
    return ModelMatrices(M1, C1, wheel_jacobian(robot, radii).T)


def moving_frame_matrices(robot: RobotParameters, radii: Radii, omega: float) -> ModelMatrices:
    """Eq. (9): ``M2 Vdot + C2 V = B2 u`` in the moving frame, for contact radii ``radii``.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    radii : sequence of float or ContactMode
        Contact radius of each wheel [m] (a mode's radii, or ``L_a`` for the average model).
    omega : float
        Rotation rate ``theta_dot`` [rad/s] (enters the Coriolis block of ``C2``).

    Returns
    -------
    ModelMatrices
        ``M2`` (3, 3) [kg, kg*m, kg*m^2], ``C2`` (3, 3), ``B2`` (3, N) [N/V, N*m/V].

    Examples
    --------
    >>> mats = moving_frame_matrices(RobotParameters.paper(), (0.2, 0.2, 0.3), 0.5)
    >>> np.allclose(mats.M, mats.M.T)
    True
    """
    omega = _finite_scalar("omega", omega)
    return moving_frame_from_jacobian(wheel_jacobian(robot, radii), omega, robot)


def moving_frame_from_jacobian(
    J: np.ndarray, omega: float, robot: RobotParameters
) -> ModelMatrices:
    """Eq. (9) from a kinematic matrix ``J`` (N, 3), without validating it.

    For the simulator's sliding right-hand side, whose equivalent radii may leave
    ``[D_in, D_out]`` at trial stage points past a sliding exit; ``M2`` stays positive definite
    for any real radii. Everything else should call :func:`moving_frame_matrices`.

    Parameters
    ----------
    J : ndarray, shape (N, 3)
        Rows ``[cos psi_i, sin psi_i, L_i]``.
    omega : float
        Rotation rate [rad/s].
    robot : RobotParameters
        Robot parameters.

    Returns
    -------
    ModelMatrices
        ``M2``, ``C2``, ``B2`` as in :func:`moving_frame_matrices`.
    """
    JtJ = J.T @ J
    M = np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * JtJ
    C = robot.p1 * JtJ
    C[0, 1] -= robot.m * omega
    C[1, 0] += robot.m * omega
    return ModelMatrices(M, C, robot.p2 * J.T)


def rotation(theta: float) -> np.ndarray:
    """Eq. (1): rotation from the moving frame to the world frame.

    Parameters
    ----------
    theta : float
        Heading [rad].

    Returns
    -------
    ndarray, shape (3, 3)
        ``R(theta)``.

    Examples
    --------
    >>> np.round(rotation(np.pi / 2) @ [1.0, 0.0, 0.0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_rate(theta: float, theta_dot: float) -> np.ndarray:
    """Time derivative of :func:`rotation` along ``theta(t)``.

    Parameters
    ----------
    theta : float
        Heading [rad].
    theta_dot : float
        Rotation rate [rad/s].

    Returns
    -------
    ndarray, shape (3, 3)
        ``dR/dt`` at ``theta`` and ``omega`` [1/s].

    Examples
    --------
    >>> fd = (rotation(0.3 + 1e-7) - rotation(0.3)) / 1e-7 * 2.0  # d/dt R at theta_dot = 2
    >>> np.allclose(rotation_rate(0.3, 2.0), fd, atol=1e-6)
    True
    """
    c, s = np.cos(theta), np.sin(theta)
    return theta_dot * np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])


def world_frame_matrices(
    robot: RobotParameters, radii: Radii, theta: float, theta_dot: float
) -> ModelMatrices:
    """Eq. (10): ``M qdd + C qd = B u`` in the world frame, ``q = (x, y, theta)``.

    ``M = M2 R^T``, ``C = C2 R^T - M2 R^T Rdot R^T``, ``B = B2``, with ``R`` from eq. (1).

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    radii : sequence of float or ContactMode
        Contact radius of each wheel [m].
    theta, theta_dot : float
        Heading [rad] and rotation rate [rad/s].

    Returns
    -------
    ModelMatrices
        ``M``, ``C``, ``B`` of eq. (10) in the world frame.

    Examples
    --------
    >>> mats = world_frame_matrices(RobotParameters.paper(), (0.2, 0.2, 0.3), 0.0, 0.0)
    >>> mats.B.shape
    (3, 3)
    """
    theta = _finite_scalar("theta", theta)
    theta_dot = _finite_scalar("theta_dot", theta_dot)
    M2, C2, B2 = moving_frame_matrices(robot, radii, theta_dot)
    Rt = rotation(theta).T
    Rdot = rotation_rate(theta, theta_dot)
    return ModelMatrices(M2 @ Rt, C2 @ Rt - M2 @ Rt @ Rdot @ Rt, B2)


def average_matrices(
    robot: RobotParameters, theta: float, theta_dot: float, *, frame: str = "world"
) -> ModelMatrices:
    """Eq. (11): the average model, every ``L_i = L_a = (D_in + D_out)/2``.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    theta, theta_dot : float
        Heading [rad] and rotation rate [rad/s] of the average model.
    frame : {"world", "moving"}
        ``"world"`` gives ``(M_a, C_a, B_a)`` of eq. (11); ``"moving"`` gives
        ``(M2a, C2a, B_a)``.

    Returns
    -------
    ModelMatrices
        ``M2``, ``C2``, ``B2`` of eq. (11) at the average radius.

    Examples
    --------
    >>> mats = average_matrices(RobotParameters.paper(), 0.0, 0.0)
    >>> mats.M.shape
    (3, 3)
    """
    radii = np.full(robot.n_wheels, robot.L_average)
    if frame == "world":
        return world_frame_matrices(robot, radii, theta, theta_dot)
    if frame == "moving":
        return moving_frame_matrices(robot, radii, theta_dot)
    raise ValueError(f"frame must be 'world' or 'moving'; got {frame!r}")


def velocity_derivative(
    robot: RobotParameters,
    radii: Radii,
    velocity: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
) -> np.ndarray:
    """``Vdot = M2^-1 (B2 u - C2 V)`` [m/s^2, m/s^2, rad/s^2] of eq. (9).

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    radii : sequence of float or ContactMode
        Contact radii [m].
    velocity : array_like, shape (3,)
        ``V_M = (vx, vy, omega)`` [m/s, m/s, rad/s].
    u : array_like, shape (N,)
        Motor voltages [V].

    Returns
    -------
    ndarray, shape (3,)
        ``Vdot`` [m/s^2, m/s^2, rad/s^2].

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> velocity_derivative(p, (0.25, 0.25, 0.25), [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]).tolist()
    [0.0, 0.0, 0.0]
    """
    V = np.asarray(velocity, dtype=float)
    if V.shape != (3,):
        raise ValueError(f"velocity has the wrong shape; expected (3,) instead of {V.shape}")
    u_arr = np.asarray(u, dtype=float)
    if u_arr.shape != (robot.n_wheels,):
        raise ValueError(
            f"input u has the wrong shape; expected ({robot.n_wheels},) instead of {u_arr.shape}"
        )
    if not (np.all(np.isfinite(V)) and np.all(np.isfinite(u_arr))):
        raise ValueError("velocity and input must be finite")
    M2, C2, B2 = moving_frame_matrices(robot, radii, V[2])
    return np.linalg.solve(M2, B2 @ u_arr - C2 @ V)


def velocity_derivatives(
    robot: RobotParameters, radii: np.ndarray, velocity: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """:func:`velocity_derivative` at many points at once (eq. (9), batched).

    For analyses along a whole run; the radii are not checked to lie in ``[D_in, D_out]``
    (``M2`` is positive definite for any real radii).

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    radii : ndarray, shape (T, N)
        Contact radii at each point [m].
    velocity : ndarray, shape (T, 3)
        ``V_M`` at each point [m/s, m/s, rad/s].
    u : ndarray, shape (T, N)
        Motor voltages at each point [V].

    Returns
    -------
    ndarray, shape (T, 3)
        ``Vdot`` at each point [m/s^2, m/s^2, rad/s^2].

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> L = np.full((4, 3), p.L_average)
    >>> velocity_derivatives(p, L, np.zeros((4, 3)), np.ones((4, 3))).shape
    (4, 3)
    """
    L, V, U = (np.asarray(a, dtype=float) for a in (radii, velocity, u))
    N = robot.n_wheels
    T = V.shape[0] if V.ndim == 2 else -1
    if V.shape != (T, 3) or L.shape != (T, N) or U.shape != (T, N):
        raise ValueError(
            f"expected radii (T, {N}), velocity (T, 3), u (T, {N}); "
            f"got {L.shape}, {V.shape}, {U.shape}"
        )
    if not (np.all(np.isfinite(L)) and np.all(np.isfinite(V)) and np.all(np.isfinite(U))):
        raise ValueError("radii, velocity and input must be finite")
    J = np.empty((T, N, 3))
    J[:, :, :2] = robot.directions
    J[:, :, 2] = L
    JtJ = J.transpose(0, 2, 1) @ J
    M = np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * JtJ
    rhs = robot.p2 * np.einsum("tni,tn->ti", J, U) - robot.p1 * np.einsum("tij,tj->ti", JtJ, V)
    rhs[:, 0] += robot.m * V[:, 2] * V[:, 1]  # -C2's Coriolis block: -m omega S V
    rhs[:, 1] -= robot.m * V[:, 2] * V[:, 0]
    return np.linalg.solve(M, rhs[:, :, None])[:, :, 0]


def filippov_velocity_derivative(
    robot: RobotParameters,
    radii: Radii,
    velocity: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
) -> np.ndarray:
    """``Vdot`` of Filippov's continuation on the switching surfaces (docs/model.md §6).

    A wheel whose radius lies strictly between ``D_in`` and ``D_out`` slides, and ``radii``
    holds its equivalent radius ``L*``. Filippov's velocity rate is the multilinear convex
    combination of the corner modes' rates (each sliding wheel at ``D_in`` or ``D_out``) with
    weight ``lambda = (D_out - L*)/(D_out - D_in)`` on a wheel's ``D_in`` corner: the
    combination whose shaft rates ``(d_i . v + L_i omega)/R`` vanish. Without sliding wheels it
    is :func:`velocity_derivative`.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    radii : sequence of float or ContactMode
        Contact radii [m]; ``L*`` for the sliding wheels.
    velocity : array_like, shape (3,)
        ``V_M = (vx, vy, omega)`` [m/s, m/s, rad/s].
    u : array_like, shape (N,)
        Motor voltages [V].

    Returns
    -------
    ndarray, shape (3,)
        ``Vdot`` [m/s^2, m/s^2, rad/s^2].
    """
    L = _radii_array(radii, robot)
    lo, hi = robot.D_in, robot.D_out
    sliding = np.nonzero((L > lo) & (L < hi))[0]
    weight_in = (hi - L[sliding]) / (hi - lo)
    out = np.zeros(3)
    for corner in itertools.product((True, False), repeat=sliding.size):
        take_in = np.array(corner, dtype=bool)
        radii_c = L.copy()
        radii_c[sliding] = np.where(take_in, lo, hi)
        weight = float(np.prod(np.where(take_in, weight_in, 1.0 - weight_in)))
        if weight:
            out += weight * velocity_derivative(robot, radii_c, velocity, u)
    return out
