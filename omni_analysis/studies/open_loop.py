"""The paper's open-loop study (Section IV, Figs. 6-10), reproduced and quantified.

The input is the average model's inverse dynamics along a reference (docs/model.md §9), given
unchanged to the detailed switched model and to the average model. :func:`open_loop_study`
simulates both on a common time grid and measures what the paper only shows: the pose
difference between the models, the velocity ripple, the switching and the sliding.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..model.parameters import RobotParameters
from ..model.references import (
    Reference,
    inverse_dynamics_input,
    paper_case,
)
from ..simulation import Budgets
from ..simulation.driver import simulate
from ..simulation.results import SimulationResult, sample

__all__ = [
    "OpenLoopStudy",
    "average_run",
    "open_loop_study",
]


@dataclass(frozen=True)
class OpenLoopStudy(Plottable):
    """Detailed versus average model under the same open-loop input.

    Figures: ``.plot(kind)`` with kind ``"pose"``, ``"path"``, ``"velocity"``, ``"inputs"``,
    ``"contact_radius"`` (the first is the default).

    Attributes
    ----------
    name : str
        Label of the case, e.g. ``"case 1"``.
    reference : Reference
        The reference whose average-model inverse dynamics is the input.
    timepts : ndarray
        Common comparison grid [s].
    detailed, average : SimulationResult
        The two simulations (the detailed one also holds every event).
    pose_error_max, pose_error_rms : ndarray, shape (3,)
        Max and RMS of detailed minus average in ``x, y, theta`` [m, m, rad] over the grid.
    final_pose_error : ndarray, shape (3,)
        Detailed minus average at the end [m, m, rad].
    velocity_ripple_rms, velocity_ripple_max : ndarray, shape (3,)
        RMS and max of detailed minus average in ``vx, vy, omega`` [m/s, m/s, rad/s].
    average_tracking_error : float
        Largest pose error of the average model against the reference (its input is exact
        inverse dynamics, so this only measures integration error) [m or rad].
    mode_occupancy : dict
        Fraction of time in each Table I mode (key 0: some wheel sliding).
    """

    __repr__ = short_repr

    name: str
    reference: Reference
    timepts: np.ndarray
    detailed: SimulationResult
    average: SimulationResult
    pose_error_max: np.ndarray
    pose_error_rms: np.ndarray
    final_pose_error: np.ndarray
    velocity_ripple_rms: np.ndarray
    velocity_ripple_max: np.ndarray
    average_tracking_error: float
    mode_occupancy: dict[int, float]

    @property
    def t_final(self) -> float:
        """End time [s]."""
        return float(self.timepts[-1])

    @property
    def switch_counts(self) -> tuple[int, ...]:
        """Contact switches of each wheel in the detailed model."""
        return self.detailed.switch_counts

    @property
    def switching_frequency(self) -> np.ndarray:
        """Switches per second of each wheel [Hz]."""
        return np.array(self.switch_counts) / self.t_final

    @property
    def subsystem_switching_frequency(self) -> float:
        """Changes of the active subsystem per second (any event) [Hz]."""
        return len(self.detailed.mode_change_times) / self.t_final

    def detailed_steps(self) -> SimulationResult:
        """The detailed run again, with every integrator step as output (no ``timepts``).

        The integrator's steps do not depend on the output grid, so this is the same
        trajectory as :attr:`detailed`, recorded at its own steps: what run-based
        estimates (``error_bound_study(..., steps=...)``) are computed on.

        Returns
        -------
        SimulationResult
            The same input, initial state, reset and sliding model, at every step.
        """
        det = self.detailed
        return simulate(
            det.params,
            inverse_dynamics_input(det.params, self.reference),
            det.t_final,
            initial_state=det.states[:, 0],
            reset=det.reset,
            sliding=det.sliding_model,
            tolerances=det.tolerances,
        )

    def mode_at(self, t: float) -> int:
        """Active Table I mode of the detailed model at time ``t`` (0 while sliding).

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        int
            The mode number.
        """
        res = self.detailed
        k = int(np.searchsorted(res.time, t, side="right")) - 1
        return int(res.mode[max(k, 0)])

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers of the study.

        Returns
        -------
        dict
            Switches, sliding, pose errors and ripple, mode occupancy.
        """
        d = self.detailed
        return {
            "name": self.name,
            "t_final": self.t_final,
            "switch_counts": list(self.switch_counts),
            "switching_frequency_hz": self.switching_frequency.tolist(),
            "subsystem_switching_frequency_hz": self.subsystem_switching_frequency,
            "sliding_episodes": len(d.sliding),
            "sliding_time": float(sum(s.duration for s in d.sliding)),
            "sliding": [
                {"wheel": s.wheel, "start": s.start, "end": s.end, "angle": s.angle}
                for s in d.sliding
            ],
            "max_position_error": self.pose_error_max.tolist(),
            "rms_position_error": self.pose_error_rms.tolist(),
            "final_position_error": self.final_pose_error.tolist(),
            "velocity_ripple_rms": self.velocity_ripple_rms.tolist(),
            "velocity_ripple_max": self.velocity_ripple_max.tolist(),
            "average_tracking_error": self.average_tracking_error,
            "mode_occupancy": {str(k): v for k, v in self.mode_occupancy.items()},
        }


def average_run(
    robot: RobotParameters,
    reference: Reference,
    t_final: float,
    *,
    dt: float = 0.01,
    max_steps: int = 500_000,
    max_events: int = 100_000,
) -> SimulationResult:
    """The average model's open-loop run of ``reference``, wheels at 0, for
    :func:`open_loop_study` to share across wheel-angle draws.

    The average model's velocities do not depend on the shaft angles (its radii are constant),
    and its shaft angles move by the same amount whatever they start at: the run of any other
    draw is this one with the draw's angles added (:func:`open_loop_study` does so). The two
    agree to the integrator's tolerance, not to round-off (the step sizes see the angles).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference
        The reference (its average-model inverse dynamics drive the run).
    t_final : float
        Length [s].
    dt : float
        Spacing of the comparison grid [s], as in :func:`open_loop_study`.
    max_steps, max_events : int
        Budgets of the simulation.

    Returns
    -------
    SimulationResult
        The run, on the study's grid.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> shared = average_run(p, paper_case(1), 3.0)
    >>> a = open_loop_study(p, 1, t_final=3.0, wheel_angles=(0.1, 0.2, 0.3), average=shared)
    >>> b = open_loop_study(p, 1, t_final=3.0, wheel_angles=(0.1, 0.2, 0.3))
    >>> bool(np.allclose(a.pose_error_max, b.pose_error_max, rtol=1e-6, atol=1e-9))
    True
    """
    return simulate(
        robot,
        inverse_dynamics_input(robot, reference),
        t_final,
        timepts=_comparison_grid(t_final, dt),
        model="average",
        budgets=Budgets(max_steps=max_steps, max_events=max_events),
    )


def _comparison_grid(t_final: float, dt: float) -> np.ndarray:
    """The grid both models are compared on: ``0, dt, ..., t_final``."""
    return np.linspace(0.0, t_final, int(np.ceil(t_final / dt - 1e-9)) + 1)


def _checked_average(
    average: SimulationResult,
    robot: RobotParameters,
    timepts: np.ndarray,
    wheel_angles: Sequence[float] | np.ndarray | None,
) -> SimulationResult:
    """``average`` (from :func:`average_run`) with the draw's shaft angles added."""
    if (
        not isinstance(average, SimulationResult)
        or average.model != "average"
        or average.params != robot
        or average.time.shape != timepts.shape
        or not np.array_equal(average.time, timepts)
        or np.any(average.states[6:, 0] != 0.0)
    ):
        raise ValueError(
            "average must be average_run() of this robot and reference on the study's grid "
            "(the average model, wheels at 0)"
        )
    phi0 = np.zeros(robot.n_wheels) if wheel_angles is None else np.asarray(wheel_angles, float)
    states = average.states.copy()
    states[6:] += phi0[:, None]
    return replace(average, states=states)


def open_loop_study(
    robot: RobotParameters,
    reference: Reference | int,
    *,
    t_final: float | None = None,
    wheel_angles: Sequence[float] | np.ndarray | None = None,
    dt: float = 0.01,
    reset: str = "continuous",
    sliding: str = "equivalent",
    max_steps: int = 500_000,
    max_events: int = 100_000,
    average: SimulationResult | None = None,
) -> OpenLoopStudy:
    """Run the paper's open-loop comparison for one reference.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : Reference or int
        A reference, or ``1``/``2`` for the paper's cases.
    t_final : float, optional
        Length [s]; default one period of a circle reference (30 s for the paper), else 30 s.
    wheel_angles : array_like, optional
        Initial shaft angles [rad]; default zeros (the paper does not give them).
    dt : float
        Spacing of the common comparison grid [s].
    reset, sliding : str
        Passed to :func:`simulate`.
    max_steps, max_events : int
        Budgets of each simulation (:func:`simulate`).
    average : SimulationResult, optional
        The average model's run to compare with, from :func:`average_run` (shared by studies
        that differ only in the wheel angles); default: run it here.

    Returns
    -------
    OpenLoopStudy
        Both models' simulations and the measured differences.

    Examples
    --------
    >>> study = open_loop_study(RobotParameters.paper(), 1, t_final=3.0)
    >>> study.mode_at(3.0)  # the paper: at t = 3 s every wheel is on D_in, mode 1
    1
    """
    ref = paper_case(reference) if isinstance(reference, int) else reference
    if not isinstance(ref, Reference):
        raise ValueError(f"reference must be a Reference or 1/2; got {reference!r}")
    if t_final is None:
        period = getattr(ref, "period", np.inf)
        t_final = float(period) if np.isfinite(period) else 30.0
    if not (np.isfinite(dt) and 0.0 < dt <= t_final):
        raise ValueError(f"dt must be in (0, t_final]; got {dt!r}")
    timepts = _comparison_grid(t_final, dt)
    u = inverse_dynamics_input(robot, ref)
    det = simulate(
        robot,
        u,
        t_final,
        wheel_angles=wheel_angles,
        timepts=timepts,
        reset=reset,
        sliding=sliding,
        budgets=Budgets(max_steps=max_steps, max_events=max_events),
    )
    if average is None:
        avg = simulate(
            robot,
            u,
            t_final,
            wheel_angles=wheel_angles,
            timepts=timepts,
            model="average",
            budgets=Budgets(max_steps=max_steps, max_events=max_events),
        )
    else:
        avg = _checked_average(average, robot, timepts, wheel_angles)
    Xd, Xa = sample(det, timepts), sample(avg, timepts)
    dpose = Xd[:3] - Xa[:3]
    dvel = Xd[3:6] - Xa[3:6]
    return OpenLoopStudy(
        name=ref.name,
        reference=ref,
        timepts=timepts,
        detailed=det,
        average=avg,
        pose_error_max=np.abs(dpose).max(axis=1),
        pose_error_rms=np.sqrt(np.mean(dpose**2, axis=1)),
        final_pose_error=dpose[:, -1],
        velocity_ripple_rms=np.sqrt(np.mean(dvel**2, axis=1)),
        velocity_ripple_max=np.abs(dvel).max(axis=1),
        average_tracking_error=float(np.abs(Xa[:3] - ref.pose(timepts)).max()),
        mode_occupancy=det.mode_occupancy,
    )
