"""Global sensitivity of the average model's error: Sobol' indices over the design space.

The paper's closing question: how do the trajectory and the mechanical design influence the
average model's error? :func:`sensitivity_study` answers it with Sobol' indices (SALib:
Saltelli's sampling on a scrambled Sobol' sequence, the Saltelli 2010 first-order and Jansen
total-order estimators, bootstrap 95 % intervals) of the largest position error of the
average model against the detailed one over 30 s of a circle, with the variables in groups:

- ``D_in/D_out`` at the robot's mean radius, and the mean radius itself (the design);
- the speed along the circle and the rotation rate (the trajectory);
- mass and inertia (the body), switches per shaft turn (the wheel mechanism);
- the initial wheel angles, all of them one group (chance).

The error spans about two orders of magnitude over this space, so the variance of the error
itself is dominated by its largest values; the study gives the indices of ``log(error)``
(its relative variations, the headline) and of the error [m], both from the same runs.

The sample grows (``N`` doubling, each run kept: the first rows of Saltelli's sample of
``2 N`` are the sample of ``N``) until the leading total indices are *resolved* — the
smallest set of at most :data:`MAX_LEADING` groups whose intervals lie wholly above every
other group's — or ``max_samples`` is reached (the study then says it is not resolved).
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._parallel import map_chunked
from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.references import inverse_dynamics_input, paper_case
from ..simulation.driver import simulate
from ..simulation.errors import SimulationError
from ..simulation.results import sample
from .design_maps import (
    RATIO_RANGE,
    ROTATION_FACTORS,
    SPEED_FACTORS,
    case_circle,
    with_ratio,
)
from .design_radius import COMPARISON_TIME, comparison_grid, position_error

__all__ = [
    "GROUPS",
    "MAX_LEADING",
    "SensitivityStudy",
    "design_space",
    "error_at",
    "sensitivity_study",
]

#: the groups of variables, in the order of the indices
GROUPS = (
    "D_in/D_out",
    "mean radius",
    "speed",
    "rotation rate",
    "mass and inertia",
    "switches per turn",
    "initial wheel angles",
)
#: the most groups that count as "leading"
MAX_LEADING = 3
#: bootstrap resamples of the indices' intervals
RESAMPLES = 1000


def design_space(robot: RobotParameters) -> list[tuple[str, str, float, float, str]]:
    """The variables of the study: ``(name, group, low, high, unit)``, each sampled uniformly.

    ``D_in/D_out`` from 0.5 to 0.95 at the mean radius; the mean radius 0.8 to 1.2 times the
    robot's; speed 0.25 to 2 times Case 1's (a circle of 1 m); rotation rate 0 to 2 times Case
    1's; mass and inertia each 0.75 to 1.25 times the robot's; switches per shaft turn an even
    number from 4 to 32 (sampled as a share ``s`` in [0, 1): ``2 (2 + floor(15 s))``); each
    initial wheel angle a share of the contact period (``phi_i = s_i 2 w``).

    Parameters
    ----------
    robot : RobotParameters
        The robot the factors scale.

    Returns
    -------
    list of tuple
        One per variable.
    """
    base = paper_case(1)
    speed = base.radius * base.alpha
    space = [
        ("D_in/D_out", "D_in/D_out", *RATIO_RANGE, "-"),
        ("mean radius", "mean radius", 0.8 * robot.L_average, 1.2 * robot.L_average, "m"),
        ("speed", "speed", SPEED_FACTORS[0] * speed, SPEED_FACTORS[1] * speed, "m/s"),
        (
            "rotation rate",
            "rotation rate",
            ROTATION_FACTORS[0] * base.beta,
            ROTATION_FACTORS[1] * base.beta,
            "rad/s",
        ),
        ("m", "mass and inertia", 0.75 * robot.m, 1.25 * robot.m, "kg"),
        ("Iv", "mass and inertia", 0.75 * robot.Iv, 1.25 * robot.Iv, "kg m^2"),
        ("switches per turn", "switches per turn", 0.0, 1.0, "share"),
    ]
    space += [
        (f"phi{i + 1}(0)", "initial wheel angles", 0.0, 1.0, "share of 2 w")
        for i in range(robot.n_wheels)
    ]
    return space


def error_at(robot: RobotParameters, point: np.ndarray) -> float:
    """The average model's largest position error [m] at one point of :func:`design_space`.

    Parameters
    ----------
    robot : RobotParameters
        The robot the factors scale.
    point : ndarray
        The variables, in the order of :func:`design_space`.

    Returns
    -------
    float
        The error over 30 s on a 10 ms grid; NaN when a run failed (a budget or Zeno guard).
    """
    ratio, mean, speed, beta, m, iv, spt = (float(v) for v in point[:7])
    params = with_ratio(robot, ratio, mean).replace(
        m=m, Iv=iv, switches_per_turn=2 * (2 + min(14, int(spt * 15)))
    )
    u = inverse_dynamics_input(params, case_circle(speed, beta))
    grid = comparison_grid()
    phi = np.asarray(point[7:], float) * 2.0 * params.sector_width
    try:
        avg = simulate(params, u, COMPARISON_TIME, model="average", timepts=grid)
        det = simulate(params, u, COMPARISON_TIME, wheel_angles=phi, timepts=grid)
    except SimulationError:
        return float("nan")
    return position_error(sample(det, grid)[:2], sample(avg, grid)[:2])


def errors_at(points: list[np.ndarray], robot: dict[str, Any]) -> list[float]:
    """:func:`error_at` of many points (a module-level function: any executor runs it).

    Parameters
    ----------
    points : list of ndarray
        Points of :func:`design_space`.
    robot : dict
        The robot as :meth:`RobotParameters.to_dict` (plain data).

    Returns
    -------
    list of float
        Their errors [m].
    """
    params = RobotParameters.from_dict(dict(robot))
    return [error_at(params, p) for p in points]


@dataclass(frozen=True)
class Indices:
    """Sobol' indices of one output with their bootstrap 95 % intervals, per group.

    Attributes
    ----------
    output : str
        ``"log(error)"`` or ``"error"``.
    first, first_ci, total, total_ci : ndarray, shape (G,)
        First-order and total indices and the half-widths of their 95 % intervals.
    total_sum, total_sum_ci : float
        The sum of the total indices and its interval's half-width (above 1: interactions).
    first_sum : float
        The sum of the first-order indices (``1 - first_sum``: the variance only
        interactions explain).
    leading : tuple of str
        The resolved leading groups (empty when not resolved).
    """

    __repr__ = short_repr

    output: str
    first: np.ndarray
    first_ci: np.ndarray
    total: np.ndarray
    total_ci: np.ndarray
    total_sum: float
    total_sum_ci: float
    first_sum: float
    leading: tuple[str, ...]

    def summary(self) -> dict[str, Any]:
        """JSON-ready indices.

        Returns
        -------
        dict
            Per group ``first``/``total`` with ``ci95`` intervals, the sums, ``leading``.
        """
        groups = {
            g: {
                "first": float(self.first[k]),
                "first_ci95": _interval(self.first[k], self.first_ci[k]),
                "total": float(self.total[k]),
                "total_ci95": _interval(self.total[k], self.total_ci[k]),
            }
            for k, g in enumerate(GROUPS)
        }
        return {
            "output": self.output,
            "groups": groups,
            "total_sum": self.total_sum,
            "total_sum_ci95": _interval(self.total_sum, self.total_sum_ci),
            "first_sum": self.first_sum,
            "leading": list(self.leading),
            "resolved": bool(self.leading),
        }


def _interval(value: float, half: float) -> list[float]:
    return [float(value - half), float(value + half)]


@dataclass(frozen=True)
class SensitivityStudy(Plottable):
    """Sobol' indices of the average model's error over the design space.

    Figure: ``.plot()`` draws ``"indices"``.

    Attributes
    ----------
    groups : tuple of str
        The groups of variables (:data:`GROUPS`).
    space : list of tuple
        :func:`design_space`: ``(name, group, low, high, unit)`` per variable.
    base_samples : int
        Saltelli's ``N`` the study ended at; ``runs = N (G + 2)``.
    points : ndarray, shape (runs, variables)
        The design points run.
    errors : ndarray, shape (runs,)
        Their errors [m] (NaN where a run failed).
    log_error, error : Indices
        The indices of ``log(error)`` (the headline) and of the error [m].
    failures : int
        Runs that failed; their Saltelli blocks are left out of the estimates.
    resolved : bool
        Whether the headline's leading total indices are resolved.
    """

    __repr__ = short_repr

    groups: tuple[str, ...]
    space: list[tuple[str, str, float, float, str]]
    base_samples: int
    points: np.ndarray
    errors: np.ndarray
    log_error: Indices
    error: Indices
    failures: int

    @property
    def resolved(self) -> bool:
        """Whether the leading total indices of ``log(error)`` are resolved."""
        return bool(self.log_error.leading)

    @property
    def runs(self) -> int:
        """Simulations run (each a detailed and an average run)."""
        return len(self.errors)

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Sample size, runs, failures, the design space and both outputs' indices.
        """
        return {
            "base_samples": self.base_samples,
            "runs": self.runs,
            "failures": self.failures,
            "resolved": self.resolved,
            "space": [
                {"name": n, "group": g, "low": lo, "high": hi, "unit": u}
                for n, g, lo, hi, u in self.space
            ],
            "log_error": self.log_error.summary(),
            "error": self.error.summary(),
        }


def _problem(space: list[tuple[str, str, float, float, str]]) -> dict[str, Any]:
    groups = list(dict.fromkeys(s[1] for s in space))  # SALib's order: first appearance
    assert tuple(groups) == GROUPS, f"design_space() groups {groups} are not GROUPS"
    return {
        "num_vars": len(space),
        "names": [s[0] for s in space],
        "groups": [s[1] for s in space],
        "bounds": [[s[2], s[3]] for s in space],
    }


def _leading(total: np.ndarray, half: np.ndarray) -> tuple[str, ...]:
    """The smallest top set (at most :data:`MAX_LEADING`) whose intervals lie above the rest."""
    order = np.argsort(-total)
    low, high = total - half, total + half
    for k in range(1, min(MAX_LEADING, len(total) - 1) + 1):
        if low[order[:k]].min() > high[order[k:]].max():
            return tuple(GROUPS[i] for i in order[:k])
    return ()


def _indices(problem: dict[str, Any], y: np.ndarray, output: str, seed: int) -> Indices:
    from SALib.analyze import sobol

    s = sobol.analyze(
        problem,
        y,
        calc_second_order=False,
        num_resamples=RESAMPLES,
        conf_level=0.95,
        keep_resamples=True,
        seed=seed + 1,  # SALib resamples from NumPy's global generator when seed is 0 (falsy)
    )
    z = 1.959963984540054  # the two-sided 95 % normal quantile, as SALib's intervals
    total_sum_ci = float(z * np.std(s["ST_conf_all"].sum(axis=1), ddof=1))
    return Indices(
        output=output,
        first=np.asarray(s["S1"], float),
        first_ci=np.asarray(s["S1_conf"], float),
        total=np.asarray(s["ST"], float),
        total_ci=np.asarray(s["ST_conf"], float),
        total_sum=float(np.sum(s["ST"])),
        total_sum_ci=total_sum_ci,
        first_sum=float(np.sum(s["S1"])),
        leading=_leading(np.asarray(s["ST"], float), np.asarray(s["ST_conf"], float)),
    )


def sensitivity_study(
    robot: RobotParameters,
    *,
    base_samples: int = 128,
    max_samples: int = 512,
    seed: int = 0,
    executor: Executor | None = None,
    workers: int | None = None,
) -> SensitivityStudy:
    """Sobol' indices of the average model's error, the sample doubled until resolved.

    Parameters
    ----------
    robot : RobotParameters
        The robot the design space scales (:func:`design_space`).
    base_samples : int
        Saltelli's ``N`` to start from, a power of 2 (8 to 65,536); ``N (G + 2)`` runs.
    max_samples : int
        The largest ``N``, a power of 2 not below ``base_samples``.
    seed : int
        Seed of the scrambled Sobol' sequence and of the bootstrap.
    executor : concurrent.futures.Executor, optional
        Where the runs go (any executor, e.g. Dask's).
    workers : int, optional
        Processes of a local pool (ignored with ``executor``).

    Returns
    -------
    SensitivityStudy
        The indices of ``log(error)`` and of the error, with intervals.

    Examples
    --------
    >>> from omni_analysis.studies import sensitivity_study
    >>> st = sensitivity_study(RobotParameters.paper(), base_samples=8, max_samples=8)
    >>> st.runs, len(st.log_error.total)
    (72, 7)
    """
    for name, v in (("base_samples", base_samples), ("max_samples", max_samples)):
        if isinstance(v, bool) or not isinstance(v, int) or not 8 <= v <= 65_536 or v & (v - 1):
            raise ValueError(f"{name} must be a power of 2 from 8 to 65536; got {v!r}")
    if max_samples < base_samples:
        raise ValueError(f"max_samples ({max_samples}) must not be below base_samples")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer; got {seed!r}")
    from SALib.sample import sobol as saltelli

    space = design_space(robot)
    problem = _problem(space)
    plain = robot.to_dict()
    points = np.empty((0, len(space)))
    errors = np.empty(0)
    n = base_samples
    while True:
        new = saltelli.sample(problem, n, calc_second_order=False, seed=seed)[len(points) :]
        errors = np.concatenate([errors, _run(new, plain, executor, workers)])
        points = np.concatenate([points, new])
        study = _study(space, problem, n, points, errors, seed)
        if study.resolved or n >= max_samples:
            return study
        n *= 2


def _run(
    points: np.ndarray, robot: dict[str, Any], executor: Executor | None, workers: int | None
) -> np.ndarray:
    found = map_chunked(
        errors_at, list(points), (robot,), executor=executor, workers=workers, lost=math.nan
    )
    return np.array(found, dtype=float)


def _study(
    space: list[tuple[str, str, float, float, str]],
    problem: dict[str, Any],
    n: int,
    points: np.ndarray,
    errors: np.ndarray,
    seed: int,
) -> SensitivityStudy:
    block = len(GROUPS) + 2
    blocks = errors.reshape(n, block)
    keep = np.all(np.isfinite(blocks) & (blocks > 0), axis=1)  # a failed run: its block out
    y = blocks[keep].reshape(-1)
    return SensitivityStudy(
        groups=GROUPS,
        space=space,
        base_samples=n,
        points=points,
        errors=errors,
        log_error=_indices(problem, np.log(y), "log(error)", seed),
        error=_indices(problem, y, "error", seed),
        failures=int((~np.isfinite(errors)).sum()),
    )
