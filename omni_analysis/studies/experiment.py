"""Experiment design: a voltage signal that makes a robot's parameters identifiable.

:func:`excitation_voltages` builds a multisine in the robot's own force directions: three
independent sums of sines (Schroeder phases, a band of frequencies) command the body force
``(F_x, F_y)`` and the torque ``tau``, and the voltages are their least-squares image through
``B_2 = p_2 J_M^T`` at the average radius, scaled to the voltage limit. The robot translates
and turns at once, so the wheels switch and the Coriolis coupling separates the inertia and
the contact radii (docs/guide/identification.md).
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._files import write_atomic
from .._plotting import Plottable
from ..model.dynamics import wheel_jacobian
from ..model.parameters import U_MAX, RobotParameters
from .robot_log import RobotLog

__all__ = ["Excitation", "excitation", "excitation_voltages"]

#: Most samples an excitation signal may have (10 minutes at 1 kHz).
MAX_EXCITATION_SAMPLES = 600_000


def excitation_voltages(
    robot: RobotParameters,
    duration: float,
    *,
    u_max: float = 0.5 * U_MAX,
    dt: float = 0.01,
    band: tuple[float, float] = (0.1, 1.5),
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Sampled multisine voltages for an identification experiment (held between samples).

    Parameters
    ----------
    robot : RobotParameters
        The robot (its wheel directions and average radius shape the signal).
    duration : float
        Length of the experiment [s].
    u_max : float
        Largest voltage any motor gets [V] (the signal is scaled to reach it).
    dt : float
        Sample period [s] of the held voltages.
    band : (float, float)
        Lowest and highest frequency of the sines [Hz].
    seed : int
        Seed of the frequencies' assignment to the three force directions.

    Returns
    -------
    times : ndarray, shape (K,)
        Sample times [s] from 0.
    voltages : ndarray, shape (N, K)
        Motor voltages [V], ``max |u| = u_max``.

    Examples
    --------
    >>> import omni_analysis as oa
    >>> t, u = excitation_voltages(oa.RobotParameters.paper(), 2.0, u_max=6.0)
    >>> u.shape, round(float(abs(u).max()), 6)
    ((3, 200), 6.0)
    """
    for name, value in (("duration", duration), ("u_max", u_max), ("dt", dt)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite positive number; got {value!r}")
    lo, hi = (float(f) for f in band)
    if not (0.0 < lo < hi < 0.5 / dt):
        raise ValueError(
            f"band must be (low, high) frequencies [Hz] with 0 < low < high < the Nyquist "
            f"frequency {0.5 / dt:g} Hz; got {band!r}"
        )
    count = math.floor(duration / dt + 1e-9)
    if not 2 <= count <= MAX_EXCITATION_SAMPLES:
        raise ValueError(
            f"duration/dt gives {count} samples; expected 2 to {MAX_EXCITATION_SAMPLES}"
        )
    t = dt * np.arange(count)
    base = 1.0 / duration  # whole periods over the experiment
    freqs = base * np.arange(max(1, math.ceil(lo / base)), math.floor(hi / base) + 1)
    rng = np.random.default_rng(seed)
    channel = rng.permutation(freqs.size) % 3  # interleaved: each direction gets its own lines
    forces = np.zeros((3, count))
    for c in range(3):
        f = freqs[channel == c]
        k = np.arange(1, f.size + 1)
        phase = -math.pi * k * (k - 1) / max(f.size, 1)  # Schroeder: a low crest factor
        forces[c] = np.sin(2 * math.pi * f[:, None] * t[None, :] + phase[:, None]).sum(axis=0)
        forces[c] /= max(float(np.abs(forces[c]).max()), 1e-300)
    J = wheel_jacobian(robot, np.full(robot.n_wheels, robot.L_average))
    # torque scaled by the average radius: force and torque directions drive the wheels alike
    forces[2] *= robot.L_average
    u = np.linalg.pinv(J.T) @ forces
    u *= u_max / float(np.abs(u).max())
    return t, u


@dataclass(frozen=True)
class Excitation(Plottable):
    """An identification experiment: the voltages to play and what a fit of its log would give.

    Figure: ``.plot()`` draws ``"voltages"``.

    Attributes
    ----------
    times : ndarray, shape (K,)
        Sample times [s].
    voltages : ndarray, shape (N, K)
        Motor voltages [V], each held to the next sample.
    fit : tuple of str
        The fields the expectation is for.
    expected_standard_errors : dict
        The standard error each fitted field would get from this experiment's log [SI]
        (Gauss–Newton, at the robot's own parameters, with the noise given).
    expected_offset_standard_errors : ndarray, shape (N,)
        The same for the encoder offsets [rad].
    log : RobotLog
        The simulated log the expectation was computed from.
    """

    times: np.ndarray
    voltages: np.ndarray
    fit: tuple[str, ...]
    expected_standard_errors: dict[str, float]
    expected_offset_standard_errors: np.ndarray
    log: RobotLog

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write the voltages to play as a CSV (``t, u1..uN``), atomically.

        Parameters
        ----------
        path : path
            The file.

        Returns
        -------
        Path
            The file written.
        """
        names = ["t", *(f"u{i + 1}" for i in range(self.voltages.shape[0]))]
        buf = io.StringIO()
        buf.write("# voltages to play, each held to the next row (omni_analysis.excitation)\n")
        buf.write(",".join(names) + "\n")
        np.savetxt(buf, np.column_stack([self.times, *self.voltages]), delimiter=",", fmt="%.10g")
        text = buf.getvalue()
        return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def excitation(
    robot: RobotParameters,
    duration: float,
    *,
    u_max: float = 0.5 * U_MAX,
    dt: float = 0.01,
    fit: Sequence[str] = ("m", "Iv", "b0", "D_in", "D_out"),
    encoder_counts: int = 10_000,
    pose_noise: tuple[float, float] | None = (1e-3, 1e-3),
    seed: int = 0,
) -> Excitation:
    """A voltage signal to play on the robot for an identifiable log, and what it would give.

    The signal is :func:`excitation_voltages` (a multisine in force and torque: the robot
    turns while it translates, so the wheels switch and the parameters separate). The
    expected standard errors come from simulating it on ``robot`` and measuring it as the
    lab would (encoders of ``encoder_counts``, motion capture with ``pose_noise``).

    Parameters
    ----------
    robot : RobotParameters
        The robot (its best-known parameters).
    duration : float
        Length of the experiment [s].
    u_max : float
        Largest voltage [V].
    dt : float
        Sample period of the held voltages [s].
    fit : sequence of str
        The fields the experiment is meant to identify.
    encoder_counts : int
        Encoder counts per shaft turn.
    pose_noise : (float, float) or None
        Motion-capture noise (position [m], heading [rad]); None: encoders only.
    seed : int
        Seed of the signal and of the simulated noise.

    Returns
    -------
    Excitation
        The voltages and the expected standard errors.

    Examples
    --------
    >>> import omni_analysis as oa
    >>> plan = oa.excitation(oa.RobotParameters.paper(), 5.0, u_max=12.0, fit=("m", "Iv"))
    >>> plan.voltages.shape, plan.expected_standard_errors["m"] < 0.01 * 33.0
    ((3, 500), True)
    """
    from ._fit import FitProblem
    from .identification import central_jacobian, checked_fit, covariance, physical_covariance
    from .robot_log import simulated_log

    fit = checked_fit(fit)
    t, u = excitation_voltages(robot, duration, u_max=u_max, dt=dt, seed=seed)
    log = simulated_log(
        robot, t, u, encoder_counts=encoder_counts, pose_noise=pose_noise, seed=seed
    )
    q = 2.0 * math.pi / encoder_counts
    sigma_pose = (
        np.ones(3)
        if pose_noise is None
        else np.array([pose_noise[0], pose_noise[0], pose_noise[1]])
    )
    problem = FitProblem(log, robot, fit, q / math.sqrt(12.0), sigma_pose)
    z = problem.first_guess()
    z[problem.layout.velocity] = 0.0  # the simulated robot starts at rest, offsets zero
    cov_z, undetermined = covariance(central_jacobian(problem, z), 1.0)
    _, se = physical_covariance(problem, z, cov_z, undetermined)
    expected = {n: float(se[j]) for j, n in enumerate(fit)}
    return Excitation(t, u, fit, expected, se[problem.layout.offsets], log)
