"""Certificates of linear models of the robot (LMIs, verified with ``eigvalsh``).

Each is a certificate of *linear models*, none of the nonlinear switched robot:

- :func:`nonrotating_check`: the ``2^N`` LTI velocity models with ``omega = 0``
  (docs/model.md §7) share a quadratic Lyapunov function (arbitrary switching among those
  linear models, while the robot does not rotate);
- :func:`lqr_heading0_check`: an LQR gain designed on the non-rotating average model, in
  closed loop with each mode's model linearised at rest **about heading 0**
  (:func:`heading_abscissa` reports other headings: the same gain is unstable at some);
- :func:`envelope_map`: at each point of a speed × rotation-rate grid, the modes' velocity
  linearisations about their own trims (no common equilibrium) in a few travel directions
  share a quadratic function — one ``P`` per grid point, nothing between points, sliding
  excluded.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from .._repr import short_repr
from ..lmi.certificate import LyapunovCertificate
from ..lmi.common import DecayRateResult, common_lyapunov, max_common_decay_rate
from ..model.contact import contact_modes
from ..model.linearization import default_envelope, nonrotating_lti, trim_input, velocity_jacobians
from ..model.parameters import U_MAX, RobotParameters

__all__ = [
    "EnvelopeMap",
    "LQRHeading0Check",
    "envelope_map",
    "heading_abscissa",
    "lqr_heading0_check",
    "nonrotating_check",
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
            adm[i, j] = all(np.abs(trim_input(robot, "average", V0)).max() <= u_max for V0 in V0s)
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
