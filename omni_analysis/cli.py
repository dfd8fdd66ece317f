"""Command line: ``omni-analysis report`` (the reports on a robot).

Exit codes: 0 success, 2 bad arguments or parameters (nothing written), 1 a failed analysis.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .parameters import RobotParameters
from .report import write_reports

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="omni-analysis",
        description="Analyse omnidirectional robots whose wheels switch contact radius.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("report", help="write the Markdown/PNG/JSON reports for a robot")
    rep.add_argument("--out", default="reports", help="output folder (default: reports/)")
    rep.add_argument(
        "--params",
        default=None,
        help="JSON file of robot parameters in SI units (default: the paper's robot)",
    )
    rep.add_argument(
        "--cases",
        type=int,
        nargs="+",
        default=[1, 2],
        choices=[1, 2],
        help="the paper's open-loop cases to run (default: 1 2)",
    )
    rep.add_argument(
        "--wheel-angles",
        type=float,
        nargs="+",
        default=None,
        metavar="PHI",
        help="initial wheel shaft angles [rad], one per wheel (default: zeros)",
    )
    return parser


def _load_params(path: str | None) -> RobotParameters:
    return RobotParameters.paper() if path is None else RobotParameters.from_json(path)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        params = _load_params(args.params)
    except ValueError as exc:
        print(f"omni-analysis: error: {exc}", file=sys.stderr)
        return 2
    if args.command == "report":
        try:
            files = write_reports(
                args.out, params, cases=args.cases, wheel_angles=args.wheel_angles
            )
        except ValueError as exc:
            print(f"omni-analysis: error: {exc}", file=sys.stderr)
            return 2
        for f in files:
            print(f"wrote {f}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
