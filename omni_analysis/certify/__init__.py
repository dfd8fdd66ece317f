"""What we prove: certificates of linear models and of the nonlinear velocity dynamics.

:mod:`.linear` certifies linear models of the robot and :mod:`.stability` runs the
``omni-analysis lmi`` checks;
:mod:`.contraction` certifies the nonlinear velocity dynamics on a velocity box;
:mod:`.bound` bounds the detailed-versus-average error that follows from it on a box, and
:mod:`.reference_bound` along one circle's inverse-dynamics input (both through the metric SDP
of :mod:`.components`);
:mod:`.attraction` proves a region of attraction of the cascade law along a circle;
:mod:`.cascade` evaluates the cascade law's certificate along a closed-loop run (an
estimate from the run's steps).
Every certificate is verified independently in the original coordinates (``eigvalsh``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

_EXPORTS = {
    "CascadeRegion": ".attraction",
    "cascade_region": ".attraction",
    "BoxPerturbationBound": ".bound",
    "ErrorBound": ".bound",
    "box_perturbation_bound": ".bound",
    "error_bound": ".bound",
    "CascadeEstimate": ".cascade",
    "cascade_estimate": ".cascade",
    "ContractionCertificate": ".contraction",
    "ContractionMap": ".contraction",
    "contraction_certificate": ".contraction",
    "contraction_map": ".contraction",
    "largest_certified_box": ".contraction",
    "ReferenceErrorBound": ".reference_bound",
    "reference_error_bound": ".reference_bound",
    "CHECKS": ".stability",
    "EnvelopeMap": ".linear",
    "LQRHeading0Check": ".linear",
    "SCOPES": ".stability",
    "apply_requirement": ".stability",
    "certify": ".stability",
    "envelope_map": ".linear",
    "heading_abscissa": ".linear",
    "lqr_heading0_check": ".linear",
    "nonrotating_check": ".linear",
    "stability_checks": ".stability",
}

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = attach(__name__, _EXPORTS)

if TYPE_CHECKING:
    from .attraction import CascadeRegion as CascadeRegion
    from .attraction import cascade_region as cascade_region
    from .bound import BoxPerturbationBound as BoxPerturbationBound
    from .bound import ErrorBound as ErrorBound
    from .bound import box_perturbation_bound as box_perturbation_bound
    from .bound import error_bound as error_bound
    from .cascade import CascadeEstimate as CascadeEstimate
    from .cascade import cascade_estimate as cascade_estimate
    from .contraction import ContractionCertificate as ContractionCertificate
    from .contraction import ContractionMap as ContractionMap
    from .contraction import contraction_certificate as contraction_certificate
    from .contraction import contraction_map as contraction_map
    from .contraction import largest_certified_box as largest_certified_box
    from .linear import EnvelopeMap as EnvelopeMap
    from .linear import LQRHeading0Check as LQRHeading0Check
    from .linear import envelope_map as envelope_map
    from .linear import heading_abscissa as heading_abscissa
    from .linear import lqr_heading0_check as lqr_heading0_check
    from .linear import nonrotating_check as nonrotating_check
    from .reference_bound import ReferenceErrorBound as ReferenceErrorBound
    from .reference_bound import reference_error_bound as reference_error_bound
    from .stability import CHECKS as CHECKS
    from .stability import SCOPES as SCOPES
    from .stability import apply_requirement as apply_requirement
    from .stability import certify as certify
    from .stability import stability_checks as stability_checks
