"""Python side of the compiled core: packs a simulation into arrays, runs it, unpacks it."""

from __future__ import annotations

import warnings

import numpy as np

from ...model.parameters import RobotParameters
from ...model.references import CircleReference, LineReference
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
from ..inputs import InputSignal
from ..loop import ControllerSamples, FeedbackLaw, time_saturated
from ..results import EventTable, SimulationResult
from . import events as ev
from . import remove_cache
from .discrete import new_discrete_state
from .kernels import CONSTANT, HARMONIC
from .kernels import LINE as LINE_INPUT
from .kernels import SAMPLED as SAMPLED_INPUT
from .laws import CASCADE, CIRCLE, CONTINUOUS, K_START, LINE, SAMPLED
from .loop import run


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
    elif name == "sampled":
        kind = SAMPLED_INPUT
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


def fits(settings: _Settings, timepts: np.ndarray | None, n_wheels: int) -> bool:
    """Whether the worst-case output buffer stays within :data:`MAX_BUFFER_BYTES`.

    Parameters
    ----------
    settings : _Settings
        The budgets.
    timepts : ndarray or None
        Requested output times.
    n_wheels : int
        Number of wheels N (a row holds ``2 + 6 + 2N`` numbers).

    Returns
    -------
    bool
        True when the compiled core can take the run.
    """
    return record_capacity(settings, timepts) * (8 + 2 * n_wheels) * 8 <= MAX_BUFFER_BYTES


def controller_arrays(law: FeedbackLaw, plant: _Plant) -> tuple[np.ndarray, ...] | None:
    """The compiled form of the loop (saturation, a computed-torque law), or None.

    Parameters
    ----------
    law : FeedbackLaw
        The controller in the loop.
    plant : _Plant
        The simulated robot.

    Returns
    -------
    tuple or None
        ``ctl = (ci, cf, limits, held, La, ws, when)`` for :mod:`.tracking`; None when the loop must
        stay in the interpreted core (a callable, another python-control system, encoder
        quantisation, a law designed for other parameters or a reference without a kernel).
    """
    N = plant.N
    ci = np.zeros(5, dtype=np.int64)
    cf = np.zeros(K_START + 3 * N)
    limits = np.zeros(N) if law.limits is None else law.limits.astype(float)
    ci[2] = 0 if law.limits is None else 1
    ctl = (
        ci,
        cf,
        limits,
        np.zeros(N),
        np.full(N, plant.p.L_average),
        np.zeros((4, N)),
        np.zeros(1),
    )
    if law.k is not None:
        return None
    if law.io is None:
        return ctl  # open loop, perhaps saturated
    spec = getattr(law.io.system, "compiled_law", None)
    if not isinstance(spec, dict) or spec.get("law") not in ("computed_torque", "cascade"):
        return None
    ref = spec["reference"]
    if spec.get("encoder_counts") is not None or spec["params"] != plant.p:
        return None
    if isinstance(ref, CircleReference):
        ci[3] = CIRCLE
        cf[6:13] = (*ref.center, ref.radius, ref.alpha, ref.beta, ref.phase, ref.theta0)
    elif type(ref) is LineReference:
        ci[3] = LINE
        cf[6:12] = (*ref.start, ref.rate[0], ref.rate[1], ref.rate[2])
    else:
        return None
    ci[0] = SAMPLED if law.io.discrete else CONTINUOUS
    ci[1] = 1 if spec["model"] == "switching" else 0
    if spec["law"] == "cascade":
        ci[4] = CASCADE
        cf[0] = spec["kp"]
        cf[K_START:] = np.asarray(spec["K"], dtype=float).reshape(-1)
    else:
        cf[0:3], cf[3:6] = spec["kp"], spec["kd"]
    return ctl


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
    N, n = plant.N, plant.n
    disc = _discrete_state(prm, dirs, spec, N, n)
    stops, breaks, samples = time_stops(settings, signal.breakpoints, breakpoints, law.sample_time)
    stop_break = np.array(
        [2 if s in samples else 1 if s in breaks else 0 for s in stops.tolist()], dtype=np.int64
    )
    tp = np.zeros(0) if timepts is None else np.ascontiguousarray(timepts, dtype=float)
    rec = np.empty((record_capacity(settings, timepts, len(samples)), 2 + n + 2 * N))
    smp = np.empty((len(samples) + 1, 1 + N))
    # a switch under the impact reset may end N - 1 slides with it: room past the budget's check
    evs = np.empty((settings.max_events + N, 8))
    cnt = np.zeros(7, dtype=np.int64)
    info = np.zeros(8)
    iset, fset = _settings_arrays(settings, plant.p)
    ctx = (prm, dirs, disc, inp, ctl)
    args = (ctx, rec, evs, smp, cnt, info, iset, fset, tp, stops, stop_break, x0.astype(float))
    try:
        status = run(*args)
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
            stacklevel=4,
        )
        remove_cache()
        status = run(*args)
    events = EventTable(evs[: cnt[ev.C_EVENTS]])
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
    )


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
) -> SimulationResult:
    """The result object from the kernels' record rows."""
    N, n = plant.N, plant.n
    time = rec[:, 0].copy()
    states = np.ascontiguousarray(rec[:, 1 : 1 + n].T)
    feedforward = signal.at(time) if time.size else np.zeros((N, 0))
    inputs = feedforward if law.is_open_loop else np.ascontiguousarray(rec[:, 2 + n + N :].T)
    return SimulationResult(
        time=time,
        states=states,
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
        controller_samples=_samples(smp, law),
        stats={
            "n_steps": int(cnt[ev.C_STEPS]),
            "n_rejected": int(cnt[ev.C_REJECTED]),
            "n_rhs": int(cnt[ev.C_RHS]),
            "n_events": len(events),
            "compiled": 1,
        },
    )


def _samples(rows: np.ndarray, law: FeedbackLaw) -> ControllerSamples | None:
    if law.sample_time is None:
        return None
    return ControllerSamples(rows[:, 0].copy(), np.zeros((0, rows.shape[0])), rows[:, 1:].T.copy())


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
