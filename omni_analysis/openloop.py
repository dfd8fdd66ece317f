"""The paper's open-loop study (Section IV, Figs. 6-10), reproduced and quantified.

The input is the average model's inverse dynamics along a reference (docs/model.md §9), given
unchanged to the detailed switched model and to the average model. :func:`open_loop_study`
simulates both on a common time grid and measures what the paper only shows: the pose
difference between the models, the velocity ripple, the switching and the sliding.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .parameters import RobotParameters
from .references import (
    CircleReference,
    LineReference,
    Reference,
    inverse_dynamics_input,
    paper_case,
)
from .simulation import simulate
from .simulation.results import SimulationResult

__all__ = [
    "ROUND_OFF_FLOOR",
    "OpenLoopStudy",
    "StatementCheck",
    "check_paper_statements",
    "format_small",
    "format_vector",
    "open_loop_study",
    "sample",
]


def sample(res: SimulationResult, timepts: np.ndarray) -> np.ndarray:
    """States of ``res`` at the requested output times ``timepts`` (right limits at events).

    Parameters
    ----------
    res : SimulationResult
        A result simulated with ``timepts`` among its output times.
    timepts : array_like
        Times [s] to pick.

    Returns
    -------
    ndarray
        The signal on the grid.
    """
    index = {}
    for k, t in enumerate(res.time.tolist()):
        index[t] = k  # the last occurrence: the right limit at an event
    try:
        ks = [index[t] for t in np.asarray(timepts, dtype=float).tolist()]
    except KeyError as exc:
        raise ValueError(f"time {exc.args[0]!r} s is not an output time of the result") from exc
    return res.states[:, ks]


@dataclass(frozen=True)
class OpenLoopStudy:
    """Detailed versus average model under the same open-loop input.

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

    def mode_at(self, t: float) -> int:
        """Active Table I mode of the detailed model at time ``t`` (0 while sliding)."""
        res = self.detailed
        k = int(np.searchsorted(res.time, t, side="right")) - 1
        return int(res.mode[max(k, 0)])

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers of the study."""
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


def open_loop_study(
    params: RobotParameters,
    reference: Reference | int,
    *,
    t_final: float | None = None,
    wheel_angles: Sequence[float] | np.ndarray | None = None,
    dt: float = 0.01,
    reset: str = "continuous",
    sliding: str = "equivalent",
    max_steps: int = 500_000,
    max_events: int = 100_000,
) -> OpenLoopStudy:
    """Run the paper's open-loop comparison for one reference.

    Parameters
    ----------
    params : RobotParameters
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
    n = int(np.ceil(t_final / dt - 1e-9))
    timepts = np.linspace(0.0, t_final, n + 1)
    u = inverse_dynamics_input(ref, params)
    det = simulate(
        params,
        u,
        t_final,
        wheel_angles=wheel_angles,
        timepts=timepts,
        reset=reset,
        sliding=sliding,
        max_steps=max_steps,
        max_events=max_events,
    )
    avg = simulate(
        params,
        u,
        t_final,
        wheel_angles=wheel_angles,
        timepts=timepts,
        model="average",
        max_steps=max_steps,
        max_events=max_events,
    )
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


@dataclass(frozen=True)
class StatementCheck:
    """One statement of the paper, measured.

    Attributes
    ----------
    statement : str
        What the paper says (Section and wording).
    measured : str
        What the simulation gives.
    verdict : str
        ``"holds"``, ``"does not hold"``, or ``"qualified"`` (true only in part or only in
        general, as ``measured`` says).
    """

    statement: str
    measured: str
    verdict: str


def _modes_statement(
    params: RobotParameters, case1: OpenLoopStudy, case2: OpenLoopStudy
) -> StatementCheck:
    """ "Not all modes always appear": a general claim, proven by a simulated witness.

    Steady translation along the normal of the last wheel leaves that wheel's shaft at rest,
    so at most half of the ``2^N`` modes can appear; the witness is simulated for 10 s.
    """
    n_modes = 2**params.n_wheels
    psi = params.psi[-1]
    speed = 0.2
    witness = open_loop_study(
        params,
        LineReference(
            (1.0, 0.0, 0.0),
            (-speed * math.sin(psi), speed * math.cos(psi), 0.0),
            name=f"translation along wheel {params.n_wheels}'s normal",
        ),
        t_final=10.0,
    )
    seen = sorted(k for k in witness.mode_occupancy if k > 0)
    modes1 = sorted(k for k in case1.mode_occupancy if k > 0)
    modes2 = sorted(k for k in case2.mode_occupancy if k > 0)
    return StatementCheck(
        f"II-B: not all of the {n_modes} contact modes always appear in the robot motion",
        f"witness: steady translation at {speed:g} m/s along wheel {params.n_wheels}'s normal "
        f"for 10 s visits {len(seen)} of {n_modes} modes ({', '.join(map(str, seen))}); the "
        f"paper's cases visit {len(modes1)} (case 1) and {len(modes2)} (case 2) of {n_modes}",
        _verdict(len(seen) < n_modes),
    )


def check_paper_statements(
    params: RobotParameters, case1: OpenLoopStudy, case2: OpenLoopStudy
) -> tuple[StatementCheck, ...]:
    """Check the paper's claims about its open-loop study against the simulations.

    Runs two more open-loop studies without rotation (an accelerating circle and a steady
    line) for the claim that switching matters only when the robot rotates (docs/model.md §7).

    Parameters
    ----------
    params : RobotParameters
        The robot.
    case1, case2 : OpenLoopStudy
        The studies of the paper's Cases 1 and 2.

    Returns
    -------
    tuple of StatementCheck
        Each statement, what was measured, and the verdict.
    """
    out = []
    worse = all(case1.pose_error_max < case2.pose_error_max) and all(
        case1.pose_error_rms < case2.pose_error_rms
    )
    out.append(
        StatementCheck(
            "IV: the average model with Case 1 performs better than with Case 2",
            "max abs(detailed − average) in (x [m], y [m], θ [rad]): case 1 "
            f"{format_vector(case1.pose_error_max)}, case 2 "
            f"{format_vector(case2.pose_error_max)}; RMS case 1 "
            f"{format_vector(case1.pose_error_rms)}, case 2 "
            f"{format_vector(case2.pose_error_rms)}",
            _verdict(worse),
        )
    )
    m3 = case1.mode_at(3.0)
    out.append(
        StatementCheck(
            "IV (Fig. 10): at t = 3 s in Case 1 all wheels are on D_in, i.e. Mode 1",
            f"mode at t = 3 s: {m3} (initial wheel angles "
            f"{format_vector(case1.detailed.states[6:, 0])} rad, which the paper does not give)",
            _verdict(m3 == 1),
        )
    )
    ripple = min(case1.velocity_ripple_rms.min(), case2.velocity_ripple_rms.min())
    out.append(
        StatementCheck(
            "IV (Fig. 8): the detailed model's velocities fluctuate, the average model's are "
            "smooth",
            "RMS velocity ripple (vx [m/s], vy [m/s], ω [rad/s]): case 1 "
            f"{format_vector(case1.velocity_ripple_rms)}, case 2 "
            f"{format_vector(case2.velocity_ripple_rms)}; the average model follows the "
            "reference to "
            + format_small(max(case1.average_tracking_error, case2.average_tracking_error)),
            _verdict(ripple > 0.0),
        )
    )
    n_slide = len(case1.detailed.sliding) + len(case2.detailed.sliding)
    t_slide = sum(s.duration for c in (case1, case2) for s in c.detailed.sliding)
    out.append(
        StatementCheck(
            "II-B: smoothness is lost only at instantaneous, discrete switching events",
            f"{n_slide} sliding episodes lasting {t_slide:.3f} s in all, on attractive switching "
            "surfaces where a wheel reverses while the robot rotates: there the switching is not "
            "an instantaneous event",
            _verdict(n_slide == 0),
        )
    )
    out.append(_modes_statement(params, case1, case2))
    circle = open_loop_study(
        params,
        CircleReference(
            1.0,
            case1.reference.alpha if isinstance(case1.reference, CircleReference) else math.pi / 15,
            0.0,
            name="circle without rotation",
        ),
    )
    line = open_loop_study(
        params,
        LineReference((1.0, 0.0, 0.0), (0.1, 0.2, 0.0), name="steady line"),
        t_final=10.0,
    )
    theta_circle = float(np.abs(circle.detailed.states[2]).max())
    theta_line = float(np.abs(line.detailed.states[2]).max())
    out.append(
        StatementCheck(
            "II-B: nonlinearity and switching are introduced only when the robot rotates",
            "steady translation: the detailed model keeps its heading "
            f"(max abs θ: {format_small(theta_line)} rad) and stays on the average model's path "
            f"(max error: {format_small(line.pose_error_max[:2].max())} m); accelerating "
            "translation on a "
            f"circle without rotation: it switches {sum(circle.switch_counts)} times, turns by up "
            f"to {theta_circle:.2e} rad and leaves the average path by "
            f"{circle.pose_error_max[:2].max() * 1e3:.2f} mm",
            "holds"
            if theta_circle < 1e-9
            else ("qualified" if theta_line < 1e-9 else "does not hold"),
        )
    )
    return tuple(out)


def format_vector(v: np.ndarray | Sequence[float], fmt: str = "{:.3g}") -> str:
    """``(a, b, c)`` with each entry formatted by ``fmt`` (for reports).

    Parameters
    ----------
    v : array_like
        The numbers.
    fmt : str
        Format of one entry.

    Returns
    -------
    str
        The entries formatted and joined, in parentheses.
    """
    return "(" + ", ".join(fmt.format(x) for x in np.asarray(v).tolist()) + ")"


#: Numbers below this magnitude are round-off in the reports (they differ between BLAS builds).
ROUND_OFF_FLOOR = 1e-9


def format_small(x: float, fmt: str = "{:.1e}") -> str:
    """``x`` for a report, or ``"< 1e-9"`` when it is at round-off level.

    Results such as the heading error of steady translation (6.8e-12 rad here, 1.5e-11 on
    another BLAS) are zero up to round-off; printing them as a bound keeps the reports the same
    on every machine.

    Parameters
    ----------
    x : float
        The number (its magnitude is compared with :data:`ROUND_OFF_FLOOR`).
    fmt : str
        Format when it is larger.

    Returns
    -------
    str
        The formatted number or the bound.
    """
    return "< 1e-9" if abs(x) < ROUND_OFF_FLOOR else fmt.format(x)


def _verdict(ok: bool) -> str:
    return "holds" if ok else "does not hold"
