"""``omni-analysis report``: the Markdown, figure and JSON reports for a robot."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from ._common import EXIT_FAILED, EXIT_IO, EXIT_OK, EXIT_USAGE, jobs, number, progress, warm_up

__all__ = [
    "DESCRIPTION",
    "EXAMPLES",
    "FIGURE_FORMATS",
    "HELP",
    "REPORT_SECTIONS",
    "add_arguments",
    "run",
]

EXAMPLES = """examples:
  omni-analysis report --out reports
  omni-analysis report --params examples/robot.toml --out my_robot
      (examples/robot.toml: three wheels, every field with its unit;
       examples/robot4.toml: four wheels)
"""

#: ``--skip``'s names; the same as ``reporting.OPTIONAL_SECTIONS`` (tested), written out here
#: so that the arguments parse before the numerical stack is imported.
REPORT_SECTIONS = ("stability", "certificates", "closed_loop", "design")


def _angle(text: str) -> float:
    """``--wheel-angles``: a finite shaft angle the contact law resolves (|phi| <= 1e9 rad)."""
    return number(text, least=-1e9, most=1e9, strict=False, unit="rad")


def _section_list(text: str) -> list[str]:
    """``--skip``'s value: distinct names of optional reports, comma-separated."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in REPORT_SECTIONS]
    if not names or unknown or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"expected distinct names among {','.join(REPORT_SECTIONS)}; got {text!r}"
        )
    return names


#: ``--format``'s names; the same as ``reporting.FIGURE_FORMATS`` (tested)
FIGURE_FORMATS = ("png", "svg")


def _format_list(text: str) -> list[str]:
    """``--format``'s value: distinct figure formats, comma-separated (the first is linked)."""
    names = [n.strip().lower() for n in text.split(",") if n.strip()]
    if not names or set(names) - set(FIGURE_FORMATS) or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"expected distinct formats among {','.join(FIGURE_FORMATS)}; got {text!r}"
        )
    return names


#: the sub-command's line in ``omni-analysis --help``
HELP = "write the Markdown/PNG/JSON reports for a robot"
#: the first paragraph of ``omni-analysis report --help`` (None: none)
DESCRIPTION = None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``report`` sub-command's own arguments (:mod:`omni_analysis.cli` makes its parser
    from :data:`HELP`, :data:`DESCRIPTION` and :data:`EXAMPLES`, with the shared options).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    Returns
    -------
    None
    """
    parser.add_argument("--out", default="reports", help="output folder (default: reports/)")
    parser.add_argument(
        "--cases",
        type=int,
        nargs="+",
        default=[1, 2],
        choices=[1, 2],
        help="the paper's open-loop cases to run (default: 1 2)",
    )
    parser.add_argument(
        "--wheel-angles",
        type=_angle,
        nargs="+",
        default=None,
        metavar="PHI",
        help="initial wheel shaft angles [rad], one per wheel (default: zeros)",
    )
    parser.add_argument(
        "--design-full",
        action="store_true",
        help="design studies at full size: 1000 wheel-angle draws per case, 12 x 12 maps of "
        "100 draws per cell, Sobol' indices from N = 1024 (default: 64 draws, 5 x 5 maps of "
        "24 draws, N from 128, within the report's minute on 2 cores)",
    )
    parser.add_argument(
        "--jobs",
        type=jobs,
        default=None,
        metavar="N",
        help="processes for the independent analyses and the figures (default: every core; "
        "the files are the same for any N)",
    )
    parser.add_argument(
        "--skip",
        type=_section_list,
        default=[],
        metavar="SECTIONS",
        help="optional reports to leave out, comma-separated, among "
        + ", ".join(REPORT_SECTIONS)
        + " (the model, open-loop, switching and perturbation reports are always written)",
    )
    parser.add_argument(
        "--format",
        type=_format_list,
        default=["png"],
        metavar="FORMATS",
        dest="formats",
        help="figure formats, comma-separated, among png (150 dpi) and svg; the reports "
        "link the first (default: png)",
    )


def run(args: argparse.Namespace, params: Any, error: Callable[[str], None]) -> int:
    """Run ``omni-analysis report``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments.
    params : RobotParameters
        The robot (``--params``).
    error : callable
        Prints an error line.

    Returns
    -------
    int
        The exit code (:mod:`omni_analysis.cli`).
    """
    from ..reporting.build import check_report_wheels, report_folder, write_reports
    from ..reporting.safe_output import OutputWriteError, UnsafeOutputError
    from ..reporting.sections import report_files

    if args.wheel_angles is not None and len(args.wheel_angles) != params.n_wheels:
        error(f"--wheel-angles needs {params.n_wheels} angles; got {len(args.wheel_angles)}")
        return EXIT_USAGE
    try:
        check_report_wheels(params)
    except ValueError as exc:
        error(str(exc))
        return EXIT_USAGE
    say = progress(args.quiet)
    try:
        # refuse an unsafe or unwritable output before anything is computed (staging once
        # and cleaning up again), then load the simulator core
        folder = report_folder(args.out, force=args.force)
        folder.check(report_files(args.cases, args.skip, args.formats))
        with folder:
            pass
        warm_up(params, say)
        files = write_reports(
            params,
            args.out,
            cases=args.cases,
            wheel_angles=args.wheel_angles,
            progress=say,
            force=args.force,
            design="full" if args.design_full else "report",
            skip=args.skip,
            jobs=args.jobs,
            formats=args.formats,
        )
    except UnsafeOutputError as exc:
        error(str(exc))
        return EXIT_USAGE
    except OSError as exc:  # OutputWriteError and any other I/O failure
        error(str(exc) if isinstance(exc, OutputWriteError) else f"I/O failure: {exc}")
        return EXIT_IO
    except (ValueError, ArithmeticError, RuntimeError) as exc:
        error(f"the analysis could not finish: {type(exc).__name__}: {exc}")
        return EXIT_FAILED
    if not args.quiet:
        for f in files:
            print(f"wrote {f}")
    return EXIT_OK
