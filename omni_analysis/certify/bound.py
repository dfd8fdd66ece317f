"""A proven bound of the perturbation ``g`` and the detailed-vs-average error it implies.

``g = f(L, V, u) - f(L_a, V, u)`` is the difference of the velocity rates of eq. (9) with the
detailed radii ``L`` and with the average radius (docs/model.md §8). For fixed radii it is
affine in each of ``vx, vy, omega, u_1 .. u_N`` separately (the only products are
``omega * vx`` and ``omega * vy``), so every norm of it is convex along each coordinate and
its maximum over the box of velocities and inputs is attained at a vertex (§12).

- Radii at the corners of ``[D_in, D_out]^N`` (the contact modes) and Filippov sliding (a
  convex combination of the modes' rates, whose norm is at most the largest of theirs) are
  covered exactly by the vertex maximum over the modes.
- Equivalent-radius sliding puts a wheel's radius anywhere in ``[D_in, D_out]``. Over that
  continuum the bound is the maximum over a grid of radii plus a proven remainder: Taylor to
  first order at the grid point (the gradient in the radii, maximised over the vertices) plus
  a second-order term from global bounds that follow from ``M2 >= M1``.

With the average model contracting on the box at rate ``lambda`` in the metric ``P``, the
velocity error ``e = V_detailed - V_average`` of two runs with the same input and initial
velocity obeys ``||e(t)||_P <= (1 - exp(-lambda t)) sup||g||_P / lambda`` while both stay in
the box (``reset="continuous"``; the velocity jumps of ``reset="impact"`` are covered only
by the bound from a run's own ``g(t)``, :func:`omni_analysis.studies.error_bound_study`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.velocity_box import VelocityBox, vertex_jacobians
from .components import (
    TARGETS,
    ComponentBound,
    best_component,
    extreme_samples,
    pose_bounds,
)
from .contraction import ContractionCertificate

__all__ = ["BoxPerturbationBound", "ErrorBound", "box_perturbation_bound", "error_bound"]

RADII = ("modes", "continuum")


@dataclass(frozen=True)
class BoxPerturbationBound:
    """``sup ||g||`` over a box of velocities and inputs and a set of radii.

    Attributes
    ----------
    box : VelocityBox
        Velocities and inputs covered.
    radii : str
        ``"modes"`` (corners of the radius box: every mode, and Filippov sliding) or
        ``"continuum"`` (every ``L`` in ``[D_in, D_out]^N``: equivalent-radius sliding too).
    norm_P : float
        Bound of ``||g||_P = sqrt(g^T P g)`` (``nan`` without a metric).
    norm_2 : float
        Bound of the Euclidean norm (mixed units: m/s^2 and rad/s^2).
    components : tuple of float
        Bounds of ``|g_vx|, |g_vy|`` [m/s^2] and ``|g_omega|`` [rad/s^2].
    grid_maximum_P : float
        For ``"continuum"``: the maximum over the grid alone (the rest is the remainder).
    remainder_2 : float
        For ``"continuum"``: the proven remainder (Euclidean), 0 for ``"modes"``.
    P : ndarray or None
        The metric used.
    """

    __repr__ = short_repr

    box: VelocityBox
    radii: str
    norm_P: float
    norm_2: float
    components: tuple[float, float, float]
    grid_maximum_P: float
    remainder_2: float
    P: np.ndarray | None


def _mass(robot: RobotParameters, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Kinematic matrices (k, N, 3) and ``M2`` (k, 3, 3) of every radii set."""
    d = np.broadcast_to(robot.directions, (L.shape[0], *robot.directions.shape))
    J = np.concatenate([d, L[:, :, None]], axis=2)
    JtJ = J.transpose(0, 2, 1) @ J
    M = np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * JtJ
    return J, M


def _rates(robot: RobotParameters, L: np.ndarray, V: np.ndarray, U: np.ndarray) -> np.ndarray:
    """``f(L_k, V_j, U_l)`` for every radii set, velocity and input: shape (k, j, l, 3)."""
    J, M = _mass(robot, L)
    JtJ = J.transpose(0, 2, 1) @ J
    SV = np.column_stack([-V[:, 1], V[:, 0], np.zeros(len(V))])
    drift = -(robot.p1 * np.einsum("kab,jb->kja", JtJ, V) + robot.m * (V[:, 2:3] * SV)[None])
    push = robot.p2 * np.einsum("kna,ln->kla", J, U)
    rhs = drift[:, :, None, :] + push[:, None, :, :]  # (k, j, l, 3)
    k, j, l_ = rhs.shape[:3]
    out = np.linalg.solve(M, rhs.reshape(k, j * l_, 3).transpose(0, 2, 1))
    return out.transpose(0, 2, 1).reshape(k, j, l_, 3)


def _crude_bounds(robot: RobotParameters, box: VelocityBox) -> tuple[float, float, float]:
    """Global bounds over the box: ``||M2^-1||``, ``sup ||f||``, ``sup ||df/dL_i||``.

    From ``M2 >= M1`` (``p0 J^T J >= 0``), ``||J|| <= ||J||_F``, and
    ``||e3 j^T + j e3^T|| = |L_i| + ||j_i||`` for the derivative of ``J^T J`` in ``L_i``.
    """
    N = robot.n_wheels
    Dout = robot.D_out
    minv = 1.0 / min(robot.m, robot.Iv)
    norm_J = math.sqrt(N * (1.0 + Dout**2))
    norm_V = math.sqrt(2.0 * box.v_bar**2 + box.w_bar**2)
    sup_f = minv * (
        robot.p2 * norm_J * math.sqrt(N) * box.u_max
        + robot.p1 * norm_J**2 * norm_V
        + robot.m * box.w_bar * math.sqrt(2.0) * box.v_bar
    )
    d = Dout + math.sqrt(1.0 + Dout**2)
    sup_df = minv * (robot.p0 * d * sup_f + robot.p2 * box.u_max + robot.p1 * d * norm_V)
    return minv, sup_f, sup_df


def _remainder(robot: RobotParameters, box: VelocityBox, L: np.ndarray, spacing: float) -> float:
    """Proven bound of ``||f(L') - f(L)||_2`` for ``L`` on the grid, ``|L'_i - L_i| <= h/2``.

    Taylor to first order at the grid point (the gradient's norm is maximised over the
    vertices, where its multi-affine components peak) plus the second-order remainder with a
    global bound of the second derivatives.
    """
    N = robot.n_wheels
    minv, sup_f, sup_df = _crude_bounds(robot, box)
    norm_V = math.sqrt(2.0 * box.v_bar**2 + box.w_bar**2)
    d = robot.D_out + math.sqrt(1.0 + robot.D_out**2)
    # d2 f / dL_i dL_j: cross terms p0 (D_i df_j + D_j df_i); on the diagonal also
    # the derivative of D_i itself (2 e3 e3^T) times p0 f + p1 V
    off = minv * 2.0 * robot.p0 * d * sup_df
    diag = off + minv * 2.0 * (robot.p0 * sup_f + robot.p1 * norm_V)
    second = 0.5 * (N * diag + N * (N - 1) * off) * (spacing / 2.0) ** 2
    U = np.array(list(itertools.product((-box.u_max, box.u_max), repeat=N)))
    V = box.vertices()
    f = _rates(robot, L, V, U)  # (k, j, l, 3)
    J, M = _mass(robot, L)
    Minv = np.linalg.inv(M)
    e3 = np.array([0.0, 0.0, 1.0])
    grad = np.zeros(f.shape[:3])
    for i in range(N):  # d f / d L_i = M2^-1 (-p0 D_i f + p2 e3 u_i - p1 D_i V)
        ji = J[:, i, :]  # (k, 3)
        Di = e3[None, :, None] * ji[:, None, :] + ji[:, :, None] * e3[None, None, :]
        term = -robot.p0 * np.einsum("kab,kjlb->kjla", Di, f)
        term -= robot.p1 * np.einsum("kab,jb->kja", Di, V)[:, :, None, :]
        term += robot.p2 * U[None, None, :, i, None] * e3
        grad += np.linalg.norm(np.einsum("kab,kjlb->kjla", Minv, term), axis=-1)
    return float(grad.max()) * spacing / 2.0 + second


#: radius sets times input corners one sampling may evaluate (each at the box's 8 vertices):
#: 17 radii per wheel for 4 wheels, the grid the paper's robot is certified on
MAX_SAMPLES = 17**4 * 2**4
#: radii per wheel of the ``"continuum"`` grid when none is given, if ``MAX_SAMPLES`` allows
DEFAULT_GRID = 17


def continuum_grid(n_wheels: int, grid: int | None = None) -> int:
    """Radii per wheel of the ``"continuum"`` grid: ``grid``, or the default for ``N`` wheels.

    The default is the largest ``g <= 17`` with ``g**N * 2**N <= MAX_SAMPLES`` (radius sets
    times input corners), so that the sampling fits in memory at any wheel count; a coarser
    grid gives a larger proven remainder, never a false bound.

    Parameters
    ----------
    n_wheels : int
        ``N``.
    grid : int, optional
        A grid asked for (2 to 33), checked against the same cap.

    Returns
    -------
    int
        The grid.

    Examples
    --------
    >>> [continuum_grid(n) for n in (3, 4, 5, 6, 8)]
    [17, 17, 8, 5, 2]
    """
    if grid is None:
        g = DEFAULT_GRID
        while g > 2 and g**n_wheels * 2**n_wheels > MAX_SAMPLES:
            g -= 1
        grid = g
    if isinstance(grid, bool) or not isinstance(grid, int) or not 2 <= grid <= 33:
        raise ValueError(f"grid must be an integer from 2 to 33; got {grid!r}")
    if grid**n_wheels * 2**n_wheels > MAX_SAMPLES:
        raise ValueError(
            f"grid = {grid} radii per wheel for {n_wheels} wheels is {grid**n_wheels} radius "
            f"sets times {2**n_wheels} input corners, more than {MAX_SAMPLES} samples; give a "
            "smaller grid (or none: the largest that fits is chosen)"
        )
    return grid


def perturbation_samples(
    robot: RobotParameters, box: VelocityBox, radii: str = "modes", grid: int | None = None
) -> np.ndarray:
    """``g`` at every vertex of the velocity and input box, for every radii set.

    Every convex function of ``g`` (a norm, ``g^T P g``) takes its maximum over the box at one
    of these points (module docstring); for ``"continuum"`` a remainder must be added.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox
        Velocities and inputs.
    radii : {"modes", "continuum"}
        Corners of the radius box, or a grid of ``grid`` radii per wheel.
    grid : int, optional
        Radii per wheel of the ``"continuum"`` grid (:func:`continuum_grid`).

    Returns
    -------
    ndarray, shape (k, 3)
        The samples [m/s^2, m/s^2, rad/s^2].
    """
    if radii not in RADII:
        raise ValueError(f"radii must be one of {RADII}; got {radii!r}")
    N = robot.n_wheels
    if radii == "continuum":
        grid = continuum_grid(N, grid)
    elif 4**N > MAX_SAMPLES:
        raise ValueError(
            f"{N} wheels: the {2**N} contact modes times {2**N} input corners are more than "
            f"{MAX_SAMPLES} samples"
        )
    if radii == "modes":
        L = np.array(list(itertools.product((robot.D_in, robot.D_out), repeat=N)))
    else:
        axis = np.linspace(robot.D_in, robot.D_out, grid)
        L = np.array(list(itertools.product(axis, repeat=N)))
    U = np.array(list(itertools.product((-box.u_max, box.u_max), repeat=N)))
    V = box.vertices()
    g = _rates(robot, L, V, U) - _rates(robot, np.full((1, N), robot.L_average), V, U)
    return g.reshape(-1, 3)


def box_perturbation_bound(
    robot: RobotParameters,
    box: VelocityBox,
    *,
    P: np.ndarray | None = None,
    radii: str = "modes",
    grid: int | None = None,
    samples: np.ndarray | None = None,
) -> BoxPerturbationBound:
    """Proven ``sup ||g||`` over the box's velocities and inputs and the radii.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox
        Velocities ``|vx|, |vy| <= v_bar``, ``|omega| <= w_bar`` and inputs
        ``|u_i| <= u_max``.
    P : (3, 3) array, optional
        Metric of ``norm_P`` (e.g. the average model's contraction metric).
    radii : {"modes", "continuum"}
        Corners of the radius box, or every radius in ``[D_in, D_out]^N``.
    grid : int, optional
        Radii per wheel of the ``"continuum"`` grid (:func:`continuum_grid`: 17 up to 4
        wheels, coarser beyond).
    samples : ndarray, optional
        :func:`perturbation_samples` of the same arguments, if already computed.

    Returns
    -------
    BoxPerturbationBound
        The bounds.
    """
    if P is not None:
        P = np.asarray(P, dtype=float)
        if P.shape != (3, 3) or not np.all(np.isfinite(P)) or np.linalg.eigvalsh(P)[0] <= 0:
            raise ValueError("P must be a finite positive definite (3, 3) matrix")
    g = perturbation_samples(robot, box, radii, grid) if samples is None else samples
    peaks = np.abs(g).max(axis=0)
    norm_2 = float(np.linalg.norm(g, axis=1).max())
    norm_P = float(np.sqrt(np.einsum("ij,jk,ik->i", g, P, g).max())) if P is not None else math.nan
    grid_P = norm_P
    rem = 0.0
    if radii == "continuum":
        grid = continuum_grid(robot.n_wheels, grid)
        axis = np.linspace(robot.D_in, robot.D_out, grid)
        L = np.array(list(itertools.product(axis, repeat=robot.n_wheels)))
        rem = _remainder(robot, box, L, (robot.D_out - robot.D_in) / (grid - 1))
        norm_2 += rem
        peaks = peaks + rem
        if P is not None:
            norm_P += math.sqrt(float(np.linalg.eigvalsh(P)[-1])) * rem
    return BoxPerturbationBound(
        box,
        radii,
        norm_P,
        norm_2,
        (float(peaks[0]), float(peaks[1]), float(peaks[2])),
        grid_P,
        rem,
        P,
    )


@dataclass(frozen=True)
class ErrorBound(Plottable):
    """Certified bound of the velocity (and pose) error, detailed minus average model.

    Figure: ``.plot()`` draws ``"bounds"``.

    Valid while both runs' velocities stay in the box and their common input within
    ``u_max``, from the same initial velocity, under ``reset="continuous"`` (docs/model.md
    §12). Each component has its own metric, chosen by an LMI to make that component's bound
    smallest.

    Attributes
    ----------
    box : VelocityBox
        The box.
    radii : str
        ``"modes"`` (modes and Filippov sliding) or ``"continuum"`` (equivalent-radius too).
    components : dict of str to ComponentBound
        ``"vx"``, ``"vy"``, ``"omega"``, ``"speed"``.
    perturbation : BoxPerturbationBound
        The Euclidean ``g`` bound (for the record).
    n_solves : int
        LMI solves.
    """

    __repr__ = short_repr

    box: VelocityBox
    radii: str
    components: dict[str, ComponentBound]
    perturbation: BoxPerturbationBound
    n_solves: int

    @property
    def verified(self) -> bool:
        """Every component's metric was verified."""
        return all(c.verified for c in self.components.values())

    def pose_at(self, t: np.ndarray, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """Heading and position error bounds at times ``t`` [s].

        ``|e_theta(t)| <= int_0^t b_omega`` and ``||e_p(t)|| <= int_0^t (b_speed + speed
        |e_theta|)`` with ``speed`` a bound of the average run's speed [m/s] (``R(a) - R(b)``
        has norm at most ``|a - b|``).

        Parameters
        ----------
        t : ndarray
            Times [s] from the start of the run.
        speed : float
            A bound of the average run's speed [m/s].

        Returns
        -------
        tuple of ndarray
            ``(heading bound [rad], position bound [m])``.
        """
        return pose_bounds(self.components, t, speed)


def error_bound(
    robot: RobotParameters,
    contraction: ContractionCertificate,
    *,
    radii: str = "modes",
    grid: int | None = None,
) -> ErrorBound:
    """The certified detailed-vs-average error bound on the average model's contraction box.

    For each component (``vx``, ``vy``, ``omega``, the planar speed) and each rate
    ``lambda`` tried, an LMI finds the metric ``P`` in which the average model contracts at
    ``lambda`` on the box (every vertex Jacobian) and that makes
    ``sup ||g||_P * sqrt(lambda_max(E^T P^-1 E)) / lambda`` smallest; a golden-section search
    over ``lambda`` in ``(0, lambda_max)`` picks the rate. Every number is recomputed from
    the ``P`` found: the contraction LMIs with ``eigvalsh`` at every vertex, ``sup ||g||_P``
    over the vertex samples, ``P^-1``; the solver's objective is not used.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    contraction : ContractionCertificate
        A verified certificate with ``which="average"``: its box and rate (the largest
        ``lambda`` tried) are used.
    radii : {"modes", "continuum"}
        As in :func:`box_perturbation_bound` (``"continuum"`` for equivalent-radius sliding).
    grid : int, optional
        As in :func:`box_perturbation_bound`.

    Returns
    -------
    ErrorBound
        The bounds (valid under the conditions stated on :class:`ErrorBound`).
    """
    if contraction.which != "average" or not contraction.verified:
        raise ValueError(
            "error_bound needs a verified contraction certificate of the average model"
        )
    box = contraction.box
    samples = perturbation_samples(robot, box, radii, grid)
    pert = box_perturbation_bound(robot, box, radii=radii, grid=grid, samples=samples)
    g = extreme_samples(samples)
    mats = vertex_jacobians(robot, box, "average")
    comps: dict[str, ComponentBound] = {}
    n = 0
    for name in TARGETS:
        comps[name], used = best_component(name, mats, g, pert.remainder_2, contraction.decay_rate)
        n += used
    return ErrorBound(box, radii, comps, pert, n)
