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
  :mod:`omni_analysis.stability`)
- tracking controllers: :func:`computed_torque` (average-model or switching-aware),
  :func:`tracking_gains`, :class:`TrackingGains`
- simulation: :func:`simulate` (event-accurate, with sliding, controllers in the loop),
  :func:`concatenate`, :class:`SimulationResult`,
  :class:`Event`, :class:`EventKind`, :class:`SlidingInterval`, :class:`SimulationError`,
  :class:`ZenoError`

The names are imported on first use (SPEC 1 lazy loading), so ``import omni_analysis`` and the
command line start fast; ``from omni_analysis import simulate`` works as usual.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# name -> module that defines it (relative to this package)
_EXPORTS: dict[str, str] = {
    "ContactMode": ".contact",
    "contact_mode": ".contact",
    "contact_modes": ".contact",
    "contact_radius": ".contact",
    "mode_index": ".contact",
    "sector_index": ".contact",
    "switching_angle": ".contact",
    "ModelMatrices": ".dynamics",
    "average_matrices": ".dynamics",
    "moving_frame_matrices": ".dynamics",
    "rigid_body_matrices": ".dynamics",
    "rotation": ".dynamics",
    "rotation_rate": ".dynamics",
    "velocity_derivative": ".dynamics",
    "wheel_jacobian": ".dynamics",
    "world_frame_matrices": ".dynamics",
    "linearize_mode": ".linearization",
    "nonrotating_lti": ".linearization",
    "trim_input": ".linearization",
    "DecayRateResult": ".lmi",
    "DwellTimeResult": ".dwell",
    "LyapunovCertificate": ".lmi",
    "average_dwell_time": ".dwell",
    "common_lyapunov": ".lmi",
    "max_common_decay_rate": ".lmi",
    "minimum_dwell_time": ".dwell",
    "verify_certificate": ".lmi",
    "RobotParameters": ".parameters",
    "speed_constant_to_back_emf": ".parameters",
    "CircleReference": ".references",
    "InverseDynamicsInput": ".references",
    "LineReference": ".references",
    "Reference": ".references",
    "inverse_dynamics_input": ".references",
    "paper_case": ".references",
    "SimulationError": ".simulation",
    "ZenoError": ".simulation",
    "simulate": ".simulation",
    "Event": ".simulation.results",
    "EventKind": ".simulation.results",
    "SimulationResult": ".simulation.results",
    "SlidingInterval": ".simulation.results",
    "concatenate": ".simulation.results",
    "TrackingGains": ".tracking",
    "computed_torque": ".tracking",
    "tracking_gains": ".tracking",
    "average_system": ".systems",
    "input_names": ".systems",
    "mode_system": ".systems",
    "output_names": ".systems",
    "state_names": ".systems",
    "switched_system": ".systems",
}

__all__ = [
    "CircleReference",
    "ContactMode",
    "DecayRateResult",
    "DwellTimeResult",
    "Event",
    "EventKind",
    "InverseDynamicsInput",
    "LineReference",
    "LyapunovCertificate",
    "ModelMatrices",
    "Reference",
    "RobotParameters",
    "SimulationError",
    "SimulationResult",
    "SlidingInterval",
    "TrackingGains",
    "ZenoError",
    "average_dwell_time",
    "average_matrices",
    "average_system",
    "common_lyapunov",
    "computed_torque",
    "concatenate",
    "contact_mode",
    "contact_modes",
    "contact_radius",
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
    "rigid_body_matrices",
    "rotation",
    "rotation_rate",
    "sector_index",
    "simulate",
    "speed_constant_to_back_emf",
    "state_names",
    "switched_system",
    "switching_angle",
    "tracking_gains",
    "trim_input",
    "velocity_derivative",
    "verify_certificate",
    "wheel_jacobian",
    "world_frame_matrices",
]

if TYPE_CHECKING:  # the static view of the same names
    from .contact import ContactMode as ContactMode
    from .contact import contact_mode as contact_mode
    from .contact import contact_modes as contact_modes
    from .contact import contact_radius as contact_radius
    from .contact import mode_index as mode_index
    from .contact import sector_index as sector_index
    from .contact import switching_angle as switching_angle
    from .dwell import DwellTimeResult as DwellTimeResult
    from .dwell import average_dwell_time as average_dwell_time
    from .dwell import minimum_dwell_time as minimum_dwell_time
    from .dynamics import ModelMatrices as ModelMatrices
    from .dynamics import average_matrices as average_matrices
    from .dynamics import moving_frame_matrices as moving_frame_matrices
    from .dynamics import rigid_body_matrices as rigid_body_matrices
    from .dynamics import rotation as rotation
    from .dynamics import rotation_rate as rotation_rate
    from .dynamics import velocity_derivative as velocity_derivative
    from .dynamics import wheel_jacobian as wheel_jacobian
    from .dynamics import world_frame_matrices as world_frame_matrices
    from .linearization import linearize_mode as linearize_mode
    from .linearization import nonrotating_lti as nonrotating_lti
    from .linearization import trim_input as trim_input
    from .lmi import DecayRateResult as DecayRateResult
    from .lmi import LyapunovCertificate as LyapunovCertificate
    from .lmi import common_lyapunov as common_lyapunov
    from .lmi import max_common_decay_rate as max_common_decay_rate
    from .lmi import verify_certificate as verify_certificate
    from .parameters import RobotParameters as RobotParameters
    from .parameters import speed_constant_to_back_emf as speed_constant_to_back_emf
    from .references import CircleReference as CircleReference
    from .references import InverseDynamicsInput as InverseDynamicsInput
    from .references import LineReference as LineReference
    from .references import Reference as Reference
    from .references import inverse_dynamics_input as inverse_dynamics_input
    from .references import paper_case as paper_case
    from .simulation import SimulationError as SimulationError
    from .simulation import ZenoError as ZenoError
    from .simulation import simulate as simulate
    from .simulation.results import Event as Event
    from .simulation.results import EventKind as EventKind
    from .simulation.results import SimulationResult as SimulationResult
    from .simulation.results import SlidingInterval as SlidingInterval
    from .simulation.results import concatenate as concatenate
    from .systems import average_system as average_system
    from .systems import input_names as input_names
    from .systems import mode_system as mode_system
    from .systems import output_names as output_names
    from .systems import state_names as state_names
    from .systems import switched_system as switched_system
    from .tracking import TrackingGains as TrackingGains
    from .tracking import computed_torque as computed_torque
    from .tracking import tracking_gains as tracking_gains


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'omni_analysis' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
