"""Linearisation of the contact modes (eq. 9) and the non-rotating LTI models (docs/model.md §7).

In the moving frame the velocity dynamics of one mode are ``V_dot = f(V, u) =
M2^-1 (B2 u - C2(omega) V)`` with ``C2(omega) V = p1 J^T J V + m*omega*S V``. A steady motion
with constant ``V_M = V0`` needs the trim input ``u0 = B2^+ C2(omega0) V0`` (least norm with
more than three wheels), and about it the Jacobians are exact and analytic::

    A = -M2^-1 (p1 J^T J + m*omega0*S + m*(S V0) e3^T),    B = M2^-1 B2.

With ``omega == 0`` the velocity dynamics are LTI in each mode (§7): ``A = -M2^-1 p1 J^T J``.
"""

from __future__ import annotations

from collections.abc import Sequence

import control
import numpy as np

from .contact import ContactMode, contact_mode
from .dynamics import moving_frame_matrices, rotation
from .parameters import RobotParameters
from .systems import input_names

__all__ = [
    "default_envelope",
    "linearize_mode",
    "mode_radii",
    "nonrotating_lti",
    "trim_input",
    "velocity_jacobians",
]

_S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
VELOCITY_STATES = ["vx", "vy", "omega"]


def mode_radii(robot: RobotParameters, mode: int | str | ContactMode) -> tuple[float, ...]:
    """Contact radii of a mode, or of the average model for ``mode="average"``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    mode : int, str or ContactMode
        Table I mode (``3``, ``"mode:3"``, a :class:`ContactMode`) or ``"average"``.

    Returns
    -------
    tuple of float
        The contact radius of each wheel [m].

    Examples
    --------
    >>> mode_radii(RobotParameters.paper(), 2)
    (0.2, 0.2, 0.3)
    """
    if isinstance(mode, str) and mode == "average":
        return (robot.L_average,) * robot.n_wheels
    return contact_mode(robot, mode).radii


def _label(mode: int | str | ContactMode, robot: RobotParameters) -> str:
    if isinstance(mode, str) and mode == "average":
        return "average"
    return f"mode_{contact_mode(robot, mode).index}"


def _velocity(velocity: Sequence[float] | np.ndarray) -> np.ndarray:
    V0 = np.asarray(velocity, dtype=float)
    if V0.shape != (3,):
        raise ValueError(
            f"velocity has the wrong shape; expected (3,) = (vx, vy, omega) instead of {V0.shape}"
        )
    if not np.all(np.isfinite(V0)):
        raise ValueError(f"velocity must be finite; got {V0.tolist()}")
    return V0


def trim_input(
    robot: RobotParameters, mode: int | str | ContactMode, velocity: Sequence[float] | np.ndarray
) -> np.ndarray:
    """Voltages that hold the steady motion ``V_M = velocity`` in a mode: ``B2^+ C2 V0`` [V].

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    mode : int, str or ContactMode
        Table I mode or ``"average"``.
    velocity : array_like, shape (3,)
        ``(vx, vy, omega)`` [m/s, m/s, rad/s].

    Returns
    -------
    ndarray, shape (N,)
        The trim voltages ``u0`` [V].

    Examples
    --------
    >>> u0 = trim_input(RobotParameters.paper(), 3, (0.2, 0.0, 0.0))  # volts for steady motion
    >>> u0.shape
    (3,)
    """
    V0 = _velocity(velocity)
    _, C2, B2 = moving_frame_matrices(robot, mode_radii(robot, mode), V0[2])
    return np.linalg.lstsq(B2, C2 @ V0, rcond=None)[0]


def velocity_jacobians(
    robot: RobotParameters,
    mode: int | str | ContactMode,
    velocity: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of :func:`linearize_mode` as arrays, without building the system.

    For analyses that linearise many times (the envelope map: hundreds of linearisations).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    mode : int, str or ContactMode
        Table I mode (or ``"average"`` for eq. 11).
    velocity : array_like, shape (3,)
        Operating point ``V0`` [m/s, m/s, rad/s].

    Returns
    -------
    tuple of ndarray
        ``A`` (3, 3) and ``B`` (3, N) of the velocity dynamics about ``V0``.
    """
    V0 = _velocity(velocity)
    M2, C2, B2 = moving_frame_matrices(robot, mode_radii(robot, mode), V0[2])
    Minv = np.linalg.inv(M2)
    dC = C2 + robot.m * np.outer(_S @ V0, [0.0, 0.0, 1.0])
    return -Minv @ dC, Minv @ B2


def linearize_mode(
    robot: RobotParameters,
    mode: int | str | ContactMode,
    *,
    velocity: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
) -> control.StateSpace:
    """Velocity dynamics of one mode linearised about a steady motion, with its trim.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    mode : int, str or ContactMode
        Table I mode (or ``"average"`` for eq. 11).
    velocity : array_like, shape (3,)
        Operating point ``V0 = (vx, vy, omega)`` [m/s, m/s, rad/s], held by the trim input.

    Returns
    -------
    control.StateSpace
        States and outputs ``vx, vy, omega``, inputs ``u1..uN``; deviations from the operating
        point. The attribute ``operating_point`` (a :class:`control.OperatingPoint`) holds
        ``V0`` and the trim voltages ``u0``.

    Examples
    --------
    >>> lin = linearize_mode(RobotParameters.paper(), 3, velocity=(0.2, 0.0, 0.5))
    >>> lin.nstates, lin.ninputs, bool(np.all(np.linalg.eigvals(lin.A).real < 0))
    (3, 3, True)
    """
    V0 = _velocity(velocity)
    A, B = velocity_jacobians(robot, mode, V0)
    N = robot.n_wheels
    sys = control.ss(
        A,
        B,
        np.eye(3),
        np.zeros((3, N)),
        states=VELOCITY_STATES,
        inputs=input_names(N),
        outputs=VELOCITY_STATES,
        name=f"{_label(mode, robot)}_lin",
    )
    u0 = trim_input(robot, mode, V0)
    sys.operating_point = control.OperatingPoint(V0.copy(), u0, V0.copy())
    return sys


def nonrotating_lti(
    robot: RobotParameters,
    mode: int | str | ContactMode,
    *,
    form: str = "velocity",
    heading: float = 0.0,
) -> control.StateSpace:
    """The LTI model of a mode without rotation (docs/model.md §7).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    mode : int, str or ContactMode
        Table I mode or ``"average"``.
    form : {"velocity", "full"}
        ``"velocity"``: states ``vx, vy, omega`` with ``A = -M2^-1 p1 J^T J``,
        ``B = M2^-1 B2``. ``"full"``: states ``x, y, theta, vx, vy, omega`` with
        ``q_dot = R(heading) V`` — exact while the heading stays at ``heading``, the
        linearisation about it otherwise.
    heading : float
        The fixed heading of the full form [rad].

    Returns
    -------
    control.StateSpace
        With named states, inputs ``u1..uN`` and the states as outputs.

    Examples
    --------
    >>> sys = nonrotating_lti(RobotParameters.paper(), 1)  # mode 1, velocity form
    >>> bool(np.all(np.linalg.eigvals(sys.A).real < 0))
    True
    """
    radii = mode_radii(robot, mode)
    M2, C2, B2 = moving_frame_matrices(robot, radii, 0.0)
    Av = -np.linalg.solve(M2, C2)
    Bv = np.linalg.solve(M2, B2)
    N = robot.n_wheels
    name = f"{_label(mode, robot)}_nonrotating"
    if form == "velocity":
        return control.ss(
            Av,
            Bv,
            np.eye(3),
            np.zeros((3, N)),
            states=VELOCITY_STATES,
            inputs=input_names(N),
            outputs=VELOCITY_STATES,
            name=name,
        )
    if form != "full":
        raise ValueError(f"form must be 'velocity' or 'full'; got {form!r}")
    if not np.isfinite(heading):
        raise ValueError(f"heading must be finite [rad]; got {heading!r}")
    A = np.zeros((6, 6))
    A[:3, 3:] = rotation(float(heading))
    A[3:, 3:] = Av
    B = np.vstack([np.zeros((3, N)), Bv])
    states = ["x", "y", "theta", *VELOCITY_STATES]
    return control.ss(
        A,
        B,
        np.eye(6),
        np.zeros((6, N)),
        states=states,
        inputs=input_names(N),
        outputs=states,
        name=name + "_full",
    )


def default_envelope(robot: RobotParameters, u_max: float) -> tuple[float, float]:
    """Largest speed [m/s] and rotation rate [rad/s] the average model holds with ``|u| <= u_max``.

    Speed: the worst direction of pure translation; rotation rate: pure rotation.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u_max : float
        Motor voltage limit [V].

    Returns
    -------
    tuple of float
        ``(speed [m/s], rotation rate [rad/s])``.

    Examples
    --------
    >>> v, w = default_envelope(RobotParameters.paper(), 24.0)
    >>> round(float(v), 2), round(float(w), 2)
    (1.58, 6.32)
    """
    dirs = np.linspace(0.0, 2.0 * np.pi, 72, endpoint=False)
    per_speed = max(
        np.abs(trim_input(robot, "average", (np.cos(d), np.sin(d), 0.0))).max() for d in dirs
    )
    per_rate = np.abs(trim_input(robot, "average", (0.0, 0.0, 1.0))).max()
    # a hair inside, so that the trim at the envelope itself is within u_max despite round-off
    inside = 1.0 - 1e-12
    return inside * u_max / per_speed, inside * u_max / per_rate
