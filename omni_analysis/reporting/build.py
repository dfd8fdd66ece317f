"""``write_reports``: run every analysis and write the reports through the safe writer."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..model.parameters import RobotParameters, check_wheel_limit
from ..plotting import gif_bytes, plot, stacked
from . import analyses
from .analyses import DESIGN_SIZES, Analyses
from .certificates_md import certificates_report
from .closed_loop_md import closed_loop_report, closed_loop_summary
from .design_md import design_report, design_summary
from .jobs import Jobs, Pending, check_jobs, render_figure
from .model_md import model_report
from .open_loop_md import FIGURES, open_loop_report
from .perturbation_md import perturbation_report
from .safe_output import ReportFolder
from .sections import (
    DESIGN_FIGURES,
    FIGURE_FORMATS,
    OPTIONAL_SECTIONS,
    animation_file,
    case_figure,
    check_formats,
    closed_loop_figure,
    closed_loop_slugs,
    design_figure,
    figure_variants,
    report_files,
    written_sections,
)
from .stability_md import stability_report
from .summary import _strip_timings, strict_json, validate_summary
from .switching_md import switching_report

__all__ = ["ANIMATION_WIDTH", "report_folder", "write_reports"]

#: Width of the report's animations [px] (30 s at 10 frames per second, a GIF under 1 MB).
ANIMATION_WIDTH = 320


def report_folder(out: str | os.PathLike[str], *, force: bool = False) -> ReportFolder:
    """The report's safe output folder: it knows every file a report may write.

    Parameters
    ----------
    out : path
        The output folder.
    force : bool
        Replace files the toolbox did not write.

    Returns
    -------
    ReportFolder
        Its manifest trusted only for the report's own file names.
    """
    return ReportFolder(out, force=force, known=report_files((1, 2), formats=FIGURE_FORMATS))


#: the most wheels :func:`write_reports` (``omni-analysis report``) takes: 6 wheels took 65 s and
#: 1.5 GB here; at 7 the perturbation study's worst case over 5^7 radius sets along the run
#: took 5.7 GB, beyond the 4 GB a report may use
MAX_REPORT_WHEELS = 6


def check_report_wheels(robot: RobotParameters) -> None:
    """Refuse, before anything is computed, a robot with more wheels than ``MAX_REPORT_WHEELS``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.

    Returns
    -------
    None
    """
    check_wheel_limit(
        robot,
        MAX_REPORT_WHEELS,
        "the reports analyse",
        "several analyses run over all 2^N contact modes and grids of radii, beyond 4 GB of "
        f"memory past {MAX_REPORT_WHEELS}",
        "simulate(), sweeps and `omni-analysis lmi` (up to 10 wheels) still take it",
    )


def write_reports(
    robot: RobotParameters,
    out: str | os.PathLike[str],
    *,
    cases: Sequence[int] = (1, 2),
    wheel_angles: Sequence[float] | None = None,
    progress: Callable[[str], None] | None = None,
    force: bool = False,
    design: str = "report",
    skip: Sequence[str] = (),
    jobs: int | None = 1,
    formats: Sequence[str] = ("png",),
) -> list[Path]:
    """Write every report for ``params`` into the folder ``out``; return the files written.

    Writes ``README.md`` (an index), ``model.md``, ``open_loop.md``, ``switching.md``,
    ``perturbation.md``, ``stability.md``, ``figures/*.png`` and ``summary.json`` through a
    :class:`~omni_analysis.reporting.safe_output.ReportFolder`: a user's files are never
    replaced (unless ``force``), the folder is checked writable before anything is computed,
    everything is staged inside it and moved into place only when all files exist, stale
    files of an earlier run are removed, and any error leaves the folder as it was.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    out : path
        Output folder (created if missing). Not ``/`` nor the home folder.
    cases : sequence of int
        The paper's open-loop cases to run (1, 2 or both).
    wheel_angles : sequence of float, optional
        Initial wheel shaft angles [rad]; default zeros.
    progress : callable, optional
        Called with a message before each long step.
    force : bool
        Replace files in ``out`` that the toolbox did not write.
    design : {"report", "full"}
        Size of the design studies (:data:`~omni_analysis.reporting.analyses.DESIGN_SIZES`):
        ``"report"`` (64 wheel-angle draws per case, 5 x 5 maps of 24 draws per cell,
        Sobol' indices from N = 128) fits the report's minute on 2 cores; ``"full"`` (1,000
        draws, 12 x 12 maps of 100 draws, N from 1,024) is the large version.
    skip : sequence of str
        Optional sections to leave out, among :data:`OPTIONAL_SECTIONS` (``"stability"``,
        ``"certificates"``, ``"closed_loop"``, ``"design"``): their analyses are not run and
        their files not written (files of an earlier run that wrote them are removed, like
        any stale file); ``summary.json`` lists them under ``"skipped"``.
    jobs : int or None
        Processes that compute the independent analyses and draw the figures (None: every
        available core); the files are byte-identical for any number.
    formats : sequence of str
        Figure formats among ``"png"`` (150 dpi) and ``"svg"``; the reports link the first.

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> import tempfile
    >>> from omni_analysis.reporting import write_reports
    >>> with tempfile.TemporaryDirectory() as out:  # doctest: +SKIP
    ...     files = write_reports(RobotParameters.paper(), out, cases=(1,), skip=["design"])
    """
    if not isinstance(robot, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")
    check_report_wheels(robot)
    cases = tuple(cases)
    if not cases or any(c not in (1, 2) for c in cases) or len(set(cases)) != len(cases):
        raise ValueError(f"cases must be distinct values among 1 and 2; got {list(cases)}")
    if wheel_angles is not None:
        wa = np.asarray(wheel_angles, dtype=float)
        if wa.shape != (robot.n_wheels,) or not np.all(np.isfinite(wa)):
            raise ValueError(
                f"wheel_angles must be {robot.n_wheels} finite angles [rad]; got {wheel_angles!r}"
            )
    if design not in DESIGN_SIZES:
        raise ValueError(f"design must be one of {sorted(DESIGN_SIZES)}; got {design!r}")
    n_jobs = check_jobs(jobs)
    formats = check_formats(formats)
    sections = written_sections(skip)
    folder = report_folder(out, force=force)
    planned = report_files(cases, skip, formats)
    folder.check(planned)
    say = progress or (lambda msg: None)
    with folder, Jobs(n_jobs) as pool:  # staging exists from here on: an unwritable folder
        # fails before computing
        size = DESIGN_SIZES[design]
        results = analyses.analyse(robot, cases, wheel_angles, say, size, sections, pool)
        say(f"writing {folder.out}/")
        _render(folder, robot, results, pool, formats)
        assert sorted(folder.staged) == sorted(planned), f"report_files() is stale: {folder.staged}"
        return folder.commit()


def _render(
    folder: ReportFolder,
    robot: RobotParameters,
    r: Analyses,
    jobs: Jobs,
    formats: tuple[str, ...],
) -> None:
    """Stage every file of the reports into ``folder`` (the figures drawn by ``jobs``)."""
    studies, switching, traces = r.studies, r.switching, r.perturbations
    sections = r.sections
    drawn: dict[str, Pending] = {}

    def figure(rel: str, draw: Callable[..., Figure], *args: Any, **kwargs: Any) -> str:
        """Queue the figure (after the analyses); the path the reports link."""
        drawn[rel] = jobs.submit(render_figure, formats, draw, *args, **kwargs)
        return figure_variants(rel, formats)[0]

    text, model = model_report(robot)
    folder.write_text("model.md", text)
    ol_figs: dict[str, dict[str, str]] = {}
    sw_figs: dict[str, dict[str, str]] = {}
    pt_figs: dict[str, str] = {}
    movies: dict[str, Pending] = {}
    for key, study in studies.items():
        ol_figs[key] = {
            title: figure(case_figure(key, name), plot, study, kind, **options)
            for name, (title, kind, options) in FIGURES.items()
        }
        movies[animation_file(key)] = jobs.submit(
            gif_bytes,
            study.detailed,
            reference=study.reference,
            average=study.average,
            width=ANIMATION_WIDTH,
            title=f"The switching robot seen from above, {study.name}",
        )
        ol_figs[key]["animation: the robot seen from above"] = animation_file(key)
        sw_figs[key] = {
            "active subsystem, first 10 s": figure(
                case_figure(key, "modes"), plot, switching[key], "modes", t_max=10.0
            ),
            "dwell-time histogram": figure(
                case_figure(key, "dwell"), plot, switching[key], "dwell"
            ),
        }
        pt_figs[key] = figure(
            case_figure(key, "perturbation"),
            plot,
            traces[key],
            title=f"Perturbation g(t) of eq. (12), {study.name}",
        )
    sw_figs["spt"] = {
        "switching frequency against switches per turn": figure(
            "figures/switches_per_turn.png", plot, r.switches_per_turn
        )
    }
    checks = r.checks
    folder.write_text("open_loop.md", open_loop_report(studies, checks, ol_figs))
    folder.write_text(
        "switching.md",
        switching_report(switching, r.switches_per_turn, r.dwell, sw_figs, r.rate_map),
    )
    pcheck = [
        c for c in checks if c.statement.startswith("IV: the average") or "rotates" in c.statement
    ]
    folder.write_text(
        "perturbation.md",
        perturbation_report(traces, studies, r.bound, r.case_bounds, pcheck, pt_figs),
    )
    r = r.complete()  # the optional sections' analyses, from the workers
    if "stability" in sections:
        folder.write_text("stability.md", stability_report(r.stability))
    if "certificates" in sections:
        _render_certificates(folder, figure, r)
    if "closed_loop" in sections:
        _render_closed_loop(folder, figure, r)
    if "design" in sections:
        _render_design(folder, robot, figure, r)
    folder.write_text("README.md", _index(robot, r))
    folder.write_text("summary.json", _summary_json(robot, model, r))
    for rel, files in drawn.items():  # in the order drawn: the same for any number of jobs
        data = files.result()
        for fmt, name in zip(formats, figure_variants(rel, formats), strict=True):
            folder.stage(name, lambda path, b=data[fmt]: path.write_bytes(b))
    for rel, movie in movies.items():
        gif = movie.result()
        folder.stage(rel, lambda path, b=gif: path.write_bytes(b))


def _render_design(
    folder: ReportFolder, robot: RobotParameters, figure: Callable[..., str], r: Analyses
) -> None:
    """``design.md`` and its seven figures."""
    studies = r.wheel_angle_studies
    dg_figs = {
        "distribution": figure(
            design_figure("distribution"),
            stacked,
            studies,
            "distribution",
            title="How representative is the paper's φ(0) = 0?",
        ),
        "radius": figure(
            design_figure("radius"),
            stacked,
            studies,
            "radius",
            title="Which constant radius predicts the switching robot best?",
        ),
    }
    for tag, dmap in zip(DESIGN_FIGURES[2:5], r.design_maps, strict=True):
        dg_figs[dmap.title] = figure(design_figure(tag), plot, dmap)
    dg_figs["sensitivity"] = figure(design_figure("sensitivity"), plot, r.sensitivity)
    dg_figs["drift"] = figure(
        design_figure("drift"),
        stacked,
        r.design_maps,
        "drift",
        title="What explains the maps? The wheels' lever-arm drift",
    )
    folder.write_text(
        "design.md",
        design_report(robot, r.wheel_angle_studies, r.design_maps, r.sensitivity, dg_figs),
    )


def _render_certificates(folder: ReportFolder, figure: Callable[..., str], r: Analyses) -> None:
    """``certificates.md`` and its two figures."""
    certs, names = r.certificates, {k: s.name for k, s in r.studies.items()}
    ct_figs = {
        "map": figure("figures/contraction_map.png", plot, certs.rate_map, box=certs.box),
        "bounds": figure(
            "figures/error_bounds.png",
            stacked,
            list(certs.checks.values()),
            "bounds",
            title="Certified bound against the measured error, detailed − average model",
            titles=[names.get(k, k) for k in certs.checks],
        ),
    }
    grid_rates = []
    if r.stability is not None:
        grid = r.stability["rotating_linearisation_grid"]["map"]
        grid_rates = [v for row in grid for v in row if v is not None]
    folder.write_text(
        "certificates.md",
        certificates_report(
            certs,
            names,
            ct_figs,
            (min(grid_rates), max(grid_rates)) if grid_rates else None,
            r.wheel_angle_studies,
        ),
    )


def _render_closed_loop(folder: ReportFolder, figure: Callable[..., str], r: Analyses) -> None:
    """``closed_loop.md`` and its figures (two per reference)."""
    cl_figs: dict[str, dict[str, str]] = {}
    for slug, st in zip(closed_loop_slugs(r.cases), r.closed_loop, strict=True):
        cl_figs[st.name] = {
            "tracking error of each controller (sampled)": figure(
                closed_loop_figure(slug, "error"), plot, st, "error"
            ),
            "contact radii under each (first 10 s)": figure(
                closed_loop_figure(slug, "radii"), plot, st, "radii"
            ),
        }
    folder.write_text(
        "closed_loop.md",
        closed_loop_report(
            r.closed_loop,
            r.offsets,
            cl_figs,
            r.feedback,
            r.cascade_estimates,
            r.cascade_certificates,
            r.cascade_regions,
        ),
    )


def _summary_json(robot: RobotParameters, model: dict[str, Any], r: Analyses) -> str:
    """``summary.json``: strict JSON, validated against the schema."""
    traces, analyses, dwell = r.perturbations, r.switching, r.dwell
    summary: dict[str, Any] = {
        "schema": "omni_analysis.summary/3",
        "parameters": robot.to_dict(),
        "model": model,
        "cases": {
            k: {
                **s.summary(),
                "max_perturbation_norm": traces[k].max_norm,
                "max_perturbation_component": traces[k].max_component.tolist(),
                "perturbation_bound": r.case_bounds[k],
                "perturbation_bound_ratio_min": traces[k].bound_ratio,
                "switching": analyses[k].summary(),
            }
            for k, s in r.studies.items()
        },
        "switches_per_turn": r.switches_per_turn.summary(),
        "paper_statements": [
            {"statement": c.statement, "measured": c.measured, "verdict": c.verdict}
            for c in r.checks
        ],
    }
    sections = r.sections
    if "stability" in sections:
        summary["stability"] = _strip_timings(r.stability)
    if "certificates" in sections:
        summary["certificates"] = r.certificates.summary()
    if "closed_loop" in sections:
        summary["closed_loop"] = closed_loop_summary(
            r.closed_loop,
            r.feedback,
            r.cascade_estimates,
            r.cascade_certificates,
            r.cascade_regions,
        )
    if "design" in sections:
        summary["design"] = design_summary(
            robot, r.wheel_angle_studies, r.design_maps, r.sensitivity
        )
    summary["minimum_dwell_time"] = {
        "bound": dwell.bound,
        "verified": dwell.verified,
        "convention": dwell.convention,
    }
    summary["skipped"] = [s for s in OPTIONAL_SECTIONS if s not in sections]
    summary = strict_json(summary)
    validate_summary(summary)
    return json.dumps(summary, indent=2, default=float, allow_nan=False) + "\n"


def _index(robot: RobotParameters, r: Analyses) -> str:
    """``README.md``: one line per report written, with the verdict of the certificates."""
    sections = r.sections
    lines = [
        "# Reports",
        "",
        "Written by `omni-analysis report` for the robot in [model.md](model.md) "
        f"({robot.n_wheels} wheels, {robot.switches_per_turn} switches per wheel turn).",
        "",
        "- [model.md](model.md): parameters, derived constants, Table I's contact modes",
        "- [open_loop.md](open_loop.md): the open-loop study (Figs. 6–10), measured, "
        "and the paper's statements checked",
        "- [switching.md](switching.md): switching frequency, modes, dwell times, "
        "sliding; other switch-wheel mechanisms (Remark 1)",
        "- [perturbation.md](perturbation.md): g(t) of eq. (12) and its worst-case bound",
    ]
    if "closed_loop" in sections:
        lines.append(
            "- [closed_loop.md](closed_loop.md): open loop against a tracking controller "
            "designed on the average model and a switching-aware one"
        )
    if "design" in sections:
        lines.append(
            "- [design.md](design.md): unknown initial wheel angles, the best constant "
            "radius, design maps"
        )
    if "stability" in sections:
        lines.append(
            "- [stability.md](stability.md): LMI certificates of linear models of the "
            "robot (not of the nonlinear switched robot) — "
            + ("all verified" if r.stability["all_verified"] else "NOT all verified")
        )
    if "certificates" in sections:
        lines.append(
            "- [certificates.md](certificates.md): contraction of the nonlinear velocity "
            "dynamics on a velocity box, and a certified bound of the detailed-vs-average "
            "error — " + ("all verified" if r.certificates.all_verified else "NOT all verified")
        )
    lines.append(
        "- [summary.json](summary.json): the numbers (schema `omni_analysis.summary/3`, "
        "keys documented in `omni_analysis.reporting.SUMMARY_SCHEMA` and the project README)"
    )
    skipped = [s for s in OPTIONAL_SECTIONS if s not in sections]
    if skipped:
        lines += ["", "Left out of this run (`--skip`): " + ", ".join(skipped) + "."]
    lines += ["", "Cases: " + ", ".join(s.name for s in r.studies.values()) + "."]
    return "\n".join(lines) + "\n"
