"""Maps of the design with their uncertainty: every cell a Monte-Carlo over the wheel angles.

A design map is the average model's error on a grid of two design or motion variables. The
initial shaft angles of a real robot are unknown, and they alone change the error several
times over, so each cell runs the same ``draws`` initial wheel angles (common random numbers:
one set of phases ``u`` in ``[0, 1)^N``, scaled by each cell's contact period ``2 w``), and
neighbouring cells differ by the design, not by the draws. Each cell reports the median and
the 95th percentile of the draws' errors with bootstrap 95 % intervals
(:func:`.statistics.quantile_estimate`); a cell whose interval is wider than
:data:`WIDE_INTERVAL` of its value is marked.

The cells run through the same machinery as a sweep (:func:`omni_analysis._parallel.map_chunked`):
here, on a local process pool (``workers``), or on any :class:`concurrent.futures.Executor`
(a Dask cluster's ``client.get_executor()``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._parallel import map_chunked
from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.references import CircleReference, inverse_dynamics_input, paper_case
from ..simulation.driver import simulate
from ..simulation.errors import SimulationError
from ..simulation.results import sample
from .design_radius import COMPARISON_TIME, comparison_grid, lever_arm_drift, position_error
from .statistics import quantile_estimate

__all__ = [
    "DRIFT_FLOOR",
    "MAP_DRAWS",
    "RATIO_RANGE",
    "ROTATION_FACTORS",
    "SPEED_FACTORS",
    "WIDE_INTERVAL",
    "DesignMap",
    "MapEstimate",
    "case_circle",
    "design_map",
    "map_cells",
    "paper_design_maps",
    "with_ratio",
]

#: initial wheel-angle draws per cell of a map, by default
MAP_DRAWS = 24
#: a cell is marked when its 95 % interval is wider than this share of its value
WIDE_INTERVAL = 0.25
#: the range of D_in / D_out the maps and the sensitivity study cover (at the mean radius)
RATIO_RANGE = (0.5, 0.95)
#: their speeds along the circle: this range times Case 1's
SPEED_FACTORS = (0.25, 2.0)
#: their rotation rates: this range times Case 1's
ROTATION_FACTORS = (0.0, 2.0)
#: the error is compared with the lever-arm drift where the drift exceeds this [m]: below it
#: the robot hardly rotates and errs by other terms
DRIFT_FLOOR = 1e-3

Cell = Callable[[float, float], tuple[RobotParameters, CircleReference]]


@dataclass(frozen=True)
class MapEstimate:
    """One statistic of the draws in every cell of a map, with its bootstrap 95 % interval.

    Attributes
    ----------
    statistic : str
        ``"median"`` or ``"p95"`` (the 95th percentile).
    value, low, high : ndarray, shape (len(y), len(x))
        The statistic and its interval [m]; NaN where fewer than 2 draws finished.
    """

    __repr__ = short_repr

    statistic: str
    value: np.ndarray
    low: np.ndarray
    high: np.ndarray

    def wide(self, share: float = WIDE_INTERVAL) -> np.ndarray:
        """Cells whose interval is wider than ``share`` of the value (False where NaN).

        Parameters
        ----------
        share : float
            The largest width, as a share of the value, of an interval not marked.

        Returns
        -------
        ndarray of bool
            The marked cells.
        """
        with np.errstate(invalid="ignore"):
            return np.asarray((self.high - self.low) > share * self.value)

    def summary(self) -> dict[str, Any]:
        """JSON-ready grids (None where NaN).

        Returns
        -------
        dict
            ``statistic``, ``value``, ``ci95`` (per cell ``[low, high]``) and ``wide``.
        """
        return {
            "statistic": self.statistic,
            "value": _grid_list(self.value),
            "ci95": [
                [
                    None if math.isnan(lo) else [float(lo), float(hi)]
                    for lo, hi in zip(a, b, strict=True)
                ]
                for a, b in zip(self.low, self.high, strict=True)
            ],
            "wide": self.wide().tolist(),
        }


def _grid_list(a: np.ndarray) -> list[list[float | None]]:
    return [[None if math.isnan(v) else float(v) for v in row] for row in a]


@dataclass(frozen=True)
class DesignMap(Plottable):
    """The average model's error on a grid of two variables, a Monte-Carlo in every cell.

    Figure: ``.plot()`` draws ``"map"`` (median and 95th percentile side by side).

    Attributes
    ----------
    title : str
        What the map shows.
    x_name, y_name : str
        The variables, with units, for the axes.
    x, y : ndarray
        Their values.
    phases : ndarray, shape (draws, N)
        The common random numbers: each draw's initial wheel angles as a share of the
        contact period, ``phi(0) = phases * 2 w`` in every cell.
    errors : ndarray, shape (len(y), len(x), draws)
        Largest position error of the average model per cell and draw [m]; NaN where the
        run failed.
    switches_per_s : ndarray, shape (len(y), len(x))
        Contact switches per second of the detailed model, mean over the draws.
    drift : ndarray, shape (len(y), len(x), draws)
        The largest lever-arm drift of the wheels per cell and draw [m]
        (:func:`.design_radius.lever_arm_drift`): what explains the error's size.
    median, p95 : MapEstimate
        The median and the 95th percentile over the draws, with their 95 % intervals.
    failures : int
        Runs that failed (a budget or a Zeno pile-up).
    """

    __repr__ = short_repr

    title: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    phases: np.ndarray
    errors: np.ndarray
    switches_per_s: np.ndarray
    drift: np.ndarray
    median: MapEstimate
    p95: MapEstimate
    failures: int

    @property
    def draws(self) -> int:
        """Initial wheel-angle draws per cell."""
        return int(self.errors.shape[2])

    def summary(self) -> dict[str, Any]:
        """JSON-ready grid.

        Returns
        -------
        dict
            Axes, draws, the median and 95th-percentile grids with their intervals and
            marks, and the failures.
        """
        return {
            "title": self.title,
            "x": {"name": self.x_name, "values": self.x.tolist()},
            "y": {"name": self.y_name, "values": self.y.tolist()},
            "draws": self.draws,
            "wide_interval_share": WIDE_INTERVAL,
            "median": self.median.summary(),
            "p95": self.p95.summary(),
            "switches_per_s": _grid_list(self.switches_per_s),
            "lever_arm_drift": self.drift_explanation(),
            "failures": self.failures,
        }

    def drift_explanation(self) -> dict[str, Any]:
        """How well the lever-arm drift explains the error over the map's cells.

        Returns
        -------
        dict
            ``median``: the median drift per cell [m]; ``spearman_rho``: the rank correlation
            of the cells' median error with their median drift (None with fewer than 3
            cells); ``cells``: how many entered; ``error_over_drift``: the smallest, median
            and largest ratio of the two medians over the cells where the drift exceeds
            :data:`DRIFT_FLOOR` (None if none does).
        """
        from scipy.stats import spearmanr

        grid = np.full(self.drift.shape[:2], np.nan)
        for j, i in np.ndindex(*grid.shape):
            finished = self.drift[j, i][np.isfinite(self.drift[j, i])]
            grid[j, i] = np.median(finished) if finished.size else np.nan
        error, drift = self.median.value.ravel(), grid.ravel()
        use = np.isfinite(error) & np.isfinite(drift)
        rho = None
        if use.sum() >= 3 and np.ptp(error[use]) > 0 and np.ptp(drift[use]) > 0:
            rho = float(spearmanr(error[use], drift[use]).statistic)
        rotating = use & (drift > DRIFT_FLOOR)
        ratio = error[rotating] / drift[rotating]
        spread = [float(f(ratio)) for f in (np.min, np.median, np.max)] if ratio.size else None
        return {
            "median": _grid_list(grid),
            "spearman_rho": rho,
            "cells": int(use.sum()),
            "error_over_drift": spread,
        }


def map_cells(
    cells: list[tuple[RobotParameters, CircleReference]], phases: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The errors and switching rates of cells (a module-level function: any executor runs it).

    Parameters
    ----------
    cells : list of (RobotParameters, CircleReference)
        The cells' robots and references.
    phases : ndarray, shape (draws, N)
        Initial wheel angles as a share of each robot's contact period.

    Returns
    -------
    list of (ndarray, ndarray, ndarray)
        Per cell: the average model's largest position error per draw [m], the detailed
        model's switches per second per draw and its largest lever-arm drift per draw [m]
        (NaN where a run failed).
    """
    grid = comparison_grid()
    out = []
    for params, ref in cells:
        err, rate, drift = (np.full(len(phases), np.nan) for _ in range(3))
        u = inverse_dynamics_input(params, ref)
        try:
            avg = sample(simulate(params, u, COMPARISON_TIME, model="average", timepts=grid), grid)[
                :2
            ]
        except SimulationError:
            out.append((err, rate, drift))
            continue
        for k, phase in enumerate(phases):
            try:
                det = simulate(
                    params,
                    u,
                    COMPARISON_TIME,
                    wheel_angles=phase * 2 * params.sector_width,
                    timepts=grid,
                )
            except SimulationError:
                continue
            err[k] = position_error(sample(det, grid)[:2], avg)
            rate[k] = sum(det.switch_counts) / COMPARISON_TIME
            drift[k] = float(lever_arm_drift(det).max())
        out.append((err, rate, drift))
    return out


@dataclass(frozen=True)
class _MapSpec:
    title: str
    x_name: str
    x: np.ndarray
    y_name: str
    y: np.ndarray
    cell: Cell


def design_map(
    title: str,
    x_name: str,
    x: Sequence[float],
    y_name: str,
    y: Sequence[float],
    cell: Cell,
    *,
    draws: int = MAP_DRAWS,
    seed: int = 0,
    executor: Executor | None = None,
    workers: int | None = None,
) -> DesignMap:
    """The average model's error at every ``(x, y)``, over ``draws`` initial wheel angles.

    Parameters
    ----------
    title : str
        The map's title.
    x_name : str
        Label of the horizontal axis, with its unit (``"speed along the circle [m/s]"``).
    x : sequence of float
        The horizontal axis' values.
    y_name : str
        Label of the vertical axis, with its unit.
    y : sequence of float
        The vertical axis' values.
    cell : callable
        ``cell(x, y) -> (params, reference)`` of one grid point (called here; the runs go
        to the workers as plain data).
    draws : int
        Initial wheel-angle draws per cell (2 to 10,000), the same in every cell.
    seed : int
        Seed of the draws.
    executor : concurrent.futures.Executor, optional
        Where the cells run (e.g. ``distributed.Client(...).get_executor()``).
    workers : int, optional
        Processes of a local pool (ignored with ``executor``; default: here, serially).

    Returns
    -------
    DesignMap
        Per cell the draws' errors, their median and 95th percentile with intervals.

    Examples
    --------
    >>> from omni_analysis.model.references import CircleReference
    >>> from omni_analysis.studies import design_map
    >>> robot = RobotParameters.paper()
    >>> m = design_map("speed", "speed [m/s]", [0.1, 0.3], "beta [rad/s]", [0.3], lambda v, b:
    ...                (robot, CircleReference(1.0, v, b)), draws=4)
    >>> m.errors.shape, m.median.value.shape
    ((1, 2, 4), (1, 2))
    """
    spec = _MapSpec(title, x_name, np.asarray(x, float), y_name, np.asarray(y, float), cell)
    (out,) = _design_maps([spec], draws, seed, executor, workers)
    return out


def _design_maps(
    specs: list[_MapSpec],
    draws: int,
    seed: int,
    executor: Executor | None,
    workers: int | None,
) -> list[DesignMap]:
    """Every map's cells in one run of the executor (the pool balances across maps)."""
    if isinstance(draws, bool) or not isinstance(draws, int) or not 2 <= draws <= 10_000:
        raise ValueError(f"draws must be an integer from 2 to 10000; got {draws!r}")
    keys, cells = [], []
    for m, spec in enumerate(specs):
        if spec.x.ndim != 1 or spec.y.ndim != 1 or not (spec.x.size and spec.y.size):
            raise ValueError(f"map {spec.title!r}: x and y must be non-empty 1-D sequences")
        for j, yv in enumerate(spec.y):
            for i, xv in enumerate(spec.x):
                keys.append((m, j, i))
                cells.append(spec.cell(float(xv), float(yv)))
    wheels = {params.n_wheels for params, _ in cells}
    if len(wheels) != 1:
        raise ValueError(f"every cell must have the same number of wheels; got {sorted(wheels)}")
    phases = np.random.default_rng(seed).uniform(0.0, 1.0, (draws, wheels.pop()))
    nan = np.full(draws, np.nan)
    found = map_chunked(
        map_cells, cells, (phases,), executor=executor, workers=workers, lost=(nan,) * 3, size=1
    )
    results = dict(zip(keys, found, strict=True))
    return [_assembled(m, spec, phases, results) for m, spec in enumerate(specs)]


def _assembled(
    m: int, spec: _MapSpec, phases: np.ndarray, results: dict[tuple[int, int, int], Any]
) -> DesignMap:
    shape = (len(spec.y), len(spec.x))
    errors = np.full((*shape, len(phases)), np.nan)
    rate = np.full(shape, np.nan)
    drift = np.full_like(errors, np.nan)
    for j in range(shape[0]):
        for i in range(shape[1]):
            errors[j, i], r, drift[j, i] = results[(m, j, i)]
            if np.isfinite(r).any():
                rate[j, i] = float(np.nanmean(r))
    return DesignMap(
        title=spec.title,
        x_name=spec.x_name,
        y_name=spec.y_name,
        x=spec.x,
        y=spec.y,
        phases=phases,
        errors=errors,
        switches_per_s=rate,
        drift=drift,
        median=_estimate(errors, 50),
        p95=_estimate(errors, 95),
        failures=int(np.isnan(errors).sum()),
    )


def _estimate(errors: np.ndarray, q: float) -> MapEstimate:
    """The ``q``-th percentile of every cell's finished draws, with its interval."""
    value, low, high = (np.full(errors.shape[:2], np.nan) for _ in range(3))
    for j, i in np.ndindex(*errors.shape[:2]):
        finished = errors[j, i][np.isfinite(errors[j, i])]
        if finished.size >= 2:
            e = quantile_estimate(finished, q)
            value[j, i], low[j, i], high[j, i] = e.value, e.low, e.high
    return MapEstimate("median" if q == 50 else "p95", value, low, high)


def with_ratio(robot: RobotParameters, ratio: float, mean: float | None = None) -> RobotParameters:
    """The robot with ``D_in / D_out = ratio`` and ``(D_in + D_out) / 2 = mean``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    ratio : float
        ``D_in / D_out``, in ``(0, 1)``.
    mean : float, optional
        The mean radius [m] (default: the robot's, ``L_average``).

    Returns
    -------
    RobotParameters
        The robot with its two radii replaced.

    Examples
    --------
    >>> from omni_analysis.studies.design_maps import with_ratio
    >>> r = with_ratio(RobotParameters.paper(), 0.5)
    >>> round(r.D_in / r.D_out, 12), r.L_average == RobotParameters.paper().L_average
    (0.5, True)
    """
    mean = robot.L_average if mean is None else mean
    return robot.replace(D_in=2.0 * mean * ratio / (1.0 + ratio), D_out=2.0 * mean / (1.0 + ratio))


def case_circle(speed: float, beta: float) -> CircleReference:
    """Case 1's circle driven at another speed and rotation rate (the design studies' runs).

    Parameters
    ----------
    speed : float
        Speed along the circle [m/s].
    beta : float
        Rotation rate of the heading [rad/s].

    Returns
    -------
    CircleReference
        The circle of Case 1's radius.
    """
    base = paper_case(1)
    return CircleReference(base.radius, speed / base.radius, beta, name="circle")


def _paper_specs(robot: RobotParameters, size: int) -> list[_MapSpec]:
    base = paper_case(1)
    ratios = np.linspace(*RATIO_RANGE, size)
    speeds = np.linspace(*SPEED_FACTORS, size) * base.radius * base.alpha
    betas = np.linspace(*ROTATION_FACTORS, size) * base.beta
    spts = np.unique(np.round(np.linspace(2, 16, size)).astype(int) * 2).astype(float)
    case_speed = base.radius * base.alpha
    return [
        _MapSpec(
            "D_in/D_out at the same mean radius, against speed",
            "speed along the circle [m/s]",
            speeds,
            "D_in / D_out [-]",
            ratios,
            lambda v, r: (with_ratio(robot, r), case_circle(v, base.beta)),
        ),
        _MapSpec(
            "rotation rate against speed",
            "speed along the circle [m/s]",
            speeds,
            "rotation rate beta [rad/s]",
            betas,
            lambda v, b: (robot, case_circle(v, b)),
        ),
        _MapSpec(
            "switches per shaft turn against D_in/D_out",
            "D_in / D_out [-]",
            ratios,
            "switches per shaft turn [-]",
            spts,
            lambda r, s: (
                with_ratio(robot, r).replace(switches_per_turn=int(s)),
                case_circle(case_speed, base.beta),
            ),
        ),
    ]


def paper_design_maps(
    robot: RobotParameters,
    size: int = 5,
    *,
    draws: int = MAP_DRAWS,
    seed: int = 0,
    executor: Executor | None = None,
    workers: int | None = None,
) -> tuple[DesignMap, ...]:
    """The three maps of the design report (``size`` x ``size`` cells, ``draws`` runs each).

    - ``D_in/D_out`` (at the same mean radius) against the speed along Case 1's circle;
    - the rotation rate against the speed (the paper's design);
    - switches per shaft turn (Remark 1: other switch wheels) against ``D_in/D_out``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    size : int
        Points per axis (2 to 24).
    draws : int
        Initial wheel-angle draws per cell, the same in every cell of the three maps.
    seed : int
        Seed of the draws.
    executor : concurrent.futures.Executor, optional
        Where the cells run (any executor: a process pool, Dask's).
    workers : int, optional
        Processes of a local pool (ignored with ``executor``).

    Returns
    -------
    tuple of DesignMap
        The three maps.
    """
    if isinstance(size, bool) or not isinstance(size, int) or not 2 <= size <= 24:
        raise ValueError(f"size must be an integer from 2 to 24; got {size!r}")
    return tuple(_design_maps(_paper_specs(robot, size), draws, seed, executor, workers))
