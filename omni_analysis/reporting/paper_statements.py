"""The paper's statements about its open-loop study, checked against the simulation."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..model.parameters import RobotParameters
from ..model.references import CircleReference, LineReference
from ..studies.open_loop import OpenLoopStudy, open_loop_study
from ._format import format_small, format_vector
from ._format import verdict as _verdict

__all__ = ["NOT_APPLICABLE", "StatementCheck", "check_paper_statements"]

#: The verdict for a robot other than the paper's: the statements are about the paper's robot.
NOT_APPLICABLE = "not applicable: these statements are about the paper's robot"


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
        general, as ``measured`` says); :data:`NOT_APPLICABLE` for another robot than the
        paper's, where the statements are measured but not judged.
    """

    statement: str
    measured: str
    verdict: str


def _modes_statement(
    robot: RobotParameters, case1: OpenLoopStudy, case2: OpenLoopStudy
) -> StatementCheck:
    """ "Not all modes always appear": a general claim, proven by a simulated witness.

    Steady translation along the normal of the last wheel leaves that wheel's shaft at rest,
    so at most half of the ``2^N`` modes can appear; the witness is simulated for 10 s.
    """
    n_modes = 2**robot.n_wheels
    psi = robot.psi[-1]
    speed = 0.2
    witness = open_loop_study(
        robot,
        LineReference(
            (1.0, 0.0, 0.0),
            (-speed * math.sin(psi), speed * math.cos(psi), 0.0),
            name=f"translation along wheel {robot.n_wheels}'s normal",
        ),
        t_final=10.0,
    )
    seen = sorted(k for k in witness.mode_occupancy if k > 0)
    modes1 = sorted(k for k in case1.mode_occupancy if k > 0)
    modes2 = sorted(k for k in case2.mode_occupancy if k > 0)
    return StatementCheck(
        f"II-B: not all of the {n_modes} contact modes always appear in the robot motion",
        f"witness: steady translation at {speed:g} m/s along wheel {robot.n_wheels}'s normal "
        f"for 10 s visits {len(seen)} of {n_modes} modes ({', '.join(map(str, seen))}); the "
        f"paper's cases visit {len(modes1)} (case 1) and {len(modes2)} (case 2) of {n_modes}",
        _verdict(len(seen) < n_modes),
    )


def check_paper_statements(
    robot: RobotParameters, case1: OpenLoopStudy, case2: OpenLoopStudy
) -> tuple[StatementCheck, ...]:
    """Check the paper's claims about its open-loop study against the simulations.

    Runs two more open-loop studies without rotation (an accelerating circle and a steady
    line) for the claim that switching matters only when the robot rotates (docs/model.md §7).

    Parameters
    ----------
    robot : RobotParameters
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
    out.append(_modes_statement(robot, case1, case2))
    out.append(_rotation_statement(robot, case1))
    if robot != RobotParameters.paper():  # measured on this robot, judged only on the paper's
        out = [replace(c, verdict=NOT_APPLICABLE) for c in out]
    return tuple(out)


def _rotation_statement(robot: RobotParameters, case1: OpenLoopStudy) -> StatementCheck:
    """II-B's claim that switching matters only when the robot rotates, with two more runs."""
    circle = open_loop_study(
        robot,
        CircleReference(
            1.0,
            case1.reference.alpha if isinstance(case1.reference, CircleReference) else math.pi / 15,
            0.0,
            name="circle without rotation",
        ),
    )
    line = open_loop_study(
        robot,
        LineReference((1.0, 0.0, 0.0), (0.1, 0.2, 0.0), name="steady line"),
        t_final=10.0,
    )
    theta_circle = float(np.abs(circle.detailed.states[2]).max())
    theta_line = float(np.abs(line.detailed.states[2]).max())
    return StatementCheck(
        "II-B: nonlinearity and switching are introduced only when the robot rotates",
        "steady translation: the detailed model keeps its heading "
        f"(max abs θ: {format_small(theta_line)} rad) and stays on the average model's path "
        f"(max error: {format_small(line.pose_error_max[:2].max())} m); accelerating "
        "translation on a "
        f"circle without rotation: it switches {sum(circle.switch_counts)} times, turns by up "
        f"to {theta_circle:.2e} rad and leaves the average path by "
        f"{circle.pose_error_max[:2].max() * 1e3:.2f} mm",
        "holds" if theta_circle < 1e-9 else ("qualified" if theta_line < 1e-9 else "does not hold"),
    )
