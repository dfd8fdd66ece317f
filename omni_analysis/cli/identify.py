"""``omni-analysis identify``: a log in, a fitted parameter file (and a report) out.

Exit codes: 0 fitted (and identifiable); 1 the fit did not converge or the log does not
determine every fitted field (the report, if asked, says why; no parameter file is written);
2 a bad or missing log, parameter file or argument, or an output that would replace a user's
file (found before fitting, nothing written); 3 an I/O failure reading the log or writing
the outputs (nothing left half-written).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ._common import EXIT_FAILED, EXIT_IO, EXIT_OK, EXIT_USAGE

__all__ = ["DESCRIPTION", "EXAMPLES", "HELP", "add_arguments", "run"]

EXAMPLES = """examples:
  omni-analysis identify run1.csv --params base.toml --out fitted.toml
  omni-analysis identify run1.csv --fit m,Iv,b0,D_in,D_out --out fitted.toml \\
      --report identification --validate run2.csv
      (the log format: docs/guide/identification.md; an example log ships as
       omni_analysis/data/example_log.csv)
"""
#: The first line written to a parameter file this command fits: a file starting otherwise is
#: the user's, replaced only with ``--force``.
HEADER = "# fitted by omni_analysis.identify"


def _field_list(text: str) -> tuple[str, ...]:
    from ..model.parameters import SCALAR_FIELDS

    fields = tuple(f.strip() for f in text.split(",") if f.strip())
    unknown = [f for f in fields if f not in SCALAR_FIELDS]
    if not fields or unknown or len(set(fields)) != len(fields):
        raise argparse.ArgumentTypeError(
            f"expected distinct fields among {','.join(SCALAR_FIELDS)}; got {text!r}"
        )
    return fields


def _counts(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 2:
        raise argparse.ArgumentTypeError(f"expected an integer >= 2 counts per turn; got {text!r}")
    return value


#: the sub-command's line in ``omni-analysis --help``
HELP = "fit a robot's parameters and encoder offsets to a logged run"
#: the first paragraph of ``omni-analysis identify --help``
DESCRIPTION = (
    "Fit the switched model to a log (t, u1.., phi1.., optional x, y, theta); "
    "--params is the first guess."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``identify`` sub-command's own arguments (:mod:`omni_analysis.cli` makes its parser
    from :data:`HELP`, :data:`DESCRIPTION` and :data:`EXAMPLES`, with the shared options).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    Returns
    -------
    None
    """
    parser.add_argument("log", help="the log, CSV or Parquet (docs/guide/identification.md)")
    parser.add_argument(
        "--fit",
        type=_field_list,
        default=("m", "Iv", "b0", "D_in", "D_out"),
        help="fields to fit, comma-separated (default m,Iv,b0,D_in,D_out)",
    )
    parser.add_argument("--out", required=True, help="the fitted parameter file to write (TOML)")
    parser.add_argument(
        "--report", default=None, metavar="DIR", help="write identification.md here"
    )
    parser.add_argument(
        "--validate", default=None, metavar="LOG2", help="a held-out log to predict"
    )
    parser.add_argument(
        "--encoder-counts",
        type=_counts,
        default=None,
        help="encoder counts per shaft turn (default: read from the log's smallest step)",
    )
    parser.add_argument("--no-pose", action="store_true", help="fit the encoders only")


def _check_target(path: Path, force: bool) -> None:
    """Refuse an ``--out`` that is a folder or a file this command did not write."""
    if path.is_dir():
        raise ValueError(f"--out {path}: is a folder; give a file name (fitted.toml)")
    if path.exists() and not force:
        try:
            ours = path.read_text(encoding="utf-8").startswith(HEADER)
        except (OSError, UnicodeDecodeError):
            ours = False
        if not ours:
            raise ValueError(
                f"--out {path}: the file exists and was not written by omni-analysis identify; "
                "choose another name or pass --force"
            )


def run(args: argparse.Namespace, params: Any, error: Any) -> int:
    """Run ``omni-analysis identify``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments.
    params : RobotParameters
        The first guess (``--params``).
    error : callable
        Prints an error line.

    Returns
    -------
    int
        The exit code (module docstring).
    """
    import warnings

    from ..reporting.identification_md import identification_folder, write_identification_report
    from ..reporting.safe_output import OutputWriteError, UnsafeOutputError, write_text_atomic
    from ..studies.identification import IdentificationWarning, identify
    from ..studies.robot_log import read_log
    from ..studies.validation import validate

    target = Path(args.out)
    try:
        _check_target(target, args.force)
        if args.report:
            identification_folder(args.report, force=args.force).check(())
        log = read_log(args.log, params)
        held_out = read_log(args.validate, params) if args.validate else None
    except (ValueError, UnsafeOutputError) as exc:
        error(str(exc))
        return EXIT_USAGE
    except (FileNotFoundError, IsADirectoryError) as exc:  # a wrong argument
        error(f"cannot read {exc.filename or args.log}: {exc.strerror or exc}")
        return EXIT_USAGE
    except OSError as exc:  # the file is there and cannot be read
        error(f"cannot read {exc.filename or args.log}: {exc.strerror or exc}")
        return EXIT_IO
    say = (lambda _m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    say(f"fitting {', '.join(args.fit)} and the encoder offsets to {args.log} ...")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentificationWarning)  # said below, once
        result = identify(
            log, params, args.fit, encoder_counts=args.encoder_counts, use_pose=not args.no_pose
        )
        check = validate(held_out, result.robot) if held_out is not None else None
    try:
        if args.report:
            guess = {n: getattr(params, n) for n in args.fit}
            for f in write_identification_report(
                result, args.report, validation=check, guess=guess, force=args.force
            ):
                say(f"wrote {f}")
        good = result.converged and result.identifiable
        if good:
            write_text_atomic(target, result.to_toml())
            say(f"wrote {target}")
    except UnsafeOutputError as exc:
        error(str(exc))
        return EXIT_USAGE
    except OSError as exc:
        error(str(exc) if isinstance(exc, OutputWriteError) else f"I/O failure: {exc}")
        return EXIT_IO
    if not args.quiet:
        for name in result.fit:
            lo, hi = result.intervals[name]
            print(f"{name:8s} {result.estimates[name]:.6g}   95 % [{lo:.6g}, {hi:.6g}]")
        print("offsets  " + ", ".join(f"{o:.4f}" for o in result.encoder_offsets) + " rad")
        if check is not None:
            worst = max(v for k, v in check.rms["detailed"].items() if k.startswith("phi"))
            print(f"held-out {args.validate}: worst encoder RMS error {worst:.3g} rad (detailed)")
    if not good:
        why = list(result.warnings) or [result.message]
        error("no parameter file written: " + "; ".join(why))
        return EXIT_FAILED
    return EXIT_OK
