"""A set of velocities the robot's velocity dynamics provably never leave (docs/model.md §13).

The velocity dynamics of eq. (9) with any contact radii ``L`` in ``[D_in, D_out]^N`` are
``(p1 J^T J + m omega S) V + M2 V' - p2 J^T u = 0``, and their data depend on the radii only
through ``l = L`` and ``sigma = sum L_k^2``, affinely. Every ``(l, sigma)`` the robot can have
lies in a polytope: ``l`` in the box, ``sigma`` between the tangent of ``sum l_k^2`` at the
middle radius and its chord. With ``xi = (V, V', 1)`` the dynamics read ``C xi = 0``, and
``E = {V : V^T P V <= 1}`` is invariant when, on its boundary, ``2 V^T P V' < 0``; with
``|omega| <= omega_bar`` on ``E`` that follows (Finsler's lemma) from the LMIs

    [[alpha P, P, 0], [P, 0, 0], [0, 0, -alpha]] + G C + C^T G^T < 0

at every vertex of the polytope, ``omega = +-omega_bar`` and every corner ``u`` of the input
box: the left-hand side is affine in each of them, so the vertices cover every radius set
(every mode, Filippov sliding, equivalent-radius sliding, any switching at all), every
rotation rate on ``E`` and every input. Nothing is sampled.

:func:`invariant_set` finds ``P`` and the multiplier ``G`` (the smallest ellipsoid it can, by
an SDP at each multiplier ``alpha`` on a golden-section search) and verifies the result
independently: ``eigvalsh`` of every vertex LMI in the original coordinates, ``P > 0`` and
``e3^T P^-1 e3 <= omega_bar^2``. :func:`default_box` is the box around the verified
ellipsoid: every certificate on that box holds along every trajectory that starts in ``E``.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

from .._repr import short_repr
from ..model.dynamics import moving_frame_matrices
from ..model.linearization import default_envelope
from ..model.parameters import U_MAX, RobotParameters
from ..model.velocity_box import VelocityBox, envelope_box, steady_translation
from .certificate import VERIFY_TOL
from .conic import Affine, LMIProgram
from .finsler import check_finsler, common_scale, radius_gram, radius_vertices
from .search import golden_section

__all__ = [
    "MAX_INVARIANT_WHEELS",
    "InvariantSet",
    "box_for_certificates",
    "default_box",
    "invariant_set",
    "valid_from",
]

RADII = ("modes", "continuum")

#: Most wheels :func:`invariant_set` takes: its proof checks ``2^(N+2) * 2^N`` vertex LMIs
#: (1,024 at four wheels, 4,096 at five), and the SDP's time grows with them.
MAX_INVARIANT_WHEELS = 4

#: The multiplier ``alpha``: its range [1/s], the points of the first scan, and the
#: golden-section steps after it.
ALPHA_RANGE = (2.0, 100.0)
ALPHA_SCAN = 12
ALPHA_STEPS = 8
#: The proof's SDP runs at the proxy's ``alpha`` and ``omega_bar`` times these factors, in
#: this order, until one passes the check; ``omega_bar`` starts this far above the proxy's
#: rotation extent.
PROOF_TRIES = ((1.0, 1.0), (1.0, 1.05), (0.85, 1.05), (1.2, 1.05), (1.0, 1.15))
PROOF_SLACK = 1.02
#: Margin of the SDP's LMIs (they are scaled to order one), so that the check afterwards
#: finds them negative by more than round-off.
SOLVE_MARGIN = 1e-7

_S = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
_E3 = np.array([0.0, 0.0, 1.0])

PROVES = (
    "invariance: a velocity that starts in the ellipsoid stays in it for all time, under "
    "every input with |u_i| <= u_max and {radii}, with the continuous reset"
)
_RADII_WORDS = {
    "modes": "every switching among the contact modes (Filippov sliding included)",
    "continuum": (
        "any contact radii in [D_in, D_out], however they switch (every mode, Filippov and "
        "equivalent-radius sliding)"
    ),
}


@dataclass(frozen=True)
class InvariantSet:
    """An ellipsoid ``{V : V^T P V <= 1}`` of moving-frame velocities and its proof.

    Attributes
    ----------
    P : ndarray, shape (3, 3)
        The ellipsoid's matrix [1/(m/s)^2, 1/(rad/s)^2]; the extents are
        ``sqrt(diag(P^-1))``.
    G : ndarray, shape (7, 3)
        Finsler multiplier of the proof.
    u_max : float
        Input bound [V] it holds for.
    radii : str
        ``"continuum"`` (any radii in ``[D_in, D_out]``) or ``"modes"`` (the modes and
        Filippov sliding).
    alpha : float
        S-procedure multiplier [1/s].
    omega_bar : float
        Rotation-rate bound the LMIs hold at [rad/s] (``>= sqrt(e3^T P^-1 e3)``).
    max_eig : float
        Largest eigenvalue of a vertex LMI (``< 0`` when verified).
    verified : bool
        ``P > 0``, ``e3^T P^-1 e3 <= omega_bar^2`` and every vertex LMI negative by the
        relative margin ``VERIFY_TOL``, checked with ``eigvalsh`` in the original coordinates.
    n_vertices : int
        Vertex LMIs checked.
    n_solves : int
        SDPs solved.
    proves : str
        What it proves, in words.
    """

    __repr__ = short_repr

    P: np.ndarray
    G: np.ndarray
    u_max: float
    radii: str
    alpha: float
    omega_bar: float
    max_eig: float
    verified: bool
    n_vertices: int
    n_solves: int
    proves: str

    @property
    def extents(self) -> tuple[float, float, float]:
        """Largest ``|v_x|, |v_y|`` [m/s] and ``|omega|`` [rad/s] on the ellipsoid."""
        e = np.sqrt(np.diag(np.linalg.inv(self.P)))
        return float(e[0]), float(e[1]), float(e[2])

    @property
    def box(self) -> VelocityBox:
        """The smallest :class:`VelocityBox` around the ellipsoid (same ``u_max``)."""
        vx, vy, w = self.extents
        return VelocityBox(max(vx, vy), w, self.u_max)

    def contains(self, V: np.ndarray) -> np.ndarray:
        """Whether velocities lie in the ellipsoid.

        Parameters
        ----------
        V : array_like, shape (..., 3)
            Moving-frame velocities ``(vx, vy, omega)`` [m/s, m/s, rad/s].

        Returns
        -------
        ndarray of bool
            One flag per velocity (``V^T P V <= 1``).
        """
        V = np.asarray(V, dtype=float)
        return np.einsum("...i,ij,...j->...", V, self.P, V) <= 1.0

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Extents, the proof's parameters and what it proves.
        """
        return {
            "extents": list(self.extents),
            "P": self.P.tolist(),
            "u_max": self.u_max,
            "radii": self.radii,
            "alpha": self.alpha,
            "omega_bar": self.omega_bar,
            "max_eig": self.max_eig,
            "verified": self.verified,
            "n_vertices": self.n_vertices,
            "verification_relative_margin": VERIFY_TOL,
            "proves": self.proves,
        }


def _constraint(
    robot: RobotParameters, l_: np.ndarray, sigma: float, theta: float, u: np.ndarray
) -> np.ndarray:
    """``C`` (3 x 7) with ``C (V, V', 1) = 0`` exactly the velocity dynamics of eq. (9):
    ``(p1 J^T J + m theta S) V + M2 V' - p2 J^T u = 0``, ``J^T J`` written with
    ``sigma = sum l_k^2`` (so that ``C`` is affine in ``(l, sigma)``), ``theta = omega``."""
    d = robot.directions
    JtJ, M = radius_gram(robot, l_, sigma)
    C2 = robot.p1 * JtJ + robot.m * theta * _S
    Bu = robot.p2 * np.concatenate([d.T @ u, [l_ @ u]])
    return np.concatenate([C2, M, -Bu[:, None]], axis=1)


def _theta(P: np.ndarray, alpha: float) -> np.ndarray:
    """``[[alpha P, P, 0], [P, 0, 0], [0, 0, -alpha]]``: ``xi^T Theta xi = 2 V^T P V' +
    alpha (V^T P V - 1)`` for ``xi = (V, V', 1)``."""
    T = np.zeros((7, 7))
    T[:3, :3] = alpha * P
    T[:3, 3:6] = P
    T[3:6, :3] = P
    T[6, 6] = -alpha
    return T


def _all_constraints(
    robot: RobotParameters, radii: str, omega_bar: float, u_max: float
) -> list[np.ndarray]:
    """``C`` at every vertex (radii data, ``theta = +-omega_bar``, input corners), scaled by
    :func:`common_scale`."""
    U = _input_vertices(robot.n_wheels, u_max)
    return common_scale(
        [
            _constraint(robot, l_, sigma, theta, u)
            for l_, sigma in radius_vertices(robot, radii)
            for theta in (-omega_bar, omega_bar)
            for u in U
        ]
    )


def _input_vertices(n_wheels: int, u_max: float) -> np.ndarray:
    return np.array(list(itertools.product((-u_max, u_max), repeat=n_wheels)))


def _verify(
    robot: RobotParameters,
    P: np.ndarray,
    G: np.ndarray,
    alpha: float,
    omega_bar: float,
    u_max: float,
    radii: str,
) -> tuple[bool, float]:
    """The independent check with ``eigvalsh``: ``(verified, max_eig)``."""
    P = 0.5 * (P + P.T)
    eP = np.linalg.eigvalsh(P)
    if eP[0] <= VERIFY_TOL * eP[-1]:
        return False, math.inf
    if not float(np.linalg.solve(P, _E3)[2]) <= omega_bar**2:  # |omega| <= omega_bar on E
        return False, math.inf
    return check_finsler(_theta(P, alpha), G, _all_constraints(robot, radii, omega_bar, u_max))


def _solve(
    robot: RobotParameters,
    radii: str,
    u_max: float,
    alpha: float,
    omega_bar: float,
    reference: tuple[float, float],
) -> tuple[float, np.ndarray, np.ndarray] | None:
    """The SDP at one ``alpha``: the largest ``t`` with ``P >= t W`` (``W`` weighs the
    extents by the envelope's speeds), ``[[P, e3], [e3^T, omega_bar^2]] >= 0`` and
    ``Theta(P) + G C + C^T G^T <= -margin I`` at every vertex: ``(-t, P, G)``."""
    prog = LMIProgram()
    P = prog.symmetric(3)
    G = prog.matrix(7, 3)
    t = prog.scalar()
    v_ref, w_ref = reference
    W = np.diag([1.0 / v_ref**2, 1.0 / v_ref**2, 1.0 / w_ref**2])
    prog.psd(P - Affine.constant(1e-9 * np.eye(3)))
    prog.psd(P - _times(t, W))
    e3 = Affine.constant(_E3[:, None])
    prog.psd(Affine.block([[P, e3], [e3.T, Affine.constant(np.array([[omega_bar**2]]))]]))
    zero33, zero31 = Affine.constant(np.zeros((3, 3))), Affine.constant(np.zeros((3, 1)))
    theta = Affine.block(
        [
            [P * alpha, P, zero31],
            [P, zero33, zero31],
            [zero31.T, zero31.T, Affine.constant(np.array([[-alpha]]))],
        ]
    )
    for C in _all_constraints(robot, radii, omega_bar, u_max):
        GC = G @ C
        prog.psd(-(theta + GC + GC.T) - Affine.constant(SOLVE_MARGIN * np.eye(7)))
    prog.minimize(-t)
    sol = prog.solve()
    if sol.x is None:  # "optimal_inaccurate" is a candidate too: the check decides
        return None
    Pv, Gv = P.value(sol.x), G.value(sol.x)
    return float(sol.objective), 0.5 * (Pv + Pv.T), Gv


def _times(scalar: Affine, M: np.ndarray) -> Affine:
    """The 1 x 1 expression ``scalar`` times the constant matrix ``M``."""
    return Affine(scalar.coef[:, :1, :1] * M[None])


def _corner_matrices(robot: RobotParameters, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """``A_L(omega) = -M2^-1 (p1 J^T J + m omega S)`` and ``B_L = M2^-1 p2 J^T`` at the corner
    radii (the modes): shapes (2^N, 3, 3) and (2^N, 3, N)."""
    A, B = [], []
    for radii in itertools.product((robot.D_in, robot.D_out), repeat=robot.n_wheels):
        mats = moving_frame_matrices(robot, radii, omega)
        Minv = np.linalg.inv(mats.M)
        A.append(-Minv @ mats.C)
        B.append(Minv @ mats.B)
    return np.array(A), np.array(B)


def _shape_size(
    robot: RobotParameters,
    u_max: float,
    alpha: float,
    omega_bar: float,
    reference: tuple[float, float],
) -> tuple[float, np.ndarray] | None:
    """The search's fast proxy: the smallest ellipsoid ``{V^T Q^-1 V <= 1}`` with
    ``[[A Q + Q A^T + alpha Q, B u], [., -alpha]] <= 0`` at the modes, ``+-omega_bar`` and the
    input corners (the same condition without the radii between the corners):
    ``(weighted size, Q)``."""
    prog = LMIProgram()
    Q = prog.symmetric(3)
    v_ref, w_ref = reference
    weights = np.diag([1.0 / v_ref**2, 1.0 / v_ref**2, 1.0 / w_ref**2])
    prog.psd(Q - Affine.constant(1e-9 * np.eye(3)))
    e3 = Affine.constant(_E3[:, None])
    prog.psd(Affine.block([[Affine.constant(np.array([[omega_bar**2]])), e3.T], [e3, Q]]))
    U = _input_vertices(robot.n_wheels, u_max)
    for omega in (-omega_bar, omega_bar):
        A, B = _corner_matrices(robot, omega)
        scale = float(np.abs(A).max()) * omega_bar**2
        for Ak, Bk in zip(A, B, strict=True):
            for u in U:
                b = Affine.constant((Bk @ u)[:, None] / scale)
                top = (Ak / scale) @ Q + Q @ (Ak.T / scale) + Q * (alpha / scale)
                corner = Affine.constant(np.array([[-alpha / scale]]))
                prog.psd(-Affine.block([[top, b], [b.T, corner]]))
    prog.minimize(Affine(np.einsum("ab,kab->k", weights, Q.coef)[:, None, None]))
    sol = prog.solve()
    if sol.status != "optimal" or sol.x is None:
        return None
    Qv = Q.value(sol.x)
    return float(sol.objective), 0.5 * (Qv + Qv.T)


def _search_alpha(
    robot: RobotParameters, u_max: float, omega_bar: float, reference: tuple[float, float]
) -> tuple[float, np.ndarray | None, int]:
    """The multiplier ``alpha`` of the smallest proxy ellipsoid: a scan of ``ALPHA_SCAN``
    points, log-spaced over ``ALPHA_RANGE`` (the feasible ones form an interval), then a
    golden-section search between the best point's neighbours: ``(alpha, Q, solves)``."""
    cache: dict[float, tuple[float, np.ndarray] | None] = {}

    def size(x: float) -> float:
        if x not in cache:
            cache[x] = _shape_size(robot, u_max, math.exp(x), omega_bar, reference)
        found = cache[x]
        return math.inf if found is None else found[0]

    scan = np.linspace(*(math.log(a) for a in ALPHA_RANGE), ALPHA_SCAN).tolist()
    values = [size(x) for x in scan]
    k = int(np.argmin(values))
    if not math.isfinite(values[k]):
        return math.nan, None, len(cache)
    golden_section(size, scan[max(k - 1, 0)], scan[min(k + 1, len(scan) - 1)], ALPHA_STEPS)
    best = min(cache, key=size)
    found = cache[best]
    return math.exp(best), None if found is None else found[1], len(cache)


def invariant_set(
    robot: RobotParameters,
    u_max: float = U_MAX,
    *,
    radii: str = "continuum",
) -> InvariantSet:
    """The smallest ellipsoid of velocities found that the velocity dynamics never leave.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u_max : float
        Input bound ``|u_i| <= u_max`` [V].
    radii : {"continuum", "modes"}
        The radius sets covered: any radii in ``[D_in, D_out]`` (``"continuum"``, default:
        every mode, Filippov and equivalent-radius sliding), or the modes and Filippov
        sliding only (``"modes"``: fewer vertices, a slightly smaller ellipsoid).

    Returns
    -------
    InvariantSet
        The ellipsoid; ``verified`` only after the independent check.

    Examples
    --------
    >>> from omni_analysis.lmi import invariant_set
    >>> inv = invariant_set(RobotParameters.paper())
    >>> inv.verified, bool(inv.contains([0.0, 1.825, 0.0]))  # the steady motion at (24, -24, 0) V
    (True, True)
    """
    if radii not in RADII:
        raise ValueError(f"radii must be one of {RADII}; got {radii!r}")
    if robot.n_wheels > MAX_INVARIANT_WHEELS:
        raise ValueError(
            f"invariant_set takes at most {MAX_INVARIANT_WHEELS} wheels (MAX_INVARIANT_WHEELS: "
            f"its proof checks 2^(N+2) * 2^N vertex LMIs); this robot has {robot.n_wheels}"
        )
    if isinstance(u_max, bool) or not (
        isinstance(u_max, (int, float)) and math.isfinite(u_max) and u_max > 0
    ):
        raise ValueError(f"u_max must be a finite positive voltage [V]; got {u_max!r}")
    return _invariant_set(robot, float(u_max), radii)


@functools.lru_cache(maxsize=16)
def _invariant_set(robot: RobotParameters, u_max: float, radii: str) -> InvariantSet:
    """:func:`invariant_set`, once per robot and bound in a process (the result is immutable).

    The fast proxy (the modes only, no multiplier ``G``) picks ``alpha`` and ``omega_bar``:
    a first search at 1.6 times the envelope's rotation rate, a second at the rotation
    extent it found. The proof's SDP then runs at those values (and a few around them when
    it is infeasible there), and the independent check decides."""
    v_env, w_env = default_envelope(robot, u_max)
    reference = (float(v_env), float(w_env))
    proves = PROVES.format(radii=_RADII_WORDS[radii])
    n_vertices = 2 * len(radius_vertices(robot, radii)) * 2**robot.n_wheels
    omega_bar, solves = 1.6 * float(w_env), 0
    alpha, Q = math.nan, None
    for _ in range(2):
        a, q, n = _search_alpha(robot, u_max, omega_bar, reference)
        solves += n
        if q is None:
            break
        alpha, Q = a, q
        omega_bar = PROOF_SLACK * math.sqrt(float(Q[2, 2]))
    if Q is not None:
        for da, dw in PROOF_TRIES:
            found = _solve(robot, radii, u_max, alpha * da, omega_bar * dw, reference)
            solves += 1
            if found is None:
                continue
            _, P, G = found
            ok, worst = _verify(robot, P, G, alpha * da, omega_bar * dw, u_max, radii)
            if ok:
                return InvariantSet(
                    P, G, u_max, radii, alpha * da, omega_bar * dw, worst, True, n_vertices,
                    solves, proves,
                )  # fmt: skip
    return InvariantSet(
        np.full((3, 3), np.nan), np.zeros((7, 3)), u_max, radii, alpha, omega_bar, math.inf,
        False, n_vertices, solves, proves,
    )  # fmt: skip


def default_box(robot: RobotParameters, u_max: float = U_MAX) -> VelocityBox:
    """The box around the verified invariant ellipsoid of :func:`invariant_set`.

    Every velocity that starts in that ellipsoid stays in it — so in this box — for all time,
    under every input with ``|u_i| <= u_max`` and any switching and sliding of the wheels
    (continuous reset; docs/model.md §13). The certificates on this box therefore hold along
    every such trajectory. The box is larger than the ellipsoid (its corners are not
    reachable from it).

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u_max : float
        Motor voltage limit [V].

    Returns
    -------
    VelocityBox
        ``v_bar`` = the ellipsoid's largest ``|v_x|`` or ``|v_y|``, ``w_bar`` = its largest
        ``|omega|``, and ``u_max``.

    Raises
    ------
    ValueError
        When no invariant ellipsoid could be verified for this robot and bound, or the robot
        has more than :data:`MAX_INVARIANT_WHEELS` wheels.

    Examples
    --------
    >>> from omni_analysis.lmi import default_box
    >>> box = default_box(RobotParameters.paper())
    >>> bool(box.v_bar > 1.825), box.u_max  # it holds the steady motion at (24, -24, 0) V
    (True, 24.0)
    """
    inv = invariant_set(robot, u_max)
    if not inv.verified:
        raise ValueError(
            f"no invariant velocity ellipsoid was verified for this robot at u_max = {u_max:g} "
            "V; give the box explicitly (VelocityBox) and say what keeps the velocities in it"
        )
    return inv.box


def box_for_certificates(
    robot: RobotParameters, u_max: float = U_MAX
) -> tuple[VelocityBox, InvariantSet | None]:
    """The box the analyses certify on, and the invariant set that keeps trajectories in it.

    :func:`default_box` and its :class:`InvariantSet` where one is verified (at most
    :data:`MAX_INVARIANT_WHEELS` wheels); otherwise the average model's steady-motion
    envelope (:func:`~omni_analysis.model.envelope_box`) and None: certificates on that box
    hold while the velocities stay in it, which nothing then proves.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u_max : float
        Motor voltage limit [V].

    Returns
    -------
    tuple of (VelocityBox, InvariantSet or None)
        The box and its invariant set.
    """
    if robot.n_wheels <= MAX_INVARIANT_WHEELS:
        inv = invariant_set(robot, u_max)
        if inv.verified:
            return inv.box, inv
    return envelope_box(robot, u_max), None


def valid_from(robot: RobotParameters, box: VelocityBox) -> tuple[bool, str]:
    """Which trajectories a certificate on ``box`` holds along, in words.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    box : VelocityBox
        The certificate's box.

    Returns
    -------
    tuple of (bool, str)
        Whether the box holds a verified invariant ellipsoid (for inputs within that
        ellipsoid's ``u_max``), and the statement: the trajectories that start in the
        ellipsoid, or only those that stay in the box (nothing proving that they do).
    """
    # any invariant set holds every steady translation: a box narrower than those cannot
    # hold one (a cheap test before the SDP)
    holds_steady = max(steady_translation(robot, box.u_max)) <= box.v_bar
    if holds_steady and robot.n_wheels <= MAX_INVARIANT_WHEELS:
        inv = invariant_set(robot, box.u_max)
        inner = inv.box if inv.verified else None
        if inner is not None and box.v_bar >= inner.v_bar and box.w_bar >= inner.w_bar:
            return True, (
                "every trajectory whose velocity starts in the invariant ellipsoid of "
                f"lmi.invariant_set at u_max = {inv.u_max:g} V (docs/model.md §13): under "
                "inputs within that bound it never leaves the ellipsoid, so never this box"
            )
    return False, (
        "trajectories while their velocities stay in this box; nothing here proves that "
        "they do (lmi.invariant_set gives a set they never leave)"
    )
