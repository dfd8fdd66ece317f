"""The ``omni-analysis lmi`` check: four certificates, what each proves, a required rate.

Three certify *linear models* of the robot (:mod:`.linear`): the non-rotating LTI velocity
models, the LQR gain linearised about heading 0, and the rotating linearisations at the
points of a grid; the fourth certifies the nonlinear velocity dynamics of every mode on the
velocity box (:mod:`.contraction`). None is a certificate of the robot's state-dependent
switching or of sliding (:data:`SCOPES` says what each proves).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import numpy as np

from ..lmi.common import DecayRateResult
from ..lmi.invariance import box_for_certificates
from ..model.linearization import default_envelope
from ..model.parameters import U_MAX, RobotParameters, check_wheel_limit
from ..model.velocity_box import VelocityBox
from .contraction import ContractionCertificate, contraction_certificate
from .linear import (
    EnvelopeMap,
    LQRHeading0Check,
    envelope_map,
    heading_abscissa,
    lqr_heading0_check,
    nonrotating_check,
)

__all__ = [
    "CHECKS",
    "SCOPES",
    "StabilityChecks",
    "apply_requirement",
    "certify",
    "stability_checks",
]


#: What each check proves, in the words that go into the JSON and the reports.
SCOPES = {
    "nonrotating_velocity_modes": (
        "A common quadratic Lyapunov function of the 2^N LTI velocity models with omega = 0 "
        "(docs/model.md §7): their velocities decay at this rate under arbitrary switching "
        "among them. It covers the velocity dynamics while the robot does not rotate; it is "
        "not a certificate of the rotating, sliding or nonlinear switched robot."
    ),
    "lqr_heading0_linearisation": (
        "An LQR gain designed on the non-rotating average model, in closed loop with each "
        "mode's pose-and-velocity model linearised at rest about heading 0: a common quadratic "
        "Lyapunov function of those 2^N linear closed loops. It certifies nothing at other "
        "headings (see closed_loop_abscissa_by_heading), while rotating, or for the nonlinear "
        "robot."
    ),
    "rotating_linearisation_grid": (
        "At each grid point (speed, rotation rate), a common quadratic Lyapunov function of "
        "the 2^N modes' velocity linearisations about their own trims (no common equilibrium) "
        "in the listed travel directions; one P per point, nothing proven between points or "
        "for sliding wheels. The decay rate is the minimum over the admissible points."
    ),
}
SCOPES["velocity_box_contraction"] = (
    "One metric P in which the nonlinear velocity dynamics of every contact mode contract on "
    "the velocity box of the invariant velocity ellipsoid (|vx|, |vy| <= v_bar, |omega| <= "
    "w_bar: velocities starting in the ellipsoid stay in the box under |u_i| <= u_max; with "
    "more than 4 wheels the average model's steady-motion envelope, not proven invariant), "
    "verified at every vertex (the Jacobians are affine in the velocity, docs/model.md §12): two "
    "solutions under the same input and the same state-independent switching signal that stay "
    "in the box approach each other at this rate, at any heading. It is not a certificate of "
    "the state-dependent switching or of sliding."
)
CHECKS = tuple(SCOPES)


@dataclass(frozen=True)
class StabilityChecks:
    """The four certificates of the ``omni-analysis lmi`` check, and a required decay rate.

    Each check is *verified* when its certificate was confirmed independently (``eigvalsh``
    in the original coordinates) and *passed* when, in addition, its certified decay rate is
    at least ``min_decay_rate``. What each one proves is :data:`SCOPES` (linear models, and
    the velocity box): none is a certificate of the robot's state-dependent switching.

    Attributes
    ----------
    robot : RobotParameters
        The robot.
    solver : str
        The LMI solver used.
    u_max : float
        Motor voltage limit of the operating envelope [V].
    nonrotating : DecayRateResult
        ``nonrotating_velocity_modes``: the ``2^N`` non-rotating LTI velocity models.
    lqr : LQRHeading0Check
        ``lqr_heading0_linearisation``: the LQR gain with every mode, at rest about heading 0.
    lqr_by_heading : tuple of (float, float)
        ``(heading [rad], largest closed-loop spectral abscissa [1/s])`` at eight headings.
    envelope : EnvelopeMap
        ``rotating_linearisation_grid``: one certificate per grid point.
    box : VelocityBox
        The velocity box of ``velocity_box_contraction``.
    box_invariant : bool
        ``box`` is the box around a verified invariant velocity ellipsoid
        (:func:`omni_analysis.lmi.box_for_certificates`).
    contraction : ContractionCertificate
        ``velocity_box_contraction``: every mode's nonlinear velocity dynamics on ``box``.
    min_decay_rate : float
        The required certified decay rate [1/s] (0: any).
    """

    robot: RobotParameters
    solver: str
    u_max: float
    nonrotating: DecayRateResult
    lqr: LQRHeading0Check
    lqr_by_heading: tuple[tuple[float, float], ...]
    envelope: EnvelopeMap
    box: VelocityBox
    contraction: ContractionCertificate
    box_invariant: bool = False
    min_decay_rate: float = 0.0

    def verified(self, check: str) -> bool:
        """Whether the certificate of ``check`` (one of :data:`CHECKS`) was verified.

        Parameters
        ----------
        check : str
            A name of :data:`CHECKS`.

        Returns
        -------
        bool
            True when its certificate holds, checked independently.
        """
        return self._outcome(check)[0]

    def decay_rate(self, check: str) -> float | None:
        """The certified decay rate of ``check`` [1/s], or None when none was verified.

        Parameters
        ----------
        check : str
            A name of :data:`CHECKS`.

        Returns
        -------
        float or None
            The rate (the grid's smallest over its admissible points).
        """
        verified, rate = self._outcome(check)
        return float(rate) if verified else None

    def _outcome(self, check: str) -> tuple[bool, float]:
        """``(verified, rate)`` of one check: the one table from names to certificates."""
        return {
            "nonrotating_velocity_modes": (
                bool(self.nonrotating.verified),
                self.nonrotating.decay_rate,
            ),
            "lqr_heading0_linearisation": (
                bool(self.lqr.certificate.verified and self.lqr.decay.verified),
                self.lqr.decay.decay_rate,
            ),
            "rotating_linearisation_grid": (
                bool(self.envelope.all_certified),
                self.envelope.min_decay_rate,
            ),
            "velocity_box_contraction": (
                bool(self.contraction.verified),
                self.contraction.decay_rate,
            ),
        }[_check_name(check)]

    def passed(self, check: str) -> bool:
        """Verified and at least :attr:`min_decay_rate`.

        Parameters
        ----------
        check : str
            A name of :data:`CHECKS`.

        Returns
        -------
        bool
            Whether ``check`` meets the requirement.
        """
        rate = self.decay_rate(check)
        return rate is not None and rate >= self.min_decay_rate

    @property
    def all_verified(self) -> bool:
        """Every certificate verified."""
        return all(self.verified(k) for k in CHECKS)

    @property
    def all_passed(self) -> bool:
        """Every check verified and at least :attr:`min_decay_rate`."""
        return all(self.passed(k) for k in CHECKS)

    def __repr__(self) -> str:
        rates = ", ".join(
            f"{k}={r:.4g}" if (r := self.decay_rate(k)) is not None else f"{k}=not verified"
            for k in CHECKS
        )
        return f"StabilityChecks({rates}; min_decay_rate={self.min_decay_rate:g})"


def _check_name(check: str) -> str:
    if check not in CHECKS:
        raise ValueError(f"check must be one of {list(CHECKS)}; got {check!r}")
    return check


def apply_requirement(checks: StabilityChecks, min_decay_rate: float) -> StabilityChecks:
    """The same certificates judged against a required decay rate.

    Parameters
    ----------
    checks : StabilityChecks
        The output of :func:`certify`.
    min_decay_rate : float
        Smallest acceptable certified decay rate [1/s].

    Returns
    -------
    StabilityChecks
        A copy with ``min_decay_rate`` set; ``verified`` is unchanged: a valid certificate
        stays verified whatever the requirement, ``passed`` says whether it meets it.
    """
    if not np.isfinite(min_decay_rate):
        raise ValueError(f"min_decay_rate must be finite [1/s]; got {min_decay_rate!r}")
    return replace(checks, min_decay_rate=float(min_decay_rate))


#: the most wheels :func:`stability_checks` (``omni-analysis lmi``) takes: 10 wheels took 115 s
#: and 230 MB here (the 2^N modes' LMIs); the time grows about four-fold per two wheels more
MAX_LMI_WHEELS = 10


def check_lmi_wheels(robot: RobotParameters) -> None:
    """Refuse, before anything is solved, a robot with more wheels than ``MAX_LMI_WHEELS``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.

    Returns
    -------
    None
    """
    n = robot.n_wheels
    check_wheel_limit(
        robot,
        MAX_LMI_WHEELS,
        "the LMI checks take",
        f"they solve for all 2^N contact modes: 2^{n} = {2**n} here, beyond minutes of solving",
        "simulate() and sweeps still run it",
    )


def stability_checks(
    robot: RobotParameters,
    *,
    min_decay_rate: float = 0.0,
    solver: str = "CLARABEL",
    u_max: float = U_MAX,
    envelope_points: int = 5,
) -> StabilityChecks:
    """The ``omni-analysis lmi`` check: :func:`certify`, then :func:`apply_requirement`.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    min_decay_rate : float
        Smallest acceptable certified decay rate [1/s] (docs/model.md §10 convention).
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.
    u_max : float
        Motor voltage limit of the operating envelope [V].
    envelope_points : int
        Grid points per axis of the envelope map.

    Returns
    -------
    StabilityChecks
        The four certificates and the requirement (JSON: the reporting layer's
        ``stability_summary``, schema ``omni_analysis.lmi/3``).

    Examples
    --------
    >>> from omni_analysis.certify import stability_checks
    >>> checks = stability_checks(RobotParameters.paper(), envelope_points=2)
    >>> checks.all_verified, round(checks.decay_rate("nonrotating_velocity_modes"), 2)
    (True, 14.08)
    """
    if not np.isfinite(min_decay_rate):
        raise ValueError(f"min_decay_rate must be finite [1/s]; got {min_decay_rate!r}")
    check_lmi_wheels(robot)
    certs = certify(robot, solver=solver, u_max=u_max, envelope_points=envelope_points)
    return apply_requirement(certs, min_decay_rate)


def certify(
    robot: RobotParameters,
    *,
    solver: str = "CLARABEL",
    u_max: float = U_MAX,
    envelope_points: int = 5,
) -> StabilityChecks:
    """Run the four certificates (no requirement applied).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.
    u_max : float
        Motor voltage limit of the operating envelope [V].
    envelope_points : int
        Grid points per axis of the envelope map.

    Returns
    -------
    StabilityChecks
        With ``min_decay_rate = 0``. A pure function of these (immutable) arguments,
        memoised per process: a second call with the same robot returns the same object.
    """
    return _certify(robot, solver, float(u_max), envelope_points)


@functools.lru_cache(maxsize=8)
def _certify(
    robot: RobotParameters, solver: str, u_max: float, envelope_points: int
) -> StabilityChecks:
    if (
        isinstance(envelope_points, bool)
        or not isinstance(envelope_points, int)
        or envelope_points < 1
    ):
        raise ValueError(f"envelope_points must be a positive integer; got {envelope_points!r}")
    lqr = lqr_heading0_check(robot, solver=solver)
    v_max, w_max = default_envelope(robot, u_max)
    envelope = envelope_map(
        robot,
        speeds=np.linspace(0.0, v_max, envelope_points),
        omegas=np.linspace(0.0, w_max, envelope_points),
        u_max=u_max,
        solver=solver,
    )
    headings = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
    by_heading = tuple(
        (float(h), float(a))
        for h, a in zip(headings, heading_abscissa(robot, lqr.K, headings), strict=True)
    )
    box, invariant = box_for_certificates(robot, u_max)
    return StabilityChecks(
        robot=robot,
        solver=solver,
        u_max=u_max,
        nonrotating=nonrotating_check(robot, solver=solver),
        lqr=lqr,
        lqr_by_heading=by_heading,
        envelope=envelope,
        box=box,
        contraction=contraction_certificate(robot, box, which="modes"),
        box_invariant=invariant is not None,
    )
