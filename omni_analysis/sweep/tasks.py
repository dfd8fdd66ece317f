"""Tasks of a sweep: validation, identity (a hash of the definition) and study files.

A task is a plain mapping, so that a table of them is a list of dicts, a pandas DataFrame or a
TOML file. Keys (all optional but ``case`` or ``reference``):

``task_id``
    Unique name of the task in its sweep (default: its position, ``"task-00001"``).
``case`` or ``reference``
    The paper's case (1 or 2), or ``{"kind": "circle", "radius", "alpha", "beta", "phase",
    "theta0", "center"}`` / ``{"kind": "line", "start", "rate"}``.
``t_final``
    Length [s] (default: one period of a circle, else 10 s).
``wheel_angles``
    Initial shaft angles [rad] (default zeros).
``params``
    Overrides of the base robot's parameters (e.g. ``{"D_in": 0.18}``).
``reset``, ``sliding``
    As :func:`~omni_analysis.simulate`.
``controller``
    None (open loop: the detailed against the average model under the average model's
    inverse dynamics), ``"average"`` / ``"switching"`` (a computed-torque controller in the
    loop, from ``offset`` metres off the reference, with ``dt``: sample time [s], None for
    continuous), or a factory of the user's controller, ``"module:function"`` (in the API also
    the function itself): ``factory(robot, reference)`` returns a controller as
    :func:`~omni_analysis.simulate` takes it, added to the reference's feedforward, from
    ``offset`` metres off; each with ``saturation`` [V].
``max_steps``, ``max_events``
    The simulations' budgets (:func:`~omni_analysis.simulate`): a task that exceeds them fails
    with its error recorded, and the sweep goes on.
"""

from __future__ import annotations

import hashlib
import importlib
import itertools
import json
import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._repr import shown
from ..model.parameters import RobotParameters
from ..model.references import CircleReference, LineReference, Reference, paper_case

__all__ = ["TASK_KEYS", "load_study", "normalise_tasks", "reference_of", "task_hash"]

TASK_KEYS = (
    "task_id",
    "case",
    "reference",
    "t_final",
    "wheel_angles",
    "params",
    "reset",
    "sliding",
    "controller",
    "dt",
    "offset",
    "saturation",
    "max_steps",
    "max_events",
)
MAX_TASKS = 1_000_000
_DEFAULTS: dict[str, Any] = {
    "reset": "continuous",
    "sliding": "equivalent",
    "controller": None,
    "dt": None,
    "offset": 0.05,
    "saturation": None,
    "max_steps": 500_000,
    "max_events": 100_000,
}


def reference_of(task: Mapping[str, Any]) -> Reference:
    """The reference motion of a (normalised) task.

    Parameters
    ----------
    task : mapping
        A task from :func:`normalise_tasks`.

    Returns
    -------
    Reference
        The paper's case, or the circle or line the task describes.

    Examples
    --------
    >>> from omni_analysis.sweep import reference_of
    >>> reference_of({"case": 2}).name
    'case 2'
    """
    if task.get("case") is not None:
        return paper_case(int(task["case"]))
    spec = dict(task["reference"])
    kind = spec.pop("kind", None)
    if kind == "circle":
        return CircleReference(**spec)
    if kind == "line":
        return LineReference(**spec)
    raise ValueError(f"reference kind must be 'circle' or 'line'; got {kind!r}")


def _number(task_id: str, key: str, value: Any, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"task {task_id}: {key} must be a number; got {value!r}")
    try:
        out = float(value)
    except OverflowError:  # an integer beyond any float
        out = math.inf
    if not math.isfinite(out) or (positive and out <= 0.0):
        kind = "finite and positive" if positive else "finite"
        raise ValueError(f"task {task_id}: {key} must be {kind}; got {shown(value)}")
    return out


#: the computed-torque controllers a task can name without a factory
BUILT_IN_CONTROLLERS = ("average", "switching")


def _controller_spec(tid: str, controller: Any) -> str | None:
    """None, a built-in controller's name, or ``"module:function"`` of an importable factory.

    A factory (a callable given in the API is stored by its module and name, so that the task
    goes to worker processes as plain data) is imported now, so that a task naming one that
    does not exist fails before anything runs.
    """
    if controller is None or controller in BUILT_IN_CONTROLLERS:
        return controller
    if callable(controller) and not isinstance(controller, str):
        module = getattr(controller, "__module__", None)
        name = getattr(controller, "__qualname__", "")
        if not module or "<" in name:
            raise ValueError(
                f"task {tid}: a controller factory must be a module-level function (it is "
                f"sent to worker processes by name); got {controller!r}"
            )
        controller = f"{module}:{name}"
    if not isinstance(controller, str) or ":" not in controller:
        raise ValueError(
            f"task {tid}: controller must be None, 'average', 'switching' or a factory "
            f"'module:function' (factory(robot, reference) -> controller); got {controller!r}"
        )
    try:
        controller_factory(controller)
    except ValueError as exc:
        raise ValueError(f"task {tid}: {exc}") from exc
    return controller


def controller_factory(spec: str) -> Any:
    """The factory ``"module:function"`` names, imported.

    Parameters
    ----------
    spec : str
        ``"package.module:function"`` (a dotted name after the colon reaches into a class).

    Returns
    -------
    callable
        ``factory(robot, reference) -> controller`` (a callable ``k(t, x)`` or a
        python-control system, as :func:`~omni_analysis.simulate` takes).
    """
    module_name, _, attr = spec.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except Exception as exc:  # ImportError, or the module failing as it is imported
        raise ValueError(
            f"controller {spec!r}: cannot import module {module_name!r} "
            f"({type(exc).__name__}: {exc})"
        ) from exc
    for part in attr.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            raise ValueError(f"controller {spec!r}: module {module_name!r} has no {attr!r}")
    if not callable(obj):
        raise ValueError(f"controller {spec!r}: {attr!r} is not callable")
    return obj


def _check(task: dict[str, Any], base: RobotParameters) -> dict[str, Any]:
    """Validate one task in place (with defaults filled in) and return it."""
    tid = task["task_id"]
    unknown = set(task) - set(TASK_KEYS)
    if unknown:
        raise ValueError(f"task {tid}: unknown key(s) {sorted(unknown)}; expected {TASK_KEYS}")
    if (task.get("case") is None) == (task.get("reference") is None):
        raise ValueError(f"task {tid}: give exactly one of 'case' (1 or 2) and 'reference'")
    for key, value in _DEFAULTS.items():
        task.setdefault(key, value)
    try:
        params = base.replace(**dict(task.get("params") or {}))
        ref = reference_of(task)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"task {tid}: {exc}") from exc
    task["params"] = dict(task.get("params") or {})
    if task.get("t_final") is None:
        period = getattr(ref, "period", math.inf)
        task["t_final"] = float(period) if math.isfinite(period) else 10.0
    task["t_final"] = _number(tid, "t_final", task["t_final"], positive=True)
    if task["t_final"] > 3600.0:
        raise ValueError(f"task {tid}: t_final must be at most 3600 s; got {task['t_final']!r}")
    phi = task.get("wheel_angles")
    try:
        phi = np.zeros(params.n_wheels) if phi is None else np.asarray(phi, dtype=float)
    except (TypeError, ValueError, OverflowError):
        phi = np.full(1, np.nan)  # not numbers: refused below, naming the key
    if phi.shape != (params.n_wheels,) or not np.all(np.isfinite(phi)):
        raise ValueError(
            f"task {tid}: wheel_angles must be {params.n_wheels} finite angles [rad]; "
            f"got {task.get('wheel_angles')!r}"
        )
    task["wheel_angles"] = [float(a) for a in phi]
    if task["reset"] not in ("continuous", "impact"):
        raise ValueError(f"task {tid}: reset must be 'continuous' or 'impact'")
    if task["sliding"] not in ("equivalent", "filippov"):
        raise ValueError(f"task {tid}: sliding must be 'equivalent' or 'filippov'")
    task["controller"] = _controller_spec(tid, task["controller"])
    factory = task["controller"] not in (None, *BUILT_IN_CONTROLLERS)
    if task["dt"] is not None and factory:
        raise ValueError(
            f"task {tid}: dt is the sample time of the built-in controllers; the controller "
            f"{task['controller']!r} carries its own (a python-control system's dt)"
        )
    if task["dt"] is not None:
        task["dt"] = _number(tid, "dt", task["dt"], positive=True)
    if task["saturation"] is not None:
        task["saturation"] = _number(tid, "saturation", task["saturation"], positive=True)
    task["offset"] = _number(tid, "offset", task["offset"])
    for key in ("max_steps", "max_events"):
        value = task[key]
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"task {tid}: {key} must be a positive integer; got {value!r}")
        task[key] = int(value)
    return task


def task_hash(task: Mapping[str, Any], base: RobotParameters) -> str:
    """A short hash of what a task computes (its definition and the base robot).

    Parameters
    ----------
    task : mapping
        A normalised task.
    base : RobotParameters
        The robot its ``params`` override.

    Returns
    -------
    str
        16 hex digits; equal hashes mean equal results.
    """
    body = {k: v for k, v in task.items() if k != "task_id"}
    text = json.dumps([body, base.to_dict()], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def normalise_tasks(
    tasks: Iterable[Mapping[str, Any]] | Any, base: RobotParameters
) -> list[dict[str, Any]]:
    """Validated copies of ``tasks`` with defaults, ids and hashes (``task_hash`` key).

    Parameters
    ----------
    tasks : iterable of mapping or pandas.DataFrame
        The task table (a DataFrame's rows are taken as mappings; NaN means absent).
    base : RobotParameters
        The robot the tasks' ``params`` override.

    Returns
    -------
    list of dict
        One dict per task, in order.
    """
    if hasattr(tasks, "to_dict") and hasattr(tasks, "columns"):
        rows = [
            {k: v for k, v in r.items() if not (isinstance(v, float) and math.isnan(v))}
            for r in tasks.to_dict(orient="records")
        ]
    else:
        rows = [dict(t) for t in tasks]
    if not rows:
        raise ValueError("the sweep has no tasks")
    if len(rows) > MAX_TASKS:
        raise ValueError(f"at most {MAX_TASKS} tasks per sweep; got {len(rows)}")
    out, seen = [], set()
    for k, row in enumerate(rows):
        if not isinstance(row, dict):
            raise ValueError(f"task {k} must be a mapping of task keys; got {type(row).__name__}")
        row.setdefault("task_id", f"task-{k + 1:05d}")
        row["task_id"] = str(row["task_id"])
        if row["task_id"] in seen:
            raise ValueError(f"task_id {row['task_id']!r} appears twice")
        seen.add(row["task_id"])
        task = _check(row, base)
        task["task_hash"] = task_hash(task, base)
        out.append(task)
    return out


def _set(task: dict[str, Any], key: str, value: Any) -> None:
    if key.startswith("params."):
        task.setdefault("params", {})
        task["params"] = {**task["params"], key.split(".", 1)[1]: value}
    else:
        task[key] = value


def _table(study: Mapping[str, Any], key: str) -> dict[str, Any]:
    value = study.get(key) or {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{key} must be a table (key = value pairs); got {type(value).__name__}")
    return dict(value)


def _whole(value: Any, name: str, most: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= most:
        raise ValueError(f"{name} must be a whole number from 0 to {most}; got {value!r}")
    return int(value)


def _grid_tasks(
    defaults: dict[str, Any],
    grid: dict[str, Any],
    count: int,
    seed: int,
    base: RobotParameters,
) -> list[dict[str, Any]]:
    """Every grid point, ``count`` times with random wheel angles (once without)."""
    keys = list(grid)
    rng = np.random.default_rng(seed)
    tasks: list[dict[str, Any]] = []
    for g, values in enumerate(itertools.product(*(grid[k] for k in keys))):
        point = dict(defaults)
        for key, value in zip(keys, values, strict=True):
            _set(point, key, value)
        overrides = point.get("params") or {}
        if not isinstance(overrides, Mapping):
            raise ValueError(f"params must be a table of robot fields; got {overrides!r}")
        try:
            params = base.replace(**dict(overrides))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"grid point g{g:04d}: params: {exc}") from exc
        period = 2.0 * params.sector_width
        for r in range(count or 1):
            task = dict(point, task_id=f"g{g:04d}-r{r:05d}" if count else f"g{g:04d}")
            if count:
                task["wheel_angles"] = rng.uniform(0.0, period, params.n_wheels).tolist()
            tasks.append(task)
    return tasks


def expand_study(study: Mapping[str, Any], base: RobotParameters) -> list[dict[str, Any]]:
    """The tasks of a study: ``defaults``, a cartesian ``grid`` and ``random`` draws.

    Parameters
    ----------
    study : mapping
        ``{"seed": int, "defaults": {...}, "grid": {key: [values]}, "random": {"count": n,
        "wheel_angles": "period"}, "tasks": [{...}]}``: every grid point (dotted keys such as
        ``"params.D_in"`` set parameters) is run ``count`` times with wheel angles drawn
        uniformly on one period of the contact law (``[0, 4 pi / switches_per_turn)``), from
        ``seed``; explicit ``tasks`` are added as given.
    base : RobotParameters
        The robot (its wheel count and sector width size the draws).

    Returns
    -------
    list of dict
        The tasks, not yet normalised.
    """
    known = {"seed", "defaults", "grid", "random", "tasks", "name"}
    if not isinstance(study, Mapping):
        raise ValueError(f"a study must be a table of {sorted(known)}; got {type(study).__name__}")
    unknown = set(study) - known
    if unknown:
        raise ValueError(f"unknown study key(s) {sorted(unknown)}; expected {sorted(known)}")
    defaults = _table(study, "defaults")
    grid = _table(study, "grid")
    explicit = study.get("tasks") or []
    if not isinstance(explicit, list) or not all(isinstance(t, Mapping) for t in explicit):
        raise ValueError("tasks must be a list of tables ([[tasks]] in TOML)")
    for key in grid:
        if not isinstance(grid[key], list) or not grid[key]:
            raise ValueError(f"grid key {key!r} must list at least one value")
    random = _table(study, "random")
    count = _whole(random.pop("count", 0), "random.count", MAX_TASKS)
    what = random.pop("wheel_angles", "period")
    if random or what != "period":
        raise ValueError("random must be {count = n, wheel_angles = 'period'}")
    seed = _whole(study.get("seed", 0), "seed", 2**63 - 1)
    points = math.prod(len(v) for v in grid.values())
    if points * max(count, 1) > MAX_TASKS:
        raise ValueError(
            f"the study expands to {points * max(count, 1)} tasks ({points} grid points x "
            f"{max(count, 1)}); at most {MAX_TASKS} are allowed"
        )
    generated = (
        bool(grid or count or defaults) or not explicit
    )  # not an empty point beside [[tasks]]
    tasks = _grid_tasks(defaults, grid, count, seed, base) if generated else []
    tasks += [dict(t) for t in study.get("tasks") or []]
    return tasks


def load_study(path: str | Path, base: RobotParameters) -> list[dict[str, Any]]:
    """Read a study file (TOML) and expand it into tasks (:func:`expand_study`).

    Parameters
    ----------
    path : str or Path
        The study file.
    base : RobotParameters
        The robot.

    Returns
    -------
    list of dict
        The tasks, not yet normalised.
    """
    try:
        study = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except RecursionError as exc:
        raise ValueError(f"study file {path} nests lists or tables too deep to read") from exc
    except OSError as exc:
        raise ValueError(f"cannot read the study file {path}: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"study file {path} is not UTF-8 text (TOML files are): byte "
            f"{exc.object[exc.start]:#04x} at offset {exc.start}; save it as UTF-8"
        ) from exc
    except ValueError as exc:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise ValueError(f"study file {path} is not valid TOML: {exc}") from exc
    return expand_study(study, base)
