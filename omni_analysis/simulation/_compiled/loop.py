"""The compiled event loop: steps, step-size control, stops, events and output times.

Mirrors ``_Integrator.run`` and ``_record_grid``. ``fset = (t0, t_final, rtol, atol,
max_step, zeno_window, runaway speed)``; ``iset = (max_steps, max_events, zeno_events, impact
reset)``; ``stops`` are the times the integrator steps onto and ``stop_break`` says
which of them are input jumps (1: restart with the right-hand limit) or sample instants of a
sampled controller (2: update its held output, then restart).

The loop is resumable: its state between steps lives in ``st = (lf, li, y, f, slopes,
known)`` (``lf = (t, h)``, ``li = (stop index, phase)``, the state and its derivative, the
event rows' slopes). A controller of kind ``EXTERNAL`` (its held output set by the caller)
makes :func:`run` return ``S_PAUSE`` at each of its sample instants, with ``st`` saved; the
caller computes the new held output into ``ctl[3]`` and calls :func:`run` again, which goes on
exactly where the uninterrupted loop would (the same steps, events and output rows).
"""

from __future__ import annotations

import math

import numpy as np

from .._dop853 import ERROR_EXPONENT, MAX_GROWTH, MAX_SHRINK, SAFETY
from .discrete import n_rows, radii_at, rhs
from .events import (
    C_NEXT_TP,
    C_RECORDS,
    C_REJECTED,
    C_RHS,
    C_SAMPLES,
    C_STEPS,
    S_CONTROLLER,
    S_EVENT,
    S_OK,
    S_ROOT,
    S_RUNAWAY,
    S_TOUCH,
    S_UNDERFLOW,
    S_WORK,
    derivative,
    find_event,
    handle,
    immediate_events,
    new_work,
    record,
)
from .kernels import D_OUT, copy_into, input_at, kernel, scratch_size
from .laws import (
    EXTERNAL,
    I_BAD,
    LTI,
    SAMPLED,
    USER,
    applied_input,
    controller_rates,
    is_closed,
    sample_law,
)
from .stepper import STAGE_NODES, closed_loop_step, dense_at, dense_step, error_norm, rk_step

RESTART_FACTOR = 0.35
INPUT_JUMP, SAMPLE_INSTANT = 1, 2  # codes of stop_break
FRESH, PAUSED = 0, 1  # phases of the loop state (li[1])
S_PAUSE = 99  # run's status at an EXTERNAL controller's sample instant (resume with run)


def new_loop_state(y0: np.ndarray, n_wheels: int) -> tuple[np.ndarray, ...]:
    """The loop state ``st`` of a run that has not started, from the initial state ``y0``.

    Parameters
    ----------
    y0 : ndarray, shape (n,)
        Initial state.
    n_wheels : int
        Number of wheels N.

    Returns
    -------
    tuple of ndarray
        ``(lf, li, y, f, slopes, known)`` for :func:`run`.
    """
    y = np.array(y0, dtype=float)
    return (
        np.zeros(2),
        np.zeros(2, dtype=np.int64),
        y,
        np.zeros(y.size),
        np.zeros((2, 2 * n_wheels)),
        np.zeros(2, dtype=np.bool_),
    )


@kernel
def sample(ctx, smp, cnt, t, y):  # type: ignore[no-untyped-def]
    """The sampled law's update at ``t``, recorded as ``(t, held)`` in ``smp``."""
    prm, dirs, disc, _inp, ctl = ctx
    sample_law(prm, dirs, disc, ctl, t, y)
    k = cnt[C_SAMPLES]
    smp[k, 0] = t
    held = ctl[3]
    for i in range(held.size):
        smp[k, 1 + i] = held[i]
    if ctl[0][4] == LTI or ctl[0][4] == USER:  # the controller's state after the update
        nc = ctl[0][5]
        start = ctl[1].size - nc
        for i in range(nc):
            smp[k, 1 + held.size + i] = ctl[1][start + i]
    cnt[C_SAMPLES] = k + 1


LIMIT_NUDGE = 1e-9


@kernel
def record_grid(ctx, rec, cnt, tp, t, y, t_end, F, h, have_dense, y_end, inclusive):  # type: ignore[no-untyped-def]
    """Record the requested output times in (t, t_end] (or [t, t_end) when not inclusive)."""
    if tp.size == 0:
        return
    j = cnt[C_NEXT_TP]
    k = j
    while k < tp.size and (tp[k] < t_end or (inclusive and tp[k] == t_end)):
        k += 1
    if k == j:
        return
    cnt[C_NEXT_TP] = k
    point = np.empty(y.size)
    for q in range(j, k):
        tq = tp[q]
        if tq > t and tq < t_end and have_dense:
            dense_at(F, t, h, y, tq, point)
            record(ctx, rec, cnt, tq, point)
        elif tq == t_end:
            record(ctx, rec, cnt, tq, y_end)
        else:
            record(ctx, rec, cnt, tq, y)


@kernel
def begin(ctx, rec, evs, smp, cnt, info, iset, fset, tp, y, f):  # type: ignore[no-untyped-def]
    """The run's first instant: a sampled law's first update, the first output rows, ``f``
    and the events due at the start; returns a status."""
    ctl, t = ctx[4], fset[0]
    if ctl[0][0] == SAMPLED:
        sample(ctx, smp, cnt, t, y)
    if tp.size == 0:
        record(ctx, rec, cnt, t, y)
    yes, no = np.bool_(True), np.bool_(False)  # not literals: one compiled record_grid
    F = np.empty((7, y.size))
    record_grid(ctx, rec, cnt, tp, t, y, t, F, 1.0, no, y, yes)
    derivative(ctx, cnt, t, y, f)
    return immediate_events(ctx, rec, evs, cnt, info, iset, fset, t, y, f)


@kernel
def restart(ctx, rec, evs, cnt, info, iset, fset, stops, stop_idx, sampled, has_tp, t1, y, f):  # type: ignore[no-untyped-def]
    """After a stop that breaks the step sequence (an input jump, a sample instant): the held
    output's right-hand row, ``f`` with the input's right-hand limit, the events due now."""
    prm, dirs, disc, inp, ctl = ctx
    N = dirs.shape[0]
    if sampled and not has_tp:
        record(ctx, rec, cnt, t1, y)  # the held output's right-hand value
    nxt = stops[min(stop_idx + 1, stops.size - 1)]
    gap = nxt - t1
    u_right = np.empty((1, N))
    when = np.empty(1)
    when[0] = t1 + LIMIT_NUDGE * max(gap, 0.0)
    input_at(inp, when, u_right)
    cnt[C_RHS] += 1
    OUT = np.empty((1, y.size))
    first = np.int64(0)
    z = np.empty(scratch_size(N))
    if is_closed(ctl):
        Ua = np.empty((1, N))
        applied_input(prm, dirs, disc, ctl, t1, y, u_right, first, Ua)
        rhs(prm, dirs, disc, y, Ua, first, OUT, first, z)
        controller_rates(ctl, N, y, OUT, first)
    else:
        rhs(prm, dirs, disc, y, u_right, first, OUT, first, z)
    for j in range(y.size):
        f[j] = OUT[0, j]
    return immediate_events(ctx, rec, evs, cnt, info, iset, fset, t1, y, f)


@kernel
def run(ctx, fns, rec, evs, smp, cnt, info, iset, fset, tp, stops, stop_break, st):  # type: ignore[no-untyped-def]
    """Integrate to ``fset[1]`` from where the loop state ``st`` stands; returns a status
    (0: done, ``S_PAUSE``: at an ``EXTERNAL`` controller's sample instant, call again).

    ``ctx``'s controller comes without its functions ``fns``, which join it here: numba
    types a call's arguments fast when they hold arrays only, so the two function objects
    travel apart (a tuple holding them cost a millisecond per call to type).
    """
    prm, dirs, disc, inp, ctl_arrays = ctx
    ctl = (*ctl_arrays, fns)
    ctx = (prm, dirs, disc, inp, ctl)
    lf, li, y, f, slopes, known = st
    t_final, rtol, atol, max_step = fset[1], fset[2], fset[3], fset[4]
    max_steps = iset[0]
    has_tp = tp.size > 0
    n, N = y.size, dirs.shape[0]
    y1 = np.empty(n)
    f1 = np.empty(n)
    W = np.empty((17, n))
    F = np.empty((7, n))
    z = np.empty(scratch_size(N))
    arg = np.empty(n)
    hA = np.empty(12)
    work = new_work(n, N)
    U = np.empty((STAGE_NODES.size, N))
    found = np.empty(2)
    scale = np.empty(n)
    S = np.empty((5, 2 * N))
    Ys = np.empty((32, n))
    times = np.empty(STAGE_NODES.size)
    Ua = np.empty((1, N))
    closed = is_closed(ctl)
    yes, no = np.bool_(True), np.bool_(False)
    if li[1] == FRESH:
        t = fset[0]
        known[0] = known[1] = False
        status = begin(ctx, rec, evs, smp, cnt, info, iset, fset, tp, y, f)
        if status != S_OK:
            return status
        h = min(1e-3, t_final - t, max_step)
        stop_idx = 0
    else:  # resume at the sample instant where the loop paused
        t, h, stop_idx = lf[0], lf[1], li[0]
        li[1] = FRESH
        status = restart(
            ctx, rec, evs, cnt, info, iset, fset, stops, stop_idx, yes, has_tp, t, y, f
        )
        known[0] = False
        if status != S_OK:
            return status
    while t < t_final:
        while stops[stop_idx] <= t:
            stop_idx += 1
        t_stop = stops[stop_idx]
        rejected = False
        while True:
            if cnt[C_STEPS] + cnt[C_REJECTED] >= max_steps:
                info[0] = t
                return S_WORK
            h_try = min(h, max_step)
            last = t + h_try >= t_stop
            if last:
                h_try = t_stop - t
            at = max(abs(t), 1.0)
            min_h = 16.0 * (np.nextafter(at, np.inf) - at)
            if h_try < min_h and not last:
                info[0], info[1] = t, h_try
                return S_UNDERFLOW
            cap = t_stop - LIMIT_NUDGE * h_try if last and stop_break[stop_idx] else np.inf
            for q in range(STAGE_NODES.size):
                times[q] = min(t + STAGE_NODES[q] * h_try, cap)
            input_at(inp, times, U)
            if closed:
                closed_loop_step(prm, dirs, disc, ctl, t, y, f, h_try, U, W, y1, z, Ua, arg, hA)
                if ctl[0][I_BAD]:  # a user function returned NaN or inf: stop here
                    return S_CONTROLLER
            else:
                rk_step(prm, dirs, disc, t, y, f, h_try, U, W, y1, z, arg, hA)
            for j in range(n):
                f1[j] = W[13, j]
            cnt[C_RHS] += 12
            for j in range(n):
                scale[j] = atol + rtol * max(abs(y[j]), abs(y1[j]))
            err = error_norm(W, h_try, scale)
            if not math.isfinite(err):
                cnt[C_REJECTED] += 1
                h = MAX_SHRINK * h_try
                continue
            if err <= 1.0:
                factor = MAX_GROWTH if err == 0.0 else min(MAX_GROWTH, SAFETY * err**ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h = max(h_try * factor, h) if last else h_try * factor
                break
            cnt[C_REJECTED] += 1
            rejected = True
            h = h_try * max(MAX_SHRINK, SAFETY * err**ERROR_EXPONENT)
        cnt[C_STEPS] += 1
        t1 = t_stop if last else t + h_try
        if math.hypot(y1[3], y1[4]) + prm[D_OUT] * abs(y1[5]) > fset[6]:  # the runaway guard
            info[0], info[1], info[2], info[3] = t1, y1[3], y1[4], y1[5]
            return S_RUNAWAY
        have_dense = False
        if n_rows(disc) > 0:
            outcome = find_event(
                ctx, cnt, t, y, f, t1, y1, f1, h_try, W, F, slopes, known, found, S, Ys, work
            )
            known[1] = True
            if outcome < 0:
                info[0] = t
                return S_ROOT
            have_dense = outcome >= 1
            if outcome == 2:
                t_ev, row = found[0], int(found[1])
                y_ev = np.empty(n)
                copy_into(y_ev, y1)
                if t_ev != t1:
                    dense_at(F, t, h_try, y, t_ev, y_ev)
                record_grid(ctx, rec, cnt, tp, t, y, t_ev, F, h_try, yes, y_ev, no)
                record(ctx, rec, cnt, t_ev, y_ev)
                t = t_ev
                copy_into(y, y_ev)
                status = handle(ctx, rec, evs, cnt, info, iset, fset, t, row, y, f)
                if status != S_EVENT and status != S_TOUCH:
                    return status
                status = immediate_events(ctx, rec, evs, cnt, info, iset, fset, t, y, f)
                if status != S_OK:
                    return status
                h *= RESTART_FACTOR
                known[0] = False
                continue
        if has_tp:
            j = cnt[C_NEXT_TP]
            if not have_dense and j < tp.size and tp[j] <= t1:
                arg_d, Ud, times_d = work[1], work[2], work[3]
                dense_step(
                    prm, dirs, disc, inp, ctl, t, h_try, y, y1, f, f1, W, F, z, arg_d, Ud, times_d
                )
                cnt[C_RHS] += 3
                have_dense = True
            record_grid(ctx, rec, cnt, tp, t, y, t1, F, h_try, have_dense, y1, yes)
        else:
            record(ctx, rec, cnt, t1, y1)
        t = t1
        copy_into(y, y1)
        copy_into(f, f1)
        if n_rows(disc) > 0:
            for r in range(2 * N):
                slopes[0, r] = slopes[1, r]
            known[0] = known[1]
        if last and stop_break[stop_idx]:
            sampled = stop_break[stop_idx] == SAMPLE_INSTANT
            if sampled and ctl[0][0] == EXTERNAL:  # the caller updates the held output
                lf[0], lf[1], li[0], li[1] = t1, h, stop_idx, PAUSED
                return S_PAUSE
            if sampled:  # the sampled law updates its output
                sample(ctx, smp, cnt, t1, y1)
            status = restart(
                ctx, rec, evs, cnt, info, iset, fset, stops, stop_idx, sampled, has_tp, t1, y, f
            )
            known[0] = False
            if status != S_OK:
                return status
    if has_tp:
        k = cnt[C_RECORDS]
        if k == 0 or rec[k - 1, 0] != t_final:
            record(ctx, rec, cnt, t_final, y)
    return S_OK


@kernel
def run_pausing(ctx, fns, rec, evs, smp, cnt, info, iset, fset, tp, stops, stop_break, st):  # type: ignore[no-untyped-def]
    """:func:`run` as a generator for an ``EXTERNAL`` controller: yields ``S_PAUSE`` at each
    of its sample instants (the contact radii there in ``ctl[5][0]``, the state in ``st[2]``)
    and finally the run's status. The caller sets the held output ``ctl[3]`` before asking
    for the next value; resuming costs no argument passing (the generator keeps them)."""
    dirs, disc, ws = ctx[1], ctx[2], ctx[4][5]
    status = run(ctx, fns, rec, evs, smp, cnt, info, iset, fset, tp, stops, stop_break, st)
    while status == S_PAUSE:
        radii_at(dirs, disc, st[2], ws[0])
        yield status
        status = run(ctx, fns, rec, evs, smp, cnt, info, iset, fset, tp, stops, stop_break, st)
    yield status
