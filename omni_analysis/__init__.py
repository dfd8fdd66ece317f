"""omni_analysis: models, simulation and stability of switch-wheeled omnidirectional robots.

The source is the dynamic model of a three-wheeled robot with MY wheel-II assemblies whose
contact radius switches between ``D_in`` and ``D_out`` as each wheel shaft turns: a switched
nonlinear system with ``2**N`` contact modes, and its average model. Everything is SI.

Public surface (see each object's docstring):

- parameters: :class:`RobotParameters`, :func:`speed_constant_to_back_emf`
- contact law: :class:`ContactMode`, :func:`contact_modes`, :func:`contact_mode`,
  :func:`contact_radius`, :func:`mode_index`, :func:`sector_index`, :func:`switching_angle`
- matrices: :func:`wheel_jacobian`, :func:`rigid_body_matrices`, :func:`moving_frame_matrices`,
  :func:`world_frame_matrices`, :func:`average_matrices`, :func:`velocity_derivative`,
  :func:`rotation`, :func:`rotation_rate`
- systems (``control.NonlinearIOSystem``): :func:`mode_system`, :func:`average_system`,
  :func:`switched_system`, :func:`state_names`, :func:`input_names`, :func:`output_names`
- references: :class:`CircleReference`, :class:`LineReference`, :func:`paper_case`,
  :func:`inverse_dynamics_input`
- linearisation: :func:`linearize_mode`, :func:`trim_input`, :func:`nonrotating_lti`
- LMIs: :func:`common_lyapunov`, :func:`max_common_decay_rate`, :func:`average_dwell_time`,
  :func:`minimum_dwell_time`, :func:`verify_certificate` (robot analyses in
  :mod:`omni_analysis.certify.stability`)
- tracking controllers: :func:`computed_torque` (average-model or switching-aware),
  :func:`tracking_gains`, :class:`TrackingGains`
- simulation: :func:`simulate` (event-accurate, with sliding, controllers in the loop),
  :class:`Stepper` (the same robot advanced one communication step at a time),
  :class:`StepOutput`, :func:`concatenate`, :class:`SimulationResult`,
  :class:`Event`, :class:`EventKind`, :class:`SlidingInterval`, :class:`SimulationError`,
  :class:`ZenoError`, :func:`held_input` (logged voltages, held between samples)
- figures: every result's ``.plot()``, :func:`animate` (the switching robot as a GIF or MP4),
  :class:`Animation`
- identification: :func:`read_log`, :class:`RobotLog`, :func:`identify`,
  :class:`IdentificationResult`, :func:`validate`, :class:`ValidationResult`,
  :func:`excitation`, :class:`Excitation`, :func:`simulated_log`

The names are imported on first use (SPEC 1 lazy loading), so ``import omni_analysis`` and the
command line start fast; ``from omni_analysis import simulate`` works as usual.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__ as __version__

# name -> module that defines it (relative to this package)
_EXPORTS: dict[str, str] = {
    "ContactMode": ".model.contact",
    "contact_mode": ".model.contact",
    "contact_modes": ".model.contact",
    "contact_radius": ".model.contact",
    "mode_index": ".model.contact",
    "sector_index": ".model.contact",
    "switching_angle": ".model.contact",
    "ModelMatrices": ".model.dynamics",
    "average_matrices": ".model.dynamics",
    "moving_frame_matrices": ".model.dynamics",
    "rigid_body_matrices": ".model.dynamics",
    "rotation": ".model.dynamics",
    "rotation_rate": ".model.dynamics",
    "velocity_derivative": ".model.dynamics",
    "wheel_jacobian": ".model.dynamics",
    "world_frame_matrices": ".model.dynamics",
    "linearize_mode": ".model.linearization",
    "nonrotating_lti": ".model.linearization",
    "trim_input": ".model.linearization",
    "DecayRateResult": ".lmi",
    "DwellTimeResult": ".lmi",
    "LyapunovCertificate": ".lmi",
    "average_dwell_time": ".lmi",
    "common_lyapunov": ".lmi",
    "max_common_decay_rate": ".lmi",
    "minimum_dwell_time": ".lmi",
    "verify_certificate": ".lmi",
    "RobotParameters": ".model.parameters",
    "speed_constant_to_back_emf": ".model.parameters",
    "CircleReference": ".model.references",
    "InverseDynamicsInput": ".model.references",
    "LineReference": ".model.references",
    "Reference": ".model.references",
    "inverse_dynamics_input": ".model.references",
    "paper_case": ".model.references",
    "Budgets": ".simulation",
    "StepOutput": ".simulation",
    "Stepper": ".simulation",
    "SimulationError": ".simulation",
    "Tolerances": ".simulation",
    "ZenoError": ".simulation",
    "simulate": ".simulation",
    "held_input": ".simulation.inputs",
    "RobotLog": ".studies.robot_log",
    "read_log": ".studies.robot_log",
    "simulated_log": ".studies.robot_log",
    "IdentificationResult": ".studies.identification",
    "identify": ".studies.identification",
    "ValidationResult": ".studies.validation",
    "validate": ".studies.validation",
    "Excitation": ".studies.experiment",
    "excitation": ".studies.experiment",
    "Event": ".simulation.events",
    "EventKind": ".simulation.events",
    "SimulationResult": ".simulation.results",
    "SlidingInterval": ".simulation.events",
    "concatenate": ".simulation.results",
    "TrackingGains": ".control.tracking",
    "computed_torque": ".control.tracking",
    "tracking_gains": ".control.tracking",
    "Animation": ".plotting.animation",
    "animate": ".plotting.animation",
    "average_system": ".model.systems",
    "input_names": ".model.systems",
    "mode_system": ".model.systems",
    "output_names": ".model.systems",
    "state_names": ".model.systems",
    "switched_system": ".model.systems",
}

__all__ = [
    "Animation",
    "Budgets",
    "CircleReference",
    "ContactMode",
    "DecayRateResult",
    "DwellTimeResult",
    "Event",
    "EventKind",
    "Excitation",
    "IdentificationResult",
    "InverseDynamicsInput",
    "LineReference",
    "LyapunovCertificate",
    "ModelMatrices",
    "Reference",
    "RobotLog",
    "RobotParameters",
    "SimulationError",
    "SimulationResult",
    "SlidingInterval",
    "StepOutput",
    "Stepper",
    "Tolerances",
    "TrackingGains",
    "ValidationResult",
    "ZenoError",
    "animate",
    "average_dwell_time",
    "average_matrices",
    "average_system",
    "common_lyapunov",
    "computed_torque",
    "concatenate",
    "contact_mode",
    "contact_modes",
    "contact_radius",
    "excitation",
    "held_input",
    "identify",
    "input_names",
    "inverse_dynamics_input",
    "linearize_mode",
    "max_common_decay_rate",
    "minimum_dwell_time",
    "mode_index",
    "mode_system",
    "moving_frame_matrices",
    "nonrotating_lti",
    "output_names",
    "paper_case",
    "read_log",
    "rigid_body_matrices",
    "rotation",
    "rotation_rate",
    "sector_index",
    "simulate",
    "simulated_log",
    "speed_constant_to_back_emf",
    "state_names",
    "switched_system",
    "switching_angle",
    "tracking_gains",
    "trim_input",
    "validate",
    "velocity_derivative",
    "verify_certificate",
    "wheel_jacobian",
    "world_frame_matrices",
]

if TYPE_CHECKING:  # the static view of the same names
    from .control.tracking import TrackingGains as TrackingGains
    from .control.tracking import computed_torque as computed_torque
    from .control.tracking import tracking_gains as tracking_gains
    from .lmi.certificate import LyapunovCertificate as LyapunovCertificate
    from .lmi.certificate import verify_certificate as verify_certificate
    from .lmi.common import DecayRateResult as DecayRateResult
    from .lmi.common import common_lyapunov as common_lyapunov
    from .lmi.common import max_common_decay_rate as max_common_decay_rate
    from .lmi.dwell import DwellTimeResult as DwellTimeResult
    from .lmi.dwell import average_dwell_time as average_dwell_time
    from .lmi.dwell import minimum_dwell_time as minimum_dwell_time
    from .model.contact import ContactMode as ContactMode
    from .model.contact import contact_mode as contact_mode
    from .model.contact import contact_modes as contact_modes
    from .model.contact import contact_radius as contact_radius
    from .model.contact import mode_index as mode_index
    from .model.contact import sector_index as sector_index
    from .model.contact import switching_angle as switching_angle
    from .model.dynamics import ModelMatrices as ModelMatrices
    from .model.dynamics import average_matrices as average_matrices
    from .model.dynamics import moving_frame_matrices as moving_frame_matrices
    from .model.dynamics import rigid_body_matrices as rigid_body_matrices
    from .model.dynamics import rotation as rotation
    from .model.dynamics import rotation_rate as rotation_rate
    from .model.dynamics import velocity_derivative as velocity_derivative
    from .model.dynamics import wheel_jacobian as wheel_jacobian
    from .model.dynamics import world_frame_matrices as world_frame_matrices
    from .model.linearization import linearize_mode as linearize_mode
    from .model.linearization import nonrotating_lti as nonrotating_lti
    from .model.linearization import trim_input as trim_input
    from .model.parameters import RobotParameters as RobotParameters
    from .model.parameters import speed_constant_to_back_emf as speed_constant_to_back_emf
    from .model.references import CircleReference as CircleReference
    from .model.references import InverseDynamicsInput as InverseDynamicsInput
    from .model.references import LineReference as LineReference
    from .model.references import Reference as Reference
    from .model.references import inverse_dynamics_input as inverse_dynamics_input
    from .model.references import paper_case as paper_case
    from .model.systems import average_system as average_system
    from .model.systems import input_names as input_names
    from .model.systems import mode_system as mode_system
    from .model.systems import output_names as output_names
    from .model.systems import state_names as state_names
    from .model.systems import switched_system as switched_system
    from .plotting.animation import Animation as Animation
    from .plotting.animation import animate as animate
    from .simulation.driver import simulate as simulate
    from .simulation.errors import SimulationError as SimulationError
    from .simulation.errors import ZenoError as ZenoError
    from .simulation.events import Event as Event
    from .simulation.events import EventKind as EventKind
    from .simulation.events import SlidingInterval as SlidingInterval
    from .simulation.inputs import held_input as held_input
    from .simulation.options import Budgets as Budgets
    from .simulation.options import Tolerances as Tolerances
    from .simulation.results import SimulationResult as SimulationResult
    from .simulation.results import concatenate as concatenate
    from .simulation.stepper import StepOutput as StepOutput
    from .simulation.stepper import Stepper as Stepper
    from .studies.experiment import Excitation as Excitation
    from .studies.experiment import excitation as excitation
    from .studies.identification import IdentificationResult as IdentificationResult
    from .studies.identification import identify as identify
    from .studies.robot_log import RobotLog as RobotLog
    from .studies.robot_log import read_log as read_log
    from .studies.robot_log import simulated_log as simulated_log
    from .studies.validation import ValidationResult as ValidationResult
    from .studies.validation import validate as validate


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'omni_analysis' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
