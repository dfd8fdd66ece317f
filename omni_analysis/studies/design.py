"""Design studies the paper leaves open: unknown wheel angles, design maps, the best radius.

- :func:`wheel_angle_study`: the paper's results rest on ``phi(0) = 0``; the initial shaft
  angles of a real robot are unknown. Monte-Carlo over ``phi(0)`` uniform on one period of the
  contact law gives the distributions of the average model's error, the sliding time and the
  switch counts, and where ``phi(0) = 0`` falls among them. The same runs give, for every
  constant radius ``L`` between ``D_in`` and ``D_out``, the error of the model with that
  radius (``simulate(model="constant:L")``): the best ``L`` of each draw and of the paper's
  ``phi(0) = 0``, and the robust ``L`` that minimises the 95th percentile or the worst case
  over the draws, each found by a bounded 1-D optimisation (:mod:`.design_radius`) to 0.1 mm,
  with the kinematic choice (the constant radius that best matches the wheel speeds) beside.

The maps of the design (a Monte-Carlo over ``phi(0)`` in every cell) are in
:mod:`.design_maps`, the global sensitivity in :mod:`.sensitivity`.

The error is the largest distance between the detailed model's position and the compared
model's over the run, both driven by the paper's open-loop input (the average model's inverse
dynamics), on a 10 ms grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.references import inverse_dynamics_input, paper_case
from ..simulation.driver import simulate
from ..simulation.results import sample
from .design_radius import (
    COMPARISON_TIME,
    RadiusChoice,
    comparison_grid,
    constant_trajectory,
    kinematic_radius,
    minimise,
    position_error,
    rms_position_error,
)
from .statistics import draws_for_precision, quantile_estimate, worst_estimate

__all__ = ["WheelAngleStudy", "distribution_summary", "wheel_angle_study"]

#: the velocity errors each draw records, in this order
VELOCITY_ERRORS = ("vx", "vy", "omega", "speed")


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
    best_radii, best_errors : ndarray, shape (n,)
        The best constant radius of each draw [m], to 0.1 mm (:func:`.design_radius.minimise`),
        and the largest position error of the model with it [m].
    robust : dict
        ``{"p95": RadiusChoice, "max": RadiusChoice}``: the radius minimising that statistic
        of the error over the draws, to 0.1 mm.
    paper_choice : RadiusChoice
        The best radius of the paper's run (``phi(0) = 0``) and the kinematic radius of that
        run, with their errors (largest and RMS) against the average's.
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
    best_radii: np.ndarray
    best_errors: np.ndarray
    robust: dict[str, RadiusChoice]
    paper_choice: RadiusChoice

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
        """The best constant radius of each draw [m], to 0.1 mm."""
        return self.best_radii

    def robust_radius(self, statistic: str = "p95") -> tuple[float, float]:
        """The radius minimising the 95th percentile (``"p95"``) or the worst (``"max"``).

        Parameters
        ----------
        statistic : {"p95", "max"}
            The statistic of the error over the draws.

        Returns
        -------
        tuple of float
            ``(L, value of the statistic at L)`` [m, m], ``L`` to 0.1 mm.
        """
        if statistic not in self.robust:
            raise ValueError(f"statistic must be 'p95' or 'max'; got {statistic!r}")
        choice = self.robust[statistic]
        return choice.radius, choice.error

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
            out[key] = distribution_summary(getattr(self, key))
        out["paper_phi0"] = dict(self.paper)
        best = self.best_radius
        own = self.best_errors
        median_best = quantile_estimate(best, 50)
        out["best_radius"] = {
            "median": median_best.value,
            "median_ci95": [median_best.low, median_best.high],
            "min": float(best.min()),
            "max": float(best.max()),
            "error_reduction_median": float(np.median(1.0 - own / self.position_error)),
        }
        for stat in ("p95", "max"):
            choice = self.robust[stat]
            out[f"robust_radius_{stat}"] = choice.summary()
        out["paper_phi0_radius"] = self.paper_choice.summary()
        out["average_radius"] = self.average_radius
        out["worst_velocity_error"] = self.worst_velocity_error()
        out["worst_heading_error"] = float(self.heading_error.max())
        return out


def distribution_summary(samples: Any) -> dict[str, Any]:
    """Median and 95th percentile with their bootstrap 95 % intervals, the worst and the
    percentile it exceeds with 95 % confidence, the draws, and the draws a ±5 % 95th
    percentile would take (an estimate).

    Parameters
    ----------
    samples : array_like
        The draws.

    Returns
    -------
    dict
        ``median``, ``median_ci95``, ``p95``, ``p95_ci95``, ``max``,
        ``max_exceeds_percentile``, ``min``, ``draws``, ``draws_for_5pct_p95``.
    """
    v = np.asarray(samples, dtype=float)
    median, p95 = quantile_estimate(v, 50), quantile_estimate(v, 95)
    worst, level = worst_estimate(v)
    return {
        "median": median.value,
        "median_ci95": [median.low, median.high],
        "p95": p95.value,
        "p95_ci95": [p95.low, p95.high],
        "max": worst.value,
        "max_exceeds_percentile": level,
        "min": float(v.min()),
        "draws": int(v.size),
        "draws_for_5pct_p95": draws_for_precision(p95, 0.05),
    }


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
    grid = comparison_grid()
    u = inverse_dynamics_input(robot, ref)
    avg = sample(simulate(robot, u, COMPARISON_TIME, model="average", timepts=grid), grid)[:6]
    radii = np.linspace(robot.D_in, robot.D_out, n_radii)
    track = _Tracks(robot, u, grid)
    const = [track(float(L)) for L in radii]
    rng = np.random.default_rng(seed)
    phis = rng.uniform(0.0, 2.0 * robot.sector_width, (draws, robot.n_wheels))
    rows = [_measure(robot, u, grid, phi, avg) for phi in phis]
    paths = np.array([r["path"] for r in rows])
    err = np.array([r["error"] for r in rows])
    sld = np.array([r["sliding"] for r in rows])
    sw = np.array([r["switches"] for r in rows])
    motion = np.array([r["motion"] for r in rows])
    by_radius = np.array([[position_error(x, c) for c in const] for x in paths])
    best = [
        minimise(lambda L, x=x: position_error(x, track(L)), radii, by_radius[k])
        for k, x in enumerate(paths)
    ]
    robust = {
        stat: _robust_choice(stat, paths, by_radius, radii, track, err, rows)
        for stat in ("p95", "max")
    }
    zero = _measure(robot, u, grid, np.zeros(robot.n_wheels), avg)
    paper = {
        "position_error": zero["error"],
        "sliding_time": zero["sliding"],
        "switches": float(zero["switches"]),
        "position_error_rank": _percentile_rank(err, zero["error"]),
        "sliding_time_rank": _percentile_rank(sld, zero["sliding"]),
        "switches_rank": _percentile_rank(sw, zero["switches"]),
    }
    return WheelAngleStudy(
        name=ref.name,
        wheel_angles=phis,
        position_error=err,
        sliding_time=sld,
        switches=sw,
        paper=paper,
        radii=radii,
        error_by_radius=by_radius,
        average_radius=robot.L_average,
        velocity_error=motion[:, 1:],
        heading_error=motion[:, 0],
        best_radii=np.array([b[0] for b in best]),
        best_errors=np.array([b[1] for b in best]),
        robust=robust,
        paper_choice=_run_choice(zero, avg, radii, const, track),
    )


class _Tracks:
    """The constant-radius model's paths, each radius run once."""

    def __init__(self, robot: RobotParameters, u: Any, grid: np.ndarray) -> None:
        self.robot, self.u, self.grid = robot, u, grid
        self.runs: dict[float, np.ndarray] = {}

    def __call__(self, radius: float) -> np.ndarray:
        key = float(radius)
        if key not in self.runs:
            if len(self.runs) >= 256:  # the memory of 256 paths of 30 s: about 12 MB
                self.runs.clear()
            self.runs[key] = constant_trajectory(self.robot, self.u, self.grid, key)
        return self.runs[key]


def _measure(
    robot: RobotParameters, u: Any, grid: np.ndarray, phi: np.ndarray, avg: np.ndarray
) -> dict[str, Any]:
    """One draw: the detailed run's path, the average's errors, sliding, switches."""
    det = simulate(robot, u, COMPARISON_TIME, wheel_angles=phi, timepts=grid)
    x = sample(det, grid)[:6]
    e = np.abs(x - avg)
    return {
        "path": x[:2],
        "error": position_error(x[:2], avg),
        "rms_average": rms_position_error(x[:2], avg),
        "sliding": float(sum(s.duration for s in det.sliding)),
        "switches": sum(det.switch_counts),
        "motion": np.array([*e[2:6].max(axis=1), float(np.hypot(e[3], e[4]).max())]),
        "kinematic_radius": kinematic_radius(det, grid),
    }


def _robust_choice(
    stat: str,
    paths: np.ndarray,
    by_radius: np.ndarray,
    radii: np.ndarray,
    track: _Tracks,
    err: np.ndarray,
    rows: list[dict[str, Any]],
) -> RadiusChoice:
    """The radius minimising the statistic of the draws' errors, to 0.1 mm."""

    def errors(L: float) -> np.ndarray:
        return np.array([position_error(x, track(L)) for x in paths])

    def objective(L: float) -> float:
        return float(_statistic(errors(L), stat))

    radius, value, evaluations = minimise(objective, radii, _statistic(by_radius, stat))
    kinematic = float(np.mean([r["kinematic_radius"] for r in rows]))
    intervals: tuple[Any, Any] = (None, None)
    if stat == "p95":
        at, avg = quantile_estimate(errors(radius), 95), quantile_estimate(err, 95)
        intervals = ((at.low, at.high), (avg.low, avg.high))
    return RadiusChoice(
        f"{stat} over the draws",
        radius,
        value,
        float(_statistic(err, stat)),
        None,
        None,
        kinematic,
        objective(kinematic),
        evaluations,
        *intervals,
    )


def _run_choice(
    run: dict[str, Any],
    avg: np.ndarray,
    radii: np.ndarray,
    const: list[np.ndarray],
    track: _Tracks,
) -> RadiusChoice:
    """The best radius of one run (its largest error), its RMS error, the kinematic radius."""
    path = run["path"]
    on_grid = np.array([position_error(path, c) for c in const])
    radius, value, evaluations = minimise(lambda L: position_error(path, track(L)), radii, on_grid)
    kinematic = run["kinematic_radius"]
    return RadiusChoice(
        "largest error of the run",
        radius,
        value,
        run["error"],
        rms_position_error(path, track(radius)),
        run["rms_average"],
        kinematic,
        position_error(path, track(kinematic)),
        evaluations,
    )
