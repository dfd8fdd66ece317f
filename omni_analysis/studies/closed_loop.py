"""The closed-loop study: what the switching costs a tracking controller, and what knowing it buys.

For one reference, :func:`closed_loop_study` simulates the detailed (switched) robot

- in open loop, with the average model's inverse dynamics (the paper's experiment);
- with the computed-torque controller designed on the average model;
- with the switching-aware computed-torque controller (:mod:`omni_analysis.control.tracking`),

each controller continuous and sampled (zero-order hold at ``dt``), all with the motor voltage
saturated at ``u_max``, and measures the pose error, the velocity and voltage ripple, the time
saturated and the time spent sliding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..control.tracking import cascade_tracking, computed_torque
from ..model.parameters import U_MAX, RobotParameters
from ..model.references import (
    CircleReference,
    LineReference,
    Reference,
    inverse_dynamics_input,
    paper_case,
)
from ..simulation.driver import simulate
from ..simulation.results import SimulationResult

__all__ = [
    "ClosedLoopRun",
    "ClosedLoopStudy",
    "cascade_name",
    "closed_loop_study",
    "offset_convergence",
    "pose_error",
    "study_references",
]

CONTROLLERS = ("open loop", "average-model controller", "switching-aware controller")


def cascade_name(design: str, model: str) -> str:
    """The run name of a cascade controller: its gain's design and its feedforward.

    Parameters
    ----------
    design : str
        Name of the gain's design (e.g. ``"decay"``, ``"L2"``).
    model : {"average", "switching"}
        The feedforward's model.

    Returns
    -------
    str
        E.g. ``"LMI cascade (decay), average feedforward"``.
    """
    ff = "average" if model == "average" else "switching-aware"
    return f"LMI cascade ({design}), {ff} feedforward"


@dataclass(frozen=True, eq=False)
class ClosedLoopRun:
    """One simulation of the study and its measures (all on a 10 ms grid).

    Attributes
    ----------
    controller : str
        One of :data:`CONTROLLERS`.
    timing : str
        ``"continuous"``, ``"sampled"`` or ``"open loop"``.
    result : SimulationResult
        The simulation.
    pose_error_max, pose_error_rms : ndarray, shape (3,)
        ``|q - q_ref|`` (x, y [m], theta [rad], heading wrapped).
    velocity_ripple_rms : ndarray, shape (3,)
        RMS of ``V - V_ref`` (vx, vy [m/s], omega [rad/s]).
    voltage_ripple_rms : float
        RMS over motors of the applied voltage minus the average model's feedforward [V].
    time_saturated : float
        Time with some motor on ``u_max`` [s].
    sliding_time : float
        Time with some wheel sliding [s].
    """

    __repr__ = short_repr

    controller: str
    timing: str
    result: SimulationResult
    pose_error_max: np.ndarray
    pose_error_rms: np.ndarray
    velocity_ripple_rms: np.ndarray
    voltage_ripple_rms: float
    time_saturated: float
    sliding_time: float

    def summary(self) -> dict[str, Any]:
        """JSON-ready measures.

        Returns
        -------
        dict
            The measures, lists for the vectors.
        """
        return {
            "controller": self.controller,
            "timing": self.timing,
            "pose_error_max": self.pose_error_max.tolist(),
            "pose_error_rms": self.pose_error_rms.tolist(),
            "velocity_ripple_rms": self.velocity_ripple_rms.tolist(),
            "voltage_ripple_rms": self.voltage_ripple_rms,
            "time_saturated": self.time_saturated,
            "sliding_time": self.sliding_time,
            "events": len(self.result.events),
        }


@dataclass(frozen=True, eq=False)
class ClosedLoopStudy(Plottable):
    """The runs of one reference.

    Figures: ``.plot(kind)`` with kind ``"error"``, ``"radii"`` (the first is the default).

    Attributes
    ----------
    name : str
        The reference's name.
    reference : Reference
        The motion.
    t_final : float
        Duration [s].
    dt : float
        Sample time of the sampled controllers [s].
    u_max : float
        Voltage limit [V].
    offset : float
        Initial x offset from the reference [m].
    runs : tuple of ClosedLoopRun
        Open loop, then each controller continuous and sampled.
    """

    __repr__ = short_repr

    name: str
    reference: Reference
    t_final: float
    dt: float
    u_max: float
    offset: float
    runs: tuple[ClosedLoopRun, ...]

    def run(self, controller: str, timing: str) -> ClosedLoopRun:
        """The run of ``controller`` with ``timing``.

        Parameters
        ----------
        controller : str
            One of :data:`CONTROLLERS`.
        timing : str
            ``"continuous"``, ``"sampled"`` or ``"open loop"``.

        Returns
        -------
        ClosedLoopRun
            The run.
        """
        for r in self.runs:
            if r.controller == controller and r.timing == timing:
                return r
        raise ValueError(f"no run {controller!r} ({timing}) in this study")

    def compensation_gain(self, timing: str) -> np.ndarray:
        """RMS pose error of the average-model controller over the switching-aware one.

        Parameters
        ----------
        timing : str
            ``"continuous"`` or ``"sampled"``.

        Returns
        -------
        ndarray, shape (3,)
            The ratio per coordinate (> 1: the compensation helps).
        """
        avg = self.run(CONTROLLERS[1], timing).pose_error_rms
        sw = self.run(CONTROLLERS[2], timing).pose_error_rms
        return avg / np.maximum(sw, 1e-15)


def pose_error(reference: Reference, time: np.ndarray, states: np.ndarray) -> np.ndarray:
    """``q - q_ref`` at ``time`` (x, y [m], theta [rad] wrapped to ``[-pi, pi)``).

    Parameters
    ----------
    reference : Reference
        The motion.
    time : ndarray, shape (M,)
        Times [s].
    states : ndarray, shape (>= 3, M)
        States whose first rows are the pose.

    Returns
    -------
    ndarray, shape (3, M)
        The pose error.

    Examples
    --------
    >>> from omni_analysis.studies import pose_error
    >>> ref = paper_case(1)
    >>> x = np.vstack([ref.pose(np.array([0.0, 1.0])), np.zeros((6, 2))])
    >>> float(np.abs(pose_error(ref, np.array([0.0, 1.0]), x)).max())
    0.0
    """
    e = states[:3] - reference.pose(time)
    e[2] = np.remainder(e[2] + math.pi, 2 * math.pi) - math.pi
    return e


def _grid(t0: float, t_final: float) -> np.ndarray:
    return np.linspace(t0, t_final, round((t_final - t0) / 0.01) + 1)


def _measure(
    controller: str, timing: str, res: SimulationResult, ref: Reference, u_ff: object, u_max: float
) -> ClosedLoopRun:
    grid = _grid(res.t0, res.t_final)
    k = np.searchsorted(res.time, grid)  # the simulation recorded every grid time exactly
    assert np.array_equal(res.time[k], grid)
    states, inputs = res.states[:, k], res.inputs[:, k]
    e = pose_error(ref, grid, states)
    dv = states[3:6] - ref.body_velocity(grid)
    du = inputs - np.asarray(u_ff(grid))  # type: ignore[operator]
    sliding = float(sum(s.duration for s in res.sliding))
    return ClosedLoopRun(
        controller,
        timing,
        res,
        np.abs(e).max(axis=1),
        np.sqrt(np.mean(e**2, axis=1)),
        np.sqrt(np.mean(dv**2, axis=1)),
        float(np.sqrt(np.mean(du**2))),
        res.time_saturated,
        sliding,
    )


def closed_loop_study(
    robot: RobotParameters,
    reference: Reference | int,
    *,
    t_final: float | None = None,
    dt: float = 0.01,
    u_max: float = U_MAX,
    offset: float = 0.0,
    wheel_angles: Sequence[float] | None = None,
    cascades: dict[str, tuple[np.ndarray, tuple[str, ...]]] | None = None,
    kp: float = 5.0,
) -> ClosedLoopStudy:
    """Open loop, the average-model controller and the switching-aware one on ``reference``.

    With ``cascades`` (design name to a gain ``K``, e.g. from
    :func:`omni_analysis.control.synthesize_velocity_feedback`, and the feedforwards to
    run it with) the cascade tracking law (:func:`omni_analysis.control.tracking.cascade_tracking`)
    runs as well (run names from :func:`cascade_name`).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference or int
        The motion (1 or 2: the paper's cases).
    t_final : float, optional
        Duration [s]; default one circle (circles) or 10 s.
    dt : float
        Sample time of the sampled controllers [s].
    u_max : float
        Motor voltage limit [V].
    offset : float
        Initial x offset from the reference [m] (the paper's cases start on it).
    wheel_angles : sequence of float, optional
        Initial shaft angles [rad].
    cascades : dict of str to (K, models), optional
        Gains ``K`` (N, 3) of cascade controllers to run as well, each with the feedforward
        models given (``"average"``, ``"switching"``).
    kp : float
        Their pose-error gain [1/s].

    Returns
    -------
    ClosedLoopStudy
        Five runs (open loop, each computed-torque controller continuous and sampled), and
        two more per cascade gain and feedforward.

    Examples
    --------
    >>> from omni_analysis.studies import closed_loop_study
    >>> study = closed_loop_study(RobotParameters.paper(), 1, t_final=2.0)
    >>> sorted({run.timing for run in study.runs})
    ['continuous', 'open loop', 'sampled']
    """
    ref = paper_case(reference) if isinstance(reference, int) else reference
    if t_final is None:
        t_final = float(ref.period) if isinstance(ref, CircleReference) else 10.0
    if not (math.isfinite(offset) and abs(offset) < 1.0):
        raise ValueError(f"offset must be a finite distance below 1 m; got {offset!r}")
    phi = np.zeros(robot.n_wheels) if wheel_angles is None else np.asarray(wheel_angles, float)
    x0 = ref.initial_state(phi)
    x0[0] += offset
    u_ff = inverse_dynamics_input(robot, ref)
    grid = _grid(0.0, float(t_final))
    runs = [
        _measure(
            CONTROLLERS[0],
            "open loop",
            simulate(robot, u_ff, t_final, initial_state=x0, timepts=grid),
            ref,
            u_ff,
            u_max,
        )
    ]
    laws: list[tuple[str, str, np.ndarray | None]] = [
        (name, model, None)
        for name, model in zip(CONTROLLERS[1:], ("average", "switching"), strict=True)
    ]
    for design, (K, models) in (cascades or {}).items():
        laws += [(cascade_name(design, m), m, np.asarray(K, dtype=float)) for m in models]
    for name, model, gain in laws:
        for timing, sample in (("continuous", None), ("sampled", dt)):
            if gain is None:
                ctrl = computed_torque(robot, ref, model=model, dt=sample)
            else:
                ctrl = cascade_tracking(robot, ref, gain, kp=kp, model=model, dt=sample)
            res = simulate(
                robot,
                None,
                t_final,
                initial_state=x0,
                controller=ctrl,
                saturation=u_max,
                timepts=grid,
            )
            runs.append(_measure(name, timing, res, ref, u_ff, u_max))
    return ClosedLoopStudy(ref.name, ref, float(t_final), dt, u_max, offset, tuple(runs))


def offset_convergence(
    robot: RobotParameters,
    reference: Reference | int,
    *,
    offset: float = 0.05,
    times: Sequence[float] = (0.0, 0.5, 1.0, 2.0, 3.0),
    dt: float = 0.01,
) -> dict[str, list[tuple[float, float, float]]]:
    """Both sampled controllers starting ``offset`` metres off in x: the error at ``times``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference or int
        The motion.
    offset : float
        Initial x offset [m].
    times : sequence of float
        Instants to report [s].
    dt : float
        Sample time [s].

    Returns
    -------
    dict
        Controller name to ``(t, position error [m], heading error [rad])`` rows.
    """
    ref = paper_case(reference) if isinstance(reference, int) else reference
    T = np.asarray(times, dtype=float)
    x0 = ref.initial_state(np.zeros(robot.n_wheels))
    x0[0] += offset
    out = {}
    for name, model in zip(CONTROLLERS[1:], ("average", "switching"), strict=True):
        ctrl = computed_torque(robot, ref, model=model, dt=dt)
        res = simulate(robot, None, float(T[-1]), initial_state=x0, controller=ctrl, timepts=T)
        e = pose_error(ref, T, res.states[:, np.searchsorted(res.time, T)])
        out[name] = [
            (float(t), float(np.hypot(e[0, j], e[1, j])), float(abs(e[2, j])))
            for j, t in enumerate(T)
        ]
    return out


def study_references() -> tuple[Reference, ...]:
    """The references of the report's closed-loop study: both paper cases and a line.

    Returns
    -------
    tuple of Reference
        Case 1, Case 2, and a 0.2 m/s line rotating at 0.5 rad/s.
    """
    return (
        paper_case(1),
        paper_case(2),
        LineReference((1.0, 0.0, 0.0), (0.15, 0.1, 0.5), name="line, rotating"),
    )
