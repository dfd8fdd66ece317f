"""Command line: ``omni-analysis report`` (the reports) and ``omni-analysis lmi`` (a CI check).

Exit codes: 0 success, 2 bad arguments or parameters (nothing written), 1 a failed analysis.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .parameters import RobotParameters
from .report import write_reports
from .stability import stability_checks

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
        help="JSON or TOML file of robot parameters in SI units (default: the paper's robot)",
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
    lmi = sub.add_parser(
        "lmi", help="certify stability with LMIs; exit 0 only when every check is verified"
    )
    lmi.add_argument("--json", default=None, help="write the results as JSON to this file")
    lmi.add_argument(
        "--params",
        default=None,
        help="JSON or TOML file of robot parameters in SI units (default: the paper's robot)",
    )
    lmi.add_argument("--solver", default="CLARABEL", choices=["CLARABEL", "SCS"])
    lmi.add_argument(
        "--min-decay-rate",
        type=float,
        default=0.0,
        metavar="ALPHA",
        help="smallest acceptable certified decay rate [1/s] (default 0: any)",
    )
    lmi.add_argument(
        "--u-max",
        type=float,
        default=24.0,
        help="motor voltage limit of the operating envelope [V] (default 24)",
    )
    return parser


def _lmi(args: argparse.Namespace, params: RobotParameters) -> int:
    try:
        res = stability_checks(
            params, min_decay_rate=args.min_decay_rate, solver=args.solver, u_max=args.u_max
        )
    except ValueError as exc:
        print(f"omni-analysis: error: {exc}", file=sys.stderr)
        return 2
    rows = [
        ("nonrotating_velocity", "8 non-rotating velocity modes"),
        ("tracking_closed_loop", "LQR (average model) x every mode"),
        ("rotating_envelope", "rotating linearisations, envelope"),
    ]
    print(f"{'check':<36} {'feasible':>8} {'verified':>8} {'decay rate [1/s]':>17}")
    for key, label in rows:
        r = res[key]
        assert isinstance(r, dict)
        print(
            f"{label:<36} {'yes' if r['feasible'] else 'no':>8} "
            f"{'yes' if r['verified'] else 'NO':>8} {r['decay_rate']:>17.6g}"
        )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=2, default=float) + "\n")
    if res["all_verified"]:
        print("all checks verified (certificates checked with eigvalsh)")
        return 0
    failed = [label for key, label in rows if not res[key]["verified"]]  # type: ignore[index]
    print(f"omni-analysis: FAILED: not verified: {', '.join(failed)}", file=sys.stderr)
    return 1


def _load_params(path: str | None) -> RobotParameters:
    return RobotParameters.paper() if path is None else RobotParameters.from_file(path)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        params = _load_params(args.params)
    except ValueError as exc:
        print(f"omni-analysis: error: {exc}", file=sys.stderr)
        return 2
    if args.command == "lmi":
        return _lmi(args, params)
    if args.command == "report":
        try:
            files = write_reports(
                args.out,
                params,
                cases=args.cases,
                wheel_angles=args.wheel_angles,
                progress=lambda msg: print(
                    f"omni-analysis: {msg} ...", file=sys.stderr, flush=True
                ),
            )
        except ValueError as exc:
            print(f"omni-analysis: error: {exc}", file=sys.stderr)
            return 2
        for f in files:
            print(f"wrote {f}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
