"""Command line: ``omni-analysis report`` (the reports, :mod:`.report`), ``lmi`` (a CI check,
:mod:`.lmi`), ``sweep`` (studies, :mod:`.sweep`), ``identify`` (parameters from a log,
:mod:`.identify`) and ``fmu`` (the robot as an FMU, :mod:`.fmu`). Each sub-command's module has
its help texts (``HELP``, ``DESCRIPTION``, ``EXAMPLES``), ``add_arguments(parser)`` and
``run(args, params, error)``; what they share (exit codes, signals, progress) is in
:mod:`._common`.

Exit codes (also in ``--help``):

- 0: success;
- 1: a check failed (a certificate not verified, or a rate below ``--min-decay-rate``), an
  analysis could not finish (the message says why), or an identification did not converge or
  cannot determine what it was asked to fit;
- 2: bad arguments or a bad input file, or an output that would overwrite a user's file —
  found before anything is computed, nothing written;
- 3: an I/O failure writing the output (unwritable or read-only folder, disk full) —
  nothing is left half-written;
- 130 / 143: interrupted (SIGINT) / terminated (SIGTERM) — partial output removed.

The arguments are parsed before the numerical stack is imported, so ``--help``, ``--version``
and typos answer at once.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import fmu, identify, lmi, report, sweep
from ._common import (
    EPILOG,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_IO,
    EXIT_OK,
    EXIT_TERMINATED,
    EXIT_USAGE,
    PENDING,
    Terminated,
    error,
    on_signal,
)

__all__ = [
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_IO",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "main",
]

#: the sub-commands, each a module with its help texts, ``add_arguments`` and ``run``
COMMANDS = {"report": report, "sweep": sweep, "lmi": lmi, "identify": identify, "fmu": fmu}


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("omni_analysis")
    except Exception:  # not installed as a distribution: the package's own number
        from .. import __version__

        return __version__


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="omni-analysis",
        description="Analyse omnidirectional robots whose wheels switch contact radius.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"omni-analysis {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--params",
        default=None,
        help="JSON or TOML file of robot parameters in SI units (default: the paper's robot)",
    )
    common.add_argument("--quiet", "-q", action="store_true", help="print errors only")
    common.add_argument(
        "--force",
        action="store_true",
        help="replace output files that omni-analysis did not write",
    )
    for name, command in COMMANDS.items():
        command.add_arguments(
            sub.add_parser(
                name,
                parents=[common],
                help=command.HELP,
                description=command.DESCRIPTION,
                epilog=command.EXAMPLES + "\n" + EPILOG,
                formatter_class=argparse.RawDescriptionHelpFormatter,
            )
        )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (see the module docstring).
    """
    args = _parser().parse_args(argv)
    previous: dict[int, Any] = {}
    try:
        PENDING.clear()
        previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, on_signal)
        # a process started in the background inherits SIGINT ignored: Ctrl-C must still clean up
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, on_signal)
    except ValueError:  # not the main thread: leave signals alone
        pass
    try:
        return _dispatch(args)
    except KeyboardInterrupt:
        print(f"omni-analysis: interrupted; {_partial(args)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print(f"omni-analysis: terminated; {_partial(args)}", file=sys.stderr)
        return EXIT_TERMINATED
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _partial(args: argparse.Namespace) -> str:
    """What an interruption leaves: a sweep keeps its finished tasks, a report nothing half."""
    if args.command == "sweep":
        if not Path(args.out).exists():
            return f"no task had finished: nothing was written to {args.out}"
        return f"finished tasks saved in {args.out} (run the same command again to resume)"
    return "partial output removed"


def _dispatch(args: argparse.Namespace) -> int:
    from ..model.parameters import RobotParameters

    try:
        params = (
            RobotParameters.paper()
            if args.params is None
            else RobotParameters.from_file(args.params)
        )
    except (ValueError, OSError) as exc:
        error(str(exc) if isinstance(exc, ValueError) else f"cannot read {args.params}: {exc}")
        return EXIT_USAGE
    return COMMANDS[args.command].run(args, params, error)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
