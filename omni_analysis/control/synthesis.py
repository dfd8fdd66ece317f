"""Velocity-feedback synthesis by LMIs: one ``P`` for every mode at every vertex of a box.

The cascade tracking law (:func:`omni_analysis.control.tracking.cascade_tracking`) commands a body
velocity ``V_c`` and applies ``u = u_ff + K (V_c - V)``, with ``u_ff`` making a model (the
average one, or the plant's own radii) follow ``V_c``. The velocity error ``e = V_c - V``
then obeys (docs/model.md §12)

    e' = (A - B_s K) e + w,     A in conv{J_s(v_k)},     w = f_model(V_c, u_ff) - f_s(V_c, u_ff),

for the plant's mode ``s``, as long as ``V`` and ``V_c`` stay in the box. ``B_s`` is the mode's
input matrix and ``w`` the model mismatch (zero for the switching-aware feedforward away from
sliding). With ``Q = P^-1`` and ``Y = K Q`` every condition below is an LMI:

- decay rate: ``A Q + Q A^T - B Y - Y^T B^T + 2 lambda Q <= 0`` at every mode and vertex;
  ``lambda`` is maximised by bisection;
- input bound: ``[[u_bar^2, Y_j], [Y_j^T, Q]] >= 0`` keeps ``|K_j e| <= u_bar`` on the
  ellipsoid ``e^T P e <= 1``, and ``[[1, e0^T], [e0, Q]] >= 0`` puts the initial errors
  ``e0`` (vertices of a box) inside it. With ``w = 0`` the ellipsoid is invariant, so the
  feedback voltage stays within ``u_bar``;
- L2 gain (bounded-real lemma): ``[[A_cl Q + Q A_cl^T, I, Q], [I, -gamma I, 0],
  [Q, 0, -gamma I]] <= 0`` at every mode and vertex gives ``||e||_2 <= gamma ||w||_2``.

Every result is verified independently in the original variables: ``P = Q^-1`` and
``K = Y P`` are formed, and ``eigvalsh`` checks each closed-loop LMI at each vertex, the input
bound (``sqrt(K_j P^-1 K_j^T) <= u_bar``) and the initial errors (``e0^T P e0 <= 1``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._repr import short_repr
from ..lmi.certificate import VERIFY_TOL, verify_certificate
from ..lmi.conic import Affine, LMIProgram
from ..lmi.invariance import default_box, valid_from
from ..lmi.search import bisect_largest, check_limit, check_tolerance
from ..model.contact import contact_modes
from ..model.parameters import RobotParameters
from ..model.velocity_box import VelocityBox, jacobian

__all__ = [
    "CascadeCertificate",
    "VelocityFeedback",
    "cascade_certificate",
    "hinf_velocity_feedback",
    "synthesize_velocity_feedback",
]


@dataclass(frozen=True)
class VelocityFeedback:
    """A synthesised velocity feedback ``K`` and its certificate.

    Attributes
    ----------
    kind : str
        ``"decay"`` (largest certified decay rate) or ``"l2"`` (smallest L2 gain).
    K : ndarray, shape (N, 3)
        Feedback [V per (m/s, m/s, rad/s)]: ``u = u_ff + K (V_c - V)``.
    P : ndarray, shape (3, 3)
        The common Lyapunov matrix of every mode's closed loop at every vertex.
    decay_rate : float
        Certified decay rate ``lambda`` [1/s] of ``e^T P e`` (with ``w = 0``).
    gamma : float
        Certified L2 gain from ``w`` to ``e`` (``nan`` for ``kind="decay"``).
    box : VelocityBox
        The velocity box.
    u_bar : float
        Bound of each feedback voltage on the ellipsoid ``e^T P e <= 1`` [V].
    initial_error : tuple of float
        Half-widths of the initial error box inside that ellipsoid.
    verified : bool
        Every condition checked independently in the original variables: each closed-loop
        LMI negative by the relative margin ``VERIFY_TOL``, ``sqrt(K_j P^-1 K_j^T) <= u_bar``
        and ``e0^T P e0 <= 1`` at the initial-error corners with no tolerance (the solve
        aimed ``SOLVE_MARGIN`` inside them).
    max_eig : float
        Largest eigenvalue of the checked closed-loop LMIs (< 0).
    n_solves : int
        LMI solves.
    valid_from : str
        Along which runs it holds: it needs ``V`` and ``V_c`` in ``box``. For ``V`` that is
        :func:`omni_analysis.lmi.valid_from` of the box (when the applied voltages stay
        within its ``u_max``, as saturation keeps them); for ``V_c`` nothing here proves it.
    """

    __repr__ = short_repr

    kind: str
    K: np.ndarray
    P: np.ndarray
    decay_rate: float
    gamma: float
    box: VelocityBox
    u_bar: float
    initial_error: tuple[float, float, float]
    verified: bool
    max_eig: float
    n_solves: int
    valid_from: str = ""

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Gain, rate, gain bound and what was verified.
        """
        return {
            "kind": self.kind,
            "K": self.K.tolist(),
            "decay_rate": self.decay_rate,
            "gamma": self.gamma if math.isfinite(self.gamma) else None,
            "u_bar": self.u_bar,
            "initial_error": list(self.initial_error),
            "box": {"v_bar": self.box.v_bar, "w_bar": self.box.w_bar},
            "verified": self.verified,
            "valid_from": self.valid_from,
            "verification": {
                "lmi_relative_margin": VERIFY_TOL,
                "input_bound_tolerance": 0.0,
                "initial_error_tolerance": 0.0,
            },
        }


#: The solve aims this far (relative) inside the voltage bound and outside the initial-error
#: box, so that the checks afterwards test the limits themselves with no tolerance.
SOLVE_MARGIN = 1e-6


def _valid_from(robot: RobotParameters, box: VelocityBox) -> str:
    """The runs a feedback certificate on ``box`` holds along, in words."""
    _, where = valid_from(robot, box)
    return (
        f"runs whose velocity V and command V_c stay in the box. V does along {where}; "
        "nothing here proves that V_c does"
    )


def _vertex_pairs(robot: RobotParameters, box: VelocityBox) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(A, B)`` of every mode at every vertex: Jacobian and input matrix ``M2^-1 p2 J^T``."""
    out = []
    for mode in contact_modes(robot):
        J = np.column_stack([robot.directions, mode.radii])
        M = np.diag([robot.m, robot.m, robot.Iv]) + robot.p0 * J.T @ J
        B = np.linalg.solve(M, robot.p2 * J.T)
        out += [(jacobian(robot, mode.radii, v), B) for v in box.vertices()]
    return out


def _check(
    robot: RobotParameters,
    box: VelocityBox | None,
    u_bar: float,
    initial_error: Sequence[float],
) -> tuple[VelocityBox, float, np.ndarray]:
    box = default_box(robot) if box is None else box
    if not (isinstance(u_bar, (int, float)) and math.isfinite(u_bar) and u_bar > 0):
        raise ValueError(f"u_bar must be a finite positive voltage [V]; got {u_bar!r}")
    e0 = np.asarray(initial_error, dtype=float)
    if e0.shape != (3,) or not np.all(np.isfinite(e0)) or np.any(e0 < 0):
        raise ValueError(
            "initial_error must be 3 finite half-widths >= 0 (vx [m/s], vy [m/s], omega "
            f"[rad/s]); got {initial_error!r}"
        )
    return box, float(u_bar), e0


def _program(
    pairs: list[tuple[np.ndarray, np.ndarray]],
    u_bar: float,
    e0: np.ndarray,
    rate: float | None,
    l2: bool,
) -> tuple[LMIProgram, Affine, Affine, Affine | None]:
    """The synthesis LMIs, with the voltage bound and the initial errors ``SOLVE_MARGIN``
    inside their limits, so that the exact checks of :func:`_verify` pass on the solution."""
    u_bar, e0 = u_bar * (1.0 - SOLVE_MARGIN), e0 * (1.0 + SOLVE_MARGIN)
    N = pairs[0][1].shape[1]
    prog = LMIProgram()
    Q = prog.symmetric(3)
    Y = prog.matrix(N, 3)
    gamma = prog.scalar() if l2 else None
    eye = np.eye(3)
    scale = max(np.abs(A).max() for A, _ in pairs)  # keeps the LMIs of order one
    prog.psd(Q - 1e-9 * eye)
    for A, B in pairs:
        closed = (A / scale) @ Q + Q @ (A.T / scale) - (B / scale) @ Y - Y.T @ (B.T / scale)
        if rate is not None:
            closed = closed + Q * (2.0 * rate / scale)
        if gamma is None:
            prog.psd(-closed)
        else:
            g = gamma.times_identity(3) * (1.0 / scale)
            prog.psd(
                -Affine.block(
                    [
                        [closed, Affine.constant(eye / scale), Q * (1.0 / scale)],
                        [Affine.constant(eye / scale), -g, Affine.constant(np.zeros((3, 3)))],
                        [Q * (1.0 / scale), Affine.constant(np.zeros((3, 3))), -g],
                    ]
                )
            )
    for j in range(N):
        row = Affine(Y.coef[:, j : j + 1, :])  # (1, 3)
        prog.psd(Affine.block([[Affine.constant(np.array([[u_bar**2]])), row], [row.T, Q]]))
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        v = (np.array(signs) * e0)[:, None]
        prog.psd(
            Affine.block(
                [[Affine.constant(np.ones((1, 1))), Affine.constant(v.T)], [Affine.constant(v), Q]]
            )
        )
    if gamma is not None:
        prog.minimize(gamma)
    return prog, Q, Y, gamma


def _verify(
    pairs: list[tuple[np.ndarray, np.ndarray]],
    P: np.ndarray,
    K: np.ndarray,
    rate: float,
    gamma: float,
    u_bar: float,
    e0: np.ndarray,
) -> tuple[bool, float]:
    closed = [A - B @ K for A, B in pairs]
    ok, _, lmis = verify_certificate(closed, P, rate)
    worst = max(lmis)
    if math.isfinite(gamma):
        eye, zero = np.eye(3), np.zeros((3, 3))
        for Acl in closed:
            M = np.block(
                [
                    [Acl.T @ P + P @ Acl, P, eye],
                    [P, -gamma * eye, zero],
                    [eye, zero, -gamma * eye],
                ]
            )
            top = float(np.linalg.eigvalsh(0.5 * (M + M.T)).max())
            worst = max(worst, top)
            ok = ok and top < -1e-12 * np.abs(M).max()
    Pinv = np.linalg.inv(P)
    # the limits themselves, no tolerance: the solve aimed SOLVE_MARGIN inside them
    ok = ok and all(math.sqrt(float(k @ Pinv @ k)) <= u_bar for k in K)
    corners = [np.array(s) * e0 for s in itertools.product((-1.0, 1.0), repeat=3)]
    ok = ok and all(float(v @ P @ v) <= 1.0 for v in corners)
    return bool(ok), worst


def _solve(prog: LMIProgram, Q: Affine, Y: Affine) -> tuple[np.ndarray, np.ndarray] | None:
    sol = prog.solve()
    if sol.status != "optimal" or sol.x is None:
        return None
    Qv = Q.value(sol.x)
    Qv = 0.5 * (Qv + Qv.T)
    if np.linalg.eigvalsh(Qv)[0] <= 0:
        return None
    P = np.linalg.inv(Qv)
    return 0.5 * (P + P.T), Y.value(sol.x) @ P


def synthesize_velocity_feedback(
    robot: RobotParameters,
    box: VelocityBox | None = None,
    *,
    u_bar: float = 6.0,
    initial_error: Sequence[float] = (0.1, 0.1, 0.3),
    tol: float = 1e-3,
    max_rate: float = 1e4,
) -> VelocityFeedback:
    """The velocity feedback with the largest certified decay rate under the input bound.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox, optional
        Velocities the plant and the command stay in; default
        :func:`omni_analysis.lmi.default_box` (around the invariant velocity ellipsoid).
    u_bar : float
        Bound of each feedback voltage on the invariant ellipsoid [V].
    initial_error : sequence of 3 float
        Half-widths of the initial velocity errors the ellipsoid must contain [m/s, m/s,
        rad/s].
    tol : float
        Relative tolerance of the rate.
    max_rate : float
        Largest rate tried [1/s].

    Returns
    -------
    VelocityFeedback
        ``kind="decay"``; ``verified`` only after the independent checks.

    Examples
    --------
    >>> from omni_analysis.control import synthesize_velocity_feedback
    >>> fb = synthesize_velocity_feedback(RobotParameters.paper(), u_bar=6.0)
    >>> fb.verified, fb.K.shape, round(fb.decay_rate)
    (True, (3, 3), 41)
    """
    box, u_bar, e0 = _check(robot, box, u_bar, initial_error)
    tol = check_tolerance("tol", tol)
    max_rate = check_limit("max_rate", max_rate, 1.0, "1/s")
    pairs = _vertex_pairs(robot, box)
    n = 0
    best: tuple[float, np.ndarray, np.ndarray] | None = None

    def attempt(rate: float) -> bool:
        nonlocal n, best
        n += 1
        prog, Q, Y, _ = _program(pairs, u_bar, e0, rate, l2=False)
        found = _solve(prog, Q, Y)
        if found is None:
            return False
        P, K = found
        if not _verify(pairs, P, K, rate, math.nan, u_bar, e0)[0]:
            return False
        if best is None or rate > best[0]:
            best = (rate, P, K)
        return True

    lo, hi = 0.0, 1.0
    if attempt(0.0):
        while hi < max_rate and attempt(hi):
            lo, hi = hi, 2.0 * hi
        bisect_largest(attempt, lo, hi, tol)
    if best is None:
        zero = np.zeros((robot.n_wheels, 3))
        return VelocityFeedback(
            "decay", zero, np.eye(3), -math.inf, math.nan, box, u_bar, tuple(e0), False,
            math.nan, n, _valid_from(robot, box),
        )  # fmt: skip
    rate, P, K = best
    ok, worst = _verify(pairs, P, K, rate, math.nan, u_bar, e0)
    return VelocityFeedback(
        "decay", K, P, rate, math.nan, box, u_bar, tuple(e0), ok, worst, n,
        _valid_from(robot, box),
    )  # fmt: skip


def hinf_velocity_feedback(
    robot: RobotParameters,
    box: VelocityBox | None = None,
    *,
    u_bar: float = 6.0,
    initial_error: Sequence[float] = (0.1, 0.1, 0.3),
    decay_rate: float = 0.0,
) -> VelocityFeedback:
    """The velocity feedback with the smallest certified L2 gain from ``w`` to ``e``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox, optional
        Velocities the plant and the command stay in; default
        :func:`omni_analysis.lmi.default_box` (around the invariant velocity ellipsoid).
    u_bar : float
        Bound of each feedback voltage on the ellipsoid ``e^T P e <= 1`` [V].
    initial_error : sequence of 3 float
        Half-widths of the initial errors that ellipsoid must contain.
    decay_rate : float
        Decay rate [1/s] to certify as well (``>= 0``).

    Returns
    -------
    VelocityFeedback
        ``kind="l2"``; ``verified`` only after the independent checks.
    """
    box, u_bar, e0 = _check(robot, box, u_bar, initial_error)
    if not (math.isfinite(decay_rate) and decay_rate >= 0):
        raise ValueError(f"decay_rate must be finite and >= 0 [1/s]; got {decay_rate!r}")
    pairs = _vertex_pairs(robot, box)
    prog, Q, Y, gamma = _program(pairs, u_bar, e0, decay_rate or None, l2=True)
    sol = prog.solve()
    zero = np.zeros((robot.n_wheels, 3))
    if sol.status != "optimal" or sol.x is None or gamma is None:
        return VelocityFeedback(
            "l2", zero, np.eye(3), -math.inf, math.inf, box, u_bar, tuple(e0), False, math.nan,
            1, _valid_from(robot, box),
        )  # fmt: skip
    Qv = Q.value(sol.x)
    P = np.linalg.inv(0.5 * (Qv + Qv.T))
    P = 0.5 * (P + P.T)
    K = Y.value(sol.x) @ P
    g = float(gamma.value(sol.x)[0, 0]) * (1.0 + 1e-6)  # a hair above the optimum
    ok, worst = _verify(pairs, P, K, decay_rate, g, u_bar, e0)
    return VelocityFeedback(
        "l2", K, P, decay_rate, g, box, u_bar, tuple(e0), ok, worst, 1, _valid_from(robot, box)
    )


@dataclass(frozen=True)
class CascadeCertificate:
    """A Lyapunov function of the cascade's pose *and* velocity error, at any heading.

    With the pose error ``e_q`` (world frame) and the velocity error ``e``,
    ``e_q' = -k_p e_q + R(theta) e`` and ``e' = (A - B K) e`` (``w = 0``). The function is
    ``V = c |e_q|^2 + e^T P e``: because ``R(theta)^T R(theta) = I`` its LMI does not depend
    on the heading (docs/model.md §12), so one check covers every heading.

    Attributes
    ----------
    decay_rate : float
        Certified rate [1/s] of ``V`` (at most ``min(k_p, lambda)``).
    c : float
        Weight of the pose error.
    P : ndarray, shape (6, 6)
        ``diag(c I, P_velocity)`` on ``(e_x, e_y, e_theta, e_vx, e_vy, e_omega)``.
    kp : float
        Pose-error gain [1/s].
    verified : bool
        ``eigvalsh`` confirmed the 6 x 6 LMI at every mode and vertex, at 16 headings.
    """

    __repr__ = short_repr

    decay_rate: float
    c: float
    P: np.ndarray
    kp: float
    verified: bool


def cascade_certificate(
    robot: RobotParameters, feedback: VelocityFeedback, kp: float, *, fraction: float = 0.9
) -> CascadeCertificate:
    """Certify the pose-and-velocity error of the cascade law at ``fraction * min(k_p, lambda)``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    feedback : VelocityFeedback
        A verified velocity-feedback certificate (its ``K``, ``P``, box).
    kp : float
        The law's pose-error gain [1/s].
    fraction : float
        Share of ``min(k_p, lambda)`` to certify, in ``(0, 1)``.

    Returns
    -------
    CascadeCertificate
        ``verified`` only after the independent check.
    """
    if not feedback.verified:
        raise ValueError("cascade_certificate needs a verified velocity-feedback certificate")
    if not (isinstance(kp, (int, float)) and math.isfinite(kp) and kp > 0):
        raise ValueError(f"kp must be a finite positive gain [1/s]; got {kp!r}")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction must be in (0, 1); got {fraction!r}")
    rate = fraction * min(kp, feedback.decay_rate)
    closed = [A - B @ feedback.K for A, B in _vertex_pairs(robot, feedback.box)]
    P = feedback.P
    margin = -max(
        float(np.linalg.eigvalsh(Acl.T @ P + P @ Acl + 2.0 * rate * P).max()) for Acl in closed
    )
    # [[-2 (kp - rate) c I, c R], [c R^T, M]] <= 0  <=  M + c / (2 (kp - rate)) I < 0
    c = kp - rate if margin <= 0 else (kp - rate) * margin  # half of what the Schur step allows
    full = np.zeros((6, 6))
    full[:3, :3] = c * np.eye(3)
    full[3:, 3:] = P
    ok = margin > 0
    for theta in np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False):
        cth, sth = math.cos(theta), math.sin(theta)
        R = np.array([[cth, -sth, 0.0], [sth, cth, 0.0], [0.0, 0.0, 1.0]])
        mats = []
        for Acl in closed:
            A6 = np.zeros((6, 6))
            A6[:3, :3] = -kp * np.eye(3)
            A6[:3, 3:] = R
            A6[3:, 3:] = Acl
            mats.append(A6)
        ok = ok and verify_certificate(mats, full, rate)[0]
    return CascadeCertificate(rate, float(c), full, float(kp), bool(ok))
