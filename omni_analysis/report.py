"""Reports for people: Markdown, PNG figures and a JSON summary, written atomically.

:func:`write_reports` builds every report into a temporary folder beside ``out`` and moves the
files into ``out`` only when all of them were made, so a failure leaves nothing half-written.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .contact import contact_modes
from .dynamics import moving_frame_matrices
from .openloop import OpenLoopStudy, StatementCheck, check_paper_statements, open_loop_study
from .parameters import SCALAR_FIELDS, RobotParameters
from .plotting import plot_contact_radius, plot_inputs, plot_path, plot_pose, plot_velocity

__all__ = ["model_report", "open_loop_report", "write_reports"]

_UNITS = {
    "m": "kg",
    "Iv": "kg·m²",
    "R": "m",
    "D_in": "m",
    "D_out": "m",
    "I0": "kg·m²",
    "kt": "N·m/A",
    "kb": "V·s/rad",
    "n": "–",
    "b0": "N·m·s/rad",
    "Ra": "Ω",
}


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def model_report(params: RobotParameters) -> tuple[str, dict[str, Any]]:
    """The model report: parameters, derived constants, contact modes and their time constants.

    Parameters
    ----------
    params : RobotParameters
        The robot.

    Returns the Markdown text and a JSON-ready dict.
    """
    modes = contact_modes(params)
    lines = [
        "# Robot model",
        "",
        "The detailed model (eq. 9 of the paper) in each contact mode, and the average model "
        "(eq. 11). All values SI; `kb` is the back-emf constant in V·s/rad "
        f"(the paper's 328 rpm/V gives {params.kb:.6g}).",
        "",
        "## Parameters",
        "",
        "| parameter | value | unit |",
        "|---|---:|---|",
    ]
    lines += [f"| `{k}` | {_fmt(getattr(params, k))} | {_UNITS[k]} |" for k in SCALAR_FIELDS]
    psi_deg = ", ".join(f"{np.degrees(a):.1f}°" for a in params.psi)
    lines += [
        f"| `psi` (traction directions) | {psi_deg} | – |",
        f"| switches per shaft turn | {params.switches_per_turn} | – |",
        "",
        "## Derived constants (eq. 9)",
        "",
        "| constant | formula | value | unit |",
        "|---|---|---:|---|",
        f"| `p0` | n² I0 / R² | {_fmt(params.p0)} | kg |",
        f"| `p1` | (n²/R²)(b0 + kt kb / Ra) | {_fmt(params.p1)} | N·s/m |",
        f"| `p2` | n kt / (R Ra) | {_fmt(params.p2)} | N/V |",
        f"| `L_a` | (D_in + D_out)/2 | {_fmt(params.L_average)} | m |",
        "",
        "## Contact modes (Table I order)",
        "",
        "Time constants are those of the non-rotating velocity dynamics "
        "`V' = -M2⁻¹ C2 V` (ω = 0) of each mode: `1/λ` for the eigenvalues `λ` of `M2⁻¹ C2`.",
        "",
        "| mode | "
        + " | ".join(f"L{i} [m]" for i in range(1, params.n_wheels + 1))
        + " | time constants [ms] |",
        "|---|" + "---:|" * params.n_wheels + "---|",
    ]
    table = []
    entries = [(f"{m.index}", m.radii) for m in modes]
    entries.append(("average", (params.L_average,) * params.n_wheels))
    for label, radii in entries:
        M2, C2, _ = moving_frame_matrices(radii, 0.0, params)
        lam = np.sort(np.linalg.eigvals(np.linalg.solve(M2, C2)).real)
        tau_ms = 1e3 / lam
        table.append({"mode": label, "radii": list(radii), "time_constants_s": list(1 / lam)})
        lines.append(
            f"| {label} | "
            + " | ".join(_fmt(r) for r in radii)
            + " | "
            + ", ".join(f"{t:.2f}" for t in tau_ms)
            + " |"
        )
    lines.append("")
    data = {
        "parameters": params.to_dict(),
        "derived": {
            "p0": params.p0,
            "p1": params.p1,
            "p2": params.p2,
            "L_average": params.L_average,
        },
        "modes": table,
    }
    return "\n".join(lines), data


def open_loop_report(
    studies: dict[str, OpenLoopStudy],
    checks: Sequence[StatementCheck],
    figures: dict[str, dict[str, str]],
) -> str:
    """The open-loop report (Markdown): summary table, the paper's statements, figures.

    Parameters
    ----------
    studies : dict of str to OpenLoopStudy
        The studies, by case key.
    checks : sequence of StatementCheck
        The paper's statements, checked.
    figures : dict
        For each case key, figure title to relative PNG path.
    """
    first = next(iter(studies.values()))
    d = first.detailed
    lines = [
        "# Open-loop study: detailed versus average model",
        "",
        "Reproduces Section IV of the paper (Figs. 6–10) and measures what it only shows. The "
        "input is the average model's inverse dynamics along the reference (eq. 11), given "
        "unchanged to the detailed switched model (eq. 9, mode chosen by the wheel angles) and "
        "to the average model. Both start on the reference at t = 0 (pose (1 m, 0, 0)); the "
        "initial wheel angles, which the paper does not give, are "
        f"{_vec(d.states[6:, 0])} rad. The detailed model is simulated event by event: every "
        "switch is located by root finding, and where a switching surface is attractive the "
        f"wheel slides on it with its equivalent radius ({d.reset} velocity at switches).",
        "",
        "## Summary",
        "",
        "| quantity | " + " | ".join(s.name for s in studies.values()) + " |",
        "|---|" + "---:|" * len(studies),
    ]

    def row(label: str, fn: Callable[[OpenLoopStudy], str]) -> None:
        lines.append(f"| {label} | " + " | ".join(fn(s) for s in studies.values()) + " |")

    row("duration [s]", lambda s: f"{s.t_final:g}")
    row("contact switches per wheel", lambda s: ", ".join(map(str, s.switch_counts)))
    row("switching frequency per wheel [Hz]", lambda s: _vec(s.switching_frequency, "{:.2f}"))
    row("subsystem changes per second [Hz]", lambda s: f"{s.subsystem_switching_frequency:.2f}")
    row(
        "sliding episodes (total time [s])",
        lambda s: f"{len(s.detailed.sliding)} ({sum(x.duration for x in s.detailed.sliding):.3f})",
    )
    row("max pose error x, y [mm]; θ [mrad]", lambda s: _vec(1e3 * s.pose_error_max, "{:.1f}"))
    row("RMS pose error x, y [mm]; θ [mrad]", lambda s: _vec(1e3 * s.pose_error_rms, "{:.1f}"))
    row("final pose error x, y [mm]; θ [mrad]", lambda s: _vec(1e3 * s.final_pose_error, "{:.1f}"))
    row(
        "RMS velocity ripple vx, vy [mm/s]; ω [mrad/s]",
        lambda s: _vec(1e3 * s.velocity_ripple_rms, "{:.1f}"),
    )
    row(
        "max velocity ripple vx, vy [mm/s]; ω [mrad/s]",
        lambda s: _vec(1e3 * s.velocity_ripple_max, "{:.1f}"),
    )
    row(
        "time in modes 1–8 [%]",
        lambda s: ", ".join(
            f"{100 * s.mode_occupancy.get(k, 0.0):.0f}" for k in range(1, 2**d.params.n_wheels + 1)
        ),
    )
    row("time with a wheel sliding [%]", lambda s: f"{100 * s.mode_occupancy.get(0, 0.0):.1f}")
    lines += [
        "",
        "Errors are detailed minus average model on a 10 ms grid; the ripple is the detailed "
        "model's velocity minus the average model's (which follows the reference exactly).",
        "",
        "## The paper's statements, checked",
        "",
        "| statement | measured | verdict |",
        "|---|---|---|",
    ]
    lines += [f"| {c.statement} | {c.measured} | **{c.verdict}** |" for c in checks]
    for key, study in studies.items():
        figs = figures[key]
        lines += ["", f"## Figures, {study.name}", ""]
        for title, rel in figs.items():
            lines += [f"![{title}]({rel})", ""]
    return "\n".join(lines)


def _vec(v: Any, fmt: str = "{:.3g}") -> str:
    return "(" + ", ".join(fmt.format(x) for x in np.asarray(v).tolist()) + ")"


_FIGURES = {
    "pose": ("Fig. 6: pose against time", plot_pose),
    "path": ("Fig. 7: path in the plane", plot_path),
    "velocity": ("Fig. 8: velocities", plot_velocity),
    "voltages": ("Fig. 9: motor voltages", plot_inputs),
    "contact_radius": ("Fig. 10: contact radii", plot_contact_radius),
}


def write_reports(
    out: str | os.PathLike[str],
    params: RobotParameters,
    *,
    cases: Sequence[int] = (1, 2),
    wheel_angles: Sequence[float] | None = None,
) -> list[Path]:
    """Write every report for ``params`` into the folder ``out``; return the files written.

    Writes ``model.md``, ``open_loop.md``, ``figures/*.png`` and ``summary.json``. Everything
    is made in a temporary folder first; ``out`` receives the files only when all of them
    exist, so an error leaves ``out`` as it was.

    Parameters
    ----------
    out : path
        Output folder (created if missing; files of the same names are replaced).
    params : RobotParameters
        The robot.
    cases : sequence of int
        The paper's open-loop cases to run (1, 2 or both).
    wheel_angles : sequence of float, optional
        Initial wheel shaft angles [rad]; default zeros.
    """
    if not isinstance(params, RobotParameters):
        raise ValueError(f"params must be a RobotParameters; got {type(params).__name__}")
    cases = tuple(cases)
    if not cases or any(c not in (1, 2) for c in cases) or len(set(cases)) != len(cases):
        raise ValueError(f"cases must be distinct values among 1 and 2; got {list(cases)}")
    if wheel_angles is not None:
        wa = np.asarray(wheel_angles, dtype=float)
        if wa.shape != (params.n_wheels,) or not np.all(np.isfinite(wa)):
            raise ValueError(
                f"wheel_angles must be {params.n_wheels} finite angles [rad]; got {wheel_angles!r}"
            )
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"output path {str(out_dir)!r} exists and is not a folder")
    studies = {str(c): open_loop_study(params, c, wheel_angles=wheel_angles) for c in cases}
    checks: tuple[StatementCheck, ...] = ()
    if set(cases) == {1, 2}:
        checks = check_paper_statements(params, studies["1"], studies["2"])
    parent = out_dir.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=parent, prefix=".omni-report-") as tmp:
        tmp_dir = Path(tmp)
        names: list[Path] = []
        text, model = model_report(params)
        names.append(_write(tmp_dir / "model.md", text))
        figures: dict[str, dict[str, str]] = {}
        for key, study in studies.items():
            figures[key] = {}
            for fig_name, (title, plot) in _FIGURES.items():
                rel = f"figures/case{key}_{fig_name}.png"
                fig = plot(study)
                (tmp_dir / "figures").mkdir(exist_ok=True)
                fig.savefig(tmp_dir / rel, dpi=110)
                names.append(tmp_dir / rel)
                figures[key][title] = rel
        names.append(_write(tmp_dir / "open_loop.md", open_loop_report(studies, checks, figures)))
        summary = {
            "schema": "omni_analysis.summary/1",
            "parameters": params.to_dict(),
            "model": model,
            "cases": {k: s.summary() for k, s in studies.items()},
            "paper_statements": [
                {"statement": c.statement, "measured": c.measured, "verdict": c.verdict}
                for c in checks
            ],
        }
        names.append(_write(tmp_dir / "summary.json", json.dumps(summary, indent=2) + "\n"))
        out_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for src in names:
            dst = out_dir / src.relative_to(tmp_dir)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(src), dst)
            written.append(dst)
    return written


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path
