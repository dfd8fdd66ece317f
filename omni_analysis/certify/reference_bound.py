"""A certified detailed-vs-average velocity bound along one reference's inverse-dynamics input.

The box bound of :mod:`.bound` takes the worst perturbation ``g`` over every velocity and
every input of a box; along a circle the input is known exactly, and so is the average
model's velocity (it follows the reference). The velocity error ``e = V_d - V_a`` then obeys

    e' = [f_L(V_d, u) - f_L(V_a, u)] + g(L, V_ref(t), u(t)),

where ``f_L`` is the detailed robot's velocity rate with the radii ``L(t)`` it has at that
moment (a mode, a Filippov combination of modes, or an equivalent radius of a sliding wheel)
and ``g`` is evaluated on the reference only. If every ``f_L`` contracts at rate ``lambda``
in a metric ``P`` on a box that holds both runs, ``||e(t)||_P <= (1 - exp(-lambda t))
sup ||g||_P / lambda`` (docs/model.md §14, Theorem 4). Along a circle ``V_ref`` and ``u``
are harmonics of one phase, so ``sup ||g||_P`` over the phase is a maximum over the vertices
of small boxes that hold each arc of the phase, exactly; over the radii it is a maximum on a
grid plus the proven error of multilinear interpolation. The box is proven never left by a
bootstrap: the reference plus the bounds lies inside it.

It holds for every initial wheel angle, every switching and sliding, from ``V(0) =
V_ref(0)``, under ``reset="continuous"`` and the average model's inverse-dynamics input.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..lmi.finsler import radius_gram, radius_vertices
from ..model.dynamics import velocity_derivatives
from ..model.parameters import RobotParameters
from ..model.references import CircleReference, inverse_dynamics_input
from ..model.velocity_box import VelocityBox, vertex_jacobians
from .components import ComponentBound, best_component, extreme_samples, pose_bounds
from .continuum import MAX_CONTINUUM_WHEELS, continuum_constraints
from .contraction import contraction_certificate

__all__ = ["ReferenceErrorBound", "reference_error_bound", "reference_samples"]

RADII = ("modes", "continuum")
#: the components bounded: the planar speed error (which bounds ``|e_vx|`` and ``|e_vy|``
#: too) and the rotation-rate error
COMPONENTS = ("speed", "omega")
#: phase samples times radius sets one bound may evaluate
MAX_EVALUATIONS = 30_000_000

PROVES = (
    "for every initial wheel angle, every switching and every sliding the radii cover "
    "(radii='continuum': Filippov and equivalent-radius; 'modes': Filippov only), under "
    "reset='continuous', with the average model's inverse-dynamics input of this reference "
    "and V(0) = V_ref(0): |e(t)| <= (1 - exp(-lambda t)) * bound for each component, at every "
    "t >= 0, and the detailed velocity never leaves the box"
)


@dataclass(frozen=True)
class ReferenceErrorBound(Plottable):
    """Certified detailed-vs-average velocity bound along one circle's input.

    Figure: ``.plot()`` draws ``"bounds"``.

    Attributes
    ----------
    reference : CircleReference
        The reference; the input is ``inverse_dynamics_input(robot, reference)``.
    box : VelocityBox
        A box both runs provably never leave (``u_max``: the input's largest voltage).
    radii : str
        ``"continuum"`` or ``"modes"``.
    components : dict of str to ComponentBound
        ``"speed"`` (``||(e_vx, e_vy)||`` [m/s], so also a bound of each) and ``"omega"``
        [rad/s]: each with its metric and rate; ``bound`` is ``sup |component|`` over all
        time.
    remainder : float
        The proven interpolation error of ``g`` between the radii grid's points
        (Euclidean, [m/s^2 and rad/s^2]); 0 for ``"modes"``.
    intervals : int
        Arcs the circle's phase is cut into.
    grid : int
        Radii per wheel (2 for ``"modes"``).
    iterations : int
        Boxes tried until the reference plus the bounds fitted.
    consistent : bool
        The reference plus the bounds lies inside ``box`` (the bootstrap that proves the box
        is never left).
    n_solves : int
        LMI solves.
    """

    __repr__ = short_repr

    reference: CircleReference
    box: VelocityBox
    radii: str
    components: dict[str, ComponentBound]
    remainder: float
    intervals: int
    grid: int
    iterations: int
    consistent: bool
    n_solves: int

    @property
    def verified(self) -> bool:
        """Every component's contraction verified with ``eigvalsh`` and the box consistent."""
        return self.consistent and all(c.verified for c in self.components.values())

    @property
    def speed(self) -> float:
        """The reference's (and the average run's) speed [m/s]."""
        return self.reference.radius * abs(self.reference.alpha)

    @property
    def proves(self) -> str:
        """What a verified bound proves, in words."""
        return PROVES if self.verified else "nothing (not verified)"

    def pose_at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heading [rad] and position [m] bounds at times ``t`` [s] (the velocity bounds
        integrated: :func:`omni_analysis.certify.bound.pose_bounds`).

        Parameters
        ----------
        t : ndarray
            Times [s].

        Returns
        -------
        tuple of ndarray
            ``(heading bound, position bound)``.
        """
        return pose_bounds(self.components, t, self.speed)

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers: bounds, rates, the box, what it proves.

        Returns
        -------
        dict
            Plain floats, ints, strings and booleans.
        """
        return {
            "reference": self.reference.name,
            "verified": self.verified,
            "proves": self.proves,
            "radii": self.radii,
            "bounds": {k: c.bound for k, c in self.components.items()},
            "decay_rates": {k: c.decay_rate for k, c in self.components.items()},
            "box": {"v_bar": self.box.v_bar, "w_bar": self.box.w_bar, "u_max": self.box.u_max},
            "remainder": self.remainder,
            "intervals": self.intervals,
            "grid": self.grid,
            "iterations": self.iterations,
            "n_solves": self.n_solves,
        }


def _arc_ranges(rows: np.ndarray, intervals: int) -> tuple[np.ndarray, np.ndarray]:
    """Exact ranges of ``c0 + c1 cos(chi) + c2 sin(chi)`` over each of ``intervals`` equal
    arcs of ``[0, 2 pi]``: the ends, and ``c0 +- hypot(c1, c2)`` where the arc holds the
    peak. Returns ``(lo, hi)``, each ``(intervals, len(rows))``."""
    edges = np.linspace(0.0, 2.0 * math.pi, intervals + 1)
    a, b = edges[:-1], edges[1:]
    lo, hi = [], []
    for c0, c1, c2 in rows:
        ends = np.array([c0 + c1 * np.cos(x) + c2 * np.sin(x) for x in (a, b)])
        peak, amp = math.atan2(c2, c1), math.hypot(c1, c2)
        holds_max = np.mod(peak - a, 2.0 * math.pi) <= b - a
        holds_min = np.mod(peak + math.pi - a, 2.0 * math.pi) <= b - a
        hi.append(np.where(holds_max, c0 + amp, ends.max(axis=0)))
        lo.append(np.where(holds_min, c0 - amp, ends.min(axis=0)))
    return np.array(lo).T, np.array(hi).T


def reference_samples(
    robot: RobotParameters, reference: CircleReference, intervals: int = 128
) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and inputs at the vertices of boxes that hold the reference's every phase.

    Along a circle ``V_ref = (s cos chi, s sin chi, beta)`` and the inverse-dynamics input
    ``u = u0 + uc cos chi + us sin chi`` share the phase ``chi``; each arc of ``intervals``
    has an exact box of ``(vx, vy, u_1 .. u_N)``, and any function convex along each of
    those coordinates (every norm of ``g``) peaks at one of the boxes' vertices.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : CircleReference
        The circle.
    intervals : int
        Arcs of the phase.

    Returns
    -------
    tuple of ndarray
        ``V`` (k, 3) [m/s, m/s, rad/s] and ``U`` (k, N) [V], ``k = intervals * 2^(N+2)``.
    """
    harmonic = inverse_dynamics_input(robot, reference).harmonic
    assert harmonic is not None  # a circle's input is harmonic
    s = reference.radius * reference.alpha
    rows = np.vstack([[0.0, s, 0.0], [0.0, 0.0, s], harmonic[0]])
    lo, hi = _arc_ranges(rows, intervals)
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=rows.shape[0])))
    pts = (lo[:, None, :] * (1.0 - corners) + hi[:, None, :] * corners).reshape(-1, len(rows))
    V = np.column_stack([pts[:, 0], pts[:, 1], np.full(len(pts), reference.beta)])
    return V, pts[:, 2:]


def _interpolation_remainder(
    robot: RobotParameters, V: np.ndarray, U: np.ndarray, f_max: np.ndarray, spacing: float
) -> float:
    """Proven ``sup ||f(L) - Q(L)||_2`` with ``Q`` the multilinear interpolant of ``f`` on
    the radii grid (docs/model.md §14, Lemma 5).

    ``||f - Q|| <= spacing^2 / 8 * sum_i sup ||d^2 f / dL_i^2||``, and from ``M2 f = r``:
    ``f_i = M2^-1 (r_i - M2_i f)``, ``f_ii = M2^-1 (r_ii - M2_ii f - 2 M2_i f_i)`` with
    ``||M2^-1|| <= 1 / min lambda_min(M2)`` over the radius polytope's vertices (concave),
    ``||M2_i|| <= p0 (D_out + sqrt(1 + D_out^2))``, ``||M2_ii|| = 2 p0``, ``||r_ii|| = 2 p1
    |omega|``, ``||r_i|| <= p1 ||D_i|| ||V|| + p2 |u_i|``; ``sup ||f||`` over the radii,
    ``F``, satisfies ``F <= max_grid ||f|| + c (a + b F)`` and is solved for.
    """
    lam_min = min(
        float(np.linalg.eigvalsh(radius_gram(robot, l_, s)[1])[0])
        for l_, s in radius_vertices(robot)
    )
    inv = 1.0 / lam_min
    dn = robot.D_out + math.sqrt(1.0 + robot.D_out**2)
    p0, p1, p2 = robot.p0, robot.p1, robot.p2
    norm_v, w = np.linalg.norm(V, axis=1), np.abs(V[:, 2])
    a = np.zeros(len(V))
    for i in range(robot.n_wheels):
        r_i = p1 * dn * norm_v + p2 * np.abs(U[:, i])
        a += inv * (2.0 * p1 * w + 2.0 * p0 * dn * inv * r_i)
    b = robot.n_wheels * inv * (2.0 * p0 + 2.0 * (p0 * dn) ** 2 * inv)
    c = spacing**2 / 8.0
    if c * b >= 0.5:
        raise ValueError(
            f"the radii grid is too coarse for the interpolation bound (c b = {c * b:.3g})"
        )
    F = (f_max + c * a) / (1.0 - c * b)
    return float((c * (a + b * F)).max())


def _perturbation_samples(
    robot: RobotParameters, V: np.ndarray, U: np.ndarray, radii: str, grid: int
) -> tuple[np.ndarray, float]:
    """``g`` at every radii grid point and every sample (hull vertices only), and the
    interpolation remainder (0 at the corners alone, ``"modes"``)."""
    N = robot.n_wheels
    axis = np.linspace(robot.D_in, robot.D_out, 2 if radii == "modes" else grid)
    f_avg = velocity_derivatives(robot, np.full((len(V), N), robot.L_average), V, U)
    kept, f_max = [], np.zeros(len(V))
    for L in itertools.product(axis, repeat=N):
        f = velocity_derivatives(robot, np.broadcast_to(np.array(L), (len(V), N)), V, U)
        kept.append(extreme_samples(f - f_avg))
        f_max = np.maximum(f_max, np.linalg.norm(f, axis=1))
    g = extreme_samples(np.vstack(kept))
    if radii == "modes":
        return g, 0.0
    return g, _interpolation_remainder(robot, V, U, f_max, float(axis[1] - axis[0]))


def _check(
    robot: RobotParameters, reference: object, radii: str, intervals: int, grid: int
) -> None:
    if not isinstance(reference, CircleReference):
        raise ValueError(
            "reference must be a CircleReference (its input and velocity are harmonics of one "
            f"phase, which the bound covers exactly); got {type(reference).__name__}"
        )
    if radii not in RADII:
        raise ValueError(f"radii must be one of {RADII}; got {radii!r}")
    for name, value, low in (("intervals", intervals, 8), ("grid", grid, 2)):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= 4096:
            raise ValueError(f"{name} must be an integer from {low} to 4096; got {value!r}")
    N = robot.n_wheels
    if radii == "continuum" and N > MAX_CONTINUUM_WHEELS:
        raise ValueError(
            f"radii='continuum' takes at most {MAX_CONTINUUM_WHEELS} wheels; this robot has {N}"
        )
    sets = 2**N if radii == "modes" else grid**N
    if intervals * 2 ** (N + 2) * sets > MAX_EVALUATIONS:
        raise ValueError(
            f"intervals = {intervals} and grid = {grid} for {N} wheels evaluate "
            f"{intervals * 2 ** (N + 2) * sets} samples, more than {MAX_EVALUATIONS}: give "
            "fewer intervals or a coarser grid"
        )


def default_grid(n_wheels: int) -> int:
    """Radii per wheel of the ``"continuum"`` grid: the largest ``<= 9`` with at most 729
    radius sets (9 for 3 wheels, 5 for 4, 3 for 5 and 6).

    Parameters
    ----------
    n_wheels : int
        ``N``.

    Returns
    -------
    int
        The grid.
    """
    g = 9
    while g > 2 and g**n_wheels > 729:
        g -= 1
    return g


def reference_error_bound(
    robot: RobotParameters,
    reference: CircleReference,
    *,
    radii: str = "continuum",
    intervals: int = 128,
    grid: int | None = None,
    max_iterations: int = 4,
) -> ReferenceErrorBound:
    """Certified bound of the detailed-vs-average velocity error along a circle's input.

    For the open-loop input ``inverse_dynamics_input(robot, reference)`` (the paper's
    Section IV) and both runs from ``V_ref(0)``: a bound of each error component that holds
    for every initial wheel angle and every switching and sliding (docs/model.md §14).
    For each component an LMI finds the metric in which the detailed robot contracts on the
    box (every radius: Finsler LMIs; ``"modes"``: the modes' vertex Jacobians) and which
    makes the bound smallest; a golden-section search picks the rate. The box starts a
    little beyond the reference and grows until the reference plus the bounds fits.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    reference : CircleReference
        The circle (e.g. :func:`omni_analysis.paper_case`).
    radii : {"continuum", "modes"}
        Every radius in ``[D_in, D_out]`` (the simulator's default, equivalent-radius
        sliding) or the modes' corners only (Filippov sliding).
    intervals : int
        Arcs of the circle's phase (8 to 4096).
    grid : int, optional
        Radii per wheel for ``"continuum"`` (default :func:`default_grid`).
    max_iterations : int
        Boxes tried before giving up (the result is then not verified).

    Returns
    -------
    ReferenceErrorBound
        The bounds; ``verified`` only when every metric passed ``eigvalsh`` and the box held
        the reference plus the bounds.

    Examples
    --------
    The modes' corners alone (Filippov sliding; the default ``"continuum"`` takes seconds):

    >>> from omni_analysis.certify import reference_error_bound
    >>> b = reference_error_bound(RobotParameters.paper(), paper_case(1), radii="modes")
    >>> b.verified, round(b.components["speed"].bound, 3)
    (True, 0.026)
    """
    grid = default_grid(robot.n_wheels) if grid is None else grid
    _check(robot, reference, radii, intervals, grid)
    V, U = reference_samples(robot, reference, intervals)
    g, rem = _perturbation_samples(robot, V, U, radii, grid)
    s, beta = reference.radius * abs(reference.alpha), abs(reference.beta)
    u_max = max(float(np.abs(U).max()), 1e-9)
    box = VelocityBox(1.1 * s + 0.01, 1.1 * beta + 0.1, u_max)
    solves = iteration = 0
    guess = None
    if radii == "continuum":  # the box and the rates from the modes' cheaper LMIs (a guess)
        guess, solves = _bounds_on(robot, box, g, rem, "modes")
        need = _needed(s, beta, guess)
        if math.isfinite(sum(need)) and max(need) < 1e3:
            box = VelocityBox(1.1 * need[0], 1.1 * need[1], u_max)
    while iteration < max_iterations:
        iteration += 1
        comps, used = _bounds_on(robot, box, g, rem, radii, guess)
        solves += used
        need_v, need_w = _needed(s, beta, comps)
        consistent = need_v <= box.v_bar and need_w <= box.w_bar
        if consistent or not math.isfinite(need_v + need_w) or max(need_v, need_w) > 1e3:
            break
        box = VelocityBox(1.05 * max(need_v, box.v_bar), 1.05 * max(need_w, box.w_bar), u_max)
    grid_used = 2 if radii == "modes" else grid
    return ReferenceErrorBound(
        reference, box, radii, comps, rem, intervals, grid_used, iteration, consistent, solves
    )


def _needed(speed: float, beta: float, comps: dict[str, ComponentBound]) -> tuple[float, float]:
    """The box the reference plus the bounds needs: ``(v_bar, w_bar)``."""
    return speed + comps["speed"].bound, beta + comps["omega"].bound


def _bounds_on(
    robot: RobotParameters,
    box: VelocityBox,
    g: np.ndarray,
    rem: float,
    radii: str,
    guess: dict[str, ComponentBound] | None = None,
) -> tuple[dict[str, ComponentBound], int]:
    """Each component's smallest certified bound with the contraction proven on ``box``;
    with a ``guess``, the rate is searched near the guess's (fewer solves)."""
    # the modes' rate bounds every radius set's (the corners are among them)
    lam_max = contraction_certificate(robot, box, which="modes").decay_rate
    if not lam_max > 0.0:
        inf = ComponentBound("", math.inf, 0.0, np.eye(3), math.inf, False)
        return dict.fromkeys(COMPONENTS, inf), 0
    mats = vertex_jacobians(robot, box, "modes")
    finsler = continuum_constraints(robot, box) if radii == "continuum" else None
    comps: dict[str, ComponentBound] = {}
    n = 0
    for name in COMPONENTS:
        near = guess is not None and guess[name].verified
        bracket = (
            (0.7 * guess[name].decay_rate, min(1.3 * guess[name].decay_rate, 0.98 * lam_max))
            if near
            else None
        )
        comps[name], used = best_component(
            name, mats, g, rem, lam_max, finsler, bracket, 4 if near else 7
        )
        n += used
    return comps, n
