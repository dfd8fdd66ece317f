"""``omni-analysis sweep``: a study of many simulations (TOML) into a CSV or Parquet table,
on local processes or a Dask cluster, resumable."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ._common import EXIT_FAILED, EXIT_IO, EXIT_OK, EXIT_USAGE, MAX_JOBS, progress, warm_up

__all__ = ["DESCRIPTION", "EXAMPLES", "HELP", "SCHEDULER_TIMEOUT_S", "add_arguments", "run"]

EXAMPLES = """examples:
  omni-analysis sweep examples/study.toml --workers 2 --out results.csv
      (examples/study.toml: a grid, random wheel angles and defaults, commented)
"""

#: seconds to reach a Dask scheduler before ``--scheduler`` is reported unreachable
SCHEDULER_TIMEOUT_S = 10.0


def _dask_client(address: str, error: Callable[[str], None]) -> Any:
    """A client of the scheduler at ``address``, or None (the error printed)."""
    try:
        from distributed import Client
    except ImportError:
        error("--scheduler needs Dask: pip install 'omni_analysis[dask]'")
        return None
    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        error(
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


#: the sub-command's line in ``omni-analysis --help``
HELP = "run a study of many simulations (TOML) into a CSV or Parquet table"
#: the first paragraph of ``omni-analysis sweep --help`` (None: none)
DESCRIPTION = None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``sweep`` sub-command's own arguments (:mod:`omni_analysis.cli` makes its parser
    from :data:`HELP`, :data:`DESCRIPTION` and :data:`EXAMPLES`, with the shared options).

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    Returns
    -------
    None
    """
    parser.add_argument("study", help="study file (TOML: defaults, grid, random wheel angles)")
    parser.add_argument("--out", required=True, help="results file, .csv or .parquet (resumable)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local worker processes")
    where.add_argument(
        "--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786"
    )
    parser.add_argument(
        "--retry-failed", action="store_true", help="run again the tasks that failed before"
    )
    parser.add_argument(
        "--checkpoint",
        type=float,
        default=10.0,
        metavar="SECONDS",
        help="seconds between writes of --out while the sweep runs (default 10)",
    )


def run(args: argparse.Namespace, params: Any, error: Callable[[str], None]) -> int:
    """Run ``omni-analysis sweep``; returns the exit code.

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
        if args.workers is not None and not 1 <= args.workers <= MAX_JOBS:
            raise ValueError(f"--workers must be from 1 to {MAX_JOBS}; got {args.workers}")
        out = Path(args.out)
        if out.suffix.lower() not in (".csv", ".parquet"):
            raise ValueError(f"--out must end in .csv or .parquet; got {args.out!r}")
        if not out.parent.is_dir():
            raise ValueError(f"the folder of --out does not exist: {out.parent}")
    except ValueError as exc:
        error(str(exc))
        return EXIT_USAGE
    client = None
    if args.scheduler is not None:  # reached (or not) before the core is compiled
        client = _dask_client(args.scheduler, error)
        if client is None:
            return EXIT_USAGE
    warm_up(params, progress(args.quiet))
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
        error(str(exc))
        return EXIT_USAGE
    except OSError as exc:
        error(f"cannot write {out}: {exc}")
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
        error(f"{info['failed']} task(s) failed, e.g. {first['task_id']}: {first['error']}")
        return EXIT_FAILED
    return EXIT_OK
