"""The identification report: ``identification.md`` and its figures, through the safe writer."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from ..plotting import plot
from ..studies.identification import CORRELATED, WIDE, IdentificationResult
from ..studies.validation import ValidationResult
from .jobs import render_figure
from .safe_output import MANIFEST, ReportFolder, UnsafeOutputError

__all__ = ["IDENTIFICATION_FILES", "identification_markdown", "write_identification_report"]

#: each figure's file and kind of ``IdentificationResult.plot``
_FIGURES = {
    "identification_fit.png": "fit",
    "identification_residuals.png": "residuals",
    "identification_intervals.png": "intervals",
}
#: Every file the identification report writes.
IDENTIFICATION_FILES = ("identification.md", *_FIGURES)


def identification_folder(out: str | os.PathLike[str], *, force: bool = False) -> ReportFolder:
    """The report's safe folder; refuses one that holds another omni-analysis output.

    Parameters
    ----------
    out : path
        The folder.
    force : bool
        Replace files the toolbox did not write.

    Returns
    -------
    ReportFolder
        Its manifest trusted for the identification's file names only.
    """
    manifest = Path(out) / MANIFEST
    try:
        listed = json.loads(manifest.read_text(encoding="utf-8")).get("files", {})
    except (OSError, ValueError, AttributeError):
        listed = {}
    others = sorted(str(k) for k in listed if k not in IDENTIFICATION_FILES)
    if others:
        raise UnsafeOutputError(
            f"{out} holds another omni-analysis output ({', '.join(others[:3])}...); give the "
            "identification report its own folder"
        )
    return ReportFolder(out, force=force, known=IDENTIFICATION_FILES)


def write_identification_report(
    result: IdentificationResult,
    out: str | os.PathLike[str],
    *,
    validation: ValidationResult | None = None,
    guess: dict[str, float] | None = None,
    force: bool = False,
) -> list[Path]:
    """Write ``identification.md`` and its figures into ``out``, all at once.

    Parameters
    ----------
    result : IdentificationResult
        The fit.
    out : path
        The folder (its own: a folder holding another omni-analysis output is refused).
    validation : ValidationResult, optional
        A held-out check to report beside the fit.
    guess : dict, optional
        The first guess of each fitted field, shown in the table.
    force : bool
        Replace files the toolbox did not write.

    Returns
    -------
    list of Path
        The files written.
    """
    folder = identification_folder(out, force=force)
    folder.check(IDENTIFICATION_FILES)
    with folder:
        for name, kind in _FIGURES.items():
            png = render_figure(["png"], plot, result, kind)["png"]
            folder.stage(name, lambda path, png=png: path.write_bytes(png))
        folder.write_text("identification.md", identification_markdown(result, validation, guess))
        return folder.commit()


def _number(value: float) -> str:
    return "not determined" if not math.isfinite(value) else f"{value:.6g}"


def identification_markdown(
    result: IdentificationResult,
    validation: ValidationResult | None = None,
    guess: dict[str, float] | None = None,
) -> str:
    """The report's text.

    Parameters
    ----------
    result : IdentificationResult
        The fit.
    validation : ValidationResult, optional
        A held-out check.
    guess : dict, optional
        The first guess of each fitted field.

    Returns
    -------
    str
        Markdown.
    """
    log = result.log
    source = log.source if log is not None else "a log"
    pose = "with" if log is not None and log.pose is not None else "without"
    lines = [
        "# Identification",
        "",
        f"Fitted to `{Path(source).name}` ({log.time.size if log else '?'} samples over "
        f"{log.duration if log else math.nan:.6g} s, {pose} motion capture): the event-accurate "
        "switched model driven by the logged voltages (held between samples), its encoder "
        "angles and pose fitted by weighted least squares (docs/guide/identification.md).",
        "",
        f"**{'Converged' if result.converged else 'Did NOT converge'}** "
        f"({result.message}; {result.evaluations} model runs). Variance factor "
        f"{result.variance_factor:.3g} (about 1 when the model fits to the noise; the "
        "intervals are scaled by it when larger).",
        "",
    ]
    if result.not_identifiable:
        lines += ["**Not identifiable from this log:** " + ", ".join(result.not_identifiable), ""]
        lines += [f"- {w}" for w in result.warnings] + [""]
    head = "| field | estimate | standard error | 95 % interval |"
    rule = "|---|---:|---:|---|"
    if guess:
        head, rule = head + " first guess |", rule + "---:|"
    lines += [head, rule]
    for name in result.fit:
        lo, hi = result.intervals[name]
        row = (
            f"| `{name}` | {_number(result.estimates[name])} | "
            f"{_number(result.standard_errors[name])} | {_number(lo)} .. {_number(hi)} |"
        )
        if guess:
            row += f" {guess.get(name, math.nan):.6g} |"
        lines.append(row)
    offsets = ", ".join(
        f"{o:.4f} ± {s:.2g}"
        for o, s in zip(result.encoder_offsets, result.offset_standard_errors, strict=True)
    )
    lines += [
        "",
        f"Encoder offsets in the contact pattern (`phi = encoder + offset`) [rad]: {offsets}.",
        "",
        "RMS residual per signal (the weight each got in brackets):",
        "",
    ]
    for name, value in result.rms.items():
        weight = result.noise["encoder" if name.startswith("phi") else name]
        unit = "m" if name in ("x", "y") else "rad"
        lines.append(f"- `{name}`: {value:.3g} {unit} ({weight:.3g} {unit})")
    lines += [
        "",
        f"Pairs correlated beyond {CORRELATED} and values whose 95 % interval is wider than "
        f"±{WIDE:.0%} are reported as not identifiable.",
        "",
        "![The fitted model against the log](identification_fit.png)",
        "",
        "*Encoder angles as logged (dots) and as the fitted model predicts them (lines); "
        "below, the motion-capture path and the model's.*",
        "",
        "![Residuals](identification_residuals.png)",
        "",
        "*Model minus log: a fit to the noise stays within about one encoder count (grey band) "
        "and shows no drift or pattern.*",
        "",
        "![Intervals](identification_intervals.png)",
        "",
        "*How sure the fit is of each value: the half-width of its 95 % interval, relative.*",
        "",
    ]
    if validation is not None:
        lines += _validation_lines(validation)
    return "\n".join(lines)


def _validation_lines(check: ValidationResult) -> list[str]:
    lines = [
        "## Held-out check",
        "",
        f"`{Path(check.log.source).name}` predicted with the fitted parameters (initial state "
        f"and encoder offsets from its first {check.calibration:.3g} s, the rest a "
        "prediction):",
        "",
        "| signal | detailed model RMS | max | average model RMS | max |",
        "|---|---:|---:|---:|---:|",
    ]
    for name in check.rms["detailed"]:
        d, a = check.rms["detailed"][name], check.rms["average"][name]
        dm, am = check.max["detailed"][name], check.max["average"][name]
        unit = "m" if name in ("x", "y") else "rad"
        lines.append(f"| `{name}` [{unit}] | {d:.3g} | {dm:.3g} | {a:.3g} | {am:.3g} |")
    return [*lines, ""]
