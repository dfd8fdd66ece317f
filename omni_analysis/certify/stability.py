"""Stability certificates of linear models of the robot (LMIs, verified with ``eigvalsh``).

Three checks, each certified by :mod:`omni_analysis.lmi`. Every one is a certificate of
*linear models* — none is a certificate of the nonlinear switched robot:

- ``nonrotating_velocity_modes``: the ``2^N`` LTI velocity models with ``omega = 0``
  (docs/model.md §7) share a quadratic Lyapunov function (arbitrary switching among those
  linear models, while the robot does not rotate);
- ``lqr_heading0_linearisation``: an LQR gain designed on the non-rotating average model, in
  closed loop with each mode's model linearised at rest **about heading 0** (other headings are
  reported, not certified: the same gain is unstable at some of them);
- ``rotating_linearisation_grid``: at each point of a speed × rotation-rate grid, the modes'
  velocity linearisations about their own trims (no common equilibrium) in a few travel
  directions share a quadratic function — one ``P`` per grid point, nothing between points,
  sliding excluded.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import control
import numpy as np

from .._repr import short_repr
from ..lmi.certificate import LyapunovCertificate
from ..lmi.common import DecayRateResult, common_lyapunov, max_common_decay_rate
from ..model.contact import contact_modes
from ..model.linearization import default_envelope, nonrotating_lti, trim_input, velocity_jacobians
from ..model.parameters import U_MAX, RobotParameters
from ..model.velocity_box import VelocityBox, default_box
from .contraction import ContractionCertificate, contraction_certificate

__all__ = [
    "CHECKS",
    "SCOPES",
    "EnvelopeMap",
    "LQRHeading0Check",
    "StabilityChecks",
    "apply_requirement",
    "certify",
    "default_envelope",
    "envelope_map",
    "heading_abscissa",
    "lqr_heading0_check",
    "nonrotating_check",
    "stability_checks",
]


def nonrotating_check(
    robot: RobotParameters, *, tol: float = 1e-6, solver: str = "CLARABEL"
) -> DecayRateResult:
    """Largest common decay rate of the non-rotating velocity dynamics of every mode.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    tol : float
        Relative tolerance of the rate.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.

    Returns
    -------
    DecayRateResult
        The largest verified common decay rate of the ``2^N`` LTI velocity models (a
        certificate of those linear models while ``omega = 0``, not of the rotating robot).

    Examples
    --------
    >>> from omni_analysis.certify import nonrotating_check
    >>> rate = nonrotating_check(RobotParameters.paper())
    >>> rate.verified, round(float(rate.decay_rate), 2)
    (True, 14.08)
    """
    mats = [nonrotating_lti(robot, m).A for m in contact_modes(robot)]
    return max_common_decay_rate(mats, tol=tol, solver=solver)


@dataclass(frozen=True)
class EnvelopeMap:
    """Common decay rate of the rotating linearisations over an operating envelope.

    Attributes
    ----------
    speeds : ndarray
        Translational speeds [m/s] (columns of ``decay_rate``).
    omegas : ndarray
        Rotation rates [rad/s] (rows).
    directions : ndarray
        Travel directions in the moving frame [rad] included at every point.
    decay_rate : ndarray, shape (len(omegas), len(speeds))
        Verified common decay rate [1/s] over all modes and directions; ``-inf`` where no
        common quadratic Lyapunov function was certified.
    admissible : ndarray of bool
        The average model's trim voltages are within ``u_max`` at that point.
    u_max : float
        Voltage limit of the envelope [V].
    n_solves : int
        LMI solves used.
    """

    __repr__ = short_repr

    speeds: np.ndarray
    omegas: np.ndarray
    directions: np.ndarray
    decay_rate: np.ndarray
    admissible: np.ndarray
    u_max: float
    n_solves: int

    @property
    def all_certified(self) -> bool:
        """A common quadratic Lyapunov function was verified at every admissible point."""
        return bool(np.all(self.decay_rate[self.admissible] > 0.0))

    @property
    def min_decay_rate(self) -> float:
        """Smallest certified rate over the admissible points [1/s]."""
        vals = self.decay_rate[self.admissible]
        return float(vals.min()) if vals.size else float("nan")

    def boundary(self) -> list[tuple[float, float]]:
        """For each speed, the largest rotation rate up to which every point is certified.

        Returns
        -------
        list of (float, float)
            ``(speed [m/s], rotation rate [rad/s])`` per speed; the rate is ``nan`` where not even
            ``omega = omegas[0]`` is certified.
        """
        out = []
        for j, v in enumerate(self.speeds):
            ok = self.decay_rate[:, j] > 0.0
            k = int(np.argmin(ok)) if not ok.all() else ok.size
            out.append((float(v), float(self.omegas[k - 1]) if k > 0 else float("nan")))
        return out


def envelope_map(
    robot: RobotParameters,
    *,
    speeds: Sequence[float] | np.ndarray | None = None,
    omegas: Sequence[float] | np.ndarray | None = None,
    n_directions: int = 4,
    u_max: float = U_MAX,
    tol: float = 1e-3,
    solver: str = "CLARABEL",
) -> EnvelopeMap:
    """Map the common decay rate of all modes' linearisations over a grid of speeds and rates.

    At each ``(speed, omega)`` the linearisations of every mode about ``V0 = (speed cos d,
    speed sin d, omega)`` for ``n_directions`` travel directions ``d`` form one set, and its
    largest common decay rate is found (and verified).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    speeds, omegas : sequence of float, optional
        Grid [m/s] and [rad/s]; default 5 points each up to what ``u_max`` allows
        (:func:`default_envelope`).
    n_directions : int
        Travel directions per point.
    u_max : float
        Motor voltage limit [V] (default :data:`~omni_analysis.model.parameters.U_MAX`).
    tol : float
        Relative tolerance of each rate.
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.

    Returns
    -------
    EnvelopeMap
        The verified rate at each grid point: a certificate of the linearisations at that
        point (one ``P`` per point), nothing between points and nothing for sliding wheels.
    """
    if not (np.isfinite(u_max) and u_max > 0):
        raise ValueError(f"u_max must be finite and positive [V]; got {u_max!r}")
    if isinstance(n_directions, bool) or not isinstance(n_directions, int) or n_directions < 1:
        raise ValueError(f"n_directions must be a positive integer; got {n_directions!r}")
    v_max, w_max = default_envelope(robot, u_max)
    sp = np.linspace(0.0, v_max, 5) if speeds is None else np.asarray(speeds, dtype=float)
    om = np.linspace(0.0, w_max, 5) if omegas is None else np.asarray(omegas, dtype=float)
    for name, arr in (("speeds", sp), ("omegas", om)):
        if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be a non-empty 1-D array of finite values")
    dirs = np.linspace(0.0, 2.0 * np.pi, n_directions, endpoint=False)
    modes = contact_modes(robot)
    rate = np.full((om.size, sp.size), -np.inf)
    adm = np.zeros((om.size, sp.size), dtype=bool)
    certs: dict[tuple[int, int], np.ndarray] = {}
    n = 0
    for i, w in enumerate(om):
        for j, v in enumerate(sp):
            V0s = [(v * np.cos(d), v * np.sin(d), w) for d in (dirs if v > 0 else dirs[:1])]
            mats = [velocity_jacobians(robot, m, V0)[0] for m in modes for V0 in V0s]
            adm[i, j] = all(
                np.abs(trim_input(robot, "average", V0)).max() <= u_max * (1.0 + 1e-9) for V0 in V0s
            )
            # the neighbour's certificate (left, else below) starts the search
            near = certs.get((i, j - 1), certs.get((i - 1, j)))
            res = max_common_decay_rate(mats, tol=tol, solver=solver, warm_start=near)
            n += res.n_solves
            if res.verified:
                rate[i, j] = res.decay_rate
                assert res.certificate is not None and res.certificate.P is not None
                certs[i, j] = res.certificate.P
    return EnvelopeMap(sp, om, dirs, rate, adm, float(u_max), n)


@dataclass(frozen=True)
class LQRHeading0Check:
    """An LQR gain of the average model, certified with every mode linearised at heading 0.

    A certificate of ``2^N`` linear closed loops at rest about heading 0 only: the same
    gain can be unstable about other headings (:func:`heading_abscissa`).

    Attributes
    ----------
    K : ndarray, shape (N, 6)
        State feedback on ``(x, y, theta, vx, vy, omega)`` deviations, ``u = -K dx``.
    certificate : LyapunovCertificate
        Common quadratic Lyapunov function of the closed loops ``A_i - B_i K`` of all modes.
    decay : DecayRateResult
        Their largest common decay rate.
    closed_loop_abscissa : tuple of float
        Spectral abscissa of each mode's closed loop [1/s].
    """

    __repr__ = short_repr

    K: np.ndarray
    certificate: LyapunovCertificate
    decay: DecayRateResult
    closed_loop_abscissa: tuple[float, ...]


def lqr_heading0_check(
    robot: RobotParameters,
    *,
    Q: np.ndarray | None = None,
    R: np.ndarray | None = None,
    solver: str = "CLARABEL",
) -> LQRHeading0Check:
    """Design LQR on the non-rotating average model; certify it with every mode at heading 0.

    The design model is the full non-rotating form of eq. (11) about heading 0 (states
    ``x, y, theta, vx, vy, omega``). Default weights (Bryson's rule): 1 cm, 1 cm, 0.02 rad,
    0.05 m/s, 0.05 m/s, 0.2 rad/s and 12 V. The certificate covers the linear closed loops
    ``A_i - B_i K`` about heading 0 and nothing else; the gain is world-frame feedback, so at
    other headings the loop differs (:func:`heading_abscissa` reports it).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    Q, R : ndarray, optional
        LQR weights, (6, 6) and (N, N).
    solver : {"CLARABEL", "SCS"}
        cvxpy solver.

    Returns
    -------
    LQRHeading0Check
        The gain, its common certificate and decay rate, and each mode's spectral abscissa.
    """
    N = robot.n_wheels
    if Q is None:
        Q = np.diag(1.0 / np.array([0.01, 0.01, 0.02, 0.05, 0.05, 0.2]) ** 2)
    if R is None:
        R = np.eye(N) / 12.0**2
    Q, R = np.asarray(Q, dtype=float), np.asarray(R, dtype=float)
    if Q.shape != (6, 6):
        raise ValueError(f"Q has the wrong shape; expected (6, 6) instead of {Q.shape}")
    if R.shape != (N, N):
        raise ValueError(f"R has the wrong shape; expected ({N}, {N}) instead of {R.shape}")
    design = nonrotating_lti(robot, "average", form="full")
    K, _, _ = control.lqr(design, Q, R)
    K = np.asarray(K)
    closed = []
    for m in contact_modes(robot):
        sys = nonrotating_lti(robot, m, form="full")
        closed.append(np.asarray(sys.A) - np.asarray(sys.B) @ K)
    decay = max_common_decay_rate(closed, tol=1e-4, solver=solver)
    # a verified certificate at a positive rate is a common Lyapunov function already
    cert = decay.certificate if decay.verified else common_lyapunov(closed, solver=solver)
    assert cert is not None
    absc = tuple(float(np.linalg.eigvals(A).real.max()) for A in closed)
    return LQRHeading0Check(K, cert, decay, absc)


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
    "the velocity box of what u_max allows (|vx|, |vy| <= v_bar, |omega| <= w_bar), verified "
    "at every vertex (the Jacobians are affine in the velocity, docs/model.md §12): two "
    "solutions under the same input and the same state-independent switching signal that stay "
    "in the box approach each other at this rate, at any heading. It is not a certificate of "
    "the state-dependent switching or of sliding."
)
CHECKS = tuple(SCOPES)


def heading_abscissa(
    robot: RobotParameters, K: np.ndarray, headings: Sequence[float] | np.ndarray
) -> list[float]:
    """Largest closed-loop spectral abscissa over the modes, per heading, of ``u = -K dx``.

    The pose-and-velocity model linearised at rest about heading ``h`` is
    :func:`nonrotating_lti` with ``form="full", heading=h``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    K : ndarray, shape (N, 6)
        State feedback on ``(x, y, theta, vx, vy, omega)`` deviations.
    headings : sequence of float
        Headings [rad].

    Returns
    -------
    list of float
        ``max_i max Re eig(A_i(h) - B_i K)`` [1/s] for each heading (> 0: unstable there).
    """
    out = []
    for h in headings:
        worst = -np.inf
        for m in contact_modes(robot):
            sys = nonrotating_lti(robot, m, form="full", heading=float(h))
            closed = np.asarray(sys.A) - np.asarray(sys.B) @ K
            worst = max(worst, float(np.linalg.eigvals(closed).real.max()))
        out.append(worst)
    return out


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
        return {
            "nonrotating_velocity_modes": bool(self.nonrotating.verified),
            "lqr_heading0_linearisation": bool(
                self.lqr.certificate.verified and self.lqr.decay.verified
            ),
            "rotating_linearisation_grid": bool(self.envelope.all_certified),
            "velocity_box_contraction": bool(self.contraction.verified),
        }[_check_name(check)]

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
        rate = {
            "nonrotating_velocity_modes": self.nonrotating.decay_rate,
            "lqr_heading0_linearisation": self.lqr.decay.decay_rate,
            "rotating_linearisation_grid": self.envelope.min_decay_rate,
            "velocity_box_contraction": self.contraction.decay_rate,
        }[_check_name(check)]
        return float(rate) if self.verified(check) else None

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
    box = default_box(robot, u_max)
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
    )
