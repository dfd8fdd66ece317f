"""Command line: ``omni-analysis report`` (the reports), ``lmi`` (a CI check), ``sweep`` (studies),
``identify`` (parameters from a log, :mod:`.identify`).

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
import math
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

__all__ = [
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_IO",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "main",
]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_IO = 0, 1, 2, 3
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143

_EPILOG = """exit codes:
  0    success
  1    a check failed (certificate not verified, rate below --min-decay-rate),
       an analysis could not finish, or a fit did not converge or is not
       identifiable from the log
  2    bad arguments or input file, or output that would overwrite a user's file
       (found before computing; nothing written)
  3    I/O failure writing the output (nothing left half-written)
  130  interrupted (Ctrl-C): partial output removed
  143  terminated (SIGTERM): partial output removed
"""

#: Example files to copy, shown at the end of each command's --help.
_EXAMPLES = {
    "report": """examples:
  omni-analysis report --out reports
  omni-analysis report --params examples/robot.toml --out my_robot
      (examples/robot.toml: three wheels, every field with its unit;
       examples/robot4.toml: four wheels)
""",
    "lmi": """examples:
  omni-analysis lmi --json stability.json
  omni-analysis lmi --params examples/robot4.toml --min-decay-rate 4
""",
    "sweep": """examples:
  omni-analysis sweep examples/study.toml --workers 2 --out results.csv
      (examples/study.toml: a grid, random wheel angles and defaults, commented)
""",
}


#: ``--skip``'s names; the same as ``reporting.OPTIONAL_SECTIONS`` (tested), written out here
#: so that the arguments parse before the numerical stack is imported.
REPORT_SECTIONS = ("stability", "certificates", "closed_loop", "design")
#: ``--u-max``'s default: ``omni_analysis.model.parameters.U_MAX`` (tested), written out here
#: for the same reason.
U_MAX = 24.0


def _number(text: str, *, least: float, most: float, strict: bool, unit: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    low_ok = value > least if strict else value >= least
    if not (math.isfinite(value) and low_ok and value <= most):
        low = f"above {least:g}" if strict else f"at least {least:g}"
        raise argparse.ArgumentTypeError(
            f"expected a finite number {low} and at most {most:g} {unit}; got {text!r}"
        )
    return value


def _angle(text: str) -> float:
    """``--wheel-angles``: a finite shaft angle the contact law resolves (|phi| <= 1e9 rad)."""
    return _number(text, least=-1e9, most=1e9, strict=False, unit="rad")


def _voltage(text: str) -> float:
    """``--u-max``: a motor voltage limit, positive and at most 1000 V."""
    return _number(text, least=0.0, most=1000.0, strict=True, unit="V")


def _rate(text: str) -> float:
    """``--min-decay-rate``: a finite rate of at least 0."""
    return _number(text, least=0.0, most=1e9, strict=False, unit="1/s")


#: the most processes ``--jobs`` (and ``sweep --workers``) take
MAX_JOBS = 512


def _jobs(text: str) -> int:
    """``--jobs``: a whole number of processes, from 1 to :data:`MAX_JOBS`."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= MAX_JOBS or str(value) != text.strip():
        raise argparse.ArgumentTypeError(
            f"expected a whole number of processes from 1 to {MAX_JOBS}; got {text!r}"
        )
    return value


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
        epilog=_EPILOG,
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
    _report_arguments(sub, common)
    _sweep_arguments(sub, common)
    _lmi_arguments(sub, common)
    from .identify import add_arguments as _identify_arguments

    _identify_arguments(sub, common, _EPILOG)
    from .fmu import add_arguments as _fmu_arguments

    _fmu_arguments(sub, common, _EPILOG)
    return parser


def _report_arguments(sub: Any, common: argparse.ArgumentParser) -> None:
    rep = sub.add_parser(
        "report",
        parents=[common],
        help="write the Markdown/PNG/JSON reports for a robot",
        epilog=_EXAMPLES["report"] + "\n" + _EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    rep.add_argument("--out", default="reports", help="output folder (default: reports/)")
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
        type=_angle,
        nargs="+",
        default=None,
        metavar="PHI",
        help="initial wheel shaft angles [rad], one per wheel (default: zeros)",
    )
    rep.add_argument(
        "--design-full",
        action="store_true",
        help="design studies at full size: 1000 wheel-angle draws per case, 12 x 12 maps of "
        "100 draws per cell, Sobol' indices from N = 1024 (default: 64 draws, 5 x 5 maps of "
        "24 draws, N from 128, within the report's minute on 2 cores)",
    )
    rep.add_argument(
        "--jobs",
        type=_jobs,
        default=None,
        metavar="N",
        help="processes for the independent analyses and the figures (default: every core; "
        "the files are the same for any N)",
    )
    rep.add_argument(
        "--skip",
        type=_section_list,
        default=[],
        metavar="SECTIONS",
        help="optional reports to leave out, comma-separated, among "
        + ", ".join(REPORT_SECTIONS)
        + " (the model, open-loop, switching and perturbation reports are always written)",
    )
    rep.add_argument(
        "--format",
        type=_format_list,
        default=["png"],
        metavar="FORMATS",
        dest="formats",
        help="figure formats, comma-separated, among png (150 dpi) and svg; the reports "
        "link the first (default: png)",
    )


def _sweep_arguments(sub: Any, common: argparse.ArgumentParser) -> None:
    swp = sub.add_parser(
        "sweep",
        parents=[common],
        help="run a study of many simulations (TOML) into a CSV or Parquet table",
        epilog=_EXAMPLES["sweep"] + "\n" + _EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    swp.add_argument("study", help="study file (TOML: defaults, grid, random wheel angles)")
    swp.add_argument("--out", required=True, help="results file, .csv or .parquet (resumable)")
    where = swp.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local worker processes")
    where.add_argument(
        "--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786"
    )
    swp.add_argument(
        "--retry-failed", action="store_true", help="run again the tasks that failed before"
    )
    swp.add_argument(
        "--checkpoint",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="seconds between writes of --out while the sweep runs (default 10)",
    )


def _lmi_arguments(sub: Any, common: argparse.ArgumentParser) -> None:
    lmi = sub.add_parser(
        "lmi",
        parents=[common],
        help="LMI certificates (linear models, and contraction of every mode on a velocity "
        "box); exit 0 only when every check passes",
        epilog=_EXAMPLES["lmi"] + "\n" + _EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    lmi.add_argument("--json", default=None, help="write the results as JSON to this file")
    lmi.add_argument(
        "--solver",
        default="CLARABEL",
        choices=["CLARABEL", "SCS"],
        help="the conic solver of the LMIs (default CLARABEL; SCS goes through cvxpy)",
    )
    lmi.add_argument(
        "--min-decay-rate",
        type=_rate,
        default=0.0,
        metavar="ALPHA",
        help="smallest acceptable certified decay rate [1/s] (default 0: any)",
    )
    lmi.add_argument(
        "--u-max",
        type=_voltage,
        default=U_MAX,
        help=f"motor voltage limit of the operating envelope [V] (default {U_MAX:g})",
    )


class _Terminated(BaseException):
    """Raised by the SIGTERM handler so that every ``finally`` and ``__exit__`` runs."""


#: Signals received. One that lands in a finalizer or in a ctypes callback of llvmlite (numba
#: compiling or loading the simulator core) cannot raise there (the exception would be printed
#: and ignored): it is delivered again a moment later, and every progress point
#: (:func:`_check_signals`) raises for it too.
_PENDING: list[int] = []


def _raise_for(signum: int) -> None:
    if signum == signal.SIGTERM:
        raise _Terminated
    raise KeyboardInterrupt


def _in_unraisable_context(frame: FrameType | None) -> bool:
    """Whether an exception raised in ``frame`` would be swallowed: a finalizer (``__del__``)
    or one of llvmlite's ctypes callbacks (numba compiling or loading the core)."""
    depth = 0
    while frame is not None and depth < 40:
        code = frame.f_code
        if code.co_name == "__del__" or "llvmlite" in code.co_filename:
            return True
        frame, depth = frame.f_back, depth + 1
    return False


def _on_signal(signum: int, frame: FrameType | None) -> None:
    _PENDING.append(signum)
    if _in_unraisable_context(frame):
        # raising here would be printed and ignored: deliver the signal again in a moment
        import os
        import threading

        timer = threading.Timer(0.05, os.kill, (os.getpid(), signum))
        timer.daemon = True
        timer.start()
        return
    _raise_for(signum)


def _check_signals() -> None:
    """Raise for a signal whose first raise was swallowed (see :data:`_PENDING`)."""
    if _PENDING:
        _raise_for(_PENDING[0])


def _error(message: str) -> None:
    print(f"omni-analysis: error: {message}", file=sys.stderr)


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
        _PENDING.clear()
        previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, _on_signal)
        # a process started in the background inherits SIGINT ignored: Ctrl-C must still clean up
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_signal)
    except ValueError:  # not the main thread: leave signals alone
        pass
    try:
        return _dispatch(args)
    except KeyboardInterrupt:
        print(f"omni-analysis: interrupted; {_partial(args)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except _Terminated:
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
        _error(str(exc) if isinstance(exc, ValueError) else f"cannot read {args.params}: {exc}")
        return EXIT_USAGE
    if args.command == "identify":
        from .identify import run as identify

        return identify(args, params, _error)
    if args.command == "fmu":
        from .fmu import run as fmu

        return fmu(args, params, _error)
    run = {"report": _report, "lmi": _lmi, "sweep": _sweep}[args.command]
    return run(args, params)


def _progress(quiet: bool) -> Callable[[str], None]:
    """Progress lines on stderr (none when quiet); each is also a point where a signal that
    was swallowed takes effect."""

    def say(msg: str) -> None:
        _check_signals()
        if not quiet:
            print(f"omni-analysis: {msg} ...", file=sys.stderr, flush=True)

    return say


def _warm_up(params: Any, say: Callable[[str], None]) -> None:
    """Load the compiled simulator core (compile it, the first time on a machine) before the
    work starts, so that Ctrl-C during the work interrupts it at once."""
    import warnings

    import numpy as np

    from ..simulation import CoreCompileWarning, compiled_core_is_cached, simulate

    if not compiled_core_is_cached():
        say("compiling the simulator core for this machine (once, about a minute)")
    with warnings.catch_warnings():  # said above, in the command's own words
        warnings.filterwarnings("ignore", category=CoreCompileWarning)
        simulate(params, np.zeros(params.n_wheels), 1e-3)
    _check_signals()


#: seconds to reach a Dask scheduler before ``--scheduler`` is reported unreachable
SCHEDULER_TIMEOUT_S = 10.0


def _dask_client(address: str) -> Any:
    """A client of the scheduler at ``address``, or None (the error printed)."""
    try:
        from distributed import Client
    except ImportError:
        _error("--scheduler needs Dask: pip install 'omni_analysis[dask]'")
        return None
    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        _error(
            f"--scheduler {address}: no Dask scheduler answered within "
            f"{SCHEDULER_TIMEOUT_S:g} s ({why[:200]}); is it running, and is the address "
            "(tcp://host:port) right?"
        )
        return None


def _quiet_dask_logs() -> None:
    """Silence every log record from here on (the process is ending: Dask's and tornado's
    loggers, whose levels Dask's configuration sets one by one, have nothing to add)."""
    import logging

    logging.disable(logging.CRITICAL)


def _sweep(args: argparse.Namespace, params: Any) -> int:
    from ..sweep.runner import run_sweep
    from ..sweep.tasks import load_study, normalise_tasks

    # a controller factory 'module:function' may live beside the study file or in the current
    # folder, as `python -m` would find it (worker processes inherit the path)
    for folder in (str(Path.cwd()), str(Path(args.study).resolve().parent)):
        if folder not in sys.path:
            sys.path.insert(0, folder)
    try:
        tasks = load_study(args.study, params)
        normalise_tasks(tasks, params)  # every task valid before anything runs
        if args.workers is not None and not 1 <= args.workers <= 512:
            raise ValueError(f"--workers must be from 1 to 512; got {args.workers}")
        out = Path(args.out)
        if out.suffix.lower() not in (".csv", ".parquet"):
            raise ValueError(f"--out must end in .csv or .parquet; got {args.out!r}")
        if not out.parent.is_dir():
            raise ValueError(f"the folder of --out does not exist: {out.parent}")
    except ValueError as exc:
        _error(str(exc))
        return EXIT_USAGE
    client = None
    if args.scheduler is not None:  # reached (or not) before the core is compiled
        client = _dask_client(args.scheduler)
        if client is None:
            return EXIT_USAGE
    _warm_up(params, _progress(args.quiet))
    try:
        df = run_sweep(
            tasks,
            robot=params,
            executor=None if client is None else client.get_executor(),
            workers=args.workers,
            out=out,
            progress=None if not args.quiet else False,
            retry_failed=args.retry_failed,
            checkpoint_s=args.checkpoint,
        )
    except ValueError as exc:
        _error(str(exc))
        return EXIT_USAGE
    except OSError as exc:
        _error(f"cannot write {out}: {exc}")
        return EXIT_IO
    except BaseException:
        if client is not None:  # interrupted: Dask's and tornado's logs of the torn-down
            _quiet_dask_logs()  # connections are not the user's news (one line is)
        raise
    finally:
        if client is not None:
            client.close()
    info = df.attrs["sweep"]
    if not args.quiet:
        rate = info["runs_per_s"]
        print(
            f"{info['tasks']} tasks: {info['ok']} ok, {info['failed']} failed, "
            f"{info['reused']} reused from {out}; {info['ran']} run in {info['elapsed_s']:.1f} s"
            + (f" ({rate:.1f} runs/s)" if rate == rate else "")
        )
    if info["failed"]:
        first = df.loc[df["status"] == "failed"].iloc[0]
        _error(f"{info['failed']} task(s) failed, e.g. {first['task_id']}: {first['error']}")
        return EXIT_FAILED
    return EXIT_OK


def _report(args: argparse.Namespace, params: Any) -> int:
    from ..reporting.build import check_report_wheels, report_folder, write_reports
    from ..reporting.safe_output import OutputWriteError, UnsafeOutputError
    from ..reporting.sections import report_files

    if args.wheel_angles is not None and len(args.wheel_angles) != params.n_wheels:
        _error(f"--wheel-angles needs {params.n_wheels} angles; got {len(args.wheel_angles)}")
        return EXIT_USAGE
    try:
        check_report_wheels(params)
    except ValueError as exc:
        _error(str(exc))
        return EXIT_USAGE
    say = _progress(args.quiet)
    try:
        # refuse an unsafe or unwritable output before anything is computed (staging once
        # and cleaning up again), then load the simulator core
        folder = report_folder(args.out, force=args.force)
        folder.check(report_files(args.cases, args.skip, args.formats))
        with folder:
            pass
        _warm_up(params, say)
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
        _error(str(exc))
        return EXIT_USAGE
    except OSError as exc:  # OutputWriteError and any other I/O failure
        _error(str(exc) if isinstance(exc, OutputWriteError) else f"I/O failure: {exc}")
        return EXIT_IO
    except (ValueError, ArithmeticError, RuntimeError) as exc:
        _error(f"the analysis could not finish: {type(exc).__name__}: {exc}")
        return EXIT_FAILED
    if not args.quiet:
        for f in files:
            print(f"wrote {f}")
    return EXIT_OK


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


def _lmi(args: argparse.Namespace, params: Any) -> int:
    import json

    from ..certify.stability import check_lmi_wheels, stability_checks
    from ..reporting.safe_output import OutputWriteError, write_text_atomic
    from ..reporting.stability_json import stability_summary
    from ..reporting.summary import strict_json

    try:
        check_lmi_wheels(params)
    except ValueError as exc:
        _error(str(exc))
        return EXIT_USAGE
    target = None
    if args.json:
        try:
            target = _json_target(args.json, args.force)
        except ValueError as exc:
            _error(str(exc))
            return EXIT_USAGE
        except OSError as exc:
            _error(str(exc))
            return EXIT_IO
    try:
        checks = stability_checks(
            params, min_decay_rate=args.min_decay_rate, solver=args.solver, u_max=args.u_max
        )
    except ValueError as exc:
        _error(f"the analysis could not finish: {exc}")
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
            _error(str(exc) if isinstance(exc, OutputWriteError) else f"I/O failure: {exc}")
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
