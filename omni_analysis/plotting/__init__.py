"""What people see: one module of figures per study.

Every function takes ``ax=`` (one axes, or a sequence for multi-panel figures) or makes its
own :class:`matplotlib.figure.Figure`, and returns the figure; the library never calls
``plt.show()`` and needs no display.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

_EXPORTS = {
    "plot_contraction_map": ".certificates",
    "plot_error_bounds": ".certificates",
    "plot_closed_loop_error": ".closed_loop",
    "plot_closed_loop_radii": ".closed_loop",
    "plot_design_map": ".design",
    "plot_radius_choice": ".design",
    "plot_wheel_angle_distribution": ".design",
    "plot_identification_fit": ".identification",
    "plot_identification_intervals": ".identification",
    "plot_residuals": ".identification",
    "plot_contact_radius": ".open_loop",
    "plot_inputs": ".open_loop",
    "plot_path": ".open_loop",
    "plot_pose": ".open_loop",
    "plot_velocity": ".open_loop",
    "plot_perturbation": ".perturbation",
    "plot_dwell_histogram": ".switching",
    "plot_mode_sequence": ".switching",
    "plot_switches_per_turn": ".switching",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .certificates import plot_contraction_map as plot_contraction_map
    from .certificates import plot_error_bounds as plot_error_bounds
    from .closed_loop import plot_closed_loop_error as plot_closed_loop_error
    from .closed_loop import plot_closed_loop_radii as plot_closed_loop_radii
    from .design import plot_design_map as plot_design_map
    from .design import plot_radius_choice as plot_radius_choice
    from .design import plot_wheel_angle_distribution as plot_wheel_angle_distribution
    from .identification import plot_identification_fit as plot_identification_fit
    from .identification import plot_identification_intervals as plot_identification_intervals
    from .identification import plot_residuals as plot_residuals
    from .open_loop import plot_contact_radius as plot_contact_radius
    from .open_loop import plot_inputs as plot_inputs
    from .open_loop import plot_path as plot_path
    from .open_loop import plot_pose as plot_pose
    from .open_loop import plot_velocity as plot_velocity
    from .perturbation import plot_perturbation as plot_perturbation
    from .switching import plot_dwell_histogram as plot_dwell_histogram
    from .switching import plot_mode_sequence as plot_mode_sequence
    from .switching import plot_switches_per_turn as plot_switches_per_turn
