"""Sweeps: thousands of simulations from a table of tasks, on any executor.

What it offers:

- :func:`run_sweep` — run a task table (list of dicts or a DataFrame) serially, on a local
  process pool (``workers=``) or on any :class:`concurrent.futures.Executor`, such as a Dask
  cluster's ``distributed.Client(...).get_executor()``; one summary row per task in a pandas
  DataFrame (switch and sliding counts, sliding time, pose-error statistics, ripple),
  written to CSV or Parquet as it goes, resumable (a re-run into the same file runs only the
  tasks it lacks), with a progress bar; a failing task is a row with its error.
- :func:`run_task` — one task's simulations and measures (what the workers run).
- :func:`load_study`, :func:`expand_study` — study files (TOML): defaults, a cartesian grid
  and seeded random wheel angles (``omni-analysis sweep study.toml``).
- :func:`normalise_tasks` — validation, ids and the definition hash a resume compares.
"""

from .runner import run_sweep, run_task
from .store import read_results, write_results
from .tasks import TASK_KEYS, expand_study, load_study, normalise_tasks, reference_of

__all__ = [
    "TASK_KEYS",
    "expand_study",
    "load_study",
    "normalise_tasks",
    "read_results",
    "reference_of",
    "run_sweep",
    "run_task",
    "write_results",
]
