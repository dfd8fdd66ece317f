"""Python side of the compiled core: packs a simulation into arrays, runs it, unpacks it."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ...model.parameters import RobotParameters
from .._hybrid import ModelSpec
from .._integrator import (
    _Settings,
    equivalent_radius_error,
    event_budget_error,
    runaway_error,
    runaway_speed,
    stuck_error,
    time_stops,
    underflow_error,
    work_budget_error,
    zeno_error,
)
from .._plant import _Plant
from ..errors import SimulationError
from ..events import EventTable
from ..inputs import InputSignal
from ..loop import (
    ControllerSamples,
    FeedbackLaw,
    SampledFeedback,
    checked_feedback,
    time_saturated,
)
from ..results import SimulationResult
from . import events as ev
from . import remove_cache
from .discrete import new_discrete_state, radii_at
from .kernels import CONSTANT, HARMONIC
from .kernels import HELD as HELD_INPUT
from .kernels import LINE as LINE_INPUT
from .kernels import SAMPLED as SAMPLED_INPUT
from .laws import (
    CONTINUOUS,
    EXTERNAL,
    I_BAD,
    I_BAD_OUTPUT,
    I_NC,
    LTI,
    SAMPLED,
    USER,
)
from .loop import S_PAUSE, new_loop_state, run, run_pausing
from .user_functions import (
    quiet_run,
)


def robot_arrays(plant: _Plant) -> tuple[np.ndarray, np.ndarray]:
    """``(prm, dirs)`` of a robot, as the kernels read them.

    Parameters
    ----------
    plant : _Plant
        The robot's precomputed data.

    Returns
    -------
    tuple of ndarray
        ``prm = (m, Iv, p0, p1, p2, R, D_in, D_out, sector_width)`` and ``dirs`` (N, 2).
    """
    p = plant.p
    prm = np.array([p.m, p.Iv, p.p0, p.p1, p.p2, p.R, p.D_in, p.D_out, plant.w], dtype=float)
    return prm, np.ascontiguousarray(plant.dirs, dtype=float)


def input_arrays(signal: InputSignal, N: int) -> tuple[object, ...] | None:
    """The compiled form of a built-in input, or None when it must stay in Python.

    Parameters
    ----------
    signal : InputSignal
        The normalised input.
    N : int
        Number of wheels.

    Returns
    -------
    tuple or None
        ``(kind, fpar, coef, K_acc, K_damp, K_cor, T, Us)`` for :func:`.kernels.input_at`.
    """
    spec = signal.builtin
    if spec is None:
        return None
    z3 = np.zeros((N, 3))
    fpar = np.zeros(6)
    coef, T, Us = z3, np.zeros(1), np.zeros((N, 1))
    gains: tuple[np.ndarray, ...] = (z3, z3, z3)
    name = spec[0]
    if name == "harmonic":
        kind = HARMONIC
        coef = np.ascontiguousarray(spec[1], dtype=float)
        fpar[0], fpar[1] = spec[2], spec[3]
    elif name == "line":
        kind = LINE_INPUT
        gains = tuple(np.ascontiguousarray(g, dtype=float) for g in spec[1])
        fpar[:3], fpar[3:] = spec[2], spec[3]
    elif name == "constant":
        kind = CONSTANT
        Us = np.ascontiguousarray(np.asarray(spec[1], dtype=float).reshape(N, 1))
    elif name in ("sampled", "held"):
        kind = SAMPLED_INPUT if name == "sampled" else HELD_INPUT
        T = np.ascontiguousarray(spec[1], dtype=float)
        Us = np.ascontiguousarray(spec[2], dtype=float)
    else:  # pragma: no cover - a new closed form without a kernel
        return None
    return (np.array([kind], dtype=np.int64), fpar, coef, *gains, T, Us)


#: Largest output buffer [bytes] the compiled core reserves (virtual memory, touched only where
#: written); a budget that could need more runs in the interpreted core.
MAX_BUFFER_BYTES = 1 << 30


def _from_numba_cache(exc: BaseException) -> bool:
    """The exception was raised while numba read its cache files."""
    tb = exc.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.replace("\\", "/").endswith("numba/core/caching.py"):
            return True
        tb = tb.tb_next
    return False


def record_capacity(settings: _Settings, timepts: np.ndarray | None, n_samples: int = 0) -> int:
    """Output rows the budgets allow at most: one per accepted step (or output time), two
    per event, one per sample instant, the first and the last.

    Parameters
    ----------
    settings : _Settings
        ``max_steps`` and ``max_events``.
    timepts : ndarray or None
        Requested output times.
    n_samples : int
        Sample instants of a sampled controller.

    Returns
    -------
    int
        The worst-case number of output rows.
    """
    per_step = settings.max_steps if timepts is None else timepts.size
    return per_step + 2 * (settings.max_events + 1) + n_samples + 4


def fits(settings: _Settings, timepts: np.ndarray | None, n_wheels: int, n_extra: int = 0) -> bool:
    """Whether the worst-case output buffer stays within :data:`MAX_BUFFER_BYTES`.

    Parameters
    ----------
    settings : _Settings
        The budgets.
    timepts : ndarray or None
        Requested output times.
    n_wheels : int
        Number of wheels N (a row holds ``2 + 6 + 2N`` numbers, and the controller's states).
    n_extra : int
        States of a continuous controller integrated with the plant's.

    Returns
    -------
    bool
        True when the compiled core can take the run.
    """
    row = 8 + 2 * n_wheels + n_extra
    return record_capacity(settings, timepts) * row * 8 <= MAX_BUFFER_BYTES


def simulate_compiled(
    plant: _Plant,
    spec: ModelSpec,
    signal: InputSignal,
    inp: tuple[object, ...],
    x0: np.ndarray,
    settings: _Settings,
    timepts: np.ndarray | None,
    breakpoints: np.ndarray,
    law: FeedbackLaw,
    ctl: tuple[np.ndarray, ...],
) -> SimulationResult:
    """Run one open-loop simulation in the compiled core.

    Parameters
    ----------
    plant, spec, signal : _Plant, ModelSpec, InputSignal
        The robot, the model (and its initial sectors) and the input.
    inp : tuple
        :func:`input_arrays` of ``signal``.
    x0 : ndarray
        Initial state.
    settings : _Settings
        Validated options.
    timepts : ndarray or None
        Output times.
    breakpoints : ndarray
        Declared input jumps.
    law : FeedbackLaw
        The loop (for the result's closed-loop fields).
    ctl : tuple
        :func:`controller_arrays` of ``law``.

    Returns
    -------
    SimulationResult
        As the interpreted core's, with ``stats["compiled"] = 1``.
    """
    prm, dirs = robot_arrays(plant)
    N, n = plant.N, plant.n + law.n_extra  # the plant's states, then a controller's
    disc = _discrete_state(prm, dirs, spec, N, n)
    stops, breaks, samples = time_stops(
        settings, signal.breakpoints, breakpoints, law.sample_time, signal.jumps
    )
    stop_break = np.array(
        [2 if s in samples else 1 if s in breaks else 0 for s in stops.tolist()], dtype=np.int64
    )
    tp = np.zeros(0) if timepts is None else _writeable(np.ascontiguousarray(timepts, float))
    rec = np.empty((record_capacity(settings, timepts, len(samples)), 2 + n + 2 * N))
    kept_states = int(ctl[0][I_NC]) if ctl[0][0] == SAMPLED and ctl[0][4] in (LTI, USER) else 0
    smp = np.empty((len(samples) + 1, 1 + N + kept_states))
    # a switch under the impact reset may end N - 1 slides with it: room past the budget's check
    evs = np.empty((settings.max_events + N, 8))
    cnt = np.zeros(7, dtype=np.int64)
    info = np.zeros(8)
    iset, fset = _settings_arrays(settings, plant.p)
    # the functions ctl[8] travel apart (loop.run); read-only arrays as writeable copies
    ctx = _writeable((prm, dirs, disc, inp, ctl[:8]))
    y0 = np.concatenate([x0, law.x0]) if law.n_extra else x0
    if ctl[0][4] == USER and ctl[0][0] == CONTINUOUS:  # shape and dtype told as in Python
        checked_feedback(law.k, settings.t0, x0, law.n)  # type: ignore[arg-type]
    elif ctl[0][4] == USER and isinstance(law.io, SampledFeedback):
        law.io.output(settings.t0, np.zeros(0), np.array(x0, dtype=float))
    st = new_loop_state(y0, N)
    args = (ctx, ctl[8], rec, evs, smp, cnt, info, iset, fset, tp, stops, stop_break, st)
    status = _run_loop(args, law, settings.t0)
    events = EventTable(evs[: cnt[ev.C_EVENTS]])
    if ctl[0][I_BAD]:
        raise _controller_error(law, ctl)
    if status != ev.S_OK:
        raise _error(status, info, settings, cnt, events, plant.p)
    return _result(
        rec[: cnt[ev.C_RECORDS]],
        smp[: cnt[ev.C_SAMPLES]],
        cnt,
        events,
        plant,
        spec,
        signal,
        settings,
        law,
        ctl,
        timepts is None,
    )


def _writeable(value: Any) -> Any:
    """``value`` (an array, or tuples of them) with every read-only array a writeable copy.

    numba types a read-only array apart from a writeable one: without this, a read-only
    ``timepts`` (a cached grid, a frozen result's times) or input table compiled the whole
    core again, a minute, for each combination of flags met (four were seen in one test run).
    The core never writes these arrays (it could not write a read-only one), so a copy is
    the same to it.
    """
    if isinstance(value, np.ndarray):
        return value if value.flags.writeable else value.copy()
    if isinstance(value, tuple):
        return tuple(_writeable(v) for v in value)
    return value


def _run_loop(args: tuple[Any, ...], law: FeedbackLaw, t0: float) -> int:
    """Run the core's loop to its end (recompiling once after a corrupt cache file); a
    controller that runs in Python is called at each sample instant, where the loop pauses."""
    ctx, st = args[0], args[-1]
    ctl = ctx[4]
    if ctl[0][0] != EXTERNAL:
        return _recompiling_once(lambda: quiet_run(run, *args))
    radii = np.empty(ctx[1].shape[0])
    radii_at(ctx[1], ctx[2], st[2], radii)
    _sample_in_python(law, t0, st[2], radii, ctl)  # the controller's first sample, at t0
    steps = quiet_run(run_pausing, *args)
    status = _recompiling_once(lambda: next(steps))
    while status == S_PAUSE:  # one sample instant of the controller (radii in ctl[5][0])
        _sample_in_python(law, float(st[0][0]), st[2], ctl[5][0], ctl)
        status = next(steps)
    return int(status)


def _recompiling_once(first: Any) -> int:
    """``first()``, the run's first call; after a corrupt cache file, once more."""
    try:
        return int(first())
    except Exception as exc:
        if not _from_numba_cache(exc):
            raise
        # a corrupt cache file (a disk full or a killed process while numba wrote it) failed
        # every run: remove the core's cache, say so, compile again (once)
        warnings.warn(
            f"the compiled simulator core's cache was unreadable ({type(exc).__name__}: "
            f"{str(exc)[:120]}); it was removed and the core is compiled again (once, about a "
            "minute)",
            RuntimeWarning,
            stacklevel=6,
        )
        remove_cache()
        return int(first())


def _controller_error(law: FeedbackLaw, ctl: tuple[Any, ...]) -> ValueError:
    """The error of a user's compiled function that returned NaN, inf or the wrong size."""
    t, index = float(ctl[7][0]), int(ctl[0][I_BAD_OUTPUT])
    if law.k is not None:
        return ValueError(
            f"controller k(t, x) is not finite at t = {t:.9g} s (output {index + 1} of "
            f"{law.n}, a result of the wrong size, or an exception raised in it); expected "
            "finite volts"
        )
    assert law.io is not None
    return ValueError(
        f"controller {law.io.name!r}: its output {index + 1} is not finite at t = {t:.9g} s "
        f"(or its output or update has the wrong size or raised; expected {law.n} volts and "
        f"{law.io.nstates} states)"
    )


def _sample_in_python(
    law: FeedbackLaw, t: float, y: np.ndarray, radii: np.ndarray, ctl: tuple[np.ndarray, ...]
) -> None:
    """The Python controller's update at its sample instant ``t``: its new held output into
    ``ctl[3]`` (what the interpreted core's ``FeedbackLaw.sample`` does at the same instant)."""
    law.sample(t, y.copy(), radii.copy())
    ctl[3][:] = law.held


def _discrete_state(
    prm: np.ndarray, dirs: np.ndarray, spec: ModelSpec, N: int, n: int
) -> tuple[np.ndarray, ...]:
    """The kernels' discrete state: the sectors of the detailed model, or a fixed model."""
    if spec.sectors is not None:
        filippov = spec.sliding_model == "filippov"
        return new_discrete_state(prm, dirs, np.asarray(spec.sectors), None, 0, filippov, n)
    radii = np.asarray(spec.radii, dtype=float)
    return new_discrete_state(prm, dirs, np.zeros(N, dtype=np.int64), radii, spec.index, False, n)


def _settings_arrays(settings: _Settings, robot: RobotParameters) -> tuple[np.ndarray, np.ndarray]:
    """The budgets and options as the kernels' integer and float arrays."""
    iset = np.array(
        [
            settings.max_steps,
            settings.max_events,
            settings.zeno_events,
            1 if settings.reset == "impact" else 0,
        ],
        dtype=np.int64,
    )
    fset = np.array(
        [
            settings.t0,
            settings.t_final,
            settings.rtol,
            settings.atol,
            settings.max_step,
            settings.zeno_window,
            runaway_speed(settings, robot),
        ]
    )
    return iset, fset


def _result(
    rec: np.ndarray,
    smp: np.ndarray,
    cnt: np.ndarray,
    events: EventTable,
    plant: _Plant,
    spec: ModelSpec,
    signal: InputSignal,
    settings: _Settings,
    law: FeedbackLaw,
    ctl: tuple[np.ndarray, ...],
    every_step: bool,
) -> SimulationResult:
    """The result object from the kernels' record rows."""
    N, n_plant = plant.N, plant.n
    n = n_plant + law.n_extra
    time = rec[:, 0].copy()
    states = np.ascontiguousarray(rec[:, 1 : 1 + n_plant].T)
    feedforward = signal.at(time) if time.size else np.zeros((N, 0))
    inputs = feedforward if law.is_open_loop else np.ascontiguousarray(rec[:, 2 + n + N :].T)
    extra = np.ascontiguousarray(rec[:, 1 + n_plant : 1 + n].T) if law.n_extra else None
    return SimulationResult(
        time=time,
        states=states,
        controller_states=extra,
        inputs=inputs,
        contact_radius=np.ascontiguousarray(rec[:, 1 + n : 1 + n + N].T),
        mode=rec[:, 1 + n + N].astype(int),
        events=events,
        params=plant.p,
        model=spec.label,
        reset=settings.reset,
        t_final=settings.t_final,
        t0=settings.t0,
        sliding_model=spec.sliding_model,
        feedforward=None if law.is_open_loop else feedforward,
        time_saturated=time_saturated(time, law.saturated(inputs)),
        controller_samples=_samples(smp, law, ctl),
        tolerances=settings.tolerances(),
        every_step=every_step,
        stats={
            "n_steps": int(cnt[ev.C_STEPS]),
            "n_rejected": int(cnt[ev.C_REJECTED]),
            "n_rhs": int(cnt[ev.C_RHS]),
            "n_events": len(events),
            "compiled": 1,
            "python_controller_calls": len(law.samples().time) if ctl[0][0] == EXTERNAL else 0,
        },
    )


def _samples(
    rows: np.ndarray, law: FeedbackLaw, ctl: tuple[np.ndarray, ...]
) -> ControllerSamples | None:
    if law.sample_time is None:
        return None
    if ctl[0][0] == EXTERNAL:
        return law.samples()
    N = law.n
    time, outputs, states = rows[:, 0].copy(), rows[:, 1 : 1 + N].T.copy(), rows[:, 1 + N :].T
    return ControllerSamples(time, np.ascontiguousarray(states), outputs)


def _error(
    status: int,
    info: np.ndarray,
    settings: _Settings,
    cnt: np.ndarray,
    events: EventTable,
    robot: RobotParameters,
) -> Exception:
    """The exception the interpreted core raises for the same outcome."""
    t = float(info[0])
    if status == ev.S_WORK:
        return work_budget_error(
            settings, t, int(cnt[ev.C_STEPS]), int(cnt[ev.C_REJECTED]), len(events)
        )
    if status == ev.S_UNDERFLOW:
        return underflow_error(t, float(info[1]))
    if status == ev.S_EVENTS:
        return event_budget_error(settings, t, events[-1])
    if status == ev.S_ZENO:
        return zeno_error(list(events[-settings.zeno_events :]), float(info[1]), t)
    if status == ev.S_STUCK:
        return stuck_error(t)
    if status == ev.S_LSTAR:
        return equivalent_radius_error(int(info[1]), t, float(info[2]), info[3], info[4])
    if status == ev.S_RUNAWAY:
        return runaway_error(settings, robot, t, info[1:4])
    return SimulationError(
        f"root location of an event failed in the step from t = {t:.12g} s (no sign change "
        "on the continuous extension); no consistent continuation"
    )
