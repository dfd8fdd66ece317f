"""The cascade law's certified region checked by simulation from its boundary."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..certify.attraction import CascadeRegion
from ..control.tracking import CascadeLaw, cascade_tracking
from ..model.parameters import U_MAX, RobotParameters
from ..simulation.driver import simulate
from ..simulation.results import SimulationResult

__all__ = ["RegionCheck", "region_check", "region_errors"]

#: the normalised quantities a run from the boundary is checked on, in this order
MEASURES = ("velocity", "position", "heading", "voltage")


@dataclass(frozen=True)
class RegionCheck(Plottable):
    """Runs of the continuous cascade law from the boundary of its certified region.

    Figure: ``.plot()`` draws ``"usage"``.

    Attributes
    ----------
    region : CascadeRegion
        The region checked.
    worst : dict of str to float
        Over every run and every integrator step, the largest of ``||e||_P / r_e``
        (``"velocity"``), ``||e_p|| / r_p``, ``|e_theta| / r_theta`` and ``max |u_i| /
        u_max``: at most 1 (up to the runs' stated accuracy) where the region holds.
    final : dict of str to float
        The same at the end of the runs (largest over runs).
    starts : int
        Runs, each from a different boundary point and random wheel angles.
    t_final : float
        Length of each run [s].
    saturated : float
        Longest time any run spent with a saturated voltage [s].
    """

    __repr__ = short_repr

    region: CascadeRegion
    worst: dict[str, float]
    final: dict[str, float]
    starts: int
    t_final: float
    saturated: float

    @property
    def holds(self) -> bool:
        """Every run stayed in the region (a relative 1e-6 for the runs' accuracy) and no
        voltage saturated."""
        return self.saturated == 0.0 and all(v <= 1.0 + 1e-6 for v in self.worst.values())

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            ``worst``, ``final``, the runs, ``holds``.
        """
        return {
            "worst": dict(self.worst),
            "final": dict(self.final),
            "starts": self.starts,
            "t_final": self.t_final,
            "saturated": self.saturated,
            "holds": self.holds,
        }


def region_errors(region: CascadeRegion, res: SimulationResult) -> np.ndarray:
    """The normalised measures of :data:`MEASURES` at every output time of a cascade run.

    Parameters
    ----------
    region : CascadeRegion
        The region (its reference, ``P``, ``k_p`` and radii).
    res : SimulationResult
        A run of the cascade law on the region's reference.

    Returns
    -------
    ndarray, shape (4, len(res.time))
        ``||e||_P / r_e``, ``||e_p|| / r_p``, ``|e_theta| / r_theta``, ``max |u_i| / u_max``.
    """
    ref, t, X = region.reference, res.time, res.states
    eq = ref.pose(t) - X[:3]
    eq[2] = np.remainder(eq[2] + math.pi, 2.0 * math.pi) - math.pi
    law = CascadeLaw(res.params, ref, "average", region.K, region.kp)
    unused = np.zeros((X.shape[0] - 6, t.size))  # radii: the average-model law ignores them
    e = law.commands(t, X[:6], unused)[0].T - X[3:6]  # the law's own V_c, minus V
    return np.array(
        [
            np.sqrt(np.einsum("it,ij,jt->t", e, region.P, e)) / region.velocity_radius,
            np.hypot(eq[0], eq[1]) / region.position_radius,
            np.abs(eq[2]) / region.heading_radius,
            np.abs(res.inputs).max(axis=0) / U_MAX,
        ]
    )


def _boundary_start(
    robot: RobotParameters, region: CascadeRegion, k: int, starts: int, rng: np.random.Generator
) -> np.ndarray:
    """A state on the region's boundary: the pose error at full radius in direction
    ``2 pi k / starts`` (heading error +- its radius), the velocity error on the ellipsoid's
    boundary (its extreme points along each axis first, then random directions)."""
    ref = region.reference
    a = 2.0 * math.pi * k / starts
    eq = np.array(
        [
            region.position_radius * math.cos(a),
            region.position_radius * math.sin(a),
            region.heading_radius * (1.0 if k % 2 == 0 else -1.0),
        ]
    )
    Pinv = np.linalg.inv(region.P)
    if k < 6:  # the ellipsoid's points of largest +-e_x, +-e_y, +-e_omega
        j, sign = k // 2, 1.0 if k % 2 == 0 else -1.0
        e = sign * Pinv[:, j] / math.sqrt(Pinv[j, j])
    else:
        d = rng.normal(size=3)
        e = np.linalg.solve(np.linalg.cholesky(region.P).T, d / np.linalg.norm(d))
    e = e * region.velocity_radius
    q = ref.pose(0.0) - eq
    world = ref.pose_rate(0.0) + region.kp * eq
    c, s = math.cos(q[2]), math.sin(q[2])
    Vc = np.array([c * world[0] + s * world[1], -s * world[0] + c * world[1], world[2]])
    phi = rng.uniform(0.0, 2.0 * robot.sector_width, robot.n_wheels)
    return np.concatenate([q, Vc - e, phi])


def region_check(
    robot: RobotParameters,
    region: CascadeRegion,
    *,
    starts: int = 12,
    t_final: float = 10.0,
    seed: int = 0,
) -> RegionCheck:
    """Simulate the continuous cascade law from ``starts`` points of the region's boundary.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    region : CascadeRegion
        A verified region (:func:`omni_analysis.certify.cascade_region`).
    starts : int
        Runs (1 to 1,000).
    t_final : float
        Length of each run [s] (> 0, at most 600).
    seed : int
        Seed of the random wheel angles and directions.

    Returns
    -------
    RegionCheck
        The largest normalised errors over the runs.

    Examples
    --------
    >>> from omni_analysis.certify import cascade_region
    >>> from omni_analysis.control import synthesize_velocity_feedback
    >>> from omni_analysis.studies import region_check
    >>> p = RobotParameters.paper()
    >>> fb = synthesize_velocity_feedback(p)
    >>> region = cascade_region(p, paper_case(1), fb, intervals=16, grid=3)  # coarse: fast
    >>> region_check(p, region, starts=2, t_final=1.0).holds
    True
    """
    if not region.verified:
        raise ValueError("region must be verified (cascade_region found none)")
    if isinstance(starts, bool) or not isinstance(starts, int) or not 1 <= starts <= 1000:
        raise ValueError(f"starts must be an integer from 1 to 1000; got {starts!r}")
    if not (isinstance(t_final, (int, float)) and 0.0 < t_final <= 600.0):
        raise ValueError(f"t_final must be in (0, 600] s; got {t_final!r}")
    law = cascade_tracking(robot, region.reference, region.K, kp=region.kp)
    rng = np.random.default_rng(seed)
    worst, final = np.zeros(4), np.zeros(4)
    saturated = 0.0
    for k in range(starts):
        x0 = _boundary_start(robot, region, k, starts, rng)
        res = simulate(robot, None, t_final, initial_state=x0, controller=law, saturation=U_MAX)
        m = region_errors(region, res)
        worst, final = np.maximum(worst, m.max(axis=1)), np.maximum(final, m[:, -1])
        saturated = max(saturated, float(res.time_saturated))
    return RegionCheck(
        region,
        dict(zip(MEASURES, map(float, worst), strict=True)),
        dict(zip(MEASURES, map(float, final), strict=True)),
        starts,
        float(t_final),
        saturated,
    )
