"""The velocity box, its vertices and the Jacobians of the velocity dynamics there."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .contact import contact_modes
from .linearization import default_envelope, mode_radii
from .parameters import U_MAX, RobotParameters

__all__ = ["VelocityBox", "envelope_box", "jacobian", "steady_translation", "vertex_jacobians"]

_S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
_E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class VelocityBox:
    """``|vx|, |vy| <= v_bar`` [m/s], ``|omega| <= w_bar`` [rad/s], ``|u_i| <= u_max`` [V].

    Attributes
    ----------
    v_bar : float
        Bound of each moving-frame velocity component [m/s], >= 0.
    w_bar : float
        Bound of the rotation rate [rad/s], >= 0.
    u_max : float
        Bound of each motor voltage [V], > 0 (used by the perturbation bound only).
    """

    v_bar: float
    w_bar: float
    u_max: float = U_MAX

    def __post_init__(self) -> None:
        for name in ("v_bar", "w_bar", "u_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise ValueError(f"{name} must be a number; got {value!r}")
            if not math.isfinite(value) or value < 0 or (name == "u_max" and value == 0):
                raise ValueError(
                    f"{name} must be finite and {'positive' if name == 'u_max' else '>= 0'}; "
                    f"got {value!r}"
                )
            if value > 1e3:
                raise ValueError(f"{name} = {value!r} is not a physical bound (at most 1e3)")

    def vertices(self) -> np.ndarray:
        """The eight vertices ``(vx, vy, omega)`` (fewer where a bound is 0).

        Returns
        -------
        ndarray, shape (k, 3)
            Distinct vertices.
        """
        sides = [
            (-self.v_bar, self.v_bar) if self.v_bar > 0 else (0.0,),
            (-self.v_bar, self.v_bar) if self.v_bar > 0 else (0.0,),
            (-self.w_bar, self.w_bar) if self.w_bar > 0 else (0.0,),
        ]
        return np.array(list(itertools.product(*sides)), dtype=float)

    def contains(self, V: np.ndarray, *, tol: float = 1e-12) -> np.ndarray:
        """Whether velocities ``V`` (shape (..., 3)) lie in the box.

        Parameters
        ----------
        V : ndarray, shape (..., 3)
            Moving-frame velocities ``(vx, vy, omega)`` [m/s, m/s, rad/s].
        tol : float
            Slack on each bound, relative to it.

        Returns
        -------
        ndarray of bool
            One flag per velocity.
        """
        V = np.asarray(V, dtype=float)
        lim = np.array([self.v_bar, self.v_bar, self.w_bar]) * (1 + tol) + tol
        return np.all(np.abs(V) <= lim, axis=-1)

    def scaled(self, factor: float) -> VelocityBox:
        """The box with both velocity bounds times ``factor`` (same ``u_max``).

        Parameters
        ----------
        factor : float
            Positive scale.

        Returns
        -------
        VelocityBox
            The scaled box.
        """
        return VelocityBox(self.v_bar * factor, self.w_bar * factor, self.u_max)


def envelope_box(robot: RobotParameters, u_max: float = U_MAX) -> VelocityBox:
    """The box of the average model's steady motions: ``v_bar`` = its largest steady speed
    in any direction, ``w_bar`` = its largest steady rotation rate under ``|u_i| <= u_max``.

    Not an invariant set: the detailed robot's steady motions reach beyond it (at
    ``u = (24, -24, 0)`` V the paper's robot settles at ``v_y = 1.825`` m/s, above ``v_bar =
    1.58``), and nothing keeps trajectories in it. The box that does is
    :func:`omni_analysis.lmi.default_box`.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u_max : float
        Motor voltage limit [V].

    Returns
    -------
    VelocityBox
        The box.

    Examples
    --------
    >>> from omni_analysis.model import envelope_box
    >>> box = envelope_box(RobotParameters.paper())
    >>> round(box.v_bar, 2), round(box.w_bar, 2), box.u_max
    (1.58, 6.32, 24.0)
    """
    v_bar, w_bar = default_envelope(robot, u_max)
    return VelocityBox(float(v_bar), float(w_bar), float(u_max))


def steady_translation(robot: RobotParameters, u_max: float = U_MAX) -> tuple[float, float]:
    """Largest ``|v_x|`` and ``|v_y|`` of the detailed robot's steady translations.

    In a steady translation (``omega = 0``, ``V' = 0``) every traction force vanishes, so
    each wheel's speed ``d_i . v`` is ``p2 u_i / p1``: the steady translations are the polygon
    ``|d_i . v| <= p2 u_max / p1``, whatever the contact radii. Two linear programs give its
    extents.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u_max : float
        Motor voltage limit [V].

    Returns
    -------
    tuple of float
        ``(largest |v_x|, largest |v_y|)`` [m/s].

    Examples
    --------
    >>> from omni_analysis.model import steady_translation
    >>> [round(v, 2) for v in steady_translation(RobotParameters.paper())]
    [1.58, 1.83]
    """
    limit = robot.p2 * u_max / robot.p1
    d = robot.directions
    A = np.vstack([d, -d])
    b = np.full(A.shape[0], limit)
    out = []
    for axis in (0, 1):
        cost = -np.eye(2)[axis]
        res = scipy.optimize.linprog(cost, A_ub=A, b_ub=b, bounds=[(None, None)] * 2)
        out.append(float(-res.fun))
    return out[0], out[1]


def jacobian(robot: RobotParameters, radii: tuple[float, ...], V: np.ndarray) -> np.ndarray:
    """``d Vdot / d V`` of eq. (9) at velocity ``V`` with contact radii ``radii``.

    ``-M2^-1 (p1 J^T J + m omega S + m (S V) e3^T)``: affine in ``V``, independent of ``u``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    radii : sequence of float
        Contact radius of each wheel [m].
    V : ndarray, shape (3,)
        Moving-frame velocity ``(vx, vy, omega)`` [m/s, m/s, rad/s].

    Returns
    -------
    ndarray, shape (3, 3)
        The Jacobian [1/s].

    Examples
    --------
    >>> from omni_analysis.model.velocity_box import jacobian
    >>> J = jacobian(RobotParameters.paper(), (0.25, 0.25, 0.25), np.zeros(3))
    >>> bool(np.all(np.linalg.eigvals(J).real < 0))  # at rest: the viscous and back-emf damping
    True
    """
    J = np.column_stack([robot.directions, np.asarray(radii, dtype=float)])
    JtJ = J.T @ J
    M = np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * JtJ
    dC = robot.p1 * JtJ + robot.m * V[2] * _S + robot.m * np.outer(_S @ V, _E3)
    return -np.linalg.solve(M, dC)


def vertex_jacobians(
    robot: RobotParameters, box: VelocityBox, which: str = "modes"
) -> list[np.ndarray]:
    """The Jacobians at every vertex of the box, for every mode or the average model.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox
        The velocity box.
    which : {"modes", "average"}
        Every contact mode (``2^N`` radii sets) or the average model alone.

    Returns
    -------
    list of ndarray
        ``len(radii sets) * len(vertices)`` Jacobians.

    Examples
    --------
    >>> from omni_analysis.model import envelope_box, vertex_jacobians
    >>> p = RobotParameters.paper()
    >>> len(vertex_jacobians(p, envelope_box(p)))  # 8 modes x 8 vertices
    64
    """
    if which not in ("modes", "average"):
        raise ValueError(f"which must be 'modes' or 'average'; got {which!r}")
    if not isinstance(box, VelocityBox):
        raise ValueError(f"box must be a VelocityBox; got {type(box).__name__}")
    radii = (
        [mode_radii(robot, "average")]
        if which == "average"
        else [m.radii for m in contact_modes(robot)]
    )
    return [jacobian(robot, L, v) for L in radii for v in box.vertices()]
