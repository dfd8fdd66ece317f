"""From a real robot's log to its parameters: :func:`identify` and the held-out :func:`validate`.

:func:`identify` fits the named ``RobotParameters`` fields and every encoder's offset in the
contact pattern to a log (:mod:`.robot_log`) by weighted nonlinear least squares on the
event-accurate switched model (the private ``_fit``), and says how sure it is: a standard
error and a 95 % interval per value (Gauss–Newton covariance at the optimum, scaled by the
residual variance), the correlation matrix, and which parameters this log cannot separate.
:func:`validate` replays another log with given parameters, detailed and average model side
by side (docs/guide/identification.md).
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._files import write_atomic
from .._plotting import Plottable
from ..model.parameters import RobotParameters
from ._fit import (
    FITTABLE,
    FitProblem,
    Stage,
    encoder_quantum,
    pose_noise_estimate,
    staged_fit,
)
from .robot_log import RobotLog, read_log

__all__ = [
    "CORRELATED",
    "IdentificationResult",
    "IdentificationWarning",
    "identify",
]

#: Two fitted values whose estimates correlate beyond this are "not separately identifiable".
CORRELATED = 0.99
#: A fitted value whose 95 % interval's half-width exceeds this fraction of the value is "not
#: identifiable from this log".
WIDE = 0.5
#: Eigenvalues of the normalised information matrix below this fraction of the largest are
#: directions the log does not determine at all.
_NULL = 1e-10
#: A fit whose variance factor ends above this (residuals ten times the noise they were
#: weighted by) is reported as not converged, whatever the optimiser says.
POOR_FIT = 100.0
#: 95 % two-sided normal quantile.
Z95 = 1.959963984540054


class IdentificationWarning(UserWarning):
    """The log does not determine some parameters (they are named)."""


@dataclass(frozen=True)
class IdentificationResult(Plottable):
    """What :func:`identify` found, and how sure it is.

    Figures: ``.plot(kind)`` with kind ``"fit"``, ``"residuals"``, ``"intervals"`` (the first is the
    default).

    Attributes
    ----------
    robot : RobotParameters
        The fitted parameters (the fields not fitted as given).
    fit : tuple of str
        The fields fitted.
    estimates, standard_errors : dict
        Each fitted field's value and standard error (SI units; ``inf``: not determined).
    intervals : dict
        Each fitted field's 95 % interval ``(low, high)``.
    encoder_offsets : ndarray, shape (N,)
        Each encoder's zero in the contact pattern [rad], in ``[0, 2w)``:
        ``phi = encoder angle + offset``.
    offset_standard_errors : ndarray, shape (N,)
        Their standard errors [rad].
    initial_state : ndarray, shape (6 + N,)
        The fitted state at the first sample (pose, velocity, true shaft angles).
    labels : tuple of str
        Names of every unknown (fields, ``offset1..N``, ``vx0, vy0, omega0`` and, with motion
        capture, ``x0, y0, theta0``), the order of ``correlation``.
    correlation : ndarray
        Correlation matrix of the unknowns (NaN where a standard error is infinite).
    residuals : dict
        Model minus log on the log's samples: ``"encoders"`` (N, K) [rad] and, with motion
        capture, ``"pose"`` (3, K) [m, m, rad].
    rms : dict
        RMS of the residual per signal (``phi1..``, ``x, y, theta``).
    noise : dict
        The standard deviation each signal was weighted with (``"encoder"``, ``"x"`` ...).
    variance_factor : float
        Weighted residual sum of squares per degree of freedom: about 1 when the model fits
        to the noise; the covariance is scaled by it when it is larger.
    converged : bool
        The optimiser stopped on a tolerance (not on its budget) with a variance factor at
        most :data:`POOR_FIT`.
    message : str
        The optimiser's message.
    evaluations : int
        Model runs used.
    not_identifiable : tuple of str
        Fitted fields (and offsets) this log does not determine (infinite or wide intervals,
        or a correlation beyond :data:`CORRELATED`).
    warnings : tuple of str
        What was warned about (also issued as :class:`IdentificationWarning`).
    stages : tuple of Stage
        The fit's stages: the window each fitted [s], the variance factor it reached and the
        model runs it used.
    log : RobotLog
        The log fitted.
    """

    robot: RobotParameters
    fit: tuple[str, ...]
    estimates: dict[str, float]
    standard_errors: dict[str, float]
    intervals: dict[str, tuple[float, float]]
    encoder_offsets: np.ndarray
    offset_standard_errors: np.ndarray
    initial_state: np.ndarray
    labels: tuple[str, ...]
    correlation: np.ndarray
    residuals: dict[str, np.ndarray]
    rms: dict[str, float]
    noise: dict[str, float]
    variance_factor: float
    converged: bool
    message: str
    evaluations: int
    not_identifiable: tuple[str, ...]
    warnings: tuple[str, ...] = field(default=())
    stages: tuple[Stage, ...] = field(default=())
    log: RobotLog | None = None

    def __repr__(self) -> str:
        parts = ", ".join(
            f"{n}={self.estimates[n]:.6g}±{self.standard_errors[n]:.2g}" for n in self.fit
        )
        state = "converged" if self.converged else "NOT converged"
        offsets = np.round(self.encoder_offsets, 4).tolist()
        return f"<IdentificationResult {state}: {parts}; offsets {offsets} rad>"

    @property
    def identifiable(self) -> bool:
        """Every fitted value is determined by the log (none in :attr:`not_identifiable`)."""
        return not self.not_identifiable

    def to_toml(self, path: str | os.PathLike[str] | None = None) -> str:
        """The fitted parameters as a parameter file, the intervals as comments.

        Parameters
        ----------
        path : path, optional
            Also write the text there (atomically).

        Returns
        -------
        str
            The TOML text (``--params`` and :meth:`RobotParameters.from_file` read it).
        """
        head = [f"# fitted by omni_analysis.identify to {self.log.source if self.log else 'a log'}"]
        for name in self.fit:
            lo, hi = self.intervals[name]
            head.append(
                f"# {name} = {self.estimates[name]:.6g} +- {self.standard_errors[name]:.3g} "
                f"(95 % interval {lo:.6g} .. {hi:.6g})"
            )
        offsets = ", ".join(f"{o:.6f}" for o in self.encoder_offsets)
        head.append(f"# encoder offsets [rad] (phi = encoder + offset): {offsets}")
        if self.not_identifiable:
            head.append(f"# NOT identifiable from this log: {', '.join(self.not_identifiable)}")
        text = "\n".join(head) + "\n" + self.robot.to_toml()
        if path is not None:
            write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
        return text


def identify(
    log: RobotLog | str | os.PathLike[str],
    robot: RobotParameters,
    fit: Sequence[str] = ("m", "Iv", "b0", "D_in", "D_out"),
    *,
    encoder_counts: int | None = None,
    pose_noise: tuple[float, float] | None = None,
    use_pose: bool = True,
    reset: str = "continuous",
    sliding: str = "equivalent",
    max_evaluations: int = 4000,
) -> IdentificationResult:
    """Fit a robot's parameters and its encoders' offsets to a logged experiment.

    Parameters
    ----------
    log : RobotLog or path
        The log (a file is read with :func:`~omni_analysis.read_log`).
    robot : RobotParameters
        The first guess; fields not in ``fit`` keep its values.
    fit : sequence of str
        The ``RobotParameters`` fields to fit (scalars: ``m, Iv, R, D_in, D_out, I0, kt, kb,
        n, b0, Ra``). The encoder offsets, the initial velocity and (with motion capture)
        the initial pose are always estimated.
    encoder_counts : int, optional
        Encoder counts per shaft turn (the readings' weight is ``q / sqrt(12)`` with ``q = 2
        pi / counts``); default: ``q`` read from the log (its smallest step).
    pose_noise : (float, float), optional
        Standard deviation of the motion-capture position [m] and heading [rad]; default
        estimated from the log (second differences).
    use_pose : bool
        Fit the logged pose as well as the encoders.
    reset, sliding : str
        The switched model's options (as :func:`~omni_analysis.simulate`).
    max_evaluations : int
        Budget of model runs for the whole fit (a fit that needs more stops there and says it
        did not converge).

    Returns
    -------
    IdentificationResult
        The fitted robot, intervals, offsets, residuals and what the log cannot determine.

    Examples
    --------
    A robot 10 % heavier than the paper's, its encoders zeroed anywhere, 4 s of excitation:

    >>> import omni_analysis as oa
    >>> guess = oa.RobotParameters.paper()
    >>> plan = oa.excitation(guess, 4.0, u_max=12.0, fit=("m",))
    >>> log = oa.simulated_log(guess.replace(m=36.3), plan.times, plan.voltages,
    ...                        encoder_offsets=[0.3, 0.9, 0.1])
    >>> res = oa.identify(log, guess, fit=("m",))
    >>> round(res.estimates["m"], 2), res.converged, res.identifiable
    (36.3, True, True)
    >>> res.encoder_offsets.round(2).tolist()
    [0.3, 0.9, 0.1]
    """
    fit = checked_fit(fit)
    if not isinstance(log, RobotLog):
        log = read_log(log, robot)
    elif log.n_wheels != robot.n_wheels:
        raise ValueError(
            f"log {log.source!r} has {log.n_wheels} wheels; the robot has {robot.n_wheels}"
        )
    q = (
        2.0 * math.pi / _checked_counts(encoder_counts)
        if encoder_counts
        else encoder_quantum(log.encoder_angles)
    )
    if q <= 0.0:
        raise ValueError(f"log {log.source!r}: no encoder reading ever changes; nothing to fit")
    sigma_pose = pose_sigma(log, pose_noise)
    problem = FitProblem(log, robot, fit, q / math.sqrt(12.0), sigma_pose, reset, sliding, use_pose)
    if (
        isinstance(max_evaluations, bool)
        or not isinstance(max_evaluations, int)
        or max_evaluations < 50
    ):
        raise ValueError(f"max_evaluations must be an integer >= 50; got {max_evaluations!r}")
    z, opt, stages = staged_fit(problem, problem.first_guess(), max_evaluations=max_evaluations)
    return _result(problem, z, opt, q, sigma_pose, stages)


def checked_fit(fit: Sequence[str]) -> tuple[str, ...]:
    if isinstance(fit, str):
        fit = tuple(f.strip() for f in fit.split(",") if f.strip())
    fit = tuple(fit)
    unknown = [f for f in fit if f not in FITTABLE]
    if unknown or not fit or len(set(fit)) != len(fit):
        raise ValueError(
            f"fit must name distinct RobotParameters fields among {list(FITTABLE)}; got "
            f"{list(fit)!r}"
        )
    return fit


def _checked_counts(counts: int) -> int:
    if isinstance(counts, bool) or not isinstance(counts, (int, np.integer)) or counts < 2:
        raise ValueError(f"encoder_counts must be an integer >= 2 per turn; got {counts!r}")
    return int(counts)


def pose_sigma(log: RobotLog, pose_noise: tuple[float, float] | None) -> np.ndarray:
    """The pose's weights [m, m, rad]: ``pose_noise`` checked, or estimated from the log.

    Parameters
    ----------
    log : RobotLog
        The log.
    pose_noise : (float, float) or None
        Position [m] and heading [rad] standard deviations, or None to estimate them.

    Returns
    -------
    ndarray, shape (3,)
        The standard deviations of ``x, y, theta`` (ones when the log has no pose).
    """
    if log.pose is None:
        return np.ones(3)
    if pose_noise is None:
        est = pose_noise_estimate(log.pose)
        floor = np.array([1e-6, 1e-6, 1e-6])  # a noiseless (synthetic) pose: micrometres
        return np.maximum(est, floor)
    try:
        s_xy, s_th = (float(v) for v in pose_noise)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"pose_noise must be (position [m], heading [rad]); got {pose_noise!r}"
        ) from exc
    if not (s_xy > 0 and s_th > 0 and math.isfinite(s_xy) and math.isfinite(s_th)):
        raise ValueError(f"pose_noise must be two positive standard deviations; got {pose_noise!r}")
    return np.array([s_xy, s_xy, s_th])


def central_jacobian(problem: FitProblem, z: np.ndarray) -> np.ndarray:
    """The weighted residuals' Jacobian at ``z`` by central differences (for the covariance)."""
    cols = []
    for j in range(z.size):
        h = 1e-5 * max(1.0, abs(z[j]))
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        cols.append((problem.residuals(zp) - problem.residuals(zm)) / (2.0 * h))
    return np.column_stack(cols)


def covariance(
    J: np.ndarray, factor: float, scores: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The unknowns' covariance and a mask of those the data do not determine.

    With ``scores`` (each sample's ``J_k^T r_k``, summed over the signals at that sample) it
    is the sandwich ``A^-1 S A^-1`` (``A = J^T J``) whose middle ``S`` is the Newey–West
    (Bartlett) estimate of the scores' long-run covariance: quantisation errors of a slowly
    turning shaft are correlated from sample to sample, which ``factor A^-1`` (the
    Gauss–Newton covariance for independent residuals) would not see. Directions of the
    column-normalised ``A`` with eigenvalues below ``_NULL`` times the largest are not
    determined; every unknown loading on one gets an infinite variance, the rest the inverse
    on the determined subspace.

    Parameters
    ----------
    J : ndarray, shape (m, n)
        Jacobian of the weighted residuals.
    factor : float
        Residual variance factor (used without ``scores``).
    scores : ndarray, shape (K, n), optional
        Per-sample scores.

    Returns
    -------
    cov : ndarray, shape (n, n)
        The covariance (``inf`` rows and columns for the undetermined).
    undetermined : ndarray of bool, shape (n,)
        The unknowns the data do not determine.
    """
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0.0] = 1.0
    A = (J / scale).T @ (J / scale)
    w, V = np.linalg.eigh(A)
    keep = w > _NULL * max(w.max(), 1e-300)
    undetermined = np.zeros(J.shape[1], dtype=bool)
    if not keep.all():
        undetermined = np.abs(V[:, ~keep]).max(axis=1) > 0.05
    inv = (V[:, keep] / w[keep]) @ V[:, keep].T
    if scores is None:
        middle = factor * A
    else:
        middle = long_run_covariance(scores / scale)
    cov = inv @ middle @ inv / np.outer(scale, scale)
    cov[undetermined, :] = np.inf
    cov[:, undetermined] = np.inf
    return cov, undetermined


def long_run_covariance(scores: np.ndarray) -> np.ndarray:
    """Newey–West estimate of ``sum_k s_k`` 's covariance, Bartlett weights, the usual lag rule.

    Parameters
    ----------
    scores : ndarray, shape (K, n)
        A series of (mean-zero at the optimum) score vectors.

    Returns
    -------
    ndarray, shape (n, n)
        ``sum_{|l| <= L} (1 - |l|/(L+1)) sum_k s_k s_{k+l}^T`` with
        ``L = floor(4 (K/100)^(2/9))``.
    """
    K = scores.shape[0]
    lags = int(4.0 * (K / 100.0) ** (2.0 / 9.0))
    S = scores.T @ scores
    for lag in range(1, min(lags, K - 1) + 1):
        C = scores[lag:].T @ scores[:-lag]
        S += (1.0 - lag / (lags + 1.0)) * (C + C.T)
    return S


def physical_covariance(
    problem: FitProblem, z: np.ndarray, cov_z: np.ndarray, undetermined: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The covariance of the fields' values (not of the fit's coordinates) and the standard
    errors of every unknown (``inf`` where undetermined).

    Parameters
    ----------
    problem : FitProblem
        The fit (its map from coordinates to values).
    z : ndarray
        Where.
    cov_z : ndarray
        Covariance in the fit's coordinates (:func:`covariance`).
    undetermined : ndarray of bool
        The unknowns the data do not determine.

    Returns
    -------
    cov : ndarray
        Covariance of the values (fields in SI, offsets [rad], velocity, pose).
    se : ndarray
        Their standard errors.
    """
    p = problem.layout.n_params
    G = np.eye(z.size)
    G[:p, :p] = problem.value_jacobian(z)
    cov = G @ np.where(np.isfinite(cov_z), cov_z, 0.0) @ G.T
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    se[undetermined] = np.inf
    return cov, se


def _result(
    problem: FitProblem,
    z: np.ndarray,
    opt: Any,
    q: float,
    sigma_pose: np.ndarray,
    stages: list[Stage],
) -> IdentificationResult:
    lay, log = problem.layout, problem.log
    r = problem.residuals(z)
    dof = max(r.size - z.size, 1)
    factor = max(1.0, float(r @ r) / dof)
    J = central_jacobian(problem, z)
    cov_z, undetermined = covariance(J, factor, problem.sample_scores(J, r))
    cov, se_all = physical_covariance(problem, z, cov_z, undetermined)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_all, se_all)
    corr[undetermined, :] = np.nan
    corr[:, undetermined] = np.nan
    values = problem.values_of(z)
    fitted = problem.robot_of(z)
    labels = tuple(lay.labels())
    estimates = {n: float(values[n]) for n in lay.fit}
    ses = {n: float(se_all[j]) for j, n in enumerate(lay.fit)}
    intervals = {n: (estimates[n] - Z95 * ses[n], estimates[n] + Z95 * ses[n]) for n in lay.fit}
    X = problem.predicted(z)
    notes, bad = _identifiability(labels, estimates, ses, corr, undetermined, lay)
    _rotation_check(X, problem, notes, bad)
    N = lay.n_wheels
    enc = problem.encoder_error(X, z)
    residuals = {"encoders": enc}
    rms = {f"phi{i + 1}": float(np.sqrt(np.mean(enc[i] ** 2))) for i in range(N)}
    noise = {"encoder": q / math.sqrt(12.0)}
    if lay.has_pose:
        pose = X[:3] - log.pose
        residuals["pose"] = pose
        for k, name in enumerate(("x", "y", "theta")):
            rms[name] = float(np.sqrt(np.mean(pose[k] ** 2)))
            noise[name] = float(sigma_pose[k])
    variance = float(r @ r) / dof
    converged = bool(opt.status > 0) and not problem.failed(r) and variance <= POOR_FIT
    if not converged:
        why = (
            f"its residuals are {math.sqrt(variance):.3g} times the noise (variance factor "
            f"{variance:.3g} > {POOR_FIT:g}): a wrong basin of the offsets, or a model that "
            "does not describe this robot"
            if variance > POOR_FIT
            else str(opt.message)
        )
        notes.append(f"the fit did not converge: {why}")
    for note in notes:
        warnings.warn(note, IdentificationWarning, stacklevel=3)
    return IdentificationResult(
        robot=fitted,
        fit=lay.fit,
        estimates=estimates,
        standard_errors=ses,
        intervals=intervals,
        encoder_offsets=np.mod(z[lay.offsets], problem.period),
        offset_standard_errors=se_all[lay.offsets],
        initial_state=problem.initial_state(z),
        labels=labels,
        correlation=corr,
        residuals=residuals,
        rms=rms,
        noise=noise,
        variance_factor=variance,
        converged=converged,
        message=str(opt.message),
        evaluations=problem.evaluations,
        not_identifiable=tuple(bad),
        warnings=tuple(notes),
        stages=tuple(stages),
        log=log,
    )


def _identifiability(
    labels: tuple[str, ...],
    estimates: dict[str, float],
    ses: dict[str, float],
    corr: np.ndarray,
    undetermined: np.ndarray,
    lay: Any,
) -> tuple[list[str], list[str]]:
    """Warnings naming what the log does not determine, and the names concerned."""
    notes: list[str] = []
    bad: list[str] = []
    names = list(lay.fit) + [f"offset{i + 1}" for i in range(lay.n_wheels)]
    none = [labels[j] for j in np.nonzero(undetermined)[0] if labels[j] in names]
    if none:
        notes.append(
            f"this log does not determine {', '.join(none)}: some combination of them leaves "
            "it unchanged (a direction without sensitivity)"
        )
        bad += none
    wide = [n for n in lay.fit if n not in bad and Z95 * ses[n] > WIDE * abs(estimates[n])]
    if wide:
        notes.append(
            f"this log determines {', '.join(wide)} only loosely (95 % interval wider than "
            f"±{WIDE:.0%} of the value)"
        )
        bad += wide
    pairs = []
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            if abs(corr[a, b]) > CORRELATED:
                pairs.append((names[a], names[b], corr[a, b]))
    if pairs:
        text = ", ".join(f"{a} and {b} (correlation {c:+.3f})" for a, b, c in pairs)
        notes.append(f"not separately identifiable from this log: {text}")
        bad += [n for a, b, _ in pairs for n in (a, b) if n not in bad]
    return notes, bad


#: Rotation below this fraction of the translation (``L_a |omega|`` against ``|v|``, RMS over
#: the log) leaves the inertia, the radii and the offsets to a term too small to trust.
LITTLE_ROTATION = 0.05
_ROTATIONAL = ("Iv", "D_in", "D_out")


def _rotation_check(X: np.ndarray, problem: FitProblem, notes: list[str], bad: list[str]) -> None:
    """Name the fields only rotation determines when the robot hardly rotates in this log.

    The contact radii enter the wheel speeds only through ``L_i omega`` (docs/model.md §2) and
    the inertia ``Iv`` only through the rotation, so a log without rotation determines them
    (and the encoder offsets, which set when each radius applies) through the Coriolis term
    alone: a fit can look tight locally while a whole curve of ``(Iv, D_in, D_out)`` fits
    the log about equally well.
    """
    speed = float(np.sqrt(np.mean(X[3] ** 2 + X[4] ** 2)))
    turn = problem.base.L_average * float(np.sqrt(np.mean(X[5] ** 2)))
    ratio = turn / speed if speed > 0.0 else 0.0
    if ratio >= LITTLE_ROTATION:
        return
    names = [n for n in _ROTATIONAL if n in problem.layout.fit]
    names += [f"offset{i + 1}" for i in range(problem.layout.n_wheels)]
    notes.append(
        f"the robot hardly rotates in this log (L_a |omega| is {ratio:.1%} of the speed, RMS): "
        f"{', '.join(names)} are determined only through the rotation and cannot be trusted "
        "from it; log a run that turns while it translates (oa.excitation)"
    )
    bad.extend(n for n in names if n not in bad)
