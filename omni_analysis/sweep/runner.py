"""Running a sweep: one task's simulations and summary, many tasks on an executor.

The tasks run in chunks through :func:`omni_analysis._parallel.run_chunked` (the design
studies' cells use the same machinery).

:func:`run_task` is a module-level function of plain data (picklable), so any
:class:`concurrent.futures.Executor` runs it: serial, a process pool, or a Dask cluster
(``distributed.Client(...).get_executor()``).
"""

from __future__ import annotations

import functools
import json
import math
import os
import sys
import time
from collections.abc import Iterable, Mapping
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from .._parallel import chunk_size, run_chunked
from ..control.tracking import computed_torque
from ..model.parameters import RobotParameters
from ..model.references import inverse_dynamics_input
from ..simulation import Budgets
from ..simulation.driver import simulate
from ..studies.closed_loop import pose_error
from ..studies.design_radius import lever_arm_drift
from ..studies.open_loop import average_run, open_loop_study
from .store import read_results, results_lock, write_results
from .tasks import BUILT_IN_CONTROLLERS, controller_factory, normalise_tasks, reference_of

__all__ = ["chunk_size", "run_sweep", "run_task", "run_tasks"]

_AXES = ("x", "y", "theta")
_VEL = ("vx", "vy", "omega")


def _vector(row: dict[str, Any], name: str, values: Iterable[float], axes: tuple[str, ...]) -> None:
    for axis, v in zip(axes, values, strict=True):
        row[f"{name}_{axis}"] = float(v)


#: average-model runs a process keeps: tasks that differ only in their wheel angles (a
#: Monte-Carlo over them) share one run, since the average model does not depend on them
AVERAGE_RUNS_KEPT = 8


@functools.lru_cache(maxsize=AVERAGE_RUNS_KEPT)
def _shared_average(
    robot: RobotParameters, reference: Any, t_final: float, max_steps: int, max_events: int
) -> Any:
    return average_run(robot, reference, t_final, max_steps=max_steps, max_events=max_events)


def _open_loop(task: Mapping[str, Any], robot: RobotParameters) -> dict[str, Any]:
    ref = reference_of(task)
    budgets = (task["max_steps"], task["max_events"])
    st = open_loop_study(
        robot,
        ref,
        t_final=task["t_final"],
        wheel_angles=task["wheel_angles"],
        reset=task["reset"],
        sliding=task["sliding"],
        max_steps=task["max_steps"],
        max_events=task["max_events"],
        average=_shared_average(robot, ref, float(task["t_final"]), *budgets),
    )
    det = st.detailed
    row: dict[str, Any] = {"n_events": len(det.events), "n_switches": sum(st.switch_counts)}
    for i, c in enumerate(st.switch_counts):
        row[f"switches_{i + 1}"] = int(c)
    row["n_sliding"] = len(det.sliding)
    row["sliding_time"] = float(sum(s.duration for s in det.sliding))
    _vector(row, "pose_error_max", st.pose_error_max, _AXES)
    _vector(row, "pose_error_rms", st.pose_error_rms, _AXES)
    _vector(row, "final_pose_error", st.final_pose_error, _AXES)
    _vector(row, "velocity_ripple_rms", st.velocity_ripple_rms, _VEL)
    row["position_error_max"] = float(np.hypot(*st.pose_error_max[:2]))
    drift = lever_arm_drift(det)
    for i, d in enumerate(drift):
        row[f"lever_arm_drift_{i + 1}"] = float(d)
    row["lever_arm_drift_max"] = float(drift.max())
    return row


class ControllerError(RuntimeError):
    """A user's controller (or its factory) failed in a task: the row says which and why."""

    def __init__(self, spec: str, what: str, cause: BaseException) -> None:
        super().__init__(f"controller {spec!r}: {what}: {type(cause).__name__}: {cause}")


def _closed_loop(task: Mapping[str, Any], robot: RobotParameters) -> dict[str, Any]:
    ref = reference_of(task)
    x0 = ref.initial_state(task["wheel_angles"])
    x0[0] += task["offset"]
    spec = task["controller"]
    if spec in BUILT_IN_CONTROLLERS:
        ctrl, feedforward = computed_torque(robot, ref, model=spec, dt=task["dt"]), None
    else:  # the user's controller, on top of the reference's average-model feedforward
        try:
            ctrl = controller_factory(spec)(robot, ref)
        except Exception as exc:
            raise ControllerError(spec, "its factory failed", exc) from exc
        feedforward = ref
    grid = np.linspace(0.0, task["t_final"], round(task["t_final"] / 0.01) + 1)
    try:
        res = _closed_loop_run(robot, feedforward, ctrl, x0, grid, task)
    except Exception as exc:
        if spec in BUILT_IN_CONTROLLERS:
            raise
        raise ControllerError(spec, "the run failed", exc) from exc
    k = np.searchsorted(res.time, grid)
    e = pose_error(ref, grid, res.states[:, k])
    u_ff = inverse_dynamics_input(robot, ref)(grid)
    row: dict[str, Any] = {
        "n_events": len(res.events),
        "n_switches": sum(res.switch_counts),
        "n_sliding": len(res.sliding),
        "sliding_time": float(sum(s.duration for s in res.sliding)),
        "time_saturated": res.time_saturated,
        "voltage_ripple_rms": float(np.sqrt(np.mean((res.inputs[:, k] - u_ff) ** 2))),
    }
    for i, c in enumerate(res.switch_counts):
        row[f"switches_{i + 1}"] = int(c)
    _vector(row, "pose_error_max", np.abs(e).max(axis=1), _AXES)
    _vector(row, "pose_error_rms", np.sqrt(np.mean(e**2, axis=1)), _AXES)
    _vector(row, "final_pose_error", e[:, -1], _AXES)
    distance = np.hypot(e[0], e[1])
    row["position_error_max"] = float(distance.max())  # includes the initial offset
    # after the transient: the tracking error the controller holds, not the offset it starts at
    row["position_error_max_second_half"] = float(distance[grid >= 0.5 * task["t_final"]].max())
    return row


def _closed_loop_run(
    robot: RobotParameters,
    feedforward: Any,
    ctrl: Any,
    x0: np.ndarray,
    grid: np.ndarray,
    task: Mapping[str, Any],
) -> Any:
    return simulate(
        robot,
        feedforward,
        task["t_final"],
        initial_state=x0,
        controller=ctrl,
        saturation=task["saturation"],
        timepts=grid,
        reset=task["reset"],
        sliding=task["sliding"],
        budgets=Budgets(max_steps=task["max_steps"], max_events=task["max_events"]),
    )


def run_task(task: Mapping[str, Any], base: Mapping[str, Any]) -> dict[str, Any]:
    """Simulate one task and summarise it; a failure is a row with its error, not a raise.

    Parameters
    ----------
    task : mapping
        A normalised task (:func:`~omni_analysis.sweep.tasks.normalise_tasks`).
    base : mapping
        The base robot as :meth:`RobotParameters.to_dict` (plain data, for any executor).

    Returns
    -------
    dict
        ``task_id``, ``task_hash``, ``status`` (``"ok"`` or ``"failed"``), ``error``,
        ``elapsed_s``, the task's own settings (flattened) and the measures: event, switch
        and sliding counts, sliding time, pose-error max/RMS/final (detailed minus average in
        open loop, robot minus reference in closed loop), velocity ripple or voltage ripple
        and saturated time. In open loop also ``lever_arm_drift_1`` ... ``_N`` and
        ``lever_arm_drift_max`` [m] (:func:`~omni_analysis.studies.lever_arm_drift`, what
        explains the error's size). In closed loop also ``offset`` (the initial offset [m]) and
        ``position_error_max_second_half`` (the largest position error over the second half
        of the run [m], after the transient; ``position_error_max`` includes the offset). A
        reference and list-valued parameters are stored as JSON text.
    """
    t0 = time.perf_counter()
    row = _row_head(task)
    try:
        params = RobotParameters.from_dict(dict(base)).replace(**task["params"])
        measures = _closed_loop(task, params) if task["controller"] else _open_loop(task, params)
        row.update(status="ok", error="")
        row.update(measures)
    except Exception as exc:  # a task's failure is data: recorded, the sweep goes on
        row.update(status="failed", error=f"{type(exc).__name__}: {exc}")
    row["elapsed_s"] = time.perf_counter() - t0
    return row


def _row_head(task: Mapping[str, Any]) -> dict[str, Any]:
    """The start of every row: the task's id, hash and settings."""
    return {"task_id": task["task_id"], "task_hash": task["task_hash"], **_settings(task)}


def _settings(task: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "case": task.get("case"),
        "reference": None if task.get("reference") is None else _json(task["reference"]),
        "t_final": task["t_final"],
        "reset": task["reset"],
        "sliding": task["sliding"],
        "controller": task["controller"] or "open loop",
        "dt": task["dt"],
        "saturation": task["saturation"],
        "offset": task["offset"] if task["controller"] else None,
    }
    for i, a in enumerate(task["wheel_angles"]):
        out[f"wheel_angle_{i + 1}"] = a
    for key, value in sorted(task["params"].items()):
        out[f"param_{key}"] = value if not isinstance(value, (list, tuple)) else _json(value)
    return out


def _json(value: Any) -> str:
    """A setting that is not a scalar, as strict JSON text (one cell of the results table)."""
    return json.dumps(value, sort_keys=True, allow_nan=False)


def _progress(total: int, enabled: bool | None) -> Any:
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="sweep", file=sys.stderr)


def run_sweep(
    tasks: Iterable[Mapping[str, Any]] | Any,
    *,
    robot: RobotParameters | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    out: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    checkpoint_s: float = 10.0,
    retry_failed: bool = False,
) -> Any:
    """Run every task of a sweep and return one row per task as a pandas DataFrame.

    Parameters
    ----------
    tasks : iterable of mapping or pandas.DataFrame
        The task table (keys: :data:`~omni_analysis.sweep.tasks.TASK_KEYS`).
    robot : RobotParameters, optional
        The robot the tasks' ``params`` override (default: the paper's).
    executor : concurrent.futures.Executor, optional
        Where the tasks run: e.g. ``distributed.Client(...).get_executor()`` for a Dask
        cluster. Default: serial in this process, or a process pool with ``workers``.
    workers : int, optional
        Processes of a local pool (ignored with ``executor``).
    out : path, optional
        Results file (``.csv`` or ``.parquet``), written as tasks finish (every
        ``checkpoint_s`` seconds and at the end, atomically; also when interrupted).
        Re-running a sweep into the same file keeps its finished tasks (same ``task_id`` and
        definition) and runs only the others; a file that is not a sweep's results, or that
        holds tasks this sweep does not have, is refused and left as it is.
    progress : bool, optional
        A progress bar on stderr (default: when stderr is a terminal).
    checkpoint_s : float
        Seconds between writes of ``out``.
    retry_failed : bool
        Run again the tasks that failed in ``out`` (default: keep them as finished).

    Returns
    -------
    pandas.DataFrame
        One row per task, in task order; ``df.attrs["sweep"]`` holds the counts (``ok``,
        ``failed``, ``reused``, ``ran``), the wall time and the runs per second.

    Examples
    --------
    >>> from omni_analysis.sweep import expand_study, run_sweep
    >>> tasks = expand_study({"defaults": {"case": 1, "t_final": 1.0}, "random": {"count": 2}},
    ...                      RobotParameters.paper())
    >>> rows = run_sweep(tasks, progress=False)
    >>> len(rows), set(rows["status"])
    (2, {'ok'})
    """

    base = RobotParameters.paper() if robot is None else robot
    table = normalise_tasks(tasks, base)
    if workers is not None and (isinstance(workers, bool) or not 1 <= int(workers) <= 512):
        raise ValueError(f"workers must be an integer from 1 to 512; got {workers!r}")
    if not (math.isfinite(checkpoint_s) and checkpoint_s > 0):
        raise ValueError(f"checkpoint_s must be positive; got {checkpoint_s!r}")
    path = None if out is None else Path(out)
    with results_lock(path):  # a second sweep into the same file is refused before it runs
        return _run(path, table, base, executor, workers, progress, checkpoint_s, retry_failed)


def _run(
    path: Path | None,
    table: list[dict[str, Any]],
    base: RobotParameters,
    executor: Executor | None,
    workers: int | None,
    progress: bool | None,
    checkpoint_s: float,
    retry_failed: bool,
) -> Any:
    """The sweep itself, with the results file (if any) locked."""
    done = _finished(path, table, retry_failed)
    todo = [t for t in table if t["task_id"] not in done]
    rows: dict[str, dict[str, Any]] = dict(done)
    t_start = time.perf_counter()
    bar = _progress(len(todo), progress)
    last = [time.perf_counter()]

    def finished(row: dict[str, Any]) -> None:
        rows[row["task_id"]] = row
        if bar is not None:
            bar.update(1)
        if path is not None and time.perf_counter() - last[0] > checkpoint_s:
            write_results(path, _frame(rows, table))
            last[0] = time.perf_counter()

    try:
        run_chunked(
            run_tasks,
            todo,
            (base.to_dict(),),
            executor=executor,
            workers=workers,
            finished=lambda _task, row: finished(row),
            lost=lambda task: finished(_died(task)),
        )
    finally:
        if bar is not None:
            bar.close()
        if path is not None and rows:
            write_results(path, _frame(rows, table))
    df = _frame(rows, table)
    elapsed = time.perf_counter() - t_start
    failed = int((df["status"] == "failed").sum())
    df.attrs["sweep"] = {
        "tasks": len(table),
        "ran": len(todo),
        "reused": len(done),
        "ok": len(table) - failed,
        "failed": failed,
        "elapsed_s": elapsed,
        "runs_per_s": len(todo) / elapsed if elapsed > 0 and todo else math.nan,
    }
    return df


def run_tasks(tasks: list[dict[str, Any]], base: Mapping[str, Any]) -> list[dict[str, Any]]:
    """:func:`run_task` on a chunk of tasks (one submission to an executor).

    Parameters
    ----------
    tasks : list of mapping
        Normalised tasks.
    base : mapping
        The base robot as plain data.

    Returns
    -------
    list of dict
        Their rows, in order.
    """
    return [run_task(t, base) for t in tasks]


def _died(task: Mapping[str, Any]) -> dict[str, Any]:
    """The row of a task whose worker process died while running it."""
    row = _row_head(task)
    row.update(
        status="failed",
        error="WorkerDied: the process running this task died (killed by a signal, or out of "
        "memory); the other tasks went on",
        elapsed_s=math.nan,
    )
    return row


def _finished(
    path: Path | None, table: list[dict[str, Any]], retry_failed: bool
) -> dict[str, dict[str, Any]]:
    """Rows of ``path`` whose task is in ``table`` with the same definition."""
    if path is None or not path.exists():
        return {}
    old = read_results(path)
    wanted = {t["task_id"]: t["task_hash"] for t in table}
    foreign = [str(t) for t in old["task_id"] if str(t) not in wanted]
    if foreign:
        raise ValueError(
            f"{path} holds {len(foreign)} task(s) that are not in this sweep (e.g. "
            f"{foreign[0]!r}); re-running would drop them: write this sweep to another file"
        )
    keep: dict[str, dict[str, Any]] = {}
    for row in old.to_dict(orient="records"):
        tid = str(row["task_id"])
        if row["task_hash"] != wanted[tid]:
            raise ValueError(
                f"{path} holds task {tid!r} with another definition than this sweep's; "
                "write this sweep to another file (or give the task another task_id)"
            )
        if row["status"] == "failed" and retry_failed:
            continue
        keep[tid] = row
    return keep


def _frame(rows: Mapping[str, dict[str, Any]], table: list[dict[str, Any]]) -> Any:
    import pandas as pd

    ordered = [rows[t["task_id"]] for t in table if t["task_id"] in rows]
    return pd.DataFrame(ordered)
