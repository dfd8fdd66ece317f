"""The held-out check of identified parameters: :func:`validate` predicts another log.

Only what no parameter file can hold is estimated from the new log: the initial velocity,
the initial pose and the encoders' offsets (incremental encoders zero wherever the robot was
switched on), on its first ``calibration`` seconds. Everything after that is a prediction of
the detailed switched model and of the average model with the given parameters.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from ..model.parameters import RobotParameters
from ._fit import FitProblem, encoder_quantum, fit_initial_conditions
from .identification import pose_sigma
from .robot_log import RobotLog, read_log

__all__ = ["ValidationResult", "validate"]


@dataclass(frozen=True)
class ValidationResult(Plottable):
    """How well parameters predict a log they were not fitted to.

    Figures: ``.plot(kind)`` with kind ``"errors"``, ``"path"`` (the first is the default).

    Attributes
    ----------
    robot : RobotParameters
        The parameters checked.
    log : RobotLog
        The log predicted.
    calibration : float
        Seconds at the start of the log used to estimate the initial state and the offsets;
        the errors below are over the rest.
    encoder_offsets : ndarray, shape (N,)
        The offsets estimated from this log [rad].
    predicted : dict
        ``"detailed"`` and ``"average"``: the model states at the log's samples, (6 + N, K).
    rms : dict
        ``rms[model][signal]``: the RMS prediction error after the calibration window, per
        encoder (``phi1..``, rad) and, with motion capture, ``x, y`` [m] and ``theta`` [rad].
    max : dict
        ``max[model][signal]``: the largest error there, same keys.
    """

    robot: RobotParameters
    log: RobotLog
    calibration: float
    encoder_offsets: np.ndarray
    predicted: dict[str, np.ndarray]
    rms: dict[str, dict[str, float]]
    max: dict[str, dict[str, float]]

    def __repr__(self) -> str:
        d, a = self.rms["detailed"], self.rms["average"]
        enc_d = max(v for k, v in d.items() if k.startswith("phi"))
        enc_a = max(v for k, v in a.items() if k.startswith("phi"))
        return (
            f"<ValidationResult of {self.log.source!r}: worst encoder RMS error detailed "
            f"{enc_d:.3g} rad, average {enc_a:.3g} rad>"
        )


def validate(
    log: RobotLog | str | os.PathLike[str],
    robot: RobotParameters,
    *,
    calibration: float = 1.0,
    reset: str = "continuous",
    sliding: str = "equivalent",
) -> ValidationResult:
    """Predict a log with given parameters: the detailed and the average model side by side.

    Parameters
    ----------
    log : RobotLog or path
        A log the parameters were not fitted to.
    robot : RobotParameters
        The parameters to check (for example ``identify(...).robot``).
    calibration : float
        Seconds at the log's start on which the initial state and the encoder offsets are
        estimated (they are not parameters of the robot); the errors are over the rest.
    reset, sliding : str
        The switched model's options (as :func:`~omni_analysis.simulate`).

    Returns
    -------
    ValidationResult
        The predictions and their errors per signal.

    Examples
    --------
    >>> from importlib.resources import files
    >>> import omni_analysis as oa
    >>> path = files("omni_analysis") / "data" / "example_log.csv"
    >>> check = oa.validate(path, oa.RobotParameters.paper())
    >>> sorted(check.rms)
    ['average', 'detailed']
    """
    if not isinstance(log, RobotLog):
        log = read_log(log, robot)
    elif log.n_wheels != robot.n_wheels:
        raise ValueError(
            f"log {log.source!r} has {log.n_wheels} wheels; the robot has {robot.n_wheels}"
        )
    if not (isinstance(calibration, (int, float)) and 0.0 < calibration < log.duration):
        raise ValueError(
            f"calibration must be a number of seconds in (0, {log.duration:g}) (the log's "
            f"length); got {calibration!r}"
        )
    q = encoder_quantum(log.encoder_angles) or 1e-6
    sigma_pose = pose_sigma(log, None)  # estimated from the log, as identify does
    problem = FitProblem(log, robot, (), q / math.sqrt(12.0), sigma_pose, reset, sliding)
    k_cal = int(np.searchsorted(log.time, log.time[0] + calibration))
    z = fit_initial_conditions(problem, max(k_cal, 2))
    predicted = {"detailed": problem.predicted(z)}
    problem.model = "average"
    predicted["average"] = problem.predicted(z)
    rms: dict[str, dict[str, float]] = {}
    worst: dict[str, dict[str, float]] = {}
    offsets = z[problem.layout.offsets]
    for model, X in predicted.items():
        rms[model], worst[model] = _errors(problem.encoder_error(X, z), X, log, k_cal)
    return ValidationResult(
        robot,
        log,
        float(log.time[k_cal] - log.time[0]),
        np.mod(offsets, problem.period),
        predicted,
        rms,
        worst,
    )


def _errors(
    encoder: np.ndarray, X: np.ndarray, log: RobotLog, k0: int
) -> tuple[dict[str, float], dict[str, float]]:
    errors = {f"phi{i + 1}": encoder[i, k0:] for i in range(log.n_wheels)}
    if log.pose is not None:
        for k, name in enumerate(("x", "y", "theta")):
            errors[name] = X[k, k0:] - log.pose[k, k0:]
    rms = {k: float(np.sqrt(np.mean(e**2))) for k, e in errors.items()}
    worst = {k: float(np.abs(e).max()) for k, e in errors.items()}
    return rms, worst
