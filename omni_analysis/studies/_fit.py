"""The fit behind identification: the unknowns, the weighted residuals, the staged search.

The model is the event-accurate switched robot (``simulate``, the compiled core) driven by the
logged voltages held between samples (:func:`~omni_analysis.simulation.held_input`). The
unknowns are the named ``RobotParameters`` fields, each encoder's offset from the contact
pattern (``phi_true = phi_encoder + offset``, modulo the pattern's period ``2 w``), the initial
velocity and, with motion capture, the initial pose. The weighted residuals are the encoder
angles (weight: the quantisation's standard deviation ``q / sqrt(12)``) and the pose (weight:
its noise), fitted by ``scipy.optimize.least_squares``; the covariance is the Gauss–Newton
one at the optimum, scaled by the residual variance (docs/guide/identification.md).

A bad start is handled in stages: the offsets are chosen on a grid over the pattern's period,
then the fit runs on a window that grows to the whole log, each stage starting from the last,
so that a first guess 20 % off still converges (tested).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from ..model.dynamics import wheel_jacobian
from ..model.parameters import SCALAR_FIELDS, RobotParameters
from ..simulation import Budgets, SimulationError, Tolerances, held_input, simulate
from .robot_log import RobotLog

__all__ = ["FITTABLE", "FitProblem", "encoder_quantum", "pose_noise_estimate", "staged_fit"]

#: Fields :func:`identify` can fit (the scalar ``RobotParameters`` fields).
FITTABLE: tuple[str, ...] = SCALAR_FIELDS
#: Integrator tolerances of the fit: finite differences of the simulated angles need them far
#: below the perturbation (the relative step ``DIFF_STEP``).
FIT_TOLERANCES = Tolerances(rtol=1e-11, atol=1e-12)
#: Relative step of the finite-difference Jacobian in the fit's coordinates.
DIFF_STEP = 1e-6
#: Rounds of the offsets' grid scan around the best start on the first window (each ends
#: when it no longer lowers the cost).
REFINEMENTS = 3
#: Offsets per wheel of the joint grid the first window is searched on, and the most
#: combinations it may have (wheel by wheel beyond).
JOINT_GRID = 8
MAX_JOINT = 4096
#: The first window lasts until every wheel has turned through this many contact sectors.
FIRST_SWITCHES = 4
#: A whole-log fit ending above this variance factor (weighted residual sum of squares per
#: residual; about 1 when the model fits to the noise) is carried again from the next start,
#: within the budget. (On a real robot whose model fits only so well, every start may be.)
RETRY_VARIANCE = 10.0
#: The fit looks for each field within this factor of its first guess (either way).
FIELD_RANGE = 10.0
#: Weighted residual returned where the model cannot run (parameters out of its range).
WALL = 1e6


def encoder_quantum(angles: np.ndarray) -> float:
    """The encoders' step [rad] read from the log: the smallest change between readings.

    Parameters
    ----------
    angles : ndarray, shape (N, K)
        Encoder angles [rad].

    Returns
    -------
    float
        The quantum ``q`` [rad] (an encoder of ``c`` counts per turn has ``q = 2 pi / c``);
        0 when no reading changed.
    """
    steps = np.abs(np.diff(angles, axis=1)).ravel()
    steps = steps[steps > 1e-12]
    if steps.size == 0:
        return 0.0
    return float(steps.min())


def pose_noise_estimate(pose: np.ndarray) -> np.ndarray:
    """Noise of a motion-capture pose [m, m, rad], estimated from its second differences.

    For white noise of standard deviation ``s`` on a smooth path sampled fast, the second
    difference has standard deviation ``s sqrt(6)``; a robust (median) scale is used.

    Parameters
    ----------
    pose : ndarray, shape (3, K)
        The logged pose.

    Returns
    -------
    ndarray, shape (3,)
        The estimated standard deviations.
    """
    d2 = np.diff(pose, n=2, axis=1)
    mad = np.median(np.abs(d2 - np.median(d2, axis=1, keepdims=True)), axis=1)
    return 1.4826 * mad / math.sqrt(6.0)


@dataclass(frozen=True)
class _Layout:
    """Where each unknown sits in the fit's vector ``z``."""

    fit: tuple[str, ...]
    n_wheels: int
    has_pose: bool

    @property
    def n_params(self) -> int:
        return len(self.fit)

    @property
    def offsets(self) -> slice:
        return slice(self.n_params, self.n_params + self.n_wheels)

    @property
    def velocity(self) -> slice:
        start = self.n_params + self.n_wheels
        return slice(start, start + 3)

    @property
    def pose(self) -> slice:
        start = self.n_params + self.n_wheels + 3
        return slice(start, start + (3 if self.has_pose else 0))

    @property
    def first_counts(self) -> slice:
        """Where in its first encoder count each shaft starts (``[0, q)``)."""
        start = self.pose.stop
        return slice(start, start + self.n_wheels)

    @property
    def size(self) -> int:
        return self.first_counts.stop

    def labels(self) -> list[str]:
        out = list(self.fit)
        out += [f"offset{i + 1}" for i in range(self.n_wheels)]
        out += ["vx0", "vy0", "omega0"]
        if self.has_pose:
            out += ["x0", "y0", "theta0"]
        out += [f"first_count{i + 1}" for i in range(self.n_wheels)]
        return out


class FitProblem:
    """The weighted residuals of one log against the switched model (plain data in, arrays out).

    Parameters
    ----------
    log : RobotLog
        The log.
    robot : RobotParameters
        The first guess; fields not in ``fit`` keep its values.
    fit : sequence of str
        The fields to fit.
    encoder_sigma : float
        Standard deviation of an encoder reading [rad].
    pose_sigma : ndarray, shape (3,)
        Standard deviation of the motion-capture pose [m, m, rad].
    reset, sliding : str
        The switched model's options (as :func:`~omni_analysis.simulate`).
    use_pose : bool
        Fit the pose too (when logged).
    """

    def __init__(
        self,
        log: RobotLog,
        robot: RobotParameters,
        fit: Sequence[str],
        encoder_sigma: float,
        pose_sigma: np.ndarray,
        reset: str = "continuous",
        sliding: str = "equivalent",
        use_pose: bool = True,
    ) -> None:
        self.log, self.base, self.reset, self.sliding = log, robot, reset, sliding
        self.layout = _Layout(tuple(fit), robot.n_wheels, use_pose and log.pose is not None)
        self.encoder_sigma = float(encoder_sigma)
        self.quantum = math.sqrt(12.0) * self.encoder_sigma  # the count q
        self.pose_sigma = np.asarray(pose_sigma, dtype=float)
        self.period = 2.0 * robot.sector_width
        self.input = held_input(log.time, log.voltages)
        self.evaluations = 0
        self.model = "detailed"  # "average" in the fit's first stage
        self.pose_fitted = True  # False while the offsets are searched (encoders only)

    # ------------------------------------------------------------- the unknowns
    def robot_of(self, z: np.ndarray) -> RobotParameters:
        """The parameters at ``z`` (log-relative coordinates; radii as inner and gap)."""
        values = self.values_of(z)
        return self.base.replace(**values) if values else self.base

    def values_of(self, z: np.ndarray) -> dict[str, float]:
        """The fitted fields' values at ``z``."""
        fit, b = self.layout.fit, self.base
        out = {name: getattr(b, name) * math.exp(z[j]) for j, name in enumerate(fit)}
        if "D_in" in fit and "D_out" in fit:  # D_out = D_in + gap keeps D_in < D_out
            gap = (b.D_out - b.D_in) * math.exp(z[fit.index("D_out")])
            out["D_out"] = out["D_in"] + gap
        return out

    def value_jacobian(self, z: np.ndarray) -> np.ndarray:
        """d(values)/dz of the fitted fields, shape (p, p) (for the covariance)."""
        fit = self.layout.fit
        values = self.values_of(z)
        G = np.diag([values[name] for name in fit])
        if "D_in" in fit and "D_out" in fit:
            i, o = fit.index("D_in"), fit.index("D_out")
            G[o, i] = values["D_in"]
            G[o, o] = values["D_out"] - values["D_in"]
        return G

    def z_of(self, robot: RobotParameters) -> np.ndarray:
        """The coordinates of ``robot``'s fitted fields (inverse of :meth:`values_of`)."""
        fit, b = self.layout.fit, self.base
        z = np.array([math.log(getattr(robot, n) / getattr(b, n)) for n in fit])
        if "D_in" in fit and "D_out" in fit:
            gap = (robot.D_out - robot.D_in) / (b.D_out - b.D_in)
            z[fit.index("D_out")] = math.log(gap)
        return z

    def initial_state(self, z: np.ndarray) -> np.ndarray:
        """The state at the log's first sample: pose, velocity, true shaft angles."""
        lay, log = self.layout, self.log
        pose0 = (
            z[lay.pose]
            if lay.has_pose
            else (log.pose[:, 0] if log.pose is not None else np.zeros(3))
        )
        phi0 = log.encoder_angles[:, 0] + z[lay.offsets] + z[lay.first_counts]
        return np.concatenate([pose0, z[lay.velocity], phi0])

    def encoder_error(self, X: np.ndarray, z: np.ndarray, k_end: int | None = None) -> np.ndarray:
        """Model minus log of the encoders [rad], shape (N, k_end + 1).

        A reading ``c`` of a ``q``-count encoder says ``phi - offset`` is in ``[c, c + q)``:
        the model is compared with the middle of that count, ``c + q/2``.
        """
        N = self.layout.n_wheels
        stop = X.shape[1] if k_end is None else k_end + 1
        offsets = z[self.layout.offsets][:, None]
        reading = self.log.encoder_angles[:, :stop] + 0.5 * self.quantum
        return X[6 : 6 + N, :stop] - offsets - reading

    # ------------------------------------------------------------- the model
    def simulate(self, z: np.ndarray, k_end: int | None = None) -> Any:
        """The switched model at ``z`` over the log's samples ``0..k_end``."""
        log = self.log
        k_end = log.time.size - 1 if k_end is None else k_end
        self.evaluations += 1
        return simulate(
            self.robot_of(z),
            self.input,
            float(log.time[k_end]),
            model=self.model,
            initial_state=self.initial_state(z),
            timepts=log.time[: k_end + 1],
            t0=float(log.time[0]),
            reset=self.reset,
            sliding=self.sliding,
            tolerances=FIT_TOLERANCES,
            budgets=Budgets(max_events=1_000_000),
        )

    def predicted(self, z: np.ndarray, k_end: int | None = None) -> np.ndarray:
        """Simulated states at the log's samples ``0..k_end``, shape (6 + N, k_end + 1)."""
        res = self.simulate(z, k_end)
        T = self.log.time if k_end is None else self.log.time[: k_end + 1]
        idx = np.searchsorted(res.time, T, side="left")
        return np.asarray(res.states[:, idx])

    def residuals(self, z: np.ndarray, k_end: int | None = None) -> np.ndarray:
        """Weighted residuals (model minus log) over samples ``1..k_end``: encoders, pose."""
        lay, log = self.layout, self.log
        k_end = log.time.size - 1 if k_end is None else k_end
        try:
            X = self.predicted(z, k_end)
        except (SimulationError, ValueError, OverflowError):  # out of the model's range: a wall
            return np.full(self.residual_size(k_end), WALL)
        parts = [self.encoder_error(X, z).ravel() / self.encoder_sigma]
        if lay.has_pose and self.pose_fitted:
            pose = (X[:3, :] - log.pose[:, : k_end + 1]) / self.pose_sigma[:, None]
            parts.append(pose.ravel())
        return np.concatenate(parts)

    def sample_scores(self, J: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Each sample's score ``J_k^T r_k`` (its rows' sum over the signals), shape (K, n).

        Parameters
        ----------
        J : ndarray, shape (m, n)
            Jacobian of :meth:`residuals` over the whole log.
        r : ndarray, shape (m,)
            The residuals there.

        Returns
        -------
        ndarray, shape (K, n)
            The scores, sample by sample.
        """
        K, N = self.log.time.size, self.layout.n_wheels
        rows = J * r[:, None]
        out = rows[: N * K].reshape(N, K, -1).sum(axis=0)
        if self.layout.has_pose:
            out = out + rows[N * K :].reshape(3, K, -1).sum(axis=0)
        return np.asarray(out)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of ``z`` for the optimiser: each field within a factor ``FIELD_RANGE`` of
        the first guess, each offset within one pattern period either side of ``[0, 2w)``
        (:meth:`wrapped` brings it back between stages); velocity and pose free."""
        lo, hi = np.full(self.layout.size, -np.inf), np.full(self.layout.size, np.inf)
        lo[: self.layout.n_params] = -math.log(FIELD_RANGE)
        hi[: self.layout.n_params] = math.log(FIELD_RANGE)
        lo[self.layout.offsets] = -self.period
        hi[self.layout.offsets] = 2.0 * self.period
        lo[self.layout.first_counts] = 0.0
        hi[self.layout.first_counts] = self.quantum
        return lo, hi

    def wrapped(self, z: np.ndarray) -> np.ndarray:
        """``z`` with every offset reduced to ``[0, 2w)`` (the same model)."""
        out = np.array(z, dtype=float)
        out[self.layout.offsets] = np.mod(out[self.layout.offsets], self.period)
        return out

    @staticmethod
    def failed(residuals: np.ndarray) -> bool:
        """The residuals are the wall :meth:`residuals` returns where the model cannot run."""
        return bool(residuals.size) and bool(np.all(residuals == WALL))

    def residual_size(self, k_end: int) -> int:
        size = self.layout.n_wheels * (k_end + 1)
        return size + (3 * (k_end + 1) if self.layout.has_pose and self.pose_fitted else 0)

    def first_guess(self) -> np.ndarray:
        """``z`` at the first guess: fields as given, offsets 0, velocity from the encoders,
        each shaft in the middle of its first count."""
        lay, log = self.layout, self.log
        z = np.zeros(lay.size)
        z[lay.velocity] = self.velocity_from_encoders()
        if lay.has_pose:
            z[lay.pose] = log.pose[:, 0]
        z[lay.first_counts] = 0.5 * self.quantum
        return z

    def velocity_from_encoders(self) -> np.ndarray:
        """The body velocity at the first sample, from the encoders' first rates (average radii)."""
        log, b = self.log, self.base
        k = min(log.time.size - 1, max(2, int(np.searchsorted(log.time, log.time[0] + 0.05))))
        t = log.time[: k + 1] - log.time[0]
        rates = (
            np.polyfit(t, log.encoder_angles[:, : k + 1].T, 1)[0]
            if k >= 2
            else (
                (log.encoder_angles[:, 1] - log.encoder_angles[:, 0]) / (log.time[1] - log.time[0])
            )
        )
        J = wheel_jacobian(b, np.full(b.n_wheels, b.L_average))
        v, *_ = np.linalg.lstsq(J, b.R * np.asarray(rates), rcond=None)
        return np.asarray(v)


@dataclass(frozen=True)
class Stage:
    """One stage of :func:`staged_fit`: the window fitted and how well."""

    name: str
    window: float  # [s] of the log fitted
    variance_factor: float  # weighted residual sum of squares per residual
    evaluations: int  # model runs the stage used


def staged_fit(
    problem: FitProblem,
    z0: np.ndarray,
    *,
    grid: int = 16,
    starts: int = 4,
    first_window: float = 1.0,
    max_evaluations: int = 4000,
) -> tuple[np.ndarray, Any, list[Stage]]:
    """The average model first, offsets on a grid, the best few carried to the whole log.

    The residuals are far from quadratic in the offsets (each wheel's switching times move
    with them) and in parameters that make the angles drift over a long window, so the fit
    starts where both are tame: (1) the average model, which does not depend on the
    offsets, fitted over the whole log brings the parameters close; (2) the first
    ``first_window`` seconds are scanned wheel by wheel over ``grid`` offsets and the
    ``starts`` best combinations are each fitted there; (3) the best is carried through ever
    longer windows (:func:`windows`) to the whole log, and the next one too if it ends with
    a variance factor above ``RETRY_VARIANCE``. The first window lasts at least until every
    wheel has turned through ``FIRST_SWITCHES`` sectors.

    Parameters
    ----------
    problem : FitProblem
        The residuals.
    z0 : ndarray
        The first guess.
    grid : int
        Offsets tried per wheel over the pattern's period.
    starts : int
        Offset combinations fitted on the first window.
    first_window : float
        Length of the first window [s].
    max_evaluations : int
        Budget of model runs for the whole fit (finite-difference runs included).

    Returns
    -------
    z : ndarray
        The optimum.
    result : scipy.optimize.OptimizeResult
        The last stage's ``least_squares`` result.
    stages : list of Stage
        What each stage fitted and reached.
    """
    K = problem.log.time.size - 1
    t0 = float(problem.log.time[0])
    first_window = max(first_window, _switching_time(problem, FIRST_SWITCHES))
    ends = [
        int(np.searchsorted(problem.log.time, t0 + w))
        for w in windows(problem.log.duration, first_window)
    ]
    ends = [min(max(k, 2), K) for k in ends]
    run = _Runner(problem, max_evaluations)
    before = problem.evaluations
    z = _average_fit(problem, np.array(z0, dtype=float), K, 0.15 * max_evaluations)
    run.record("average model", K, math.nan, before)
    before = problem.evaluations
    problem.pose_fitted = False  # the offsets act through the encoders: search on them alone
    try:
        candidates = _offset_candidates(problem, z, ends[0], grid, starts)
        run.record("offset grid", ends[0], math.nan, before)
        started = sorted(
            (run.fit("start", z, ends[0], 0.25 / len(candidates)) for z in candidates),
            key=lambda r: r.cost,
        )
        for _ in range(REFINEMENTS):  # the offsets again, the other unknowns at the best start's
            (z,) = _offset_candidates(problem, problem.wrapped(started[0].x), ends[0], grid, 1)
            res = run.fit("refine", z, ends[0], 0.05)
            gain = 1.0 - res.cost / max(started[0].cost, 1e-300)
            if gain > 0.0:
                started[0] = res
            if gain < 1e-3:  # no better offsets nearby
                break
    finally:
        problem.pose_fitted = True
    best: Any = None
    for rank, start in enumerate(started):  # the best start; the next ones if it ends badly
        result = start
        reserve = 0.5 if rank + 1 < len(started) else 1.0  # keep some for the next start
        for j, k_end in enumerate(ends[1:]):
            share = reserve / (len(ends) - 1 - j)
            result = run.fit("window", result.x, k_end, share)
            if result.status == 0 and not run.spent():  # stopped on its share: once more
                result = run.fit("window", result.x, k_end, share)
        if best is None or result.cost < best.cost:
            best = result
        if _variance(result) <= RETRY_VARIANCE or run.spent():
            break
    return problem.wrapped(best.x), best, run.stages


def _switching_time(problem: FitProblem, sectors: float) -> float:
    """The time [s] by which every wheel has turned through ``sectors`` contact sectors (the
    encoders' travel), or the whole log: the first window must see each wheel switch."""
    log = problem.log
    travel = np.cumsum(np.abs(np.diff(log.encoder_angles, axis=1)), axis=1)
    need = sectors * problem.base.sector_width
    times = []
    for row in travel:
        k = int(np.searchsorted(row, need))
        times.append(log.time[min(k + 1, log.time.size - 1)] - log.time[0])
    return float(max(times))


def _variance(result: Any) -> float:
    """The variance factor a ``least_squares`` result reached."""
    return 2.0 * float(result.cost) / max(result.fun.size, 1)


class _Runner:
    """Runs :func:`staged_fit`'s least-squares stages within one budget and records each."""

    def __init__(self, problem: FitProblem, max_evaluations: int) -> None:
        self.problem = problem
        self.end = problem.evaluations + max_evaluations
        self.stages: list[Stage] = []

    def spent(self) -> bool:
        return self.problem.evaluations >= self.end

    def record(self, name: str, k_end: int, variance: float, before: int) -> None:
        log = self.problem.log
        window = float(log.time[k_end] - log.time[0])
        self.stages.append(Stage(name, window, variance, self.problem.evaluations - before))

    def fit(self, name: str, z: np.ndarray, k_end: int, share: float) -> Any:
        """Least squares on samples ``0..k_end`` with ``share`` of the budget left (the
        initial pose held while the pose is not fitted: nothing would determine it)."""
        problem, before = self.problem, self.problem.evaluations
        free = np.ones(z.size, dtype=bool)
        if not problem.pose_fitted:
            free[problem.layout.pose] = False
        runs = int(share * max(self.end - before, 0))
        res = _least_squares(problem, problem.wrapped(z), k_end, free, runs)
        self.record(name, k_end, _variance(res), before)
        return res


def _least_squares(
    problem: FitProblem, z: np.ndarray, k_end: int, free: np.ndarray, runs: int
) -> Any:
    """``least_squares`` of samples ``0..k_end`` over the unknowns ``free`` (the rest held at
    ``z``), within the bounds and about ``runs`` model runs; ``result.x`` is the whole ``z``."""
    lo, hi = problem.bounds()
    nfev = max(2, runs // (int(free.sum()) + 1))  # its Jacobian runs are not in max_nfev

    def residuals(sub: np.ndarray) -> np.ndarray:
        trial = z.copy()
        trial[free] = sub
        return problem.residuals(trial, k_end)

    res = least_squares(
        residuals,
        z[free],
        bounds=(lo[free], hi[free]),
        method="trf",
        x_scale="jac",
        diff_step=DIFF_STEP,
        max_nfev=nfev,
    )
    x = z.copy()
    x[free] = res.x
    res.x = x
    return res


def windows(duration: float, first: float = 1.0) -> list[float]:
    """The lengths [s] the fit works through: ``first``, ``3 first``, then 2.5 times longer
    each, up to the whole log (a window beyond 80 % of it is left out: the whole log follows).

    Parameters
    ----------
    duration : float
        The log's length [s].
    first : float
        The first window [s].

    Returns
    -------
    list of float
        Increasing lengths, the last one ``duration``.

    Examples
    --------
    >>> windows(20.0)
    [1.0, 3.0, 7.5, 20.0]
    """
    out, w = [], first
    while w < 0.8 * duration:
        out.append(w)
        w = 3.0 * first if w == first else 2.5 * w
    return [*out, duration]


def _average_fit(problem: FitProblem, z: np.ndarray, k_end: int, budget: float) -> np.ndarray:
    """The fields the average model sees, fitted with it over the whole log.

    The average model (every radius ``L_a``) does not depend on the encoder offsets, and its
    residuals are smooth in the parameters, so it brings a first guess 20 % off close to
    the truth before the offsets are searched. It sees the radii only through ``L_a``: with
    both radii fitted the gap ``D_out - D_in`` stays as guessed here.
    """
    lay = problem.layout
    free = np.zeros(z.size, dtype=bool)
    free[: lay.n_params] = True
    if "D_in" in lay.fit and "D_out" in lay.fit:
        free[lay.fit.index("D_out")] = False
    free[lay.velocity] = True
    free[lay.pose] = True

    problem.model = "average"
    try:
        res = _least_squares(problem, z, k_end, free, int(budget))
    finally:
        problem.model = "detailed"
    out = z.copy()
    out[: lay.n_params] = res.x[: lay.n_params]
    # only the fields: the average model's initial state absorbs its own error (its ripple),
    # and a velocity or pose fitted to that would mislead the offsets' search
    return out


def _joint_candidates(problem: FitProblem, z: np.ndarray, k_end: int, starts: int) -> list:
    """The ``starts`` best offset combinations of a joint grid (``JOINT_GRID`` per wheel)."""
    lay = problem.layout
    values = problem.period * np.arange(JOINT_GRID) / JOINT_GRID
    scored = []
    for combo in itertools.product(values, repeat=lay.n_wheels):
        trial = z.copy()
        trial[lay.offsets] = combo
        r = problem.residuals(trial, k_end)
        scored.append((float(r @ r), trial))
    scored.sort(key=lambda item: item[0])
    return [trial for _, trial in scored[:starts]]


def _offset_candidates(
    problem: FitProblem, z: np.ndarray, k_end: int, grid: int, starts: int
) -> list[np.ndarray]:
    """The ``starts`` most promising offset combinations: a joint grid over every wheel's
    offset when there are few wheels (``JOINT_GRID ** N <= MAX_JOINT``), else (and for a
    single start, around ``z``) a wheel-by-wheel scan of ``grid`` values."""
    lay = problem.layout
    if starts > 1 and JOINT_GRID**lay.n_wheels <= MAX_JOINT:
        return _joint_candidates(problem, z, k_end, starts)
    values = problem.period * np.arange(grid) / grid
    ranked: list[np.ndarray] = []
    for _sweep in range(2):  # two passes: the second with every other wheel at its best
        ranked = []
        for i in range(lay.n_wheels):
            costs = []
            for value in values:
                trial = z.copy()
                trial[lay.offsets.start + i] = value
                r = problem.residuals(trial, k_end)
                costs.append(float(r @ r))
            order = np.argsort(costs)
            ranked.append(values[order])
            z[lay.offsets.start + i] = values[order[0]]
    out = [z.copy()]
    for i in range(lay.n_wheels):  # the runner-up of each wheel, the others at their best
        if len(out) >= starts:
            break
        alt = z.copy()
        alt[lay.offsets.start + i] = ranked[i][1]
        out.append(alt)
    return out


def fit_initial_conditions(
    problem: FitProblem, k_end: int, *, grid: int = 16, starts: int = 4, budget: int = 1500
) -> np.ndarray:
    """The offsets, initial velocity and pose that fit samples ``0..k_end``, fields fixed.

    Parameters
    ----------
    problem : FitProblem
        The residuals (its ``fit`` may be empty).
    k_end : int
        Last sample of the window.
    grid, starts : int
        As :func:`staged_fit`.
    budget : int
        Model runs at most.

    Returns
    -------
    ndarray
        The fitted ``z``.
    """
    end = problem.evaluations + budget
    z = problem.first_guess()
    best: Any = None
    candidates = _offset_candidates(problem, z, k_end, grid, starts)
    for z in candidates:
        left = max(end - problem.evaluations, 0) // max(len(candidates), 1)
        every = np.ones(z.size, dtype=bool)
        res = _least_squares(problem, problem.wrapped(z), k_end, every, left)
        if best is None or res.cost < best.cost:
            best = res
    return problem.wrapped(best.x)
