"""The paper's models as python-control nonlinear I/O systems (:func:`control.nlsys`).

All systems share one state layout (docs/model.md §4)::

    x, y, theta, vx, vy, omega, phi1, ..., phiN

with ``(x, y, theta)`` the pose in the world frame [m, m, rad], ``(vx, vy, omega) = V_M`` the
velocity in the moving frame [m/s, m/s, rad/s] and ``phi_i`` the wheel shaft angles [rad]
(eq. 7: ``phi_dot = J_M V_M / R``). Inputs ``u1..uN`` are motor voltages [V]. Outputs are the
states followed by the contact radii ``L1..LN`` [m].

Robot parameters travel through python-control's ``params=`` mechanism: every system carries
the fields of :class:`~omni_analysis.RobotParameters` as its default ``params`` (``m``, ``Iv``,
..., ``psi``, ``switches_per_turn``), so ``control.input_output_response(sys, T, U, X0,
params={"m": 40.0})`` simulates a heavier robot. Overridden values are validated like the
dataclass. Keys the model does not know are ignored, as python-control does for interconnected
systems whose parameters are shared.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from .contact import ContactMode, contact_mode, contact_radius
from .dynamics import moving_frame_matrices
from .parameters import SCALAR_FIELDS, RobotParameters

if TYPE_CHECKING:  # python-control is imported when a system is built, not before
    import control

__all__ = [
    "average_system",
    "input_names",
    "mode_system",
    "output_names",
    "robot_from_params",
    "state_names",
    "switched_system",
]


def state_names(n_wheels: int = 3) -> list[str]:
    """State names of every system: ``x, y, theta, vx, vy, omega, phi1..phiN``.

    Parameters
    ----------
    n_wheels : int
        Number of wheels N.

    Returns
    -------
    list of str
        ``x, y, theta, vx, vy, omega, phi1..phiN``.

    Examples
    --------
    >>> state_names(3)
    ['x', 'y', 'theta', 'vx', 'vy', 'omega', 'phi1', 'phi2', 'phi3']
    """
    return ["x", "y", "theta", "vx", "vy", "omega"] + [f"phi{i}" for i in range(1, n_wheels + 1)]


def input_names(n_wheels: int = 3) -> list[str]:
    """Input names: motor voltages ``u1..uN`` [V].

    Parameters
    ----------
    n_wheels : int
        Number of wheels N.

    Returns
    -------
    list of str
        ``u1..uN``.

    Examples
    --------
    >>> input_names(3)
    ['u1', 'u2', 'u3']
    """
    return [f"u{i}" for i in range(1, n_wheels + 1)]


def output_names(n_wheels: int = 3) -> list[str]:
    """Output names: the states, then the contact radii ``L1..LN`` [m].

    Parameters
    ----------
    n_wheels : int
        Number of wheels N.

    Returns
    -------
    list of str
        The state names followed by ``L1..LN``.

    Examples
    --------
    >>> output_names(3)[-3:]
    ['L1', 'L2', 'L3']
    """
    return state_names(n_wheels) + [f"L{i}" for i in range(1, n_wheels + 1)]


def _system_params(robot: RobotParameters) -> dict[str, Any]:
    out: dict[str, Any] = {name: getattr(robot, name) for name in SCALAR_FIELDS}
    out["psi"] = robot.psi
    out["switches_per_turn"] = robot.switches_per_turn
    return out


@lru_cache(maxsize=256)
def _robot_cached(items: tuple[tuple[str, Any], ...]) -> RobotParameters:
    return RobotParameters(**dict(items))


def robot_from_params(params: Mapping[str, Any]) -> RobotParameters:
    """The :class:`RobotParameters` described by a system's ``params`` dict (validated, cached).

    Parameters
    ----------
    params : mapping
        A system's parameter dict: the fields of :class:`RobotParameters` (extra keys are
        ignored).

    Returns
    -------
    RobotParameters
        ``base`` with the overrides in ``params`` applied (validated).
    """
    names = (*SCALAR_FIELDS, "psi", "switches_per_turn")
    try:
        items = tuple((k, params[k]) for k in names)
    except KeyError as exc:
        raise ValueError(
            f"system parameters lack {exc.args[0]!r}; expected all of {names}"
        ) from exc
    items = tuple((k, tuple(v) if k == "psi" else v) for k, v in items)
    return _robot_cached(items)


def _check_xu(x: np.ndarray, u: np.ndarray, n_wheels: int) -> None:
    if x.shape != (6 + n_wheels,):
        raise ValueError(
            f"state has the wrong shape; expected ({6 + n_wheels},) instead of {x.shape}"
        )
    if u.shape != (n_wheels,):
        raise ValueError(f"input has the wrong shape; expected ({n_wheels},) instead of {u.shape}")


def _state_derivative(
    x: np.ndarray, u: np.ndarray, radii: np.ndarray, robot: RobotParameters
) -> np.ndarray:
    """Eqs. (2), (9), (7): pose rate, velocity rate, shaft rates for fixed contact radii."""
    theta, V = x[2], x[3:6]
    M2, C2, B2 = moving_frame_matrices(robot, radii, V[2])
    c, s = np.cos(theta), np.sin(theta)
    dx = np.empty_like(x)
    dx[0] = c * V[0] - s * V[1]
    dx[1] = s * V[0] + c * V[1]
    dx[2] = V[2]
    dx[3:6] = np.linalg.solve(M2, B2 @ u - C2 @ V)
    dx[6:] = (robot.directions @ V[:2] + radii * V[2]) / robot.R
    return dx


def _make_system(
    radii_of: RadiiRule, robot: RobotParameters, extra: dict[str, Any], name: str
) -> control.NonlinearIOSystem:
    N = robot.n_wheels
    updfcn, outfcn = _functions(radii_of)
    import control

    return control.nlsys(
        updfcn,
        outfcn,
        inputs=input_names(N),
        outputs=output_names(N),
        states=state_names(N),
        params={**_system_params(robot), **extra},
        name=name,
    )


def _check_params(robot: RobotParameters) -> None:
    if not isinstance(robot, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")


def _mode_radii(x: np.ndarray, p: Mapping[str, Any], robot: RobotParameters) -> np.ndarray:
    outer = contact_mode(robot, int(p["mode"])).outer
    return np.where(outer, robot.D_out, robot.D_in)


def _average_radii(x: np.ndarray, p: Mapping[str, Any], robot: RobotParameters) -> np.ndarray:
    return np.full(robot.n_wheels, robot.L_average)


def _switched_radii(x: np.ndarray, p: Mapping[str, Any], robot: RobotParameters) -> np.ndarray:
    return np.asarray(contact_radius(robot, x[6:]), dtype=float)


RadiiRule = Callable[[np.ndarray, Mapping[str, Any], RobotParameters], np.ndarray]


def _functions(radii_of: RadiiRule) -> tuple[Callable[..., np.ndarray], Callable[..., np.ndarray]]:
    """Update and output functions ``(t, x, u, params)`` for a rule choosing the radii."""

    def update(t: float, x: np.ndarray, u: np.ndarray, p: Mapping[str, Any]) -> np.ndarray:
        robot = robot_from_params(p)
        _check_xu(x, u, robot.n_wheels)
        return _state_derivative(x, u, radii_of(x, p, robot), robot)

    def output(t: float, x: np.ndarray, u: np.ndarray, p: Mapping[str, Any]) -> np.ndarray:
        robot = robot_from_params(p)
        return np.concatenate([x, radii_of(x, p, robot)])

    return update, output


def mode_system(
    robot: RobotParameters, mode: int | str | ContactMode, *, name: str | None = None
) -> control.NonlinearIOSystem:
    """One contact mode of Table I as a smooth nonlinear system with fixed radii.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters (become the system's default ``params``; the mode number is the
        ``"mode"`` entry).
    mode : int, str or ContactMode
        Table I mode number (1..2**N), ``"mode:K"``, or a mode from :func:`contact_modes`.
    name : str, optional
        System name; default ``"mode_K"``.

    Returns
    -------
    control.NonlinearIOSystem
        States ``x, y, theta, vx, vy, omega, phi1..phiN``; inputs ``u1..uN`` [V]; outputs the
        states and ``L1..LN``.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> sys = mode_system(p, 1)
    >>> sys.nstates, sys.ninputs
    (9, 3)
    >>> dx = sys.dynamics(0.0, np.zeros(9), [1.0, 1.0, 1.0])
    >>> bool(dx[5] > 0)  # equal voltages spin the robot
    True
    """
    _check_params(robot)
    m = contact_mode(robot, mode)
    return _make_system(_mode_radii, robot, {"mode": m.index}, name or f"mode_{m.index}")


def average_system(robot: RobotParameters, *, name: str = "average") -> control.NonlinearIOSystem:
    """The average model, eq. (11): every contact radius is ``L_a = (D_in + D_out)/2``.

    The shaft angles are integrated with ``J_M(L_a)`` so the state layout matches the other
    systems; they do not feed back into the dynamics.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        The average model, named signals.

    Examples
    --------
    >>> sys = average_system(RobotParameters.paper())
    >>> sys.output_labels[-3:]
    ['L1', 'L2', 'L3']
    """
    _check_params(robot)
    return _make_system(_average_radii, robot, {}, name)


def switched_system(robot: RobotParameters, *, name: str = "switched") -> control.NonlinearIOSystem:
    """The detailed switched model, eqs. (2), (7), (9): ``L_i`` chosen from ``phi_i`` each call.

    The right-hand side is discontinuous: the contact radius of wheel i jumps when ``phi_i``
    crosses a switching angle ``pi/8 + k*pi/4`` (docs/model.md §3). It works with every
    python-control tool (``input_output_response``, ``linearize`` away from a switching angle,
    interconnections), but a variable-step integrator handed a discontinuous right-hand side
    cannot locate the switches: it rejects steps around each one until the step is tiny, so it
    is slow and its accuracy is limited near switches. Where a switching surface is attractive
    (a wheel reversing while the robot rotates, docs/model.md §6) no crossing solution exists and
    it grinds through a chattering sequence. For simulation use :func:`omni_analysis.simulate`,
    which locates every switch by root finding and slides on attractive surfaces.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        The switched model, named signals.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> sys = switched_system(p)
    >>> x = np.zeros(9)
    >>> dx_mode8 = mode_system(p, 8).dynamics(0, x, [1, 2, 3])  # phi = 0: all outer
    >>> bool(np.allclose(sys.dynamics(0, x, [1, 2, 3]), dx_mode8))
    True
    """
    _check_params(robot)
    return _make_system(_switched_radii, robot, {}, name)
