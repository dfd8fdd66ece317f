"""``perturbation.md``: g(t) of eq. (12) and its worst-case bound."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..studies.open_loop import OpenLoopStudy
from ..studies.perturbation import PerturbationBound, PerturbationStudy
from ._format import format_vector as _vec
from .paper_statements import StatementCheck
from .tables import quantity_table

__all__ = ["perturbation_report"]


def perturbation_report(
    traces: dict[str, PerturbationStudy],
    studies: dict[str, OpenLoopStudy],
    bound: PerturbationBound,
    case_bounds: dict[str, float],
    checks: Sequence[StatementCheck],
    figures: dict[str, str],
) -> str:
    """The perturbation-bound report (Markdown).

    Parameters
    ----------
    traces : dict of str to PerturbationStudy
        ``g(t)`` per case key.
    studies : dict of str to OpenLoopStudy
        The open-loop studies.
    bound : PerturbationBound
        The worst-case bound.
    case_bounds : dict of str to float
        The bound at each case's largest speed, rotation rate and input.
    checks : sequence of StatementCheck
        The paper's statements (Case 1 vs 2, non-rotating claim).
    figures : dict
        Per case key, relative PNG path.

    Returns
    -------
    str
        Markdown.
    """
    lines = [
        "# Perturbation term g(t) and its bound",
        "",
        "Eq. (12) writes the detailed model as the average model plus a perturbation `g(t)`. "
        "At the same state and input, `g` is the difference of the two models' accelerations "
        "and its norm is that of `V̇_detailed − V̇_average` (a rotation preserves norms). Units "
        "are mixed (m/s² for x, y; rad/s² for θ), so the components are reported too.",
        "",
        "The worst-case bound over the contact radii (the 2^N modes and, because sliding "
        f"wheels run on an equivalent radius, a grid of {len(bound.radii)} radius vectors on "
        "[D_in, D_out]^N):",
        "",
        "`‖g‖ ≤ max_L (‖ΔA0_L‖ + abs(ω) ‖ΔS_L‖) · ‖V‖ + max_L ‖ΔB_L‖ · ‖u‖`, with "
        f"max ‖ΔA0_L‖ = {bound.a.max():.4g} 1/s, max ‖ΔS_L‖ = {bound.b.max():.4g}, "
        f"max ‖ΔB_L‖ = {bound.dB_norm:.4g} (m/s²)/V.",
        "",
    ]

    rows: list[tuple[str, Callable[[Any], str]]] = [
        ("max ‖g‖", lambda k: f"{traces[k].max_norm:.4g}"),
        (
            "max abs g_x, g_y [m/s²]; g_θ [rad/s²]",
            lambda k: _vec(traces[k].max_component, "{:.3g}"),
        ),
        (
            "RMS g_x, g_y [m/s²]; g_θ [rad/s²]",
            lambda k: _vec(traces[k].rms_component, "{:.3g}"),
        ),
        ("bound at the case's max speed, abs ω, ‖u‖", lambda k: f"{case_bounds[k]:.4g}"),
        ("smallest pointwise bound / ‖g‖ (≥ 1: holds)", lambda k: f"{traces[k].bound_ratio:.2f}"),
        (
            "max pose error x, y [mm]; θ [mrad]",
            lambda k: _vec(1e3 * studies[k].pose_error_max, "{:.1f}"),
        ),
        (
            "RMS pose error x, y [mm]; θ [mrad]",
            lambda k: _vec(1e3 * studies[k].pose_error_rms, "{:.1f}"),
        ),
    ]
    lines += quantity_table([s.name for s in studies.values()], list(studies), rows)
    lines += ["", "## The paper's observations, measured", ""]
    lines += [f"- **{c.verdict}** — {c.statement}: {c.measured}" for c in checks]
    for key, rel in figures.items():
        lines += ["", f"## Figure, {studies[key].name}", "", f"![g(t), {key}]({rel})", ""]
        lines.append(
            "*Top: the size of g(t), what the switching adds to the average model, under "
            "its worst-case bound (dashed). Bottom: g per component (translation in m/s², "
            "rotation in rad/s²).*"
        )
    return "\n".join(lines)
