"""Compiled event location, event handling and the output record.

Mirrors ``_Integrator._find_event``, ``_immediate_events``, ``_handle``, ``_turning_back``,
``_check_equivalent_radius`` and ``_zeno_check``. Outcomes are status codes (``S_*``); the
Python bridge turns them into the same exceptions, with the same messages, as the interpreted
core. ``ctx = (prm, dirs, disc, inp, ctl)``; ``cnt`` holds the counters (``C_*``), ``info`` the
numbers an error message needs; ``rec`` and ``evs`` are the output and event buffers, sized
for the budgets' worst case (virtual memory: only the rows written are touched).
"""

from __future__ import annotations

import numpy as np

from .discrete import n_rows, radii_at, rebuild, rhs
from .kernels import (
    D_OUT,
    EXIT_LO,
    EXIT_UP,
    I_ANY,
    I_FIXED,
    I_MODE,
    I_ROWS,
    IV,
    LO,
    P0,
    SECTOR,
    UP,
    M,
    copy_into,
    frame_matrices,
    input_at,
    kernel,
    radius_of_sector,
    scratch_size,
    solve3,
)
from .laws import CONTINUOUS, OPEN, applied_input, controller_rates, held_input, is_closed
from .stepper import brent, dense_at, dense_step, hermite_min, leave_surface, row_polynomial

# statuses
S_OK, S_TOUCH, S_EVENT = 0, 1, 2
S_WORK, S_UNDERFLOW, S_EVENTS, S_ZENO, S_STUCK, S_LSTAR, S_ROOT, S_RUNAWAY = range(3, 11)
S_CONTROLLER = 11  # a user's compiled controller returned a non-finite value (ci[I_BAD])
# counters
C_STEPS, C_REJECTED, C_RHS, C_RECORDS, C_EVENTS, C_NEXT_TP, C_SAMPLES = range(7)
# event columns: t, wheel (1-based), kind (0 switch, 1 slide start, 2 slide end), angle,
# radius before, radius after, mode before, mode after
EV_SWITCH, EV_SLIDE_START, EV_SLIDE_END = range(3)
TOUCH_TOL = 1e-10
SAMPLES = np.ascontiguousarray(np.linspace(0.0, 1.0, 33)[1:])
EPS = float(np.finfo(float).eps)


@kernel
def push(buf, cnt, counter, row):  # type: ignore[no-untyped-def]
    """Append ``row`` to ``buf`` (its capacity is the budget's worst case)."""
    k = cnt[counter]
    for j in range(row.size):
        buf[k, j] = row[j]
    cnt[counter] = k + 1


@kernel
def record(ctx, rec, cnt, t, y):  # type: ignore[no-untyped-def]
    """Output row ``(t, y, radii, mode, applied voltage)`` (the voltage in closed loop)."""
    # read single arrays, not whole tuples: every array taken out of a tuple costs reference
    # counting, and this runs at every step
    dirs = ctx[1]
    ist, sliding, base = ctx[2][0], ctx[2][2], ctx[2][4]
    n, N = y.size, dirs.shape[0]
    buf = rec
    k = cnt[C_RECORDS]
    buf[k, 0] = t
    for j in range(n):
        buf[k, 1 + j] = y[j]
    any_sliding = ist[I_ANY] and not ist[I_FIXED]
    for i in range(N):
        if any_sliding and sliding[i]:
            buf[k, 1 + n + i] = -(dirs[i, 0] * y[3] + dirs[i, 1] * y[4]) / y[5]
        else:
            buf[k, 1 + n + i] = base[i]
    buf[k, 1 + n + N] = ist[I_MODE]
    ci = ctx[4][0]
    if ci[0] != OPEN or ci[2] == 1:  # closed loop
        record_applied(ctx, t, y, buf, k)
    cnt[C_RECORDS] = k + 1


@kernel
def record_applied(ctx, t, y, buf, k):  # type: ignore[no-untyped-def]
    """The applied voltage ``sat(u_ff(t) + law(t, y))`` into the last columns of row ``k``."""
    ctl = ctx[4]
    ci, ws, when = ctl[0], ctl[5], ctl[6]
    n, N = y.size, ws.shape[1]
    U, Ua = ws[2:3], ws[3:4]  # scratch rows (0 and 1 are the law's): no allocation per row
    when[0] = t
    input_at(ctx[3], when, U)
    first = np.int64(0)
    if ci[0] == CONTINUOUS:
        applied_input(ctx[0], ctx[1], ctx[2], ctl, t, y, U, first, Ua)
    else:
        held_input(ci, ctl[2], ctl[3], U, first, Ua)
    for i in range(N):
        buf[k, 2 + n + N + i] = Ua[0, i]


@kernel
def derivative(ctx, cnt, t, y, f):  # type: ignore[no-untyped-def]
    """``f = rhs(t, y, u(t))``, counted."""
    prm, dirs, disc, inp, ctl = ctx
    cnt[C_RHS] += 1
    U = np.empty((1, dirs.shape[0]))
    times = np.empty(1)
    times[0] = t
    input_at(inp, times, U)
    OUT = np.empty((1, y.size))
    first = np.int64(0)  # not a literal: one compiled rhs for every caller
    if is_closed(ctl):
        Ua = np.empty((1, dirs.shape[0]))
        applied_input(prm, dirs, disc, ctl, t, y, U, first, Ua)
        rhs(prm, dirs, disc, y, Ua, first, OUT, first, np.empty(scratch_size(dirs.shape[0])))
        controller_rates(ctl, dirs.shape[0], y, OUT, first)
    else:
        rhs(prm, dirs, disc, y, U, first, OUT, first, np.empty(scratch_size(dirs.shape[0])))
    for j in range(y.size):
        f[j] = OUT[0, j]


@kernel
def new_work(n, N):  # type: ignore[no-untyped-def]
    """Scratch of :func:`find_event`: ``(z, arg, Ud, times, coef)``."""
    return (np.empty(scratch_size(N)), np.empty(n), np.empty((3, N)), np.empty(3), np.empty(7))


@kernel
def row_values(G, g0, y, out):  # type: ignore[no-untyped-def]
    """``out = G @ y + g0`` over the event rows."""
    for r in range(out.size):
        acc = 0.0
        for j in range(y.size):
            acc += G[r, j] * y[j]
        out[r] = acc + g0[r]


@kernel
def row_slopes(G, f, out):  # type: ignore[no-untyped-def]
    """``out = G @ f``."""
    for r in range(out.size):
        acc = 0.0
        for j in range(f.size):
            acc += G[r, j] * f[j]
        out[r] = acc


@kernel
def find_event(ctx, cnt, t, y, f, t1, y1, f1, h, W, F, slopes, known, found, S, Ys, work):  # type: ignore[no-untyped-def]
    """Earliest root of an event row in the step ``[t, t1]``.

    ``slopes[0]`` is ``G @ f`` at ``t`` when ``known[0]``; ``slopes[1]`` receives it at
    ``t1``. ``S`` (6, 2N), ``Ys`` (32, n) and ``work`` (:func:`new_work`) are scratch.
    Returns 0 (no event, no extension), 1 (no event, extension built in ``F``) or 2 (event:
    ``found = (t_event, row)``); -1 when root location failed.
    """
    G, g0 = ctx[2][6], ctx[2][7]  # single arrays (see record)
    nr = 0 if ctx[2][0][I_FIXED] else ctx[2][0][I_ROWS]
    n = y.size
    GB, SA, SB, GA, FLAG = 0, 1, 2, 3, 4  # rows of S
    any_low = False
    any_dip = False
    for r in range(nr):
        acc_b = 0.0
        acc_sb = 0.0
        for j in range(n):
            acc_b += G[r, j] * y1[j]
            acc_sb += G[r, j] * f1[j]
        S[GB, r] = acc_b + g0[r]
        S[SB, r] = acc_sb
        slopes[1, r] = acc_sb
        if known[0]:
            S[SA, r] = slopes[0, r]
        else:
            acc_sa = 0.0
            for j in range(n):
                acc_sa += G[r, j] * f[j]
            S[SA, r] = acc_sa
        if S[GB, r] < 0.0:
            any_low = True
        if S[SA, r] < 0.0 and S[SB, r] > 0.0:
            any_dip = True
    if not any_low and not any_dip:
        return 0
    any_flag = False
    for r in range(nr):
        acc = 0.0
        for j in range(n):
            acc += G[r, j] * y[j]
        ga = max(acc + g0[r], 0.0)
        S[GA, r] = ga
        sa, sb, gb = S[SA, r] * h, S[SB, r] * h, S[GB, r]
        flag = gb < 0.0
        if not flag and S[SA, r] < 0.0 and S[SB, r] > 0.0:
            flag = hermite_min(ga, sa, gb, sb) < 0.25 * max(ga, gb)
        S[FLAG, r] = 1.0 if flag else 0.0
        any_flag = any_flag or flag
    if not any_flag:
        return 0
    prm, dirs, disc, inp, ctl = ctx
    z, arg, Ud, times, coef = work
    dense_step(prm, dirs, disc, inp, ctl, t, h, y, y1, f, f1, W, F, z, arg, Ud, times)
    cnt[C_RHS] += 3
    n_s = SAMPLES.size
    for k in range(n_s - 1):
        dense_at(F, t, h, y, t + SAMPLES[k] * (t1 - t), Ys[k])
    for j in range(n):
        Ys[n_s - 1, j] = y1[j]
    best_t = np.inf
    best_r = -1
    for r in range(nr):
        if S[FLAG, r] == 0.0:
            continue
        k = -1
        prev = 0.0
        for q in range(n_s):
            acc = 0.0
            for j in range(n):
                acc += G[r, j] * Ys[q, j]
            val = acc + g0[r]
            if val < 0.0:
                k = q
                break
            prev = val
        if k < 0:
            continue
        a = t if k == 0 else t + SAMPLES[k - 1] * (t1 - t)
        ga_r = S[GA, r] if k == 0 else prev
        b = t1 if k == n_s - 1 else t + SAMPLES[k] * (t1 - t)
        base = row_polynomial(F, y, G, g0, r, coef)
        if ga_r == 0.0 and k == 0:
            a, ga_r = leave_surface(coef, base, t, h, t, b)
        if ga_r == 0.0:
            t_root = a
        else:
            t_root, status = brent(coef, base, t, h, a, b, 1e-15 * max(1.0, abs(b)), 4.0 * EPS)
            if status != 0:
                return -1
        if best_r < 0 or t_root < best_t:
            best_t, best_r = t_root, r
    if best_r < 0:
        return 1
    found[0] = best_t
    found[1] = best_r
    return 2


@kernel
def impact(prm, dirs, radii_old, radii_new, V):  # type: ignore[no-untyped-def]
    """Plastic impact at the new contact (docs/model.md §5)."""
    N = dirs.shape[0]
    JV = np.empty(N)
    for i in range(N):
        JV[i] = dirs[i, 0] * V[0] + dirs[i, 1] * V[1] + radii_old[i] * V[2]
    b = np.empty(3)
    b[0] = prm[M] * V[0]
    b[1] = prm[M] * V[1]
    b[2] = prm[IV] * V[2]
    for a in range(3):
        acc = 0.0
        for i in range(N):
            ja = dirs[i, a] if a < 2 else radii_new[i]
            acc += ja * JV[i]
        b[a] += prm[P0] * acc
    M2 = np.empty((3, 3))
    C2 = np.empty((3, 3))
    frame_matrices(prm, dirs, radii_new, V[2], M2, C2)
    out = np.empty(3)
    solve3(M2, b, out)
    return out


@kernel
def impact_exits(prm, dirs, disc, radii_old, radii_new, V, exited, exit_sector):  # type: ignore[no-untyped-def]
    """The impact's velocity and the slides it ends (as ``_Integrator._impact``).

    A sliding wheel whose ``L*`` the new velocity puts outside its two radii (both shaft rates
    of one sign) leaves at the radius it passes: ``exited[j]``, ``exit_sector[j]``, and the
    impact is solved again with that radius in ``radii_new`` (at most ``N`` passes).
    """
    sliding, lower = disc[2], disc[3]
    N = dirs.shape[0]
    V_new = impact(prm, dirs, radii_old, radii_new, V)
    for _ in range(N):
        ended = False
        for j in range(N):
            if not sliding[j] or exited[j]:
                continue
            dv = dirs[j, 0] * V_new[0] + dirs[j, 1] * V_new[1]
            low = lower[j]
            rate_lo = dv + radius_of_sector(prm, low) * V_new[2]
            rate_up = dv + radius_of_sector(prm, low + 1) * V_new[2]
            if rate_lo * rate_up > 0.0:
                sector = low if abs(rate_lo) <= abs(rate_up) else low + 1
                radii_new[j] = radius_of_sector(prm, sector)
                exited[j] = True
                exit_sector[j] = sector
                ended = True
        if not ended:
            break
        V_new = impact(prm, dirs, radii_old, radii_new, V)
    return V_new


@kernel
def turning_back(ctx, cnt, t, i, y, radii, direction):  # type: ignore[no-untyped-def]
    """A wheel at its turning point on the surface whose approach rate shrinks: a touch."""
    prm, dirs = ctx[0], ctx[1]
    dv = dirs[i, 0] * y[3] + dirs[i, 1] * y[4]
    rate_here = direction * (dv + radii[i] * y[5])
    scale = abs(dv) + prm[D_OUT] * abs(y[5])
    if rate_here > TOUCH_TOL * scale:
        return False
    f = np.empty(y.size)
    derivative(ctx, cnt, t, y, f)
    return direction * (dirs[i, 0] * f[3] + dirs[i, 1] * f[4] + radii[i] * f[5]) < 0.0


@kernel
def handle(ctx, rec, evs, cnt, info, iset, fset, t, row, y, f):  # type: ignore[no-untyped-def]
    """Apply the event of ``row`` at ``(t, y)``; ``y`` and ``f`` are updated in place.

    Returns ``S_TOUCH`` (grazing touch, no event), ``S_EVENT`` or an error status.
    """
    prm, dirs, disc = ctx[0], ctx[1], ctx[2]
    ist, sectors, sliding, lower = disc[0], disc[1], disc[2], disc[3]
    row_wheel, row_kind = disc[8], disc[9]
    N = dirs.shape[0]
    i, kind = row_wheel[row], row_kind[row]
    mode_before = ist[I_MODE]
    radii_old = np.empty(N)
    radii_at(dirs, disc, y, radii_old)
    r_before = radii_old[i]
    w = prm[SECTOR]
    exited = np.zeros(N, dtype=np.bool_)  # slides the impact ends, and the sector each leaves to
    exit_sector = np.zeros(N, dtype=np.int64)
    n_ended = 0
    if kind == UP or kind == LO:
        s = sectors[i]
        new = s + 1 if kind == UP else s - 1
        b = (s + 0.5) * w if kind == UP else (s - 0.5) * w
        y[6 + i] = b
        radii_at(dirs, disc, y, radii_old)
        radii_new = np.empty(N)
        copy_into(radii_new, radii_old)
        radii_new[i] = radius_of_sector(prm, new)
        V_new = np.empty(3)
        V_new[0], V_new[1], V_new[2] = y[3], y[4], y[5]
        if iset[3] == 1:
            V_new = impact_exits(prm, dirs, disc, radii_old, radii_new, V_new, exited, exit_sector)
        direction = 1.0 if kind == UP else -1.0
        rate_here = dirs[i, 0] * y[3] + dirs[i, 1] * y[4] + radii_old[i] * y[5]
        rate_there = dirs[i, 0] * V_new[0] + dirs[i, 1] * V_new[1] + radii_new[i] * V_new[2]
        if direction * rate_there > 0.0:
            sectors[i] = new
            y[3], y[4], y[5] = V_new[0], V_new[1], V_new[2]
            for j in range(N):
                if exited[j]:
                    y[6 + j] = (lower[j] + 0.5) * w
                    sectors[j] = exit_sector[j]
                    sliding[j] = False
                    n_ended += 1
            ev_kind = EV_SWITCH
        elif direction * rate_here > 0.0 and not turning_back(
            ctx, cnt, t, i, y, radii_old, direction
        ):
            exited.fill(False)
            low = s if kind == UP else new
            sliding[i] = True
            lower[i] = low
            ev_kind = EV_SLIDE_START
            ra = radius_of_sector(prm, low)
            rb = radius_of_sector(prm, low + 1)
            lo_r, hi_r = min(ra, rb), max(ra, rb)
            L_star = -(dirs[i, 0] * y[3] + dirs[i, 1] * y[4]) / y[5]
            slack = 1e-9 * (hi_r - lo_r)
            if not (lo_r - slack <= L_star <= hi_r + slack):
                info[0], info[1], info[2], info[3], info[4] = t, i + 1, L_star, lo_r, hi_r
                return S_LSTAR
        else:
            derivative(ctx, cnt, t, y, f)
            return S_TOUCH
    else:
        low = lower[i]
        b = (low + 0.5) * w
        y[6 + i] = b
        sectors[i] = low if kind == EXIT_LO else low + 1
        sliding[i] = False
        ev_kind = EV_SLIDE_END
    rebuild(prm, dirs, disc)
    derivative(ctx, cnt, t, y, f)
    radii_after = np.empty(N)
    radii_at(dirs, disc, y, radii_after)
    ev = np.empty(8)
    ev[0], ev[1], ev[2], ev[3] = t, i + 1, ev_kind, b
    ev[4], ev[5], ev[6], ev[7] = r_before, radii_after[i], mode_before, ist[I_MODE]
    push(evs, cnt, C_EVENTS, ev)
    for j in range(N):
        if n_ended and exited[j]:
            ev[1], ev[2], ev[3] = j + 1, EV_SLIDE_END, (lower[j] + 0.5) * w
            ev[4], ev[5] = radii_old[j], radii_after[j]
            push(evs, cnt, C_EVENTS, ev)
    # one row after the instant's events: a slide the impact ended is never recorded with
    # its L* beyond the radius it left at
    record(ctx, rec, cnt, t, y)
    n_ev = cnt[C_EVENTS]
    zeno_events = iset[2]
    for k in range(1 + n_ended):  # the Zeno guard looks at each event, as the Python core's
        m = n_ev - n_ended + k
        if m >= zeno_events:
            first = evs[m - zeno_events, 0]
            if t - first < fset[5]:
                info[0], info[1] = t, t - first
                return S_ZENO
    if n_ev > iset[1]:
        info[0], info[1], info[2] = t, i + 1, ev_kind
        return S_EVENTS
    return S_EVENT


@kernel
def immediate_events(ctx, rec, evs, cnt, info, iset, fset, t, y, f):  # type: ignore[no-untyped-def]
    """Handle events due at the current instant (simultaneous crossings)."""
    dirs, disc = ctx[1], ctx[2]
    N = dirs.shape[0]
    touched = np.zeros(2 * N, dtype=np.bool_)
    g = np.empty(2 * N)
    s = np.empty(2 * N)
    for _ in range(4 * N + 4):
        nr = n_rows(disc)
        if nr == 0:
            return S_OK
        G, g0, row_kind = disc[6], disc[7], disc[9]
        row_values(G, g0, y, g)
        row_slopes(G, f, s)
        due = -1
        for r in range(nr):
            if touched[r]:
                continue
            abs_f = 0.0
            abs_y = 0.0
            for j in range(y.size):
                abs_f += abs(G[r, j]) * abs(f[j])
                abs_y += abs(G[r, j]) * abs(y[j])
            tol = 1e-10 * (1.0 + abs_f)
            is_exit = row_kind[r] == EXIT_LO or row_kind[r] == EXIT_UP
            beyond = is_exit and g[r] < -1e-12 * (1.0 + abs_y)
            if (g[r] <= 0.0 and s[r] < -tol) or beyond:
                due = r
                break
        if due < 0:
            return S_OK
        status = handle(ctx, rec, evs, cnt, info, iset, fset, t, due, y, f)
        if status == S_EVENT:
            touched.fill(False)
        elif status == S_TOUCH:
            touched[due] = True
        else:
            return status
    info[0] = t
    return S_STUCK
