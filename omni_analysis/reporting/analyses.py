"""The analyses every report shows, computed once: :func:`analyse`.

Independent pieces (the design studies, the closed loop, the linear-model certificates, the
certificates of the nonlinear dynamics) go to :class:`~.jobs.Jobs`, which runs them in worker
processes or one after the other; the open-loop studies, the switching and perturbation
analyses run in the calling process meanwhile.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

from ..certify.attraction import cascade_region
from ..certify.cascade import cascade_estimate
from ..certify.stability import stability_checks
from ..control.synthesis import (
    VelocityFeedback,
    cascade_certificate,
    hinf_velocity_feedback,
    synthesize_velocity_feedback,
)
from ..control.tracking import cascade_tracking
from ..lmi.dwell import minimum_dwell_time
from ..model.contact import contact_modes
from ..model.linearization import default_envelope, nonrotating_lti
from ..model.parameters import U_MAX, RobotParameters
from ..model.references import CircleReference, Reference
from ..simulation.driver import simulate
from ..simulation.results import SimulationResult
from ..studies.attraction import RegionCheck, region_check
from ..studies.certificates import certificate_study, reference_bounds
from ..studies.closed_loop import (
    cascade_name,
    closed_loop_study,
    offset_convergence,
    study_references,
)
from ..studies.design import wheel_angle_study
from ..studies.design_maps import DesignMap, paper_design_maps
from ..studies.open_loop import OpenLoopStudy, open_loop_study
from ..studies.perturbation import perturbation_bound, perturbation_study
from ..studies.sensitivity import SensitivityStudy, sensitivity_study
from ..studies.switching import switches_per_turn_study, switching_rate_map, switching_study
from .jobs import Jobs, Pending
from .paper_statements import StatementCheck, check_paper_statements
from .sections import OPTIONAL_SECTIONS
from .stability_json import stability_summary

__all__ = ["DESIGN_SIZES", "Analyses", "DesignSize", "analyse"]


class DesignSize(NamedTuple):
    """The size of the design studies."""

    #: initial wheel-angle draws per case of the wheel-angle study
    wheel_angle_draws: int
    #: cells per axis of each design map
    map_size: int
    #: initial wheel-angle draws per map cell (the same in every cell)
    map_draws: int
    #: Saltelli's N the sensitivity study starts from, and the largest it doubles to
    sobol_samples: int
    sobol_max: int


#: The report's design studies (within the report's minute on 2 cores) and the large ones.
DESIGN_SIZES = {
    "report": DesignSize(64, 5, 24, 128, 256),
    "full": DesignSize(1000, 12, 100, 1024, 8192),
}


def _closed_loop_references(cases: Sequence[int]) -> list[Reference]:
    refs = study_references()
    return [refs[c - 1] for c in cases] + [refs[2]]


# Analyses that depend on the robot alone (not on the cases or the wheel angles) are computed
# once per process: a second report of the same robot (another case, other angles) reuses
# them. They are read, never changed, by the renderers.
@functools.lru_cache(maxsize=4)
def _feedback(robot: RobotParameters) -> dict[str, VelocityFeedback]:
    return {
        "decay": synthesize_velocity_feedback(robot),
        "L2": hinf_velocity_feedback(robot, decay_rate=10.0),
    }


@functools.lru_cache(maxsize=8)
def _region(robot: RobotParameters, reference: CircleReference) -> RegionCheck:
    """The decay design's certified region along a circle, checked from its boundary."""
    return region_check(robot, cascade_region(robot, reference, _feedback(robot)["decay"]))


@dataclass(frozen=True)
class Analyses:
    """Everything the reports show, computed once; the optional sections' parts are None
    when their section is skipped, and still ``pending`` (running in :class:`~.jobs.Jobs`)
    until :meth:`complete` collects them.

    Parameters
    ----------
    sections : frozenset of str
        The optional sections written.
    cases : tuple of int
        The paper's cases.
    studies : dict
        The open-loop study of each case (keys ``"1"``, ``"2"``).
    checks : tuple of StatementCheck
        The paper's statements, checked (both cases only).
    switching : dict
        The switching analysis of each case.
    switches_per_turn : object
        The switches-per-turn study of the first case.
    rate_map : tuple of ndarray
        Speeds, rotation rates and the switching-rate map over them.
    bound : object
        The perturbation bound.
    perturbations : dict
        The perturbation trace of each case.
    case_bounds : dict
        The bound at each case's largest speed, rotation and input.
    dwell : object
        The minimum dwell time of the modes.
    closed_loop, feedback, cascade_certificates, cascade_estimates, offsets : optional
        The closed-loop section's results.
    cascade_regions : dict, optional
        Per circle, the certified region of the cascade law checked from its boundary.
    stability : dict, optional
        The linear-model certificates' summary.
    certificates : object, optional
        The certificates of the nonlinear velocity dynamics.
    wheel_angle_studies, design_maps, sensitivity : optional
        The design section's studies, maps and Sobol' indices.
    pending : dict of Pending
        The optional parts still computing, by name.
    """

    sections: frozenset[str]
    cases: tuple[int, ...]
    studies: dict[str, OpenLoopStudy]
    checks: tuple[StatementCheck, ...]
    switching: dict[str, Any]
    switches_per_turn: Any
    rate_map: tuple[np.ndarray, np.ndarray, np.ndarray]
    bound: Any
    perturbations: dict[str, Any]
    case_bounds: dict[str, float]
    dwell: Any
    closed_loop: list[Any] | None = None
    feedback: dict[str, VelocityFeedback] | None = None
    cascade_certificates: dict[str, Any] | None = None
    cascade_estimates: dict[tuple[str, str, str], Any] | None = None
    cascade_regions: dict[str, Any] | None = None
    offsets: dict[str, Any] | None = None
    stability: dict[str, Any] | None = None
    certificates: Any = None
    wheel_angle_studies: list[Any] | None = None
    design_maps: tuple[DesignMap, ...] | None = None
    sensitivity: SensitivityStudy | None = None
    pending: dict[str, Pending] = field(default_factory=dict)

    def complete(self) -> Analyses:
        """These analyses with the optional sections' results collected (waiting for them).

        Returns
        -------
        Analyses
            Nothing pending.
        """
        if not self.pending:
            return self
        return replace(self, pending={}, **_collected(self.pending, self.cases))


def analyse(
    robot: RobotParameters,
    cases: tuple[int, ...],
    wheel_angles: Sequence[float] | None,
    say: Callable[[str], None],
    design_size: DesignSize = DESIGN_SIZES["report"],
    sections: frozenset[str] = frozenset(OPTIONAL_SECTIONS),
    jobs: Jobs | None = None,
) -> Analyses:
    """Run every analysis the reports of ``sections`` (and the four always written) show.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    cases : tuple of int
        The paper's open-loop cases.
    wheel_angles : sequence of float or None
        Initial wheel angles [rad].
    say : callable
        Progress messages.
    design_size : DesignSize
        The size of the design studies.
    sections : frozenset of str
        The optional sections written.
    jobs : Jobs, optional
        Where the independent pieces run (default: one after the other, here).

    Returns
    -------
    Analyses
        Every result the renderers read, the optional sections' still pending.
    """
    jobs = jobs or Jobs(1)
    pending: dict[str, Pending] = {}
    say(f"open-loop study, cases {', '.join(map(str, cases))}")
    studies = {str(c): open_loop_study(robot, c, wheel_angles=wheel_angles) for c in cases}
    say("perturbation term and bound")
    bound = perturbation_bound(robot)
    traces = {k: perturbation_study(s, bound) for k, s in studies.items()}
    if "certificates" in sections:  # the longest piece first, so that it starts at once
        say("LMI certificates of the nonlinear velocity dynamics on a box")
        pending["certificates"] = jobs.submit(certificate_study, robot, studies, along_inputs=False)
        pending["reference_bounds"] = jobs.submit(reference_bounds, robot, studies)
    if "closed_loop" in sections:
        say("closed loop: LMI velocity feedback, the tracking controllers, their bounds")
        pending["closed_loop"] = jobs.submit(_closed_loop_analyses, robot, cases, wheel_angles)
    if "stability" in sections:
        say("LMI certificates of linear models")
        pending["stability"] = jobs.submit(_stability, robot)
    if "design" in sections:  # after the long pieces: the many small runs fill the gaps
        _submit_design(robot, cases, design_size, say, jobs, pending)
    checks: tuple[StatementCheck, ...] = ()
    if set(cases) == {1, 2}:
        say("checking the paper's statements")
        checks = check_paper_statements(robot, studies["1"], studies["2"])
    say("switching analysis (and other switch-wheel mechanisms)")
    v_max, w_max = default_envelope(robot, U_MAX)
    rm_speeds = np.linspace(0.0, v_max, 5)
    rm_omegas = np.linspace(0.0, w_max, 5)
    common = dict(
        sections=sections,
        cases=cases,
        studies=studies,
        checks=checks,
        switching={k: switching_study(s) for k, s in studies.items()},
        switches_per_turn=switches_per_turn_study(robot, cases[0], wheel_angles=wheel_angles),
        rate_map=(rm_speeds, rm_omegas, switching_rate_map(robot, rm_speeds, rm_omegas)),
        bound=bound,
        perturbations=traces,
        case_bounds={k: _case_bound(bound, s) for k, s in studies.items()},
        dwell=minimum_dwell_time([nonrotating_lti(robot, m).A for m in contact_modes(robot)]),
    )
    return Analyses(**common, pending=pending)


def _collected(pending: dict[str, Pending], cases: tuple[int, ...]) -> dict[str, Any]:
    """The optional sections' results, in the fields of :class:`Analyses`."""
    out: dict[str, Any] = {}
    if "design_maps" in pending:  # first: their runs queue behind the pieces running
        out["design_maps"] = pending["design_maps"].result()
        out["sensitivity"] = pending["sensitivity"].result()
        out["wheel_angle_studies"] = [pending[f"wheel_angles_{c}"].result() for c in cases]
    if "closed_loop" in pending:
        out.update(pending["closed_loop"].result())
    if "stability" in pending:
        out["stability"] = pending["stability"].result()
    if "certificates" in pending:
        out["certificates"] = replace(
            pending["certificates"].result(),
            reference_bounds=pending["reference_bounds"].result(),
        )
    return out


def _submit_design(
    robot: RobotParameters,
    cases: tuple[int, ...],
    size: DesignSize,
    say: Callable[[str], None],
    jobs: Jobs,
    pending: dict[str, Pending],
) -> None:
    """The design section's pieces: the wheel-angle studies, the maps and the Sobol' indices
    (the last two spread their runs over the workers)."""
    say(
        f"design studies: {size.wheel_angle_draws} wheel-angle draws per case, "
        f"{size.map_size} x {size.map_size} maps of {size.map_draws} draws per cell, "
        f"Sobol' indices from N = {size.sobol_samples}"
    )
    for c in cases:
        pending[f"wheel_angles_{c}"] = jobs.submit(
            wheel_angle_study, robot, c, draws=size.wheel_angle_draws, seed=c
        )
    pending["design_maps"] = jobs.deferred(
        paper_design_maps, robot, size.map_size, draws=size.map_draws
    )
    pending["sensitivity"] = jobs.deferred(
        sensitivity_study, robot, base_samples=size.sobol_samples, max_samples=size.sobol_max
    )


def _stability(robot: RobotParameters) -> dict[str, Any]:
    return stability_summary(stability_checks(robot))


def _case_bound(bound: Any, study: OpenLoopStudy) -> float:
    """The worst-case bound of ``g`` at the largest speed, rotation and input of the run."""
    d = study.detailed
    return float(
        bound(
            np.hypot(d.states[3], d.states[4]).max(),
            np.abs(d.states[5]).max(),
            np.linalg.norm(d.inputs, axis=0).max(),
        )
    )


def _every_step(
    robot: RobotParameters, study: Any, run: Any, K: np.ndarray, model: str
) -> SimulationResult:
    """A cascade run of the closed-loop study again, with every integrator step as output
    (the study's runs are on its comparison grid; the certificate's estimate needs steps)."""
    dt = study.dt if run.timing == "sampled" else None
    law = cascade_tracking(robot, study.reference, K, kp=5.0, model=model, dt=dt)
    return simulate(
        robot,
        None,
        study.t_final,
        initial_state=run.result.states[:, 0],
        controller=law,
        saturation=study.u_max,
    )


def _closed_loop_analyses(
    robot: RobotParameters, cases: tuple[int, ...], wheel_angles: Sequence[float] | None
) -> dict[str, Any]:
    """The LMI feedback designs, the closed-loop runs and the cascades' estimates."""
    feedback = _feedback(robot)
    wholes = {k: cascade_certificate(robot, f, 5.0) for k, f in feedback.items() if f.verified}
    cascades: dict[str, tuple[np.ndarray, tuple[str, ...]]] = {
        k: (f.K, ("average", "switching") if k == "decay" else ("average",))
        for k, f in feedback.items()
        if f.verified
    }
    closed = [
        closed_loop_study(robot, ref, wheel_angles=wheel_angles, cascades=cascades)
        for ref in _closed_loop_references(cases)
    ]
    cascade_estimates = {
        (st.name, r.controller, r.timing): cascade_estimate(
            robot,
            _every_step(robot, st, r, feedback[design].K, model),
            st.reference,
            feedback[design],
            model=model,
        )
        for st in closed
        for design, (_, models) in cascades.items()
        for model in models
        for r in st.runs
        if r.controller == cascade_name(design, model)
    }
    regions = {
        st.name: _region(robot, st.reference)
        for st in closed
        if isinstance(st.reference, CircleReference) and feedback["decay"].verified
    }
    return dict(
        closed_loop=closed,
        feedback=feedback,
        cascade_certificates=wholes,
        cascade_estimates=cascade_estimates,
        cascade_regions=regions,
        offsets=offset_convergence(robot, cases[0]),
    )
