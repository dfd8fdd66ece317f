"""``certificates.md``: certificates of the nonlinear velocity dynamics on a velocity box."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..certify.contraction import ContractionCertificate
from ..certify.reference_bound import ReferenceErrorBound
from ..studies.certificates import CertificateStudy
from ..studies.design import WheelAngleStudy
from ..studies.error_bound import ErrorBoundStudy
from .tables import markdown_table

__all__ = ["certificates_report"]

_UNITS = {"vx": "m/s", "vy": "m/s", "omega": "rad/s", "speed": "m/s"}
_LABELS = {"vx": "v_x", "vy": "v_y", "omega": "ω", "speed": "planar speed"}


def _cert_row(label: str, c: ContractionCertificate, factor: str = "") -> list[object]:
    return [
        label,
        f"{factor}{c.box.v_bar:.3g} m/s, {c.box.w_bar:.3g} rad/s",
        "**yes**" if c.verified else "**NO**",
        f"{c.decay_rate:.4g}" if c.verified else "none verified",
        f"{c.condition_number:.3g}" if c.verified else "–",
        c.n_vertices,
    ]


def _bound_table(chk: ErrorBoundStudy) -> list[str]:
    applies = chk.box_bound_applies

    def box(value: float) -> str:
        return f"{value:.3g}" if applies else "not covered (jumps)"

    def ratio(bound: float, measured: float, digits: str) -> str:
        return f"{bound / measured:{digits}}" if applies and measured > 0 else "–"

    rows = []
    for k in ("vx", "vy", "omega", "speed"):
        c = chk.bound.components[k].bound
        rows.append(
            [
                f"{_LABELS[k]} [{_UNITS[k]}]",
                box(c),
                f"{chk.run_estimate[k]:.3g}",
                f"{chk.measured[k]:.3g}",
                ratio(c, chk.measured[k], ".1f"),
            ]
        )
    for label, unit, bound, post, measured in (
        ("heading", "rad", chk.heading_bound, "heading", chk.measured_heading),
        ("position", "m", chk.position_bound, "position", chk.measured_position),
    ):
        rows.append(
            [
                f"{label} at {chk.horizon:.0f} s [{unit}]",
                box(bound),
                f"{chk.run_estimate[post]:.3g}",
                f"{measured:.3g}",
                ratio(bound, measured, ".0f"),
            ]
        )
    header = [
        "error",
        "certified on the box",
        "estimated from the run's g(t)",
        "measured",
        "box bound / measured",
    ]
    return markdown_table(header, rows)


def _invariance_section(rc: CertificateStudy) -> list[str]:
    """The invariant velocity ellipsoid: what it is, its size against what the robot
    reaches, what it proves."""
    inv = rc.invariant
    if inv is None or rc.envelope is None or rc.steady_translation is None:
        return []
    vx, vy, w = inv.extents
    steady = rc.steady_translation
    vx_s, vy_s = (f"{v:.3g}" for v in steady)
    beyond = max(steady) > rc.envelope.v_bar * (1.0 + 1e-6)
    return [
        "## An invariant set of velocities",
        "",
        f"An ellipsoid `Vᵀ P V ≤ 1` that the velocity dynamics never leave under |u_i| ≤ "
        f"{inv.u_max:g} V, proven by LMIs at the vertices of a polytope that holds every "
        "radius set the robot can have (docs/model.md §13, Theorem 3): "
        f"**{'verified' if inv.verified else 'NOT verified'}** with `eigvalsh` at all "
        f"{inv.n_vertices} vertex LMIs. It proves {inv.proves}.",
        "",
        *markdown_table(
            ["", "v_x [m/s]", "v_y [m/s]", "ω [rad/s]"],
            [
                ["largest on the ellipsoid", f"{vx:.3g}", f"{vy:.3g}", f"{w:.3g}"],
                ["largest steady translation of the detailed robot", vx_s, vy_s, "0"],
                [
                    "the average model's steady-motion envelope (not invariant)",
                    f"{rc.envelope.v_bar:.3g}",
                    f"{rc.envelope.v_bar:.3g}",
                    f"{rc.envelope.w_bar:.3g}",
                ],
            ],
            "lrrr",
        ),
        "",
        "Every steady motion lies inside any invariant set. In a steady translation every "
        "traction force vanishes, so the steady translations fill the polygon "
        "`|d_i · v| ≤ p2 u_max / p1`"
        + (
            ", which reaches beyond the envelope: the envelope box is not invariant, the "
            "ellipsoid holds them."
            if beyond
            else "."
        ),
        "",
    ]


def _bound_section(
    rc: CertificateStudy, names: Mapping[str, str], figures: Mapping[str, str]
) -> list[str]:
    """The detailed-vs-average bound: method, one table per case, what the numbers say."""
    lines = [
        "",
        "## Detailed against average: a certified bound",
        "",
        "With the average model contracting on a box at rate λ in a metric P, the velocity "
        "error `e` between the detailed and the average model obeys "
        "`‖e(t)‖_P ≤ ∫ exp(-λ(t-s)) ‖g(s)‖_P ds ≤ sup‖g‖_P / λ`. Here `g` is the perturbation "
        "of perturbation.md, and the bound needs the same input and initial velocity. "
        "`sup ‖g‖` over the box, the inputs and every radius in [D_in, D_out] is proven: "
        "a vertex maximum, plus a Taylor remainder for the radii of sliding wheels "
        "(docs/model.md §12). An LMI chooses a metric per component to make that "
        "component's bound smallest.",
        "",
        "*Certified on the box* uses the worst `g` over the box and holds for any input "
        "within it, under the continuous reset. *Estimated from the run's g(t)* puts the "
        "run's own `g` into the same integral, at every integrator step of the run (each "
        "interval taking its larger end), and adds each velocity jump of the impact reset: "
        "an estimate, not a bound, since `g` is known at the steps only. A measured error "
        "counts as within a bound when it is below the bound plus the two runs' stated "
        "simulation error (docs/model.md §11).",
        "",
    ]
    for key, chk in rc.checks.items():
        b = chk.box
        lines += [
            f"### {names.get(key, key)}",
            "",
            f"Box fitted around both runs (5 % margin, not proven invariant: the bound holds "
            f"for {chk.valid_from}): v_bar = {b.v_bar:.3g} m/s, "
            f"ω_bar = {b.w_bar:.3g} rad/s, u_max = {b.u_max:.3g} V; radii: "
            + (
                "every value in [D_in, D_out] (the run slides with the equivalent radius)"
                if chk.radii == "continuum"
                else "the modes and Filippov sliding"
            )
            + f"; reset: {chk.reset}. "
            + (
                "The box bound does not cover the velocity jumps of this reset."
                if chk.holds is None
                else "Every measured error is within its certified bound."
                if chk.holds
                else "**A measured error exceeds its certified bound.**"
            ),
            "",
            *_bound_table(chk),
            "",
        ]
    checks = [c for c in rc.checks.values() if c.box_bound_applies]
    lines += [
        f"![certified bounds against the measured error]({figures['bounds']})",
        "",
        "*Per case and velocity component (log scale): the bound certified on the box, the "
        "same inequality evaluated with the run's own g(t) (an estimate), and the error "
        "measured between the two runs; a bar above its right neighbour is the margin.*",
        "",
    ]
    if checks:

        def span(values: list[float], digits: str = ".1f") -> str:
            lo, hi = min(values), max(values)
            return (
                f"{lo:{digits}}"
                if f"{lo:{digits}}" == f"{hi:{digits}}"
                else (f"{lo:{digits}}–{hi:{digits}}")
            )

        post = [c.run_estimate["speed"] / c.measured["speed"] for c in checks]
        post_w = [c.run_estimate["omega"] / c.measured["omega"] for c in checks]
        heading = [c.heading_bound / c.measured_heading for c in checks]
        lines += [
            "In numbers: the box bound of the planar velocity error is "
            f"{span([c.ratio('speed') for c in checks])} times the measured error, and that "
            f"of ω {span([c.ratio('omega') for c in checks])} times: the worst case over "
            "the box turns every wheel's torque the same way. The "
            f"estimate from the run's own g(t) is {span(post, '.2f')} times the measured "
            f"planar error and {span(post_w)} times the measured ω error. The pose bounds "
            "integrate the velocity bounds and cannot see that the heading error's "
            f"oscillations cancel. Over {max(c.horizon for c in checks):.0f} s the box "
            f"bound of the heading is {span(heading, '.0f')} times the measured error, "
            "which proves nothing useful.",
            "",
        ]
    return lines


def certificates_report(
    rc: CertificateStudy,
    names: Mapping[str, str],
    figures: Mapping[str, str],
    linearised: tuple[float, float] | None = None,
    wheel_angle_studies: Sequence[WheelAngleStudy] | None = None,
) -> str:
    """The polytopic certificates report (Markdown).

    Parameters
    ----------
    rc : CertificateStudy
        The output of :func:`omni_analysis.studies.certificate_study`.
    names : mapping of str to str
        Case labels, by key of ``rc.checks``.
    figures : mapping of str to str
        ``"map"`` and ``"bounds"``: relative paths of the two figures.
    linearised : tuple of float, optional
        Smallest and largest verified rate of the linearisation grid (stability.md), for
        comparison.
    wheel_angle_studies : sequence of WheelAngleStudy, optional
        The design section's Monte-Carlo over initial wheel angles, whose worst velocity
        errors the bounds along each case's input are compared with.

    Returns
    -------
    str
        Markdown: the contraction certificates, the rate map, the error bounds.
    """
    lines = [
        "# Certificates of the nonlinear velocity dynamics (LMIs at the vertices of a box)",
        "",
        "Unlike [stability.md](stability.md), these certificates are about the velocity "
        "dynamics themselves, not their linearisations. In every contact mode the Jacobian "
        "of `M2(L) V' = B2(L) u - C2(L, ω) V` with respect to `V = (v_x, v_y, ω)` is affine "
        "in `V` and does not depend on `u`. An LMI that holds at the eight vertices of a box "
        "`|v_x|, |v_y| ≤ v_bar`, `|ω| ≤ ω_bar` therefore holds on the whole box. The "
        "moving-frame velocity dynamics do not depend on the heading, so neither do the "
        "certificates. Statements and proofs: docs/model.md §12. Every certificate below "
        "was verified with `eigvalsh` at every vertex Jacobian.",
        "",
        *_invariance_section(rc),
        *_contraction_section(rc, figures, linearised),
    ]
    lines += _bound_section(rc, names, figures)
    lines += _reference_section(rc, names, wheel_angle_studies or ())
    return "\n".join(lines) + "\n"


def _contraction_section(
    rc: CertificateStudy, figures: Mapping[str, str], linearised: tuple[float, float] | None
) -> list[str]:
    """The contraction certificates on the default box, the largest boxes and the map."""
    box = rc.box
    s_m, c_m = rc.largest_modes
    s_a, c_a = rc.largest_average
    return [
        "## Contraction",
        "",
        (
            f"The default box is the box around that ellipsoid: v_bar = {box.v_bar:.3g} m/s, "
            f"ω_bar = {box.w_bar:.3g} rad/s. Every certificate on it holds along every "
            "trajectory that starts in the ellipsoid."
            if rc.invariant is not None
            else f"The default box is the average model's steady-motion envelope at u_max = "
            f"{box.u_max:g} V: v_bar = {box.v_bar:.3g} m/s, ω_bar = {box.w_bar:.3g} rad/s. "
            "**Nothing proves that trajectories stay in it** (no invariant set is computed "
            "for more than 4 wheels): the certificates hold while they do."
        ),
        "",
        *markdown_table(
            ["certificate", "box", "verified", "rate λ [1/s]", "cond P", "vertex Jacobians"],
            [
                _cert_row("every mode, one metric", rc.modes),
                _cert_row("average model", rc.average),
                _cert_row("every mode, largest box certified", c_m, f"{s_m:.3g} × default: "),
                _cert_row(
                    "average model, largest box tried"
                    if s_a >= 64
                    else "average model, largest box certified",
                    c_a,
                    f"{s_a:.3g} × default: ",
                ),
            ],
            "lllrrr",
        ),
        "",
        "What a verified certificate with rate λ proves on its box:",
        "",
        f"- *every mode*: {rc.modes.proves}.",
        f"- *average model*: {rc.average.proves}.",
        "",
        f"On the default box they hold along {rc.modes.valid_from}.",
        "",
        "What it does not prove: the robot's wheels switch when their shaft angles cross a "
        "sector end, so the switching depends on the state. Two robots started apart are "
        "generally in different modes at the same moment, and they approach each other "
        "only to within the difference of the modes' vector fields, not to zero. Sliding "
        "is not covered as a vector field either: its weights depend on the velocity. "
        "Both enter the bound below as a perturbation instead.",
        "",
        f"![certified contraction rate against the box]({figures['map']})",
        "",
        "*The rate one metric certifies for every mode at every vertex of a box, against the "
        "box's size; grey boxes have no certificate. The circle is the box the voltage limit "
        "allows.*",
        "",
        "The largest box with a certified rate for every mode is about "
        f"{s_m:.3g} times the default one. For the average model alone the search stopped "
        f"at its limit ({s_a:.3g}×) still certified."
        + (
            " By comparison, the linearisations at the grid points of stability.md give "
            f"rates between {linearised[0]:.3g} and {linearised[1]:.3g} 1/s; each holds at "
            "its own point only, while these hold on the whole box."
            if linearised
            else ""
        ),
    ]


def _reference_table(
    b: ReferenceErrorBound, chk: ErrorBoundStudy | None, mc: WheelAngleStudy | None
) -> list[str]:
    worst = mc.worst_velocity_error() if mc is not None else None
    rows = []
    for k in b.components:
        c = b.components[k].bound
        row = [f"{_LABELS[k]} [{_UNITS[k]}]", f"{c:.3g}"]
        row.append(f"{chk.bound.components[k].bound:.3g}" if chk is not None else "–")
        if worst is not None:
            row += [f"{worst[k]:.3g}", f"{c / worst[k]:.2f}" if worst[k] > 0 else "–"]
        if chk is not None:
            row.append(f"{chk.measured[k]:.3g}")
        rows.append(row)
    header = ["error", "certified along the input", "certified on the box"]
    if mc is not None:
        header += [f"worst of {len(mc.position_error)} wheel-angle draws", "bound / worst"]
    if chk is not None:
        header.append("measured at φ(0) = 0")
    return markdown_table(header, rows)


def _reference_section(
    rc: CertificateStudy, names: Mapping[str, str], studies: Sequence[WheelAngleStudy]
) -> list[str]:
    """The bound along each case's own input, against the Monte-Carlo over wheel angles."""
    if not rc.reference_bounds:
        return []
    by_name = {st.name: st for st in studies}
    lines = [
        "## Detailed against average along each case's input",
        "",
        "The box bound above takes the worst perturbation over every velocity and input of "
        "the box. Along a circle the input is the average model's inverse dynamics, known "
        "exactly, and the average run follows the reference, so the perturbation needs "
        "bounding on the reference only. With every radius set contracting on a box that "
        "holds both runs (Finsler LMIs), the bound covers every initial wheel angle and every "
        "switching and sliding, from the reference's velocity under the continuous reset; "
        "the box is proven never left because the reference plus the bounds fits inside it "
        "(docs/model.md §14, Theorem 4). The circle's phase is covered exactly (arcs with "
        "exact ranges); radii between the grid points add a proven interpolation remainder "
        "(Lemma 5).",
        "",
    ]
    for key, b in rc.reference_bounds.items():
        name = names.get(key, key)
        mc = by_name.get(b.reference.name)
        heading, position = b.pose_at(np.array([30.0]))
        lines += [
            f"### {name}",
            "",
            f"**{'Verified' if b.verified else 'NOT verified'}** on the box v_bar = "
            f"{b.box.v_bar:.3g} m/s, ω_bar = {b.box.w_bar:.3g} rad/s ({b.intervals} arcs of "
            f"the phase, radii: "
            + (
                f"every value in [D_in, D_out], {b.grid} per wheel on the grid, remainder "
                f"{b.remainder:.3g}"
                if b.radii == "continuum"
                else "the modes' corners (Filippov sliding)"
            )
            + ").",
            "",
            *_reference_table(b, rc.checks.get(key), mc),
            "",
            f"Integrated, the velocity bounds give a heading bound of {heading[0]:.3g} rad and "
            f"a position bound of {position[0]:.3g} m at 30 s"
            + (
                f", against {mc.heading_error.max():.3g} rad and "
                f"{mc.position_error.max():.3g} m at worst over the draws"
                if mc is not None
                else ""
            )
            + ": the pose needs the ripple's cancellation, which integrating a velocity bound "
            "cannot see.",
            "",
        ]
    return lines
