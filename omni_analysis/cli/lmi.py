"""``omni-analysis lmi``: the LMI certificates as a check (exit 0 only when all pass), for CI."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ._common import EXIT_FAILED, EXIT_IO, EXIT_OK, EXIT_USAGE, number

__all__ = ["DESCRIPTION", "EXAMPLES", "HELP", "U_MAX", "add_arguments", "run"]

EXAMPLES = """examples:
  omni-analysis lmi --json stability.json
  omni-analysis lmi --params examples/robot4.toml --min-decay-rate 4
"""

#: ``--u-max``'s default: ``omni_analysis.model.parameters.U_MAX`` (tested), written out here
#: for the same reason.
U_MAX = 24.0


def _voltage(text: str) -> float:
    """``--u-max``: a motor voltage limit, positive and at most 1000 V."""
    return number(text, least=0.0, most=1000.0, strict=True, unit="V")


def _rate(text: str) -> float:
    """``--min-decay-rate``: a finite rate of at least 0."""
    return number(text, least=0.0, most=1e9, strict=False, unit="1/s")


#: the sub-command's line in ``omni-analysis --help``
HELP = (
    "LMI certificates (linear models, and contraction of every mode on a velocity "
    "box); exit 0 only when every check passes"
)
#: the first paragraph of ``omni-analysis lmi --help`` (None: none)
DESCRIPTION = None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``lmi`` sub-command's own arguments (:mod:`omni_analysis.cli` makes its parser
    from :data:`HELP`, :data:`DESCRIPTION` and :data:`EXAMPLES`, with the shared options).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    Returns
    -------
    None
    """
    parser.add_argument("--json", default=None, help="write the results as JSON to this file")
    parser.add_argument(
        "--solver",
        default="CLARABEL",
        choices=["CLARABEL", "SCS"],
        help="the conic solver of the LMIs (default CLARABEL; SCS goes through cvxpy)",
    )
    parser.add_argument(
        "--min-decay-rate",
        type=_rate,
        default=0.0,
        metavar="ALPHA",
        help="smallest acceptable certified decay rate [1/s] (default 0: any)",
    )
    parser.add_argument(
        "--u-max",
        type=_voltage,
        default=U_MAX,
        help=f"motor voltage limit of the operating envelope [V] (default {U_MAX:g})",
    )


_CHECK_LABELS = {
    "nonrotating_velocity_modes": "non-rotating LTI velocity modes",
    "lqr_heading0_linearisation": "LQR x modes, linearised at heading 0",
    "rotating_linearisation_grid": "rotating linearisations, grid points",
    "velocity_box_contraction": "velocity box, every mode (nonlinear)",
}


def _json_target(path: str, force: bool) -> Path:
    """Check the ``--json`` target before computing; raise ValueError or OSError."""
    import json
    import os

    target = Path(path)
    if target.is_dir():
        raise ValueError(f"--json {path}: is a folder; give a file name")
    folder = target.parent if str(target.parent) else Path(".")
    if folder.exists() and not os.access(folder, os.W_OK):
        raise OSError(f"cannot write {target}: folder {folder} is not writable")
    if target.exists() and not force:
        try:
            ours = str(json.loads(target.read_text())["schema"]).startswith("omni_analysis.lmi/")
        except (OSError, ValueError, KeyError, TypeError):
            ours = False
        if not ours:
            raise ValueError(
                f"--json {path}: the file exists and is not an omni-analysis lmi result; "
                "choose another name or pass --force"
            )
    return target


def run(args: argparse.Namespace, params: Any, error: Callable[[str], None]) -> int:
    """Run ``omni-analysis lmi``; returns the exit code.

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
    import json

    from ..certify.stability import check_lmi_wheels, stability_checks
    from ..reporting.safe_output import OutputWriteError, write_text_atomic
    from ..reporting.stability_json import stability_summary
    from ..reporting.summary import strict_json

    try:
        check_lmi_wheels(params)
    except ValueError as exc:
        error(str(exc))
        return EXIT_USAGE
    target = None
    if args.json:
        try:
            target = _json_target(args.json, args.force)
        except ValueError as exc:
            error(str(exc))
            return EXIT_USAGE
        except OSError as exc:
            error(str(exc))
            return EXIT_IO
    try:
        checks = stability_checks(
            params, min_decay_rate=args.min_decay_rate, solver=args.solver, u_max=args.u_max
        )
    except ValueError as exc:
        error(f"the analysis could not finish: {exc}")
        return EXIT_FAILED
    res = stability_summary(checks)
    failures = _print_checks(res, args.min_decay_rate, args.quiet)
    if target is not None:
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(
                target, json.dumps(strict_json(res), indent=2, allow_nan=False) + "\n"
            )
        except OSError as exc:
            error(str(exc) if isinstance(exc, OutputWriteError) else f"I/O failure: {exc}")
            return EXIT_IO
    if res["all_passed"]:
        if not args.quiet:
            print(
                "all certificates verified (eigvalsh): they hold for the linear models and the "
                "velocity box named, not for the robot's state-dependent switching"
            )
        return EXIT_OK
    print("omni-analysis: FAILED: " + "; ".join(failures), file=sys.stderr)
    return EXIT_FAILED


def _print_checks(res: dict[str, Any], required: float, quiet: bool) -> list[str]:
    """Print the table (unless quiet); return one line per failed check."""
    if not quiet:
        print(f"{'check':<40} {'verified':>8} {'rate [1/s]':>11}  requirement")
    failures = []
    for key, label in _CHECK_LABELS.items():
        r = res[key]
        rate = r["decay_rate"]
        rate_text = f"{rate:.6g}" if rate is not None else "-"
        if not r["verified"]:
            verdict = "no certificate"
            failures.append(f"{label}: not verified ({r.get('status', 'no certificate')})")
        elif r["meets_min_decay_rate"]:
            verdict = f"met (>= {required:g})"
        else:
            verdict = f"NOT met: certified {rate:.4g} < required {required:g}"
            failures.append(f"{label}: certified {rate:.4g} < required {required:g}")
        if not quiet:
            print(f"{label:<40} {'yes' if r['verified'] else 'NO':>8} {rate_text:>11}  {verdict}")
    return failures
