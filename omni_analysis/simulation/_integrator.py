"""The event loop of the simulator: steps, event location and handling, budgets."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.parameters import RobotParameters
from . import _dop853 as rk
from ._hybrid import _EXIT_LO, _LO, _UP, _FixedModel, _Hybrid
from ._plant import _impact, _Plant
from .errors import SimulationError, ZenoError
from .events import Event, EventKind
from .inputs import InputSignal
from .loop import FeedbackLaw, time_saturated
from .options import Tolerances
from .results import SimulationResult

_SAMPLES = np.linspace(0.0, 1.0, 33)[1:]
# After a switch the old step size is usually too long for the new transient: start the next
# step shorter (saves the rejected step that nearly every event caused; measured best of
# 1, 0.5, 0.35, 0.25, 0.15 by right-hand-side evaluations on the paper's cases).
_RESTART_FACTOR = 0.35
# One-sided limits of the input at a declared breakpoint are taken this fraction of the
# neighbouring interval away from it (a jump computed in floating point may sit an ulp off).
_LIMIT_NUDGE = 1e-9
# A shaft rate toward a surface within this fraction of |d.v| + D_out |omega| is round-off: the
# wheel touches the surface at its turning point.
_TOUCH_TOL = 1e-10


@dataclass(frozen=True)
class _Settings:
    """The validated options of one simulation."""

    t_final: float
    t0: float
    reset: str
    rtol: float
    atol: float
    max_step: float
    max_steps: int
    max_events: int
    zeno_events: int
    zeno_window: float
    max_back_emf: float  # the runaway guard [V]

    def tolerances(self) -> Tolerances:
        """The integrator's tolerances, as the result records them."""
        return Tolerances(self.rtol, self.atol, self.max_step)


def runaway_speed(settings: _Settings, p: RobotParameters) -> float:
    """``|v| + D_out |omega|`` at which a motor's back-EMF could reach ``max_back_emf``."""
    return settings.max_back_emf * p.R / (p.kb * p.n)


def time_stops(
    settings: _Settings,
    signal_breaks: np.ndarray,
    user_breaks: np.ndarray,
    sample_time: float | None,
    signal_jumps: bool = False,
) -> tuple[np.ndarray, set[float], set[float]]:
    """The times the integrator steps onto, which of them are input jumps, which are samples.

    Parameters
    ----------
    settings : _Settings
        ``t0`` and ``t_final``.
    signal_breaks : ndarray
        Kinks of the input (grid points of a sampled input).
    user_breaks : ndarray
        Declared input jumps (``breakpoints=``); those outside ``(t0, t_final)`` are ignored.
    sample_time : float or None
        ``dt`` of a sampled controller: its instants ``t0 + k*dt`` are time events.
    signal_jumps : bool
        The input jumps at its breakpoints (a held input) instead of only kinking there.

    Returns
    -------
    tuple
        ``(stops, breaks, sample_times)``: sorted stop times ending with ``t_final``, the stops
        at which the integrator restarts with the input's right-hand limit, the sample
        instants.
    """
    t0, t_final = settings.t0, settings.t_final
    user = user_breaks[(user_breaks > t0) & (user_breaks < t_final)]
    samples: np.ndarray = np.zeros(0)
    if sample_time is not None:
        count = math.floor((t_final - t0) / sample_time * (1 + 1e-12))
        if count > settings.max_steps:  # refused before the grid is allocated
            raise SimulationError(
                f"the controller's sample time dt = {sample_time:.6g} s gives {count:.4g} "
                f"samples over [{t0:.6g}, {t_final:.6g}] s, more than the work budget "
                f"max_steps={settings.max_steps} allows (every sample restarts the integrator); "
                "check the controller's dt, or raise budgets=Budgets(max_steps=...)"
            )
        samples = t0 + sample_time * np.arange(1, count + 1)
        samples = samples[samples < t_final]
    sample_times = set(samples.tolist())
    stops = np.unique(np.concatenate([[t_final], signal_breaks, user, samples]))
    jumps = set(signal_breaks[(signal_breaks > t0) & (signal_breaks < t_final)].tolist())
    breaks = set(user.tolist()) | sample_times | (jumps if signal_jumps else set())
    return stops, breaks, sample_times


class _Integrator:
    """The event loop. One instance per simulation; not part of the public API."""

    def __init__(
        self,
        plant: _Plant,
        system: _Hybrid | _FixedModel,
        signal: InputSignal,
        x0: np.ndarray,
        settings: _Settings,
        timepts: np.ndarray | None,
        breakpoints: np.ndarray,
        law: FeedbackLaw,
    ) -> None:
        self.plant, self.sys, self.signal = plant, system, signal
        self.sliding_model = system.sliding_model if isinstance(system, _Hybrid) else "equivalent"
        self.settings = settings
        self.law = law
        self._closed: tuple[object, Callable[..., np.ndarray]] | None = None
        self.t_final, self.reset, self.timepts = settings.t_final, settings.reset, timepts
        self.rtol, self.atol, self.max_step = settings.rtol, settings.atol, settings.max_step
        self.max_steps = settings.max_steps
        self.speed_cap = runaway_speed(settings, plant.p)
        self.d_out = plant.p.D_out
        self.zeno: deque[float] = deque(maxlen=settings.zeno_events)
        self.zeno_window = settings.zeno_window
        self.t0 = settings.t0
        self.t = settings.t0
        self.n_total = plant.n + law.n_extra  # plant states, then a controller's states
        system.set_width(self.n_total)
        self.y = np.concatenate([x0, law.x0]) if law.n_extra else x0.copy()
        self.ws = rk.Workspace(self.n_total)
        self.out_u: list[np.ndarray] = []  # applied voltage, recorded in closed loop
        self.out_t: list[float] = []
        self.out_y: list[np.ndarray] = []
        self.out_r: list[np.ndarray] = []
        self.out_m: list[int] = []
        self.events: list[Event] = []
        self.n_steps = self.n_rejected = 0
        self.n_rhs = 0
        self.stops, self.breaks, self.sample_times = time_stops(
            settings, signal.breakpoints, breakpoints, law.sample_time, signal.jumps
        )
        self.next_tp = 0  # index of the next output time to record
        self._slope: np.ndarray | None = None  # G @ f at the current point, when known
        self._slope_next: np.ndarray | None = None

    def rhs(self) -> Callable[..., np.ndarray]:
        """The right-hand side ``f(t, x, u_ff)`` of the current mode, with the loop closed."""
        raw = self.sys.rhs
        if self.law.is_open_loop:
            return raw
        if self._closed is None or self._closed[0] is not raw:
            self._closed = (raw, self.law.wrap(raw, self.sys.radii_at))
        return self._closed[1]

    # ------------------------------------------------------------------ output
    def _record(self, t: float, y: np.ndarray) -> None:
        self.out_t.append(t)
        self.out_y.append(y.copy())
        radii = np.array(self.sys.radii_at(y), dtype=float)
        self.out_r.append(radii)
        self.out_m.append(self.sys.mode())
        if not self.law.is_open_loop:
            self.out_u.append(self.law.applied(t, y, self.signal(t), self.sys.radii_at))

    def _record_grid(
        self, t_end: float, dense: rk.DenseStep | None, y_end: np.ndarray, inclusive: bool
    ) -> None:
        """Record requested output times in (t, t_end] (or [t, t_end) when not inclusive)."""
        tp = self.timepts
        if tp is None:
            return
        j = self.next_tp
        k = j
        while k < tp.size and (tp[k] < t_end or (inclusive and tp[k] == t_end)):
            k += 1
        if k == j:
            return
        ts = tp[j:k]
        self.next_tp = k
        inner = (ts > self.t) & (ts < t_end)
        Ys = dense.many(ts[inner]) if inner.any() and dense is not None else None
        col = 0
        for tj, is_inner in zip(ts.tolist(), inner.tolist(), strict=True):
            if is_inner:
                assert Ys is not None
                self._record(tj, Ys[:, col])
                col += 1
            else:
                self._record(tj, y_end if tj == t_end else self.y)

    # ------------------------------------------------------------------ main loop
    def run(self) -> None:
        sys, _plant = self.sys, self.plant
        u_at = self.signal.at
        t_final = self.t_final
        if self.law.sample_time is not None:
            self.law.sample(self.t0, self.y, self.sys.radii_at(self.y))
        if self.timepts is None:
            self._record(self.t0, self.y)
        self._record_grid(self.t0, None, self.y, inclusive=True)
        self.f = self._f(self.t, self.y)
        self._immediate_events()
        h = min(1e-3, t_final - self.t0, self.max_step)
        stop_idx = 0
        nodes = rk.STAGE_NODES
        while self.t < t_final:
            while self.stops[stop_idx] <= self.t:
                stop_idx += 1
            t_stop = float(self.stops[stop_idx])
            t, y, f = self.t, self.y, self.f
            # --- one accepted step
            rejected = False
            while True:
                if self.n_steps + self.n_rejected >= self.max_steps:
                    raise work_budget_error(
                        self.settings, t, self.n_steps, self.n_rejected, len(self.events)
                    )
                h_try = min(h, self.max_step)
                last = t + h_try >= t_stop
                if last:
                    h_try = t_stop - t
                min_h = 16.0 * np.spacing(max(abs(t), 1.0))
                if h_try < min_h and not last:
                    raise underflow_error(t, h_try)
                times = t + nodes * h_try
                if last and t_stop in self.breaks:  # the input's left limit at the jump
                    times = np.minimum(times, t_stop - _LIMIT_NUDGE * h_try)
                U = u_at(times)
                y1, f1 = rk.rk_step(self.rhs(), t, y, f, h_try, U, self.ws)
                self.n_rhs += 12
                scale = self.atol + self.rtol * np.maximum(np.abs(y), np.abs(y1))
                err = rk.error_norm(self.ws, h_try, scale)
                if not math.isfinite(err):
                    self.n_rejected += 1
                    h = rk.MAX_SHRINK * h_try
                    continue
                if err <= 1.0:
                    factor = (
                        rk.MAX_GROWTH
                        if err == 0.0
                        else min(rk.MAX_GROWTH, rk.SAFETY * err**rk.ERROR_EXPONENT)
                    )
                    if rejected:
                        factor = min(1.0, factor)
                    # a step cut short to land on a stop does not shrink the next one
                    h = max(h_try * factor, h) if last else h_try * factor
                    break
                self.n_rejected += 1
                rejected = True
                h = h_try * max(rk.MAX_SHRINK, rk.SAFETY * err**rk.ERROR_EXPONENT)
            self.n_steps += 1
            t1 = t_stop if last else t + h_try
            if math.hypot(y1[3], y1[4]) + self.d_out * abs(y1[5]) > self.speed_cap:
                raise runaway_error(self.settings, self.plant.p, t1, y1[3:6])
            dense = None
            if sys.G.shape[0]:
                found, dense = self._find_event(t, y, f, t1, y1, f1, h_try, U)
                if found is not None:
                    t_ev, row, y_ev = found
                    self._record_grid(t_ev, dense, y_ev, inclusive=False)
                    self._record(t_ev, y_ev)
                    self.t, self.y = t_ev, y_ev
                    self._handle(row)
                    self._immediate_events()
                    h *= _RESTART_FACTOR
                    self._slope = None
                    continue
            if self.timepts is not None:
                if dense is None and self._grid_in(t, t1):
                    dense = rk.dense_step(self.rhs(), t, h_try, y, y1, f, f1, self.ws, u_at)
                    self.n_rhs += 3
                self._record_grid(t1, dense, y1, inclusive=True)
            else:
                self._record(t1, y1)
            self.t, self.y, self.f = t1, y1, f1
            self._slope = self._slope_next
            if last and t1 in self.breaks:
                if t1 in self.sample_times:  # the sampled controller updates its output
                    self.law.sample(t1, y1, self.sys.radii_at(y1))
                    if self.timepts is None:
                        self._record(t1, y1)  # the held output's right-hand value
                # restart with the input's right limit (a jump may sit an ulp to either side)
                gap = float(self.stops[min(stop_idx + 1, self.stops.size - 1)]) - t1
                u_right = self.signal(t1 + _LIMIT_NUDGE * max(gap, 0.0))
                self.n_rhs += 1
                self.f = self.rhs()(t1, y1, u_right)
                self._slope = None
                self._immediate_events()
        if self.timepts is not None and (not self.out_t or self.out_t[-1] != t_final):
            self._record(t_final, self.y)

    def _grid_in(self, t: float, t1: float) -> bool:
        tp = self.timepts
        assert tp is not None
        j = self.next_tp
        return j < tp.size and tp[j] <= t1

    def _f(self, t: float, y: np.ndarray) -> np.ndarray:
        self.n_rhs += 1
        return self.rhs()(t, y, self.signal(t))

    # ------------------------------------------------------------------ events
    def _find_event(
        self,
        t: float,
        y: np.ndarray,
        f: np.ndarray,
        t1: float,
        y1: np.ndarray,
        f1: np.ndarray,
        h: float,
        U: np.ndarray,
    ) -> tuple[tuple[float, int, np.ndarray] | None, rk.DenseStep | None]:
        G, g0 = self.sys.G, self.sys.g0
        gb = G @ y1 + g0
        sa = G @ f if self._slope is None else self._slope
        sb = G @ f1
        self._slope_next = sb
        dip = (sa < 0.0) & (sb > 0.0)
        if gb.min() >= 0.0 and not dip.any():
            return None, None
        ga = np.maximum(G @ y + g0, 0.0)
        sa = sa * h
        sb = sb * h
        flagged = gb < 0.0
        # A dip below zero inside the step with both ends inside (e.g. a wheel reversing
        # near a boundary): test the cubic Hermite interpolant's minimum.
        dip &= ~flagged
        for r in np.nonzero(dip)[0]:
            if _hermite_min(ga[r], sa[r], gb[r], sb[r]) >= 0.25 * max(ga[r], gb[r]):
                dip[r] = False
        flagged |= dip
        if not flagged.any():
            return None, None
        dense = rk.dense_step(self.rhs(), t, h, y, y1, f, f1, self.ws, self.signal.at)
        self.n_rhs += 3
        rows = np.nonzero(flagged)[0]
        ts = t + _SAMPLES * (t1 - t)
        ts[-1] = t1
        Ys = dense.many(ts)
        Ys[:, -1] = y1
        best: tuple[float, int] | None = None
        for r in rows:
            vals = G[r] @ Ys + g0[r]
            neg = np.nonzero(vals < 0.0)[0]
            if neg.size == 0:
                continue
            k = int(neg[0])
            a = t if k == 0 else float(ts[k - 1])
            ga_r = float(ga[r]) if k == 0 else float(vals[k - 1])
            b = float(ts[k])
            g_r = dense.scalar(G[r], float(g0[r]))
            if ga_r == 0.0 and k == 0:
                # The row starts on its surface (the event just handled, or a wheel resting on
                # a switching angle): it was not due at t, so its root lies inside the step.
                a, ga_r = _leave_surface(g_r, t, b)
            if ga_r == 0.0:
                t_root = a
            else:
                from scipy.optimize import brentq  # imported by the first event located

                t_root = brentq(
                    g_r,
                    a,
                    b,
                    xtol=1e-15 * max(1.0, abs(b)),
                    rtol=4.0 * np.finfo(float).eps,
                )
            if best is None or t_root < best[0]:
                best = (t_root, int(r))
        if best is None:
            return None, dense
        t_ev, r_ev = best
        y_ev = y1.copy() if t_ev == t1 else dense(t_ev)
        return (t_ev, r_ev, y_ev), dense

    def _immediate_events(self) -> None:
        """Handle events that are due at the current instant (simultaneous crossings)."""
        sys = self.sys
        touched: set[int] = set()
        for _ in range(4 * self.plant.N + 4):
            if not sys.G.shape[0]:
                return
            g = sys.G @ self.y + sys.g0
            s = sys.G @ self.f
            tol = 1e-10 * (1.0 + np.abs(sys.G) @ np.abs(self.f))
            # a velocity jump (impact) can put a sliding wheel's L* beyond an exit radius at
            # once: that slide ends now, whichever way L* moves next
            beyond = sys.exit_rows & (g < -1e-12 * (1.0 + np.abs(sys.G) @ np.abs(self.y)))
            due_now = ((g <= 0.0) & (s < -tol)) | beyond
            due = [r for r in np.nonzero(due_now)[0] if r not in touched]
            if not due:
                return
            if self._handle(int(due[0])):
                touched.clear()  # the rows were rebuilt
            else:
                touched.add(int(due[0]))  # a grazing touch: this row has been decided
        raise stuck_error(self.t)

    def _handle(self, row: int) -> bool:
        """Apply the event of constraint ``row`` at the current time and state.

        Returns False when no event happens: a wheel that touches a switching angle while both
        sectors' shaft rates point back into its sector stays there (a grazing touch).
        """
        sys = self.sys
        assert isinstance(sys, _Hybrid)
        plant = self.plant
        i, kind = sys.meta[row]
        t, y = self.t, self.y.copy()
        mode_before = sys.mode()
        r_before = float(sys.radii_at(y)[i])
        w = plant.w
        ended: list[tuple[int, int, float]] = []  # slides the impact ends: wheel, lower, L* before
        if kind in (_UP, _LO):
            s = sys.sectors[i]
            new = s + 1 if kind == _UP else s - 1
            b = (s + 0.5) * w if kind == _UP else (s - 0.5) * w
            y[6 + i] = b
            radii_old = sys.radii_at(y)
            radii_new = radii_old.copy()
            radii_new[i] = plant.radius_of_sector(new)
            V_new, exits = y[3:6].copy(), []
            if self.reset == "impact":
                # sliding wheels take part at their L* on both sides (docs/model.md §5)
                V_new, exits = self._impact(radii_old, radii_new, y[3:6])
            direction = 1.0 if kind == _UP else -1.0  # sign of a shaft rate toward the surface
            rate_here = plant.dirs[i] @ y[3:5] + radii_old[i] * y[5]
            rate_there = plant.dirs[i] @ V_new[:2] + radii_new[i] * V_new[2]
            if direction * rate_there > 0.0:
                sys.sectors[i] = new
                y[3:6] = V_new
                for j, low, sector in exits:
                    y[6 + j] = (low + 0.5) * w
                    sys.sectors[j] = sector
                    sys.sliding[j] = None
                    ended.append((j, low, float(radii_old[j])))
                ev_kind = EventKind.SWITCH.value
            elif direction * rate_here > 0.0 and not self._turning_back(i, y, radii_old, direction):
                # both sectors' shaft rates point into the surface: slide on it
                sys.sliding[i] = s if kind == _UP else new
                ev_kind = EventKind.SLIDE_START.value
                self._check_equivalent_radius(i, y, s if kind == _UP else new)
            else:
                # both point back into this sector: the wheel touched the surface and leaves it
                self.y = y
                self.f = self._f(t, y)
                return False
        else:
            lower = sys.sliding[i]
            assert lower is not None
            b = (lower + 0.5) * w
            y[6 + i] = b
            sys.sectors[i] = lower if kind == _EXIT_LO else lower + 1
            sys.sliding[i] = None
            ev_kind = EventKind.SLIDE_END.value
        sys.rebuild()
        self.y = y
        self.f = self._f(t, y)
        radii_after = sys.radii_at(y)
        happened = [(i, ev_kind, float(b), r_before)]
        happened += [(j, EventKind.SLIDE_END.value, (low + 0.5) * w, r) for j, low, r in ended]
        for wheel, what, at, r0 in happened:
            ev = Event(
                t, wheel + 1, what, at, r0, float(radii_after[wheel]), mode_before, sys.mode()
            )
            self.events.append(ev)
        # one row after the instant's events: a slide the impact ended is never recorded
        # with its L* beyond the radius it left at
        self._record(t, y)
        for _ in happened:
            self._zeno_check(t)
        if len(self.events) > self.settings.max_events:
            raise event_budget_error(self.settings, t, self.events[-1])
        return True

    def _impact(
        self, radii_old: np.ndarray, radii_new: np.ndarray, V: np.ndarray
    ) -> tuple[np.ndarray, list[tuple[int, int, int]]]:
        """The impact's velocity (docs/model.md §5), and the slides it ends.

        A sliding wheel whose ``L*`` the new velocity puts outside its two radii (both shaft
        rates of one sign) leaves its slide at the radius it passes: the impact is solved again
        with that wheel at that radius (``radii_new`` is updated), until no slide is left out of
        range (at most ``N`` passes). Returns the velocity and ``(wheel, lower sector, sector
        it leaves to)`` per ended slide.
        """
        plant, sys = self.plant, self.sys
        assert isinstance(sys, _Hybrid)
        exits: list[tuple[int, int, int]] = []
        V_new = _impact(plant.p, radii_old, radii_new, V)
        for _ in range(plant.N):
            ended = False
            for j, low in enumerate(sys.sliding):
                if low is None or any(j == e[0] for e in exits):
                    continue
                dv = plant.dirs[j] @ V_new[:2]
                rate_lo = dv + plant.radius_of_sector(low) * V_new[2]
                rate_up = dv + plant.radius_of_sector(low + 1) * V_new[2]
                if rate_lo * rate_up > 0.0:
                    sector = low if abs(rate_lo) <= abs(rate_up) else low + 1
                    radii_new[j] = plant.radius_of_sector(sector)
                    exits.append((j, low, sector))
                    ended = True
            if not ended:
                break
            V_new = _impact(plant.p, radii_old, radii_new, V)
        return V_new, exits

    def _turning_back(self, i: int, y: np.ndarray, radii: np.ndarray, direction: float) -> bool:
        """A wheel that reaches the surface at its turning point (approach rate at round-off
        level, ``L*`` on the exit radius) and whose approach rate is shrinking: a grazing
        touch, not a slide that would end at the same instant (a start/end loop otherwise)."""
        plant = self.plant
        d = plant.dirs[i]
        rate_here = direction * (d @ y[3:5] + radii[i] * y[5])
        scale = abs(float(d @ y[3:5])) + plant.p.D_out * abs(float(y[5]))
        if rate_here > _TOUCH_TOL * scale:
            return False
        f = self.rhs()(self.t, y, self.signal(self.t))
        self.n_rhs += 1
        return bool(direction * (d @ f[3:5] + radii[i] * f[5]) < 0.0)

    def _check_equivalent_radius(self, i: int, y: np.ndarray, lower: int) -> None:
        """A slide starts only where ``L*`` lies between the two sectors' radii (model §6)."""
        plant = self.plant
        a, b = sorted((plant.radius_of_sector(lower), plant.radius_of_sector(lower + 1)))
        with np.errstate(divide="ignore", invalid="ignore"):
            L_star = -float(plant.dirs[i] @ y[3:5]) / float(y[5])
        slack = 1e-9 * (b - a)
        if not (a - slack <= L_star <= b + slack):
            raise equivalent_radius_error(i + 1, self.t, L_star, a, b)

    def _zeno_check(self, t: float) -> None:
        self.zeno.append(t)
        if len(self.zeno) == self.zeno.maxlen and t - self.zeno[0] < self.zeno_window:
            raise zeno_error(self.events[-len(self.zeno) :], t - self.zeno[0], t)

    def result(self, label: str) -> SimulationResult:
        time = np.array(self.out_t)
        Y = np.array(self.out_y).T
        n = self.plant.n
        feedforward = self.signal.at(time) if time.size else np.zeros((self.plant.N, 0))
        inputs = feedforward if self.law.is_open_loop else np.array(self.out_u).T
        return SimulationResult(
            time=time,
            states=Y[:n],
            inputs=inputs,
            contact_radius=np.array(self.out_r).T,
            mode=np.array(self.out_m, dtype=int),
            events=tuple(self.events),
            params=self.plant.p,
            model=label,
            reset=self.reset,
            t_final=self.t_final,
            t0=self.t0,
            sliding_model=self.sliding_model,
            feedforward=None if self.law.is_open_loop else feedforward,
            time_saturated=time_saturated(time, self.law.saturated(inputs)),
            controller_states=Y[n:] if self.law.n_extra else None,
            controller_samples=self.law.samples(),
            tolerances=self.settings.tolerances(),
            every_step=self.timepts is None,
            stats={
                "n_steps": self.n_steps,
                "n_rejected": self.n_rejected,
                "n_rhs": self.n_rhs,
                "n_events": len(self.events),
                "compiled": 0,
            },
        )


def work_budget_error(
    settings: _Settings, t: float, n_steps: int, n_rejected: int, n_events: int
) -> SimulationError:
    """The work budget ran out at ``t``."""
    return SimulationError(
        f"work budget max_steps={settings.max_steps} exhausted at t = {t:.9g} s of "
        f"{settings.t_final:g} s ({n_steps} steps accepted, {n_rejected} "
        f"rejected, {n_events} events); an input with many jumps "
        "can be declared with breakpoints=, else raise max_steps or loosen "
        "rtol/atol"
    )


def underflow_error(t: float, h: float) -> SimulationError:
    """The step size fell below round-off at ``t``."""
    return SimulationError(
        f"step size underflow at t = {t:.12g} s (h = {h:.3g} s); the "
        "solution may be non-finite or the tolerances too tight"
    )


def stuck_error(t: float) -> ZenoError:
    """Events keep falling due at ``t``."""
    return ZenoError(
        f"events keep falling due at t = {t:.12g} s without the state moving on; "
        "no consistent continuation was found"
    )


def event_budget_error(settings: _Settings, t: float, last: Event) -> SimulationError:
    """The event budget ran out at ``t`` (``last`` is the event that exceeded it)."""
    return SimulationError(
        f"event budget max_events={settings.max_events} exhausted at t = {t:.9g} s "
        f"of {settings.t_final:g} s ({last.kind} of wheel {last.wheel}); the motion "
        "switches contact too often for this horizon (a state diverging under an unstable "
        "controller, or very large inputs?): check the controller, shorten t_final or raise "
        "max_events"
    )


def runaway_error(
    settings: _Settings, p: RobotParameters, t: float, V: np.ndarray
) -> SimulationError:
    """The runaway guard (``Budgets.max_back_emf``) stopped the run at ``t`` at velocity ``V``."""
    speed, omega = math.hypot(V[0], V[1]), abs(V[2])
    emf = p.kb * p.n * (speed + p.D_out * omega) / p.R
    return SimulationError(
        f"runaway at t = {t:.9g} s of {settings.t_final:g} s: the body moves at {speed:.4g} m/s "
        f"and {omega:.4g} rad/s, where a motor's back-EMF could reach {emf:.4g} V, beyond "
        f"max_back_emf = {settings.max_back_emf:g} V (100 times the 24 V motor limit by "
        "default); the state is diverging: an unstable controller in the loop (check its "
        "gains and signs, or give saturation=) or inputs far beyond what the motors take. "
        "If such speeds are meant, raise budgets=Budgets(max_back_emf=...)"
    )


def equivalent_radius_error(
    wheel: int, t: float, L_star: float, a: float, b: float
) -> SimulationError:
    """A slide would start with ``L*`` outside the two sectors' radii."""
    return SimulationError(
        f"wheel {wheel} would slide at t = {t:.12g} s with the equivalent radius "
        f"L* = {L_star:.6g} m outside [{a:g}, {b:g}] m; no consistent continuation"
    )


def zeno_error(recent: list[Event], span: float, t: float) -> ZenoError:
    """``recent`` events piled up within ``span`` seconds before ``t``."""
    kinds = ", ".join(
        f"{k} x{sum(e.kind == k for e in recent)}" for k in dict.fromkeys(e.kind for e in recent)
    )
    wheels = sorted({e.wheel for e in recent})
    return ZenoError(
        f"{len(recent)} events ({kinds}; wheels {wheels}) within "
        f"{span:.3g} s at t = {t:.12g} s: a Zeno-like pile-up with no "
        "consistent continuation; check the parameters and inputs, or raise "
        "zeno_events/lower zeno_window if this is intended"
    )


def _hermite_min(g0: float, s0: float, g1: float, s1: float) -> float:
    """Minimum on [0, 1] of the cubic with values g0, g1 and (scaled) slopes s0, s1."""
    a = 2.0 * g0 - 2.0 * g1 + s0 + s1
    b = -3.0 * g0 + 3.0 * g1 - 2.0 * s0 - s1
    c = s0
    cands = [0.0, 1.0]
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            cands += [(-b + sq) / (3.0 * a), (-b - sq) / (3.0 * a)]
    elif b != 0.0:
        cands.append(-c / (2.0 * b))
    vals = [((a * x + b) * x + c) * x + g0 for x in cands if 0.0 <= x <= 1.0]
    return min(vals)


def _leave_surface(g: Callable[[float], float], t: float, b: float) -> tuple[float, float]:
    """Where a function that is 0 at ``t`` and negative at ``b`` last is positive, or touches.

    Scans ``t + (b - t) 2^-j`` towards ``t``: the first point with ``g > 0`` brackets the root
    with ``b``. If there is none (the function is tangent at ``t`` and goes negative at once),
    the closest point after ``t`` at which it is already negative is the event (the excursion is
    below round-off there); the caller then decides the event from the rates at that point.
    """
    last_negative = b
    for j in range(1, 48):
        tau = t + (b - t) * 0.5**j
        if tau <= t:
            break
        value = g(tau)
        if value > 0.0:
            return tau, value
        if value < 0.0:
            last_negative = tau
    return last_negative, 0.0
