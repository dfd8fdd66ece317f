"""Switching-frequency analysis: how often, where and for how long the subsystems switch.

A wheel crosses ``switches_per_turn`` switching angles per shaft turn, so along a motion its
switching rate is ``switches_per_turn * |phi_dot_i| / (2 pi)`` — ``4 |phi_dot_i| / pi`` for the
paper's MY wheel-II. :func:`switching_study` compares that prediction (with the average
model's shaft rates along the reference) against the event-accurate simulation, and
:func:`switches_per_turn_study` repeats the study for other switch-wheel mechanisms (the
paper's Remark 1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.references import Reference
from .open_loop import OpenLoopStudy, open_loop_study

__all__ = [
    "SwitchesPerTurnStudy",
    "SwitchingStudy",
    "predicted_switch_counts",
    "predicted_switching_rate",
    "switches_per_turn_study",
    "switching_rate_map",
    "switching_study",
]


def predicted_switching_rate(
    robot: RobotParameters, velocity: Sequence[float] | np.ndarray
) -> np.ndarray:
    """Switches per second of each wheel at moving-frame velocity ``(vx, vy, omega)`` [Hz].

    ``switches_per_turn * |d_i·v + L_a omega| / (2 pi R)``, with the average radius.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    velocity : array_like, shape (3,) or (3, M)
        ``V_M`` [m/s, m/s, rad/s].

    Returns
    -------
    ndarray
        Predicted switches per second [Hz].

    Examples
    --------
    >>> from omni_analysis.studies import predicted_switching_rate
    >>> rate = predicted_switching_rate(RobotParameters.paper(), (0.0, 0.0, 1.2))  # turning
    >>> np.round(rate, 3).tolist()
    [6.366, 6.366, 6.366]
    """
    V = np.asarray(velocity, dtype=float)
    if V.shape[0] != 3:
        raise ValueError(f"velocity must have 3 rows (vx, vy, omega); got shape {V.shape}")
    phidot = (robot.directions @ V[:2] + robot.L_average * V[2]) / robot.R
    return robot.switches_per_turn * np.abs(phidot) / (2.0 * np.pi)


def switching_rate_map(
    robot: RobotParameters,
    speeds: Sequence[float] | np.ndarray,
    omegas: Sequence[float] | np.ndarray,
    *,
    n_directions: int = 72,
) -> np.ndarray:
    """Predicted contact switches per second, all wheels, in steady motion [Hz].

    The mean over ``n_directions`` travel directions of ``sum_i k |d_i·v + L_a omega| / (2 pi R)``
    at speed ``|v|`` and rotation rate ``omega``: rows are ``omegas``, columns ``speeds``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    speeds : sequence of float
        Translational speeds [m/s].
    omegas : sequence of float
        Rotation rates [rad/s].
    n_directions : int
        Travel directions averaged over.

    Returns
    -------
    ndarray, shape (len(omegas), len(speeds))
        Predicted switches per second of all wheels [Hz].
    """
    sp = np.asarray(speeds, dtype=float)
    om = np.asarray(omegas, dtype=float)
    dirs = np.linspace(0.0, 2.0 * np.pi, n_directions, endpoint=False)
    out = np.zeros((om.size, sp.size))
    for i, w in enumerate(om):
        for j, v in enumerate(sp):
            V = np.array([v * np.cos(dirs), v * np.sin(dirs), np.full(dirs.size, w)])
            out[i, j] = predicted_switching_rate(robot, V).sum(axis=0).mean()
    return out


def predicted_switch_counts(
    robot: RobotParameters, reference: Reference, t_final: float, *, n: int = 6001
) -> np.ndarray:
    """Expected switches of each wheel along a reference: the integral of the predicted rate.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference
        The motion (its moving-frame velocity).
    t_final : float
        Length [s].
    n : int
        Quadrature points (trapezoidal rule).

    Returns
    -------
    ndarray, shape (N,)
        Predicted switches of each wheel.
    """
    t = np.linspace(0.0, t_final, n)
    rate = predicted_switching_rate(robot, reference.body_velocity(t))
    return np.trapezoid(rate, t, axis=1)


@dataclass(frozen=True)
class SwitchingStudy(Plottable):
    """Switching statistics of one open-loop case.

    Figures: ``.plot(kind)`` with kind ``"modes"``, ``"dwell"`` (the first is the default).

    Attributes
    ----------
    name : str
        Case label.
    switch_counts : tuple of int
        Simulated switches per wheel.
    predicted_counts : ndarray
        ``∫ switches_per_turn |phi_dot_i| / (2 pi) dt`` along the reference, per wheel.
    switching_frequency : ndarray
        Simulated switches per second per wheel [Hz].
    subsystem_frequency : float
        Changes of the active subsystem per second [Hz].
    modes_visited : tuple of int
        Table I modes that appear (0 = a wheel sliding).
    mode_occupancy : dict
        Fraction of time per mode.
    mode_sequence : tuple of (float, float, int)
        ``(start, end, mode)`` segments of the active subsystem.
    dwell_times : ndarray
        Time between consecutive subsystem changes [s].
    sliding_durations : ndarray
        Duration of each sliding episode [s].
    """

    __repr__ = short_repr

    name: str
    switch_counts: tuple[int, ...]
    predicted_counts: np.ndarray
    switching_frequency: np.ndarray
    subsystem_frequency: float
    modes_visited: tuple[int, ...]
    mode_occupancy: dict[int, float]
    mode_sequence: tuple[tuple[float, float, int], ...]
    dwell_times: np.ndarray
    sliding_durations: np.ndarray

    def dwell_statistics(self) -> dict[str, float]:
        """Min, median, mean and max dwell time [s] (the first and last intervals included).

        Returns
        -------
        dict of str to float
            ``min``, ``median``, ``mean`` and ``max`` [s].
        """
        d = self.dwell_times
        return {
            "min": float(d.min()),
            "median": float(np.median(d)),
            "mean": float(d.mean()),
            "max": float(d.max()),
            "count": int(d.size),
        }

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Predicted and simulated switching, dwell times, sliding durations.
        """
        return {
            "switch_counts": list(self.switch_counts),
            "predicted_switch_counts": self.predicted_counts.tolist(),
            "switching_frequency_hz": self.switching_frequency.tolist(),
            "subsystem_switching_frequency_hz": self.subsystem_frequency,
            "modes_visited": list(self.modes_visited),
            "dwell_time_s": self.dwell_statistics(),
            "sliding_durations_s": self.sliding_durations.tolist(),
        }


def switching_study(study: OpenLoopStudy) -> SwitchingStudy:
    """Switching statistics of an open-loop study, with the analytic rate prediction.

    Parameters
    ----------
    study : OpenLoopStudy
        The case (its detailed simulation and reference).

    Returns
    -------
    SwitchingStudy
        Counts, frequencies, modes, dwell times and sliding.

    Examples
    --------
    >>> from omni_analysis.studies import open_loop_study, switching_study
    >>> sa = switching_study(open_loop_study(RobotParameters.paper(), 1, t_final=2.0))
    >>> len(sa.switch_counts), bool(sa.subsystem_frequency > 0)
    (3, True)
    """
    d = study.detailed
    return SwitchingStudy(
        name=study.name,
        switch_counts=d.switch_counts,
        predicted_counts=predicted_switch_counts(d.params, study.reference, d.t_final),
        switching_frequency=study.switching_frequency,
        subsystem_frequency=study.subsystem_switching_frequency,
        modes_visited=tuple(sorted(study.mode_occupancy)),
        mode_occupancy=study.mode_occupancy,
        mode_sequence=d.mode_segments,
        dwell_times=d.dwell_times,
        sliding_durations=np.array([s.duration for s in d.sliding]),
    )


@dataclass(frozen=True)
class SwitchesPerTurnStudy(Plottable):
    """The open-loop case repeated for contact laws with other numbers of switches per turn.

    Figure: ``.plot()`` draws ``"frequency"``.

    Attributes
    ----------
    switches_per_turn : tuple of int
        The contact laws compared (8 is MY wheel-II).
    switch_counts : ndarray, shape (K, N)
        Simulated switches per wheel.
    predicted_counts : ndarray, shape (K, N)
        Predicted switches per wheel.
    subsystem_frequency : ndarray, shape (K,)
        Subsystem changes per second [Hz].
    sliding_episodes : ndarray, shape (K,)
        Sliding episodes.
    max_pose_error : ndarray, shape (K, 3)
        Max abs(detailed - average) in x, y, theta [m, m, rad].
    velocity_ripple_rms : ndarray, shape (K, 3)
        RMS velocity ripple [m/s, m/s, rad/s].
    t_final : float
        Length of each run [s].
    """

    __repr__ = short_repr

    switches_per_turn: tuple[int, ...]
    switch_counts: np.ndarray
    predicted_counts: np.ndarray
    subsystem_frequency: np.ndarray
    sliding_episodes: np.ndarray
    max_pose_error: np.ndarray
    velocity_ripple_rms: np.ndarray
    t_final: float

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Per contact law: switches, frequencies, sliding episodes and pose errors.
        """
        return {
            "t_final": self.t_final,
            "switches_per_turn": list(self.switches_per_turn),
            "switch_counts": self.switch_counts.tolist(),
            "predicted_switch_counts": self.predicted_counts.tolist(),
            "subsystem_switching_frequency_hz": self.subsystem_frequency.tolist(),
            "sliding_episodes": self.sliding_episodes.tolist(),
            "max_position_error": self.max_pose_error.tolist(),
            "velocity_ripple_rms": self.velocity_ripple_rms.tolist(),
        }


def switches_per_turn_study(
    robot: RobotParameters,
    reference: Reference | int = 1,
    *,
    switches: Sequence[int] = (2, 4, 8, 16, 24),
    wheel_angles: Sequence[float] | None = None,
) -> SwitchesPerTurnStudy:
    """Remark 1 of the paper: the same robot with other switch-wheel mechanisms.

    Only the contact law changes (``switches_per_turn``); every other parameter is kept.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference or int
        The motion (default the paper's Case 1).
    switches : sequence of int
        Switches per shaft turn to compare (even, >= 2).
    wheel_angles : sequence of float, optional
        Initial shaft angles [rad].

    Returns
    -------
    SwitchesPerTurnStudy
        The run for each contact law.
    """
    rows = []
    for k in switches:
        p = robot.replace(switches_per_turn=int(k))
        st = open_loop_study(p, reference, wheel_angles=wheel_angles)
        rows.append((st, predicted_switch_counts(p, st.reference, st.t_final)))
    return SwitchesPerTurnStudy(
        switches_per_turn=tuple(int(k) for k in switches),
        switch_counts=np.array([st.switch_counts for st, _ in rows]),
        predicted_counts=np.array([pc for _, pc in rows]),
        subsystem_frequency=np.array([st.subsystem_switching_frequency for st, _ in rows]),
        sliding_episodes=np.array([len(st.detailed.sliding) for st, _ in rows]),
        max_pose_error=np.array([st.pose_error_max for st, _ in rows]),
        velocity_ripple_rms=np.array([st.velocity_ripple_rms for st, _ in rows]),
        t_final=rows[0][0].t_final,
    )
