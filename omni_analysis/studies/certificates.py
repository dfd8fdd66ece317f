"""Every polytopic certificate of one robot, as the report shows them."""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .._repr import short_repr
from ..certify.contraction import (
    ContractionCertificate,
    ContractionMap,
    contraction_certificate,
    contraction_map,
    largest_certified_box,
)
from ..certify.reference_bound import ReferenceErrorBound, reference_error_bound
from ..lmi.invariance import InvariantSet, box_for_certificates
from ..model.parameters import U_MAX, RobotParameters
from ..model.references import CircleReference
from ..model.velocity_box import VelocityBox, envelope_box, steady_translation
from .error_bound import ErrorBoundStudy, error_bound_study
from .open_loop import OpenLoopStudy

__all__ = ["CertificateStudy", "certificate_study", "reference_bounds"]

# box sizes of the rate map, as multiples of the default box's bounds (the rate depends far
# more on v_bar than on w_bar)
MAP_V_FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
MAP_W_FACTORS = (0.25, 1.0, 4.0)
#: arcs of the circle's phase for the bound along each case's input (a little looser than
#: the default 128 arcs, and cheaper)
REFERENCE_ARCS = 64


@dataclass(frozen=True)
class CertificateStudy:
    """Contraction on the default box, the largest boxes, the rate map and the error bounds.

    Attributes
    ----------
    box : VelocityBox
        The box around the invariant velocity ellipsoid (:func:`omni_analysis.lmi.default_box`),
        or with more than 4 wheels the steady-motion envelope (``invariant`` None).
    modes, average : ContractionCertificate
        Certificates on ``box``: every mode, the average model.
    largest_modes, largest_average : tuple of (float, ContractionCertificate)
        The largest multiple of ``box`` with a certified positive rate, and its certificate.
    rate_map : ContractionMap
        Every mode's certified rate against ``v_bar`` and ``w_bar`` (:data:`MAP_V_FACTORS`,
        :data:`MAP_W_FACTORS`; rates to 1 %).
    checks : dict of str to ErrorBoundStudy
        The detailed-vs-average bound next to the measured error, per case.
    invariant : InvariantSet or None
        The ellipsoid that keeps velocities in ``box``.
    envelope : VelocityBox or None
        The average model's steady-motion envelope at the same ``u_max``, for comparison.
    steady_translation : tuple of float or None
        Largest ``|v_x|`` and ``|v_y|`` [m/s] of the detailed robot's steady translations
        (every traction force zero: ``|d_i . v| <= p2 u_max / p1``), which any invariant set
        must hold.
    reference_bounds : dict of str to ReferenceErrorBound
        The velocity bound along each case's own input, for every initial wheel angle
        (circles run with the continuous reset from the reference's velocity only).
    """

    __repr__ = short_repr

    box: VelocityBox
    modes: ContractionCertificate
    average: ContractionCertificate
    largest_modes: tuple[float, ContractionCertificate]
    largest_average: tuple[float, ContractionCertificate]
    rate_map: ContractionMap
    checks: dict[str, ErrorBoundStudy]
    invariant: InvariantSet | None = None
    envelope: VelocityBox | None = None
    steady_translation: tuple[float, float] | None = None
    reference_bounds: dict[str, ReferenceErrorBound] = field(default_factory=dict)

    @property
    def all_verified(self) -> bool:
        """Both certificates on the default box and every error bound were verified."""
        return (
            self.modes.verified
            and self.average.verified
            and all(c.bound.verified for c in self.checks.values())
            and all(b.verified for b in self.reference_bounds.values())
        )

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers (strict JSON once passed through ``strict_json``).

        Returns
        -------
        dict
            Certificates, largest boxes, map and bound checks.
        """

        def cert(c: ContractionCertificate) -> dict[str, object]:
            return {
                "box": {"v_bar": c.box.v_bar, "w_bar": c.box.w_bar},
                "which": c.which,
                "decay_rate": c.decay_rate if c.verified else None,
                "verified": c.verified,
                "condition_number": c.condition_number if c.verified else None,
                "max_eig_lmi": c.max_eig_lmi if c.verified else None,
                "vertices": c.n_vertices,
                "proves": c.proves,
                "valid_from": c.valid_from,
                "box_invariant": c.box_invariant,
            }

        return {
            "box": {"v_bar": self.box.v_bar, "w_bar": self.box.w_bar, "u_max": self.box.u_max},
            "invariant_set": None if self.invariant is None else self.invariant.summary(),
            "envelope_box": None
            if self.envelope is None
            else {"v_bar": self.envelope.v_bar, "w_bar": self.envelope.w_bar},
            "steady_translation": None
            if self.steady_translation is None
            else list(self.steady_translation),
            "modes": cert(self.modes),
            "average": cert(self.average),
            "largest_box_modes": {"factor": self.largest_modes[0], **cert(self.largest_modes[1])},
            "largest_box_average": {
                "factor": self.largest_average[0],
                **cert(self.largest_average[1]),
            },
            "rate_map": {
                "v_bars": self.rate_map.v_bars.tolist(),
                "w_bars": self.rate_map.w_bars.tolist(),
                "decay_rate": [
                    [float(r) if np.isfinite(r) else None for r in row]
                    for row in self.rate_map.decay_rate
                ],
            },
            "error_bounds": {k: c.summary() for k, c in self.checks.items()},
            "reference_bounds": {k: b.summary() for k, b in self.reference_bounds.items()},
            "all_verified": self.all_verified,
        }


@functools.lru_cache(maxsize=4)
def _box_certificates(
    robot: RobotParameters, u_max: float
) -> tuple[
    VelocityBox,
    ContractionCertificate,
    ContractionCertificate,
    tuple[float, ContractionCertificate],
    tuple[float, ContractionCertificate],
    ContractionMap,
    InvariantSet | None,
]:
    """The certificates that depend on the robot alone, once per process (immutable)."""
    box, invariant = box_for_certificates(robot, u_max)
    modes = contraction_certificate(robot, box, which="modes")
    average = contraction_certificate(robot, box, which="average")
    largest_modes = largest_certified_box(robot, box, which="modes", tol=1e-2)
    largest_average = largest_certified_box(robot, box, which="average", tol=1e-2)
    rate_map = contraction_map(
        robot,
        np.array(MAP_V_FACTORS) * box.v_bar,
        np.array(MAP_W_FACTORS) * box.w_bar,
        which="modes",
        tol=1e-2,
    )
    return box, modes, average, largest_modes, largest_average, rate_map, invariant


def certificate_study(
    robot: RobotParameters,
    studies: Mapping[str, OpenLoopStudy],
    *,
    u_max: float = U_MAX,
    along_inputs: bool = True,
) -> CertificateStudy:
    """Run every polytopic certificate for a robot and its open-loop studies.

    The certificates that depend on the robot alone (the default box, the largest boxes, the
    rate map) are computed once per process and shared (they are immutable results).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    studies : mapping of str to OpenLoopStudy
        Runs (detailed and average, same input) whose error the bound is compared with.
    u_max : float
        Voltage limit of the default box [V].
    along_inputs : bool
        Also the bounds along each study's own input (:func:`reference_bounds`; a report
        computes them as a job of their own and adds them).

    Returns
    -------
    CertificateStudy
        Everything the certificates report shows.
    """
    box, modes, average, largest_modes, largest_average, rate_map, invariant = _box_certificates(
        robot, float(u_max)
    )
    checks = {
        k: error_bound_study(robot, s.detailed, s.average, steps=s.detailed_steps())
        for k, s in studies.items()
    }
    return CertificateStudy(
        box, modes, average, largest_modes, largest_average, rate_map, checks, invariant,
        envelope_box(robot, float(u_max)), steady_translation(robot, float(u_max)),
        reference_bounds(robot, studies) if along_inputs else {},
    )  # fmt: skip


def reference_bounds(
    robot: RobotParameters, studies: Mapping[str, OpenLoopStudy]
) -> dict[str, ReferenceErrorBound]:
    """The bound along each study's own input, where it applies (:func:`_reference_bound`).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    studies : mapping of str to OpenLoopStudy
        The open-loop studies.

    Returns
    -------
    dict of str to ReferenceErrorBound
        By key of ``studies``, those that apply.
    """
    along = {k: _reference_bound(robot, s) for k, s in studies.items()}
    return {k: b for k, b in along.items() if b is not None}


def _reference_bound(robot: RobotParameters, study: OpenLoopStudy) -> ReferenceErrorBound | None:
    """The bound along the study's own input, where it applies: a circle, the continuous
    reset, the run started from the reference's velocity (any wheel angles)."""
    ref, det = study.reference, study.detailed
    if not isinstance(ref, CircleReference) or det.reset != "continuous":
        return None
    if not np.allclose(det.states[3:6, 0], ref.body_velocity(0.0), rtol=0.0, atol=1e-12):
        return None
    radii = "continuum" if det.sliding_model == "equivalent" else "modes"
    return _cached_reference_bound(robot, ref, radii)


@functools.lru_cache(maxsize=8)
def _cached_reference_bound(
    robot: RobotParameters, reference: CircleReference, radii: str
) -> ReferenceErrorBound:
    """:func:`reference_error_bound` once per process for each robot and circle (it does not
    depend on the runs, and the result is immutable)."""
    return reference_error_bound(robot, reference, radii=radii, intervals=REFERENCE_ARCS)
