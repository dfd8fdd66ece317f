"""The perturbation term ``g(t)`` of eq. (12) and a worst-case bound over the modes.

Eq. (12) writes the detailed model as the average model plus ``g``. With both models evaluated
at the same state and input, ``g`` is the difference of the world-frame accelerations, and a
rotation preserves the Euclidean norm (docs/model.md §8)::

    g = R(theta) (V_dot_detailed - V_dot_average),    ||g|| = ||V_dot_d - V_dot_a||
    V_dot_s - V_dot_a = -(M2_s^-1 C2_s(omega) - M2_a^-1 C2_a(omega)) V
                        + (M2_s^-1 B2_s - M2_a^-1 B2_a) u

so for every radius vector ``L`` in a set ``S``::

    ||g|| <= max_{L in S} ( ||dA_L(omega)||_2 ||V||_2 + ||dB_L||_2 ||u||_2 ).

The set ``S`` holds the ``2^N`` contact modes and, because a sliding wheel runs on its
equivalent radius between ``D_in`` and ``D_out``, a grid of intermediate radii as well. Units
are mixed (m/s^2 and rad/s^2): the report gives each component as well as the norm.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..model.dynamics import moving_frame_matrices, velocity_derivatives
from ..model.parameters import RobotParameters
from ..simulation.results import SimulationResult
from .open_loop import OpenLoopStudy

__all__ = [
    "PerturbationBound",
    "PerturbationStudy",
    "perturbation_bound",
    "perturbation_study",
]


@dataclass(frozen=True)
class PerturbationStudy(Plottable):
    """``g(t)`` of eq. (12) along a detailed simulation.

    Figure: ``.plot()`` draws ``"perturbation"``.

    Attributes
    ----------
    time : ndarray
        Times [s] (the simulation's output grid).
    g : ndarray, shape (3, M)
        World-frame ``g = (g_x, g_y, g_theta)`` [m/s^2, m/s^2, rad/s^2].
    norm : ndarray
        ``||g||`` (mixed units, as the paper writes it).
    bound : ndarray
        The worst-case bound of :func:`perturbation_bound` at each time's ``|V|``, ``omega``
        and ``|u|``.
    """

    __repr__ = short_repr

    time: np.ndarray
    g: np.ndarray
    norm: np.ndarray
    bound: np.ndarray

    @property
    def max_norm(self) -> float:
        """Largest ``||g||``."""
        return float(self.norm.max())

    @property
    def max_component(self) -> np.ndarray:
        """Largest ``|g|`` per component [m/s^2, m/s^2, rad/s^2]."""
        return np.abs(self.g).max(axis=1)

    @property
    def rms_component(self) -> np.ndarray:
        """RMS of ``g`` per component over the grid."""
        return np.sqrt(np.mean(self.g**2, axis=1))

    @property
    def bound_ratio(self) -> float:
        """Smallest ``bound / ||g||`` over the trace (>= 1 means the bound holds)."""
        mask = self.norm > 0
        return float(np.min(self.bound[mask] / self.norm[mask])) if mask.any() else np.inf


@dataclass(frozen=True)
class PerturbationBound:
    """Worst case of ``||g||`` over a set of contact radii.

    With ``dA_L(omega) = dA0_L + omega dS_L`` (``dS_L = m (M2_L^-1 - M2_a^-1) S``)::

        ||g|| <= max_L (||dA0_L|| + |omega| ||dS_L||) * ||V|| + max_L ||dB_L|| * ||u||

    Attributes
    ----------
    params : RobotParameters
        The robot.
    radii : ndarray, shape (K, N)
        The radius vectors the maximum runs over (modes and intermediate radii).
    a : ndarray, shape (K,)
        ``||dA0_L||_2`` [1/s].
    b : ndarray, shape (K,)
        ``||dS_L||_2`` [-] (multiplies ``|omega|``).
    dB_norm : float
        ``max_L ||M2_L^-1 B2_L - M2_a^-1 B2_a||_2`` [(m/s^2)/V].
    """

    __repr__ = short_repr

    params: RobotParameters
    radii: np.ndarray
    a: np.ndarray
    b: np.ndarray
    dB_norm: float

    def velocity_gain(self, omega: float | np.ndarray) -> np.ndarray:
        """``max_L (||dA0_L|| + |omega| ||dS_L||)`` [1/s] at each ``omega``.

        Parameters
        ----------
        omega : float or array_like
            Rotation rate(s) [rad/s].

        Returns
        -------
        ndarray
            The gain at each rotation rate [1/s].
        """
        w = np.abs(np.asarray(omega, dtype=float))
        return (self.a + self.b * w[..., None]).max(axis=-1)

    def __call__(
        self, speed: float | np.ndarray, omega: float | np.ndarray, u_norm: float | np.ndarray
    ) -> np.ndarray:
        """Bound on ``||g||`` for speed ``|v|`` [m/s], rotation rate [rad/s], ``||u||`` [V].

        Parameters
        ----------
        speed : float or array_like
            Translational speed ``sqrt(vx^2 + vy^2)`` [m/s].
        omega : float or array_like
            Rotation rate [rad/s].
        u_norm : float or array_like
            Euclidean norm of the motor voltages [V].
        """
        sp, om, un = np.broadcast_arrays(
            np.asarray(speed, float), np.asarray(omega, float), np.asarray(u_norm, float)
        )
        return self.velocity_gain(om) * np.hypot(sp, om) + self.dB_norm * un


def perturbation_bound(robot: RobotParameters, *, grid: int = 5) -> PerturbationBound:
    """The worst-case bound over every mode and a grid of intermediate (sliding) radii.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    grid : int
        Radii per wheel on ``[D_in, D_out]`` (``grid >= 2``; 2 means the ``2^N`` modes only).
        Intermediate radii cover wheels sliding with their equivalent radius.

    Returns
    -------
    PerturbationBound
        The bound as a function of speed, rotation rate and input norm.

    Examples
    --------
    >>> from omni_analysis.studies import perturbation_bound
    >>> bound = perturbation_bound(RobotParameters.paper())
    >>> bool(bound.velocity_gain(0.0) > 0)
    True
    """
    if isinstance(grid, bool) or not isinstance(grid, int) or grid < 2:
        raise ValueError(f"grid must be an integer >= 2; got {grid!r}")
    values = np.linspace(robot.D_in, robot.D_out, grid)
    radii = np.array(list(itertools.product(values, repeat=robot.n_wheels)))
    La = np.full(robot.n_wheels, robot.L_average)
    S = np.zeros((3, 3))
    S[0, 1], S[1, 0] = -robot.m, robot.m
    M2a, C2a, B2a = moving_frame_matrices(robot, La, 0.0)
    A0a, Sa, Ba = (np.linalg.solve(M2a, X) for X in (C2a, S, B2a))
    a, b, dB = [], [], 0.0
    for L in radii:
        M2, C2, B2 = moving_frame_matrices(robot, L, 0.0)
        a.append(np.linalg.norm(np.linalg.solve(M2, C2) - A0a, 2))
        b.append(np.linalg.norm(np.linalg.solve(M2, S) - Sa, 2))
        dB = max(dB, float(np.linalg.norm(np.linalg.solve(M2, B2) - Ba, 2)))
    return PerturbationBound(robot, radii, np.array(a), np.array(b), dB)


def perturbation_study(
    result: SimulationResult | OpenLoopStudy, bound: PerturbationBound | None = None
) -> PerturbationStudy:
    """``g(t)`` along a detailed simulation (or an open-loop study's detailed run).

    Parameters
    ----------
    result : SimulationResult or OpenLoopStudy
        A detailed-model simulation; its contact radii (``L*`` while sliding), states and
        inputs give ``g`` at every output time, with the vector field of the sliding model
        that produced it (``result.sliding_model``).
    bound : PerturbationBound, optional
        The bound to evaluate alongside; default :func:`perturbation_bound` of its robot.

    Returns
    -------
    PerturbationStudy
        ``g(t)``, its norm and the bound at every output time.
    """
    res = result.detailed if isinstance(result, OpenLoopStudy) else result
    p = res.params
    if bound is None:
        bound = perturbation_bound(p)
    La = np.full((res.time.size, p.n_wheels), p.L_average)
    V = res.states[3:6].T
    d = res.velocity_derivative() - velocity_derivatives(p, La, V, res.inputs.T).T
    c, s = np.cos(res.states[2]), np.sin(res.states[2])
    g = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]])  # rotation(theta) @ d
    speed = np.hypot(res.states[3], res.states[4])
    b = bound(speed, res.states[5], np.linalg.norm(res.inputs, axis=0))
    return PerturbationStudy(res.time.copy(), g, np.linalg.norm(g, axis=0), b)
