"""``closed_loop.md``: open loop against the two tracking controllers, continuous and sampled."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..certify.cascade import CascadeEstimate
from ..control.synthesis import CascadeCertificate, VelocityFeedback
from ..model.parameters import U_MAX
from ..studies.attraction import RegionCheck
from ..studies.closed_loop import ClosedLoopRun, ClosedLoopStudy, pose_error
from .tables import markdown_table

__all__ = ["closed_loop_report", "closed_loop_summary"]


def _mm(v: np.ndarray) -> str:
    """Millimetres (mrad) with round-off shown as a bound."""
    return ", ".join(
        "< 1e-6" if abs(x) < 1e-9 else f"{1e3 * x:.3g}" for x in np.asarray(v).tolist()
    )


def _ratio(avg: np.ndarray, sw: np.ndarray) -> str:
    """The compensation's gain, or a bound when the switching-aware error is round-off."""
    parts = []
    for a, s in zip(np.asarray(avg).tolist(), np.asarray(sw).tolist(), strict=True):
        parts.append(f"> {a / 1e-9:.0e}" if s < 1e-9 else f"{a / s:.1f}")
    return ", ".join(parts)


def closed_loop_report(
    studies: list[ClosedLoopStudy],
    offsets: dict[str, list[tuple[float, float, float]]],
    figures: dict[str, dict[str, str]],
    feedback: dict[str, VelocityFeedback] | None = None,
    estimates: dict[tuple[str, str, str], CascadeEstimate] | None = None,
    wholes: dict[str, CascadeCertificate] | None = None,
    regions: dict[str, RegionCheck] | None = None,
) -> str:
    """The closed-loop report (Markdown).

    Parameters
    ----------
    studies : list of ClosedLoopStudy
        One per reference.
    offsets : dict
        For each controller name, ``(t, position error [m], heading error [rad])`` after a
        5 cm initial offset.
    figures : dict
        Per study name, figure title to relative PNG path.
    feedback : dict of str to VelocityFeedback, optional
        The synthesised gains of the cascade controllers, by design.
    estimates : dict, optional
        ``(study name, controller, timing)`` to the certificate's estimate along that run.
    wholes : dict of str to CascadeCertificate, optional
        Per design, the certificate of the pose-and-velocity error at any heading.
    regions : dict of str to RegionCheck, optional
        Per reference, the decay design's certified region and its check from the boundary.

    Returns
    -------
    str
        Markdown.
    """
    first = studies[0]
    lines = [
        "# Closed loop on the switched robot",
        "",
        "The detailed (switched) model driven along each reference in open loop (the paper's "
        "experiment: the average model's inverse dynamics), by the computed-torque controller "
        "designed on the average model, and by the switching-aware one that uses the contact "
        "radii (`L*` while a wheel slides) — each controller continuous and sampled at "
        f"{1 / first.dt:g} Hz (zero-order hold), the voltage saturated at {first.u_max:g} V. "
        "Both controllers use the same world-frame pose-error gains (LQR on the error "
        "dynamics), so they are correct at any heading. Errors are measured on a 10 ms grid; "
        "the voltage ripple is the applied voltage minus the average model's feedforward.",
        "",
    ]
    for st in studies:
        lines += [
            f"## {st.name} ({st.t_final:g} s)",
            "",
            *markdown_table(_RUN_HEADER, [_run_row(r) for r in st.runs], "llrrrrrr"),
        ]
        for timing in ("continuous", "sampled"):
            avg = st.run("average-model controller", timing).pose_error_rms
            sw = st.run("switching-aware controller", timing).pose_error_rms
            lines.append("")
            lines.append(
                f"{timing.capitalize()}: the switching costs the average-model controller an "
                f"RMS error of ({_mm(avg)}) mm / mrad; the compensation divides it by "
                f"({_ratio(avg, sw)})."
            )
        lines.append("")
        for title, rel in figures.get(st.name, {}).items():
            lines += [f"![{title}]({rel})", "", f"*{_caption(title)}*", ""]
    lines += [
        "## Starting 5 cm off",
        "",
        f"{first.name}, the robot starting 5 cm off in x, sampled controllers: the position "
        "and heading error at a few instants (both converge; the pose error obeys the designed "
        "error dynamics up to the switching the average-model controller ignores).",
        "",
        *markdown_table(
            ["controller", *(f"t = {t:g} s" for t, _, _ in next(iter(offsets.values())))],
            [
                [name, *(f"{1e3 * e:.3g} mm, {1e3 * h:.3g} mrad" for _, e, h in rows)]
                for name, rows in offsets.items()
            ],
        ),
    ]
    if feedback and estimates:
        lines += _cascade_section(studies, feedback, estimates, wholes or {})
    if regions:
        lines += _region_section(regions)
    lines += [
        "",
        "What this shows, in the numbers above: in open loop the average model's input leaves "
        "the detailed robot centimetres off; a controller designed on the average model "
        "brings that to millimetres, and the rest is the switching it does not know about. "
        "Knowing the contact radii removes it: continuous, the switching-aware controller "
        "makes the error dynamics exactly linear (the error is round-off); sampled, what is "
        "left is the zero-order hold between samples.",
    ]
    return "\n".join(lines)


def _cascade_section(
    studies: list[ClosedLoopStudy],
    feedback: dict[str, VelocityFeedback],
    estimates: dict[tuple[str, str, str], CascadeEstimate],
    wholes: dict[str, CascadeCertificate],
) -> list[str]:
    """The LMI cascade controllers: their certificates, and estimate against measured error."""
    lines = [
        "",
        "## LMI cascade controllers: certified and measured",
        "",
        "The cascade law commands a body velocity from the world-frame pose error "
        "(`V_c = R(θ)ᵀ (q̇_ref + k_p e)`, k_p = 5 1/s). It then applies a feedforward that "
        "makes a model follow `V_c` (the average model, or the plant's contact radii) plus "
        "velocity feedback `K (V_c − V)`. `K` comes from LMIs with one `P` for every mode "
        "at every vertex of the default velocity box (around the invariant velocity "
        "ellipsoid of certificates.md) "
        "(`omni_analysis.control.synthesis`, docs/model.md §12). Each result was verified with "
        "`eigvalsh` in the original variables. The last rate certifies the pose and the "
        "velocity error together, with `c ‖e_q‖² + eᵀPe` (`w = 0`, docs/model.md §12):",
        "",
        *markdown_table(
            _DESIGN_HEADER,
            [_design_row(n, f, wholes.get(n)) for n, f in feedback.items()],
            "lrrrrl",
        ),
    ]
    lines += [
        "",
        "Along each run the velocity error obeys `e' = (A − B K) e + w`. Here `w` collects "
        "everything that is not the ideal continuous loop: the feedforward's model error, "
        "the zero-order hold, saturation and sliding. Given `w`, the certificate bounds `e` "
        "(docs/model.md §12); with the run's own `w` at each of its integrator steps (each "
        "interval taking its larger end) that is an *estimate*, not a bound, since `w` is "
        "known at the steps only. The pose error follows from `e_q' = −k_p e_q + R(θ) e`. "
        "Estimate / measured, largest over the run (a run counts as covered when each "
        "measured error is within its estimate plus the simulator's stated error, and its "
        "velocities stayed in the certificate's box):",
        "",
        *markdown_table(
            _ESTIMATE_HEADER,
            [
                _estimate_row(st.name, r, b)
                for st in studies
                for r in st.runs
                if (b := estimates.get((st.name, r.controller, r.timing))) is not None
            ],
            "lllrrrl",
        ),
    ]
    u_bar = max(f.u_bar for f in feedback.values())
    ff = max(b.feedforward_max for b in estimates.values())
    limit = studies[0].u_max
    lines += [
        "",
        f"The largest feedforward voltage over these runs is {ff:.3g} V. With the feedback "
        f"bound of {u_bar:g} V on the ellipsoid, the certified voltage is at most "
        f"{ff + u_bar:.3g} V, "
        + (
            f"within the {limit:g} V limit: with no model mismatch (`w = 0`), where the "
            "ellipsoid is invariant, it keeps the motors off saturation. With the mismatch of "
            "these runs nothing here proves that the error stays in the ellipsoid."
            if ff + u_bar <= limit
            else f"**above the {limit:g} V limit**: saturation may act inside the ellipsoid."
        )
        + (
            f" The certificates hold along {next(iter(feedback.values())).valid_from}."
            if next(iter(feedback.values())).valid_from
            else ""
        ),
    ]
    names = [r.controller for r in studies[0].runs if r.timing == "sampled"]
    lines += [
        "",
        "Largest position error of each sampled controller [mm]:",
        "",
        *markdown_table(
            ["reference", *names],
            [[st.name, *(_largest_position_error(st, n) for n in names)] for st in studies],
        ),
    ]
    return lines


_RUN_HEADER = [
    "controller",
    "timing",
    "RMS pose error x, y [mm]; θ [mrad]",
    "max pose error x, y [mm]; θ [mrad]",
    "RMS velocity ripple vx, vy [mm/s]; ω [mrad/s]",
    "RMS voltage ripple [V]",
    "time saturated [s]",
    "time sliding [s]",
]
_DESIGN_HEADER = [
    "design",
    "certified velocity-loop rate [1/s]",
    "certified L2 gain w → e [s]",
    "feedback bound on the ellipsoid [V]",
    "pose-and-velocity rate, any heading [1/s]",
    "verified",
]
_ESTIMATE_HEADER = [
    "reference",
    "controller",
    "timing",
    "v_x, v_y [mm/s]; ω [mrad/s]",
    "position [mm]",
    "heading [mrad]",
    "covered",
]


def _run_row(r: ClosedLoopRun) -> list[object]:
    return [
        r.controller,
        r.timing,
        _mm(r.pose_error_rms),
        _mm(r.pose_error_max),
        _mm(r.velocity_ripple_rms),
        f"{r.voltage_ripple_rms:.3f}",
        f"{r.time_saturated:.2f}",
        f"{r.sliding_time:.3f}",
    ]


def _design_row(name: str, f: VelocityFeedback, whole: CascadeCertificate | None) -> list[object]:
    ok = f.verified and (whole is None or whole.verified)
    return [
        name,
        f"{f.decay_rate:.4g}",
        f"{f.gamma:.3g}" if np.isfinite(f.gamma) else "–",
        f"{f.u_bar:g}",
        f"{whole.decay_rate:.3g}" if whole is not None and whole.verified else "–",
        "**yes**" if ok else "**NO**",
    ]


def _estimate_row(reference: str, r: ClosedLoopRun, b: CascadeEstimate) -> list[object]:
    vel = "; ".join(
        f"{_mm(np.array([x]))} / {_mm(np.array([y]))}"
        for x, y in zip(b.velocity_estimate, b.velocity_measured, strict=True)
    )
    return [
        reference,
        r.controller,
        r.timing,
        vel,
        f"{_mm(np.array([b.position_estimate]))} / {_mm(np.array([b.position_measured]))}",
        f"{_mm(np.array([b.heading_estimate]))} / {_mm(np.array([b.heading_measured]))}",
        "yes" if b.covers and b.in_box else "**NO**",
    ]


def _largest_position_error(st: ClosedLoopStudy, controller: str) -> str:
    res = st.run(controller, "sampled").result
    e = pose_error(st.reference, res.time, res.states)
    return _mm(np.array([np.hypot(e[0], e[1]).max()]))


def closed_loop_summary(
    studies: list[ClosedLoopStudy],
    feedback: dict[str, VelocityFeedback] | None = None,
    estimates: dict[tuple[str, str, str], CascadeEstimate] | None = None,
    wholes: dict[str, CascadeCertificate] | None = None,
    regions: dict[str, RegionCheck] | None = None,
) -> dict[str, Any]:
    """The ``closed_loop`` section of ``summary.json``.

    Parameters
    ----------
    studies : list of ClosedLoopStudy
        One per reference.
    feedback : dict of str to VelocityFeedback, optional
        The cascade controllers' gains and certificates.
    estimates : dict, optional
        ``(study name, controller, timing)`` to :class:`CascadeEstimate`.
    wholes : dict of str to CascadeCertificate, optional
        Per design, the pose-and-velocity certificate.
    regions : dict of str to RegionCheck, optional
        Per reference, the cascade law's certified region and its check.

    Returns
    -------
    dict
        Per reference: duration, sample time, voltage limit and each run's measures (with
        the certificate's estimate for the cascade runs); ``"lmi_feedback"`` with the gains;
        ``"regions"`` with the certified regions.
    """
    estimates = estimates or {}
    out: dict[str, Any] = {
        st.name: {
            "t_final": st.t_final,
            "dt": st.dt,
            "u_max": st.u_max,
            "runs": [
                {
                    **r.summary(),
                    **(
                        {"estimate": estimates[st.name, r.controller, r.timing].summary()}
                        if (st.name, r.controller, r.timing) in estimates
                        else {}
                    ),
                }
                for r in st.runs
            ],
        }
        for st in studies
    }
    if regions:
        out["regions"] = {
            k: {**chk.region.summary(), "check": chk.summary()} for k, chk in regions.items()
        }
    if feedback:
        out["lmi_feedback"] = {k: f.summary() for k, f in feedback.items()}
        for k, whole in (wholes or {}).items():
            out["lmi_feedback"][k]["pose_and_velocity"] = {
                "decay_rate": whole.decay_rate,
                "kp": whole.kp,
                "verified": whole.verified,
            }
    return out


def _region_section(regions: dict[str, RegionCheck]) -> list[str]:
    """The cascade law's certified region per circle, and the runs from its boundary."""
    rows = []
    for name, chk in regions.items():
        r = chk.region
        ex, ey, ew = r.velocity_extents
        rows.append(
            [
                name,
                "**yes**" if r.verified else "**NO**",
                f"{1e3 * r.position_radius:.3g} mm, {r.heading_radius:.3g} rad",
                f"{r.velocity_radius:.3g} ({ex:.3g}, {ey:.3g} m/s, {ew:.3g} rad/s)",
                f"{r.perturbation:.3g} < {r.decay_rate * r.velocity_radius:.3g}",
                f"{r.voltage:.3g} V",
                f"{max(chk.final[k] for k in ('velocity', 'position', 'heading')):.3g}",
                f"{chk.worst['voltage'] * U_MAX:.3g} V",
                "yes" if chk.holds else "**NO**",
            ]
        )
    first = next(iter(regions.values()))
    return [
        "",
        "## A region of attraction of the cascade law",
        "",
        "The continuous cascade law with the decay design's gain and the average model's "
        "feedforward, on the switched robot: a set of initial pose errors (`‖e_p‖ ≤ r_p`,"
        " `|e_θ| ≤ r_θ`) and velocity errors (`eᵀPe ≤ r_e²`, `e = V_c − V`) that the "
        "errors provably never leave. With the plant's radii, whatever they do, `ė = (A_L"
        " − B_L K) e + w` with `w = −(f_L − f_avg)(V_c, u_ff)`: the mismatch at the "
        "commanded velocity and feedforward, which the feedback voltage does not enter. "
        "The closed loop contracts for every radius (Finsler LMIs, rate λ); on the set "
        "`sup ‖w‖_P < λ r_e`, the velocities stay in the feedback's box, and `|u_ff| + |K"
        f" e| ≤ {U_MAX:g} V` (no saturation), each bounded along the circle's arcs at the "
        "vertices of boxes that hold the set (docs/model.md §15, Theorem 5). `r_e ≤ 1` "
        "keeps the feedback within the design's voltage bound; the pose radii are then as"
        " large as the conditions allow. It covers every initial wheel angle, every "
        "switching and sliding, under the continuous reset; the sampled law's hold is not"
        " covered.",
        "",
        f"Checked by simulation: {first.starts} runs per case from points of the boundary "
        f"(each over {first.t_final:g} s, random wheel angles), the largest of the normalised "
        "errors `‖e‖_P/r_e`, `‖e_p‖/r_p`, `|e_θ|/r_θ` at every integrator step: 1 at the start, "
        "never above it (*stayed inside*), and at the end of the runs.",
        "",
        *markdown_table(
            [
                "reference",
                "certified",
                "initial pose error",
                "velocity radius r_e (extents)",
                "sup ‖w‖_P < λ r_e",
                "voltage bound",
                f"largest normalised error at {first.t_final:g} s",
                "largest voltage in the runs",
                "stayed inside",
            ],
            rows,
        ),
    ]


def _caption(title: str) -> str:
    """What to see in a closed-loop figure."""
    if title.startswith("tracking error"):
        return (
            "Position and heading error of each controller (log scale) against the open "
            "loop's: the lower the line, the better the controller rejects the switching."
        )
    return (
        "Each wheel's contact radius in its own lane under each controller: where the "
        "patterns differ, the controller has changed when the wheels switch."
    )
