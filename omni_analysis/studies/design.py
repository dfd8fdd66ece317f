"""Design studies the paper leaves open: unknown wheel angles, design maps, the best radius.

- :func:`wheel_angle_study`: the paper's results rest on ``phi(0) = 0``; the initial shaft
  angles of a real robot are unknown. Monte-Carlo over ``phi(0)`` uniform on one period of the
  contact law gives the distributions of the average model's error, the sliding time and the
  switch counts, and where ``phi(0) = 0`` falls among them. The same runs give, for every
  constant radius ``L`` between ``D_in`` and ``D_out``, the error of the model with that
  radius (``simulate(model="constant:L")``): the best ``L`` of each draw, and the robust ``L``
  that minimises the 95th percentile or the worst case over the draws.
- :func:`design_map`: the average model's error on a grid of two design or motion variables
  (``D_in/D_out`` at a fixed mean radius, speed, rotation rate, switches per turn), at
  ``phi(0) = 0``.

The error is the largest distance between the detailed model's position and the compared
model's over the run, both driven by the paper's open-loop input (the average model's inverse
dynamics), on a 10 ms grid.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.references import CircleReference, inverse_dynamics_input, paper_case
from ..simulation.driver import simulate
from ..simulation.errors import SimulationError
from ..simulation.results import sample

__all__ = [
    "DesignMap",
    "WheelAngleStudy",
    "design_map",
    "paper_design_maps",
    "wheel_angle_study",
]

T_FINAL = 30.0
#: the velocity errors each draw records, in this order
VELOCITY_ERRORS = ("vx", "vy", "omega", "speed")


def _grid(t_final: float) -> np.ndarray:
    return np.linspace(0.0, t_final, round(t_final / 0.01) + 1)


def _position_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]).max())


def _percentile_rank(values: np.ndarray, x: float) -> float:
    return float(np.mean(values <= x) * 100.0)


@dataclass(frozen=True)
class WheelAngleStudy(Plottable):
    """Monte-Carlo over the initial wheel angles of one reference.

    Figures: ``.plot(kind)`` with kind ``"distribution"``, ``"radius"`` (the first is the default).

    Attributes
    ----------
    name : str
        The reference, e.g. ``"case 1"``.
    wheel_angles : ndarray, shape (n, N)
        The draws [rad], uniform on ``[0, 2 w)`` (``w`` the sector width).
    position_error, sliding_time, switches : ndarray, shape (n,)
        Per draw: the average model's largest position error [m], the time with some wheel
        sliding [s] and the number of contact switches.
    paper : dict
        The same three at ``phi(0) = 0`` and their percentile ranks among the draws.
    radii : ndarray, shape (K,)
        Constant radii compared [m], from ``D_in`` to ``D_out``.
    error_by_radius : ndarray, shape (n, K)
        Largest position error of the constant-radius model against each draw [m].
    average_radius : float
        The average model's radius ``(D_in + D_out)/2`` [m].
    velocity_error : ndarray, shape (n, 4)
        Per draw: the average model's largest ``|e_vx|``, ``|e_vy|`` [m/s], ``|e_omega|``
        [rad/s] and planar speed error [m/s] (:data:`VELOCITY_ERRORS`).
    heading_error : ndarray, shape (n,)
        Per draw: the average model's largest heading error [rad].
    """

    __repr__ = short_repr

    name: str
    wheel_angles: np.ndarray
    position_error: np.ndarray
    sliding_time: np.ndarray
    switches: np.ndarray
    paper: dict[str, float]
    radii: np.ndarray
    error_by_radius: np.ndarray
    average_radius: float
    velocity_error: np.ndarray
    heading_error: np.ndarray

    def worst_velocity_error(self) -> dict[str, float]:
        """The largest velocity error over the draws, per component of
        :data:`VELOCITY_ERRORS`.

        Returns
        -------
        dict of str to float
            ``{"vx", "vy"}`` [m/s], ``"omega"`` [rad/s], ``"speed"`` [m/s].
        """
        worst = self.velocity_error.max(axis=0)
        return {k: float(v) for k, v in zip(VELOCITY_ERRORS, worst, strict=True)}

    @property
    def best_radius(self) -> np.ndarray:
        """The best constant radius of each draw [m] (on the ``radii`` grid)."""
        return np.asarray(self.radii[np.argmin(self.error_by_radius, axis=1)])

    def robust_radius(self, statistic: str = "p95") -> tuple[float, float]:
        """The radius minimising the 95th percentile (``"p95"``) or the worst (``"max"``).

        Parameters
        ----------
        statistic : {"p95", "max"}
            The statistic of the error over the draws.

        Returns
        -------
        tuple of float
            ``(L, value of the statistic at L)`` [m, m].
        """
        stat = _statistic(self.error_by_radius, statistic)
        k = int(np.argmin(stat))
        return float(self.radii[k]), float(stat[k])

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Draws, distributions (median, 95th percentile, worst), the paper's point and its
            ranks, best and robust radii and the errors they give against the average's.
        """
        out: dict[str, Any] = {"name": self.name, "draws": len(self.position_error)}
        for key in ("position_error", "sliding_time", "switches"):
            v = np.asarray(getattr(self, key), dtype=float)
            out[key] = {
                "median": float(np.median(v)),
                "p95": float(np.percentile(v, 95)),
                "max": float(v.max()),
                "min": float(v.min()),
            }
        out["paper_phi0"] = dict(self.paper)
        best = self.best_radius
        own = self.error_by_radius.min(axis=1)
        out["best_radius"] = {
            "median": float(np.median(best)),
            "min": float(best.min()),
            "max": float(best.max()),
            "error_reduction_median": float(np.median(1.0 - own / self.position_error)),
        }
        for stat in ("p95", "max"):
            L, value = self.robust_radius(stat)
            avg = float(_statistic(self.position_error[:, None], stat)[0])
            out[f"robust_radius_{stat}"] = {"radius": L, "error": value, "average_error": avg}
        out["average_radius"] = self.average_radius
        out["worst_velocity_error"] = self.worst_velocity_error()
        out["worst_heading_error"] = float(self.heading_error.max())
        return out


def _statistic(errors: np.ndarray, statistic: str) -> np.ndarray:
    if statistic == "p95":
        return np.asarray(np.percentile(errors, 95, axis=0))
    if statistic == "max":
        return np.asarray(errors.max(axis=0))
    raise ValueError(f"statistic must be 'p95' or 'max'; got {statistic!r}")


def wheel_angle_study(
    robot: RobotParameters,
    case: int,
    *,
    draws: int = 64,
    seed: int = 0,
    n_radii: int = 41,
) -> WheelAngleStudy:
    """Monte-Carlo over ``phi(0)`` for one of the paper's cases (30 s, its open-loop input).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    case : {1, 2}
        The paper's case.
    draws : int
        Number of random initial wheel-angle vectors (1 to 100,000).
    seed : int
        Seed of the draws.
    n_radii : int
        Constant radii compared, evenly from ``D_in`` to ``D_out`` (2 to 1,001).

    Returns
    -------
    WheelAngleStudy
        Distributions, the paper's point, and the errors of every constant radius.

    Examples
    --------
    >>> from omni_analysis.studies import wheel_angle_study
    >>> st = wheel_angle_study(RobotParameters.paper(), 1, draws=4)
    >>> st.wheel_angles.shape, st.position_error.shape
    ((4, 3), (4,))
    """
    if isinstance(draws, bool) or not isinstance(draws, int) or not 1 <= draws <= 100_000:
        raise ValueError(f"draws must be an integer from 1 to 100000; got {draws!r}")
    if isinstance(n_radii, bool) or not isinstance(n_radii, int) or not 2 <= n_radii <= 1001:
        raise ValueError(f"n_radii must be an integer from 2 to 1001; got {n_radii!r}")
    ref = paper_case(case)
    grid = _grid(T_FINAL)
    u = inverse_dynamics_input(robot, ref)
    avg = sample(simulate(robot, u, T_FINAL, model="average", timepts=grid), grid)[:6]
    radii = np.linspace(robot.D_in, robot.D_out, n_radii)
    const = [
        sample(simulate(robot, u, T_FINAL, model=f"constant:{float(L)!r}", timepts=grid), grid)[:2]
        for L in radii
    ]
    rng = np.random.default_rng(seed)
    phis = rng.uniform(0.0, 2.0 * robot.sector_width, (draws, robot.n_wheels))

    def measure(phi: np.ndarray) -> tuple[float, float, int, np.ndarray, np.ndarray]:
        det = simulate(robot, u, T_FINAL, wheel_angles=phi, timepts=grid)
        x = sample(det, grid)[:6]
        by_radius = np.array([_position_error(x[:2], c) for c in const])
        sliding = float(sum(s.duration for s in det.sliding))
        e = np.abs(x - avg)
        motion = np.array([*e[2:6].max(axis=1), float(np.hypot(e[3], e[4]).max())])
        return _position_error(x[:2], avg), sliding, sum(det.switch_counts), by_radius, motion

    rows = [measure(phi) for phi in phis]
    err = np.array([r[0] for r in rows])
    sld = np.array([r[1] for r in rows])
    sw = np.array([r[2] for r in rows])
    motion = np.array([r[4] for r in rows])
    e0, s0, n0, _, _ = measure(np.zeros(robot.n_wheels))
    paper = {
        "position_error": e0,
        "sliding_time": s0,
        "switches": float(n0),
        "position_error_rank": _percentile_rank(err, e0),
        "sliding_time_rank": _percentile_rank(sld, s0),
        "switches_rank": _percentile_rank(sw, n0),
    }
    return WheelAngleStudy(
        ref.name,
        phis,
        err,
        sld,
        sw,
        paper,
        radii,
        np.array([r[3] for r in rows]),
        robot.L_average,
        motion[:, 1:],
        motion[:, 0],
    )


@dataclass(frozen=True)
class DesignMap(Plottable):
    """The average model's error on a grid of two variables (``phi(0) = 0``).

    Figure: ``.plot()`` draws ``"map"``.

    Attributes
    ----------
    title : str
        What the map shows.
    x_name, y_name : str
        The variables, with units, for the axes.
    x, y : ndarray
        Their values.
    error : ndarray, shape (len(y), len(x))
        Largest position error of the average model [m]; NaN where the run failed.
    switches_per_s : ndarray, shape (len(y), len(x))
        Contact switches per second of the detailed model.
    failures : int
        Cells whose simulation failed (a budget or a Zeno pile-up).
    """

    __repr__ = short_repr

    title: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    error: np.ndarray
    switches_per_s: np.ndarray
    failures: int

    def summary(self) -> dict[str, Any]:
        """JSON-ready grid.

        Returns
        -------
        dict
            Axes, values, the error grid (None where failed) and the failures.
        """
        err = [[None if math.isnan(v) else float(v) for v in row] for row in self.error]
        return {
            "title": self.title,
            "x": {"name": self.x_name, "values": self.x.tolist()},
            "y": {"name": self.y_name, "values": self.y.tolist()},
            "position_error": err,
            "failures": self.failures,
        }


Cell = Callable[[float, float], tuple[RobotParameters, CircleReference]]


def design_map(
    title: str, x_name: str, x: np.ndarray, y_name: str, y: np.ndarray, cell: Cell
) -> DesignMap:
    """Evaluate the average model's error at every ``(x, y)``.

    Parameters
    ----------
    title : str
        The map's title.
    x_name : str
        Label of the horizontal axis.
    x : ndarray
        The horizontal axis' values.
    y_name : str
        Label of the vertical axis.
    y : ndarray
        The vertical axis' values.
    cell : callable
        ``cell(x, y) -> (params, reference)`` of one grid point.

    Returns
    -------
    DesignMap
        The grid of errors and switching rates.
    """
    grid = _grid(T_FINAL)
    err = np.full((len(y), len(x)), np.nan)
    rate = np.full((len(y), len(x)), np.nan)
    failures = 0
    for j, yv in enumerate(y):
        for i, xv in enumerate(x):
            params, ref = cell(float(xv), float(yv))
            u = inverse_dynamics_input(params, ref)
            try:
                det = simulate(params, u, T_FINAL, timepts=grid)
                avg = simulate(params, u, T_FINAL, model="average", timepts=grid)
            except SimulationError:
                failures += 1
                continue
            err[j, i] = _position_error(sample(det, grid)[:2], sample(avg, grid)[:2])
            rate[j, i] = sum(det.switch_counts) / T_FINAL
    return DesignMap(title, x_name, y_name, np.asarray(x), np.asarray(y), err, rate, failures)


def _with_ratio(robot: RobotParameters, ratio: float) -> RobotParameters:
    """``D_in/D_out = ratio`` at the same mean radius."""
    La = robot.L_average
    return robot.replace(D_in=2.0 * La * ratio / (1.0 + ratio), D_out=2.0 * La / (1.0 + ratio))


def paper_design_maps(robot: RobotParameters, size: int = 6) -> tuple[DesignMap, ...]:
    """The three maps of the design report (``size`` x ``size`` points each).

    - ``D_in/D_out`` (at the same mean radius) against the speed along Case 1's circle;
    - the rotation rate against the speed (the paper's design);
    - switches per shaft turn (Remark 1: other switch wheels) against ``D_in/D_out``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    size : int
        Points per axis (2 to 24).

    Returns
    -------
    tuple of DesignMap
        The three maps.
    """
    if isinstance(size, bool) or not isinstance(size, int) or not 2 <= size <= 24:
        raise ValueError(f"size must be an integer from 2 to 24; got {size!r}")
    base = paper_case(1)
    ratios = np.linspace(0.5, 0.95, size)
    speeds = np.linspace(0.25, 2.0, size) * base.radius * base.alpha
    betas = np.linspace(0.0, 2.0, size) * base.beta
    spts = np.unique(np.round(np.linspace(2, 16, size)).astype(int) * 2)

    def circle(speed: float, beta: float) -> CircleReference:
        return CircleReference(base.radius, speed / base.radius, beta, name="circle")

    return (
        design_map(
            "D_in/D_out at the same mean radius, against speed",
            "speed along the circle [m/s]",
            speeds,
            "D_in / D_out [-]",
            ratios,
            lambda v, r: (_with_ratio(robot, r), circle(v, base.beta)),
        ),
        design_map(
            "rotation rate against speed",
            "speed along the circle [m/s]",
            speeds,
            "rotation rate beta [rad/s]",
            betas,
            lambda v, b: (robot, circle(v, b)),
        ),
        design_map(
            "switches per shaft turn against D_in/D_out",
            "D_in / D_out [-]",
            ratios,
            "switches per shaft turn [-]",
            spts.astype(float),
            lambda r, s: (
                _with_ratio(robot, r).replace(switches_per_turn=int(s)),
                circle(base.radius * base.alpha, base.beta),
            ),
        ),
    )
