"""``omni-analysis fmu``: the robot as an FMI 2.0 co-simulation FMU.

Exit codes: 0 written; 2 a bad argument or parameter file, a missing pythonfmu, no C
compiler for the FMU's checking binary (``--no-guard`` ships pythonfmu's alone), or an output
that is a user's file (nothing written); 3 an I/O failure (nothing left half-written).
"""

from __future__ import annotations

import argparse
import zipfile
from pathlib import Path
from typing import Any

from ._common import EXIT_IO, EXIT_OK, EXIT_USAGE

__all__ = ["DESCRIPTION", "EXAMPLES", "HELP", "add_arguments", "run"]

EXAMPLES = """examples:
  omni-analysis fmu --out robot.fmu
  omni-analysis fmu --params robot.toml --saturation 24 --out robot.fmu
      (then, in Python: fmpy.simulate_fmu("robot.fmu", ...); in Simulink or OpenModelica,
       import robot.fmu as an FMI 2.0 co-simulation block; docs/guide/fmu.md)
"""


#: the sub-command's line in ``omni-analysis --help``
HELP = "write the robot as an FMI 2.0 co-simulation FMU (Simulink, OpenModelica, FMPy)"
#: the first paragraph of ``omni-analysis fmu --help``
DESCRIPTION = (
    "Write an FMI 2.0 co-simulation FMU of the detailed switched robot: inputs "
    "u1..uN [V] held over each step, outputs the state, radii, mode and sliding flags."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``fmu`` sub-command's own arguments (:mod:`omni_analysis.cli` makes its parser
    from :data:`HELP`, :data:`DESCRIPTION` and :data:`EXAMPLES`, with the shared options).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    Returns
    -------
    None
    """
    parser.add_argument("--out", required=True, help="the FMU file to write (.fmu)")
    parser.add_argument("--saturation", type=float, default=None, help="voltage limit [V]")
    parser.add_argument("--reset", choices=("continuous", "impact"), default="continuous")
    parser.add_argument("--sliding", choices=("equivalent", "filippov"), default="equivalent")
    parser.add_argument(
        "--initial-state",
        type=float,
        nargs="+",
        default=None,
        metavar="X",
        help="x y theta vx vy omega phi1..phiN at the start (default: rest at the origin)",
    )
    parser.add_argument(
        "--no-guard",
        action="store_true",
        help="no checking binary (needs no C compiler; bad use then gets fmi2Discard or "
        "fmi2Fatal instead of fmi2Error)",
    )


def _ours(path: Path) -> bool:
    """Whether ``path`` is an FMU this command wrote (its description names omni_analysis)."""
    try:
        with zipfile.ZipFile(path) as zf:
            return b"omni_analysis" in zf.read("modelDescription.xml")
    except (OSError, KeyError, zipfile.BadZipFile):
        return False


def run(args: argparse.Namespace, params: Any, error: Any) -> int:
    """Run ``omni-analysis fmu``; returns the exit code.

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
        The exit code (module docstring).
    """
    from ..fmu import export_fmu

    target = Path(args.out)
    if target.exists() and (target.is_dir() or not (_ours(target) or args.force)):
        error(
            f"{target} exists and is not an FMU omni-analysis wrote; pass --force to replace "
            "it, or choose another --out"
        )
        return EXIT_USAGE
    try:
        export_fmu(
            params,
            target,
            initial_state=args.initial_state,
            reset=args.reset,
            sliding=args.sliding,
            saturation=args.saturation,
            guard=not args.no_guard,
        )
    except (ValueError, ImportError, RuntimeError) as exc:
        error(str(exc))
        return EXIT_USAGE
    except OSError as exc:
        error(f"I/O failure writing {target}: {exc}")
        return EXIT_IO
    if not args.quiet:
        print(f"wrote {target}")
    return EXIT_OK
