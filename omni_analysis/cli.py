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


_CHECK_LABELS = {
    "nonrotating_velocity_modes": "non-rotating LTI velocity modes",
    "lqr_heading0_linearisation": "LQR x modes, linearised at heading 0",
    "rotating_linearisation_grid": "rotating linearisations, grid points",
}


def _lmi(args: argparse.Namespace, params: RobotParameters) -> int:
    try:
        res = stability_checks(
            params, min_decay_rate=args.min_decay_rate, solver=args.solver, u_max=args.u_max
        )
    except ValueError as exc:
        print(f"omni-analysis: error: {exc}", file=sys.stderr)
        return 2
    required = args.min_decay_rate
    print(
        f"{'check (certificates of linear models)':<40} {'verified':>8} "
        f"{'rate [1/s]':>11}  requirement"
    )
    failures = []
    for key, label in _CHECK_LABELS.items():
        r = res[key]
        assert isinstance(r, dict)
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
        print(f"{label:<40} {'yes' if r['verified'] else 'NO':>8} {rate_text:>11}  {verdict}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=2, allow_nan=False) + "\n")
    if res["all_passed"]:
        print(
            "all certificates verified (eigvalsh): they hold for the linear models named, "
            "not for the nonlinear switched robot"
        )
        return 0
    print("omni-analysis: FAILED: " + "; ".join(failures), file=sys.stderr)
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
