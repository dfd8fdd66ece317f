"""What we measure: the open-loop, closed-loop, switching, perturbation and design studies, and
identification (a real robot's log to its parameters).

Each study simulates the robot and returns a frozen result object; none draws a figure or
writes Markdown (that is :mod:`omni_analysis.plotting` and :mod:`omni_analysis.reporting`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

_EXPORTS = {
    "RegionCheck": ".attraction",
    "region_check": ".attraction",
    "ErrorBoundStudy": ".error_bound",
    "error_bound_study": ".error_bound",
    "CertificateStudy": ".certificates",
    "certificate_study": ".certificates",
    "ClosedLoopRun": ".closed_loop",
    "ClosedLoopStudy": ".closed_loop",
    "cascade_name": ".closed_loop",
    "closed_loop_study": ".closed_loop",
    "offset_convergence": ".closed_loop",
    "pose_error": ".closed_loop",
    "study_references": ".closed_loop",
    "DesignMap": ".design_maps",
    "MapEstimate": ".design_maps",
    "WheelAngleStudy": ".design",
    "design_map": ".design_maps",
    "paper_design_maps": ".design_maps",
    "lever_arm_drift": ".design_radius",
    "wheel_angle_study": ".design",
    "Excitation": ".experiment",
    "excitation": ".experiment",
    "excitation_voltages": ".experiment",
    "IdentificationResult": ".identification",
    "IdentificationWarning": ".identification",
    "identify": ".identification",
    "RobotLog": ".robot_log",
    "read_log": ".robot_log",
    "simulated_log": ".robot_log",
    "ValidationResult": ".validation",
    "validate": ".validation",
    "OpenLoopStudy": ".open_loop",
    "average_run": ".open_loop",
    "open_loop_study": ".open_loop",
    "PerturbationBound": ".perturbation",
    "PerturbationStudy": ".perturbation",
    "perturbation_bound": ".perturbation",
    "perturbation_study": ".perturbation",
    "SensitivityStudy": ".sensitivity",
    "design_space": ".sensitivity",
    "sensitivity_study": ".sensitivity",
    "SwitchesPerTurnStudy": ".switching",
    "SwitchingStudy": ".switching",
    "predicted_switch_counts": ".switching",
    "predicted_switching_rate": ".switching",
    "switches_per_turn_study": ".switching",
    "switching_study": ".switching",
    "switching_rate_map": ".switching",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .attraction import RegionCheck as RegionCheck
    from .attraction import region_check as region_check
    from .certificates import CertificateStudy as CertificateStudy
    from .certificates import certificate_study as certificate_study
    from .closed_loop import ClosedLoopRun as ClosedLoopRun
    from .closed_loop import ClosedLoopStudy as ClosedLoopStudy
    from .closed_loop import cascade_name as cascade_name
    from .closed_loop import closed_loop_study as closed_loop_study
    from .closed_loop import offset_convergence as offset_convergence
    from .closed_loop import pose_error as pose_error
    from .closed_loop import study_references as study_references
    from .design import WheelAngleStudy as WheelAngleStudy
    from .design import wheel_angle_study as wheel_angle_study
    from .design_maps import DesignMap as DesignMap
    from .design_maps import MapEstimate as MapEstimate
    from .design_maps import design_map as design_map
    from .design_maps import paper_design_maps as paper_design_maps
    from .design_radius import lever_arm_drift as lever_arm_drift
    from .error_bound import ErrorBoundStudy as ErrorBoundStudy
    from .error_bound import error_bound_study as error_bound_study
    from .experiment import Excitation as Excitation
    from .experiment import excitation as excitation
    from .experiment import excitation_voltages as excitation_voltages
    from .identification import IdentificationResult as IdentificationResult
    from .identification import IdentificationWarning as IdentificationWarning
    from .identification import identify as identify
    from .open_loop import OpenLoopStudy as OpenLoopStudy
    from .open_loop import average_run as average_run
    from .open_loop import open_loop_study as open_loop_study
    from .perturbation import PerturbationBound as PerturbationBound
    from .perturbation import PerturbationStudy as PerturbationStudy
    from .perturbation import perturbation_bound as perturbation_bound
    from .perturbation import perturbation_study as perturbation_study
    from .robot_log import RobotLog as RobotLog
    from .robot_log import read_log as read_log
    from .robot_log import simulated_log as simulated_log
    from .sensitivity import SensitivityStudy as SensitivityStudy
    from .sensitivity import design_space as design_space
    from .sensitivity import sensitivity_study as sensitivity_study
    from .switching import SwitchesPerTurnStudy as SwitchesPerTurnStudy
    from .switching import SwitchingStudy as SwitchingStudy
    from .switching import predicted_switch_counts as predicted_switch_counts
    from .switching import predicted_switching_rate as predicted_switching_rate
    from .switching import switches_per_turn_study as switches_per_turn_study
    from .switching import switching_rate_map as switching_rate_map
    from .switching import switching_study as switching_study
    from .validation import ValidationResult as ValidationResult
    from .validation import validate as validate
