"""What the robot is: parameters, the contact law, the dynamics, python-control systems.

The bottom layer of the package; it imports nothing else of omni_analysis. Modules:
:mod:`.parameters` (:class:`RobotParameters`), :mod:`.contact` (the sector law and the
``2^N`` modes of Table I), :mod:`.dynamics` (eqs. 5-11), :mod:`.systems` (the modes, the
average and the switched model as ``control.NonlinearIOSystem``), :mod:`.references`
(reference motions and the inverse-dynamics input), :mod:`.linearization` and
:mod:`.velocity_box` (the velocity dynamics' Jacobians on a box of velocities).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

_EXPORTS = {
    "ContactMode": ".contact",
    "MAX_SHAFT_ANGLE": ".contact",
    "contact_mode": ".contact",
    "contact_modes": ".contact",
    "contact_radius": ".contact",
    "mode_index": ".contact",
    "sector_index": ".contact",
    "switching_angle": ".contact",
    "ModelMatrices": ".dynamics",
    "average_matrices": ".dynamics",
    "filippov_velocity_derivative": ".dynamics",
    "moving_frame_matrices": ".dynamics",
    "rigid_body_matrices": ".dynamics",
    "rotation": ".dynamics",
    "rotation_rate": ".dynamics",
    "velocity_derivative": ".dynamics",
    "velocity_derivatives": ".dynamics",
    "wheel_jacobian": ".dynamics",
    "world_frame_matrices": ".dynamics",
    "default_envelope": ".linearization",
    "linearize_mode": ".linearization",
    "mode_radii": ".linearization",
    "nonrotating_lti": ".linearization",
    "trim_input": ".linearization",
    "velocity_jacobians": ".linearization",
    "MAX_WHEELS": ".parameters",
    "RobotParameters": ".parameters",
    "speed_constant_to_back_emf": ".parameters",
    "CircleReference": ".references",
    "InverseDynamicsInput": ".references",
    "LineReference": ".references",
    "Reference": ".references",
    "inverse_dynamics_input": ".references",
    "paper_case": ".references",
    "average_system": ".systems",
    "input_names": ".systems",
    "mode_system": ".systems",
    "output_names": ".systems",
    "robot_from_params": ".systems",
    "state_names": ".systems",
    "switched_system": ".systems",
    "VelocityBox": ".velocity_box",
    "envelope_box": ".velocity_box",
    "jacobian": ".velocity_box",
    "steady_translation": ".velocity_box",
    "vertex_jacobians": ".velocity_box",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .contact import MAX_SHAFT_ANGLE as MAX_SHAFT_ANGLE
    from .contact import ContactMode as ContactMode
    from .contact import contact_mode as contact_mode
    from .contact import contact_modes as contact_modes
    from .contact import contact_radius as contact_radius
    from .contact import mode_index as mode_index
    from .contact import sector_index as sector_index
    from .contact import switching_angle as switching_angle
    from .dynamics import ModelMatrices as ModelMatrices
    from .dynamics import average_matrices as average_matrices
    from .dynamics import filippov_velocity_derivative as filippov_velocity_derivative
    from .dynamics import moving_frame_matrices as moving_frame_matrices
    from .dynamics import rigid_body_matrices as rigid_body_matrices
    from .dynamics import rotation as rotation
    from .dynamics import rotation_rate as rotation_rate
    from .dynamics import velocity_derivative as velocity_derivative
    from .dynamics import velocity_derivatives as velocity_derivatives
    from .dynamics import wheel_jacobian as wheel_jacobian
    from .dynamics import world_frame_matrices as world_frame_matrices
    from .linearization import default_envelope as default_envelope
    from .linearization import linearize_mode as linearize_mode
    from .linearization import mode_radii as mode_radii
    from .linearization import nonrotating_lti as nonrotating_lti
    from .linearization import trim_input as trim_input
    from .linearization import velocity_jacobians as velocity_jacobians
    from .parameters import MAX_WHEELS as MAX_WHEELS
    from .parameters import RobotParameters as RobotParameters
    from .parameters import speed_constant_to_back_emf as speed_constant_to_back_emf
    from .references import CircleReference as CircleReference
    from .references import InverseDynamicsInput as InverseDynamicsInput
    from .references import LineReference as LineReference
    from .references import Reference as Reference
    from .references import inverse_dynamics_input as inverse_dynamics_input
    from .references import paper_case as paper_case
    from .systems import average_system as average_system
    from .systems import input_names as input_names
    from .systems import mode_system as mode_system
    from .systems import output_names as output_names
    from .systems import robot_from_params as robot_from_params
    from .systems import state_names as state_names
    from .systems import switched_system as switched_system
    from .velocity_box import VelocityBox as VelocityBox
    from .velocity_box import envelope_box as envelope_box
    from .velocity_box import jacobian as jacobian
    from .velocity_box import steady_translation as steady_translation
    from .velocity_box import vertex_jacobians as vertex_jacobians
