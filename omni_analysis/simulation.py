"""Event-accurate simulation of the switched robot, with sliding on attractive surfaces.

The detailed model is a hybrid system: between events each wheel stays in one contact sector
and the dynamics are one smooth mode of Table I (eqs. 2, 7, 9). :func:`simulate` integrates a
mode with an 8th-order Dormand–Prince method, watches linear event functions of the state
(the distance of each ``phi_i`` to the ends of its sector, and for sliding wheels the sliding
conditions), locates their zeros by root finding on the 7th-order continuous extension, and
restarts in the new mode exactly there.

Switching surfaces (MODEL_NOTES §6). When wheel i reaches a switching angle ``b``, the shaft
rate with the radius of the sector it is entering, ``(d_i·v + L_new*omega)/R``, decides:

- it still points onward: a ``"switch"``; the mode flips and the velocity is kept
  (``reset="continuous"``, the paper's assumption) or mapped by the plastic impact
  ``M2(L+) V+ = M1 V- + p0 J(L+)^T J(L-) V-`` (``reset="impact"``, MODEL_NOTES §5; wheels
  that slide meanwhile enter it with their equivalent radius on both sides, and their ``L*``
  follows the new velocity);
- it points back while the rate in the sector it leaves points into the surface: both sides
  flow into the surface, no crossing solution exists, and the wheel *slides*: ``phi_i``
  stays on ``b`` and eq. (9) uses the equivalent radius
  ``L_i* = -(cos psi_i vx + sin psi_i vy)/omega``, which makes ``phi_dot_i = 0`` and lies
  between ``D_in`` and ``D_out`` (``"slide_start"``). The wheel leaves (``"slide_end"``) when
  ``L_i*`` reaches the radius of one of the two sectors, into that sector. Several wheels may
  slide at once. Sliding starts and ends keep the velocity continuous under both resets.
- both rates point back into the sector it is in: the wheel touched the angle and leaves it
  again (a grazing touch, no event).

A crossing that begins on a surface (right after an event) is located inside the step, never
at its start, and a slide starts only with ``D_in <= L* <= D_out``.

A Zeno guard raises :class:`ZenoError` when many events pile up in a tiny time window, and a
step budget raises :class:`SimulationError`, so a simulation never hangs.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq

from . import _dop853 as rk
from .contact import ContactMode, check_shaft_angles, contact_mode, mode_index, sector_index
from .dynamics import moving_frame_from_jacobian, moving_frame_matrices, wheel_jacobian
from .inputs import InputSignal, as_input_signal
from .parameters import RobotParameters
from .results import Event, EventKind, SimulationResult

__all__ = ["SimulationError", "ZenoError", "simulate"]


class SimulationError(RuntimeError):
    """The integration could not continue (step size underflow, step budget exhausted)."""


class ZenoError(SimulationError):
    """Too many events in too short a time (a Zeno-like pile-up)."""


_UP, _LO, _EXIT_LO, _EXIT_UP = range(4)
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


class _Plant:
    """Precomputed per-robot data and right-hand sides (the hot path)."""

    def __init__(self, params: RobotParameters) -> None:
        self.p = params
        self.N = params.n_wheels
        self.n = 6 + self.N
        self.dirs = np.asarray(params.directions)
        self.w = params.sector_width
        self._fixed: dict[tuple[float, ...], Callable[..., np.ndarray]] = {}
        self._matrices: dict[tuple[float, ...], np.ndarray] = {}
        S = np.zeros((3, 3))
        S[0, 1], S[1, 0] = -1.0, 1.0
        self.mS = params.m * S  # the Coriolis block of C2, per unit omega

    def radius_of_sector(self, s: int) -> float:
        return self.p.D_out if s % 2 == 0 else self.p.D_in

    def mode_matrix(self, radii: tuple[float, ...]) -> np.ndarray:
        """``P`` with ``d/dt (V, phi) = P @ [V, omega*V, u]`` for fixed radii (eqs. 7, 9)."""
        P = self._matrices.get(radii)
        if P is None:
            p, N = self.p, self.N
            M2, C2_0, B2 = moving_frame_matrices(radii, 0.0, p)
            Minv = np.linalg.inv(M2)
            P = np.zeros((3 + N, 6 + N))
            P[:3, :3] = -Minv @ C2_0
            P[:3, 3:6] = -Minv @ self.mS
            P[:3, 6:] = Minv @ B2
            P[3:, :3] = wheel_jacobian(radii, p) / p.R
            self._matrices[radii] = P
        return P

    def fixed_rhs(self, radii: tuple[float, ...]) -> Callable[..., np.ndarray]:
        """RHS of one mode, with everything precomputed (the hot path)."""
        cached = self._fixed.get(radii)
        if cached is not None:
            return cached
        P = self.mode_matrix(radii)
        N, n = self.N, self.n
        cos, sin, empty = math.cos, math.sin, np.empty
        z = np.empty(6 + N)

        def rhs(t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
            _, _, th, vx, vy, w = y[:6].tolist()
            z[:3] = y[3:6]
            z[3] = w * vx
            z[4] = w * vy
            z[5] = w * w
            z[6:] = u
            out = empty(n)
            out[3:] = P @ z
            c, s = cos(th), sin(th)
            out[0] = c * vx - s * vy
            out[1] = s * vx + c * vy
            out[2] = w
            return out

        self._fixed[radii] = rhs
        return rhs

    def equivalent_radii(self, y: np.ndarray, base: np.ndarray, sliding: np.ndarray) -> np.ndarray:
        """Contact radii with ``L* = -(d·v)/omega`` for the sliding wheels."""
        radii = base.copy()
        radii[sliding] = -(self.dirs[sliding] @ y[3:5]) / y[5]
        return radii

    def sliding_rhs(self, base: np.ndarray, sliding: np.ndarray) -> Callable[..., np.ndarray]:
        """RHS while some wheels slide: eq. (9) with the state-dependent ``L*`` of each.

        Trial stage points past a sliding exit may put ``L*`` outside ``[D_in, D_out]`` (or
        make it infinite when ``omega`` passes 0): eq. (9) is evaluated there without
        validation (its analytic continuation), and a non-finite value makes the integrator
        reject the step and try a shorter one.
        """
        p, n = self.p, self.n

        def rhs(t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
            with np.errstate(divide="ignore", invalid="ignore"):
                radii = self.equivalent_radii(y, base, sliding)
            out = np.empty(n)
            if not np.all(np.isfinite(radii)):
                out.fill(np.nan)
                return out
            V = y[3:6]
            M2, C2, B2 = moving_frame_from_jacobian(
                np.column_stack([self.dirs, radii]), float(V[2]), p
            )
            out[3:6] = np.linalg.solve(M2, B2 @ u - C2 @ V)
            _shaft_and_pose_rates(out, y, self.dirs, radii, sliding, p.R)
            return out

        return rhs

    def filippov_rhs(
        self, base: np.ndarray, sliding: np.ndarray, L_lo: np.ndarray, L_up: np.ndarray
    ) -> Callable[..., np.ndarray]:
        """RHS while some wheels slide, Filippov's way: the velocity rate is the convex
        (multilinear) combination of the corner modes' rates whose shaft rates cancel."""
        idx = np.nonzero(sliding)[0]
        k = idx.size
        corners = []
        for bits in itertools.product((0, 1), repeat=k):
            radii = base.copy()
            radii[idx] = np.where(np.array(bits) == 0, L_lo, L_up)
            corners.append(self.mode_matrix(tuple(radii.tolist()))[:3])
        P_st = np.array(corners)  # (2^k, 3, 6+N)
        bits_arr = np.array(list(itertools.product((0, 1), repeat=k)), dtype=bool)
        span = L_up - L_lo
        n, R = self.n, self.p.R

        def rhs(t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
            V = y[3:6]
            with np.errstate(divide="ignore", invalid="ignore"):
                radii = self.equivalent_radii(y, base, sliding)
            lam = (L_up - radii[idx]) / span  # weight of the lower sector's field
            weights = np.where(bits_arr, 1.0 - lam, lam).prod(axis=1)
            out = np.empty(n)
            out[3:6] = weights @ (P_st @ np.concatenate((V, V[2] * V, u)))
            _shaft_and_pose_rates(out, y, self.dirs, radii, sliding, R)
            return out

        return rhs


def _shaft_and_pose_rates(
    out: np.ndarray,
    y: np.ndarray,
    dirs: np.ndarray,
    radii: np.ndarray,
    sliding: np.ndarray,
    R: float,
) -> None:
    """Fill eq. (2)'s pose rates and eq. (7)'s shaft rates (zero for sliding wheels) in ``out``."""
    V = y[3:6]
    dphi = (dirs @ V[:2] + radii * V[2]) / R
    dphi[sliding] = 0.0
    out[6:] = dphi
    c, s = math.cos(y[2]), math.sin(y[2])
    out[0] = c * V[0] - s * V[1]
    out[1] = s * V[0] + c * V[1]
    out[2] = V[2]


class _Hybrid:
    """Discrete state of the detailed model: each wheel's sector, or the surface it slides on."""

    def __init__(self, plant: _Plant, sectors: np.ndarray, sliding_model: str) -> None:
        self.plant = plant
        self.sliding_model = sliding_model
        self.sectors = [int(s) for s in sectors]
        self.sliding: list[int | None] = [None] * plant.N  # lower sector while sliding
        self.rebuild()

    # ------------------------------------------------------------------ views
    def base_radii(self) -> np.ndarray:
        return np.array([self.plant.radius_of_sector(s) for s in self.sectors])

    def sliding_mask(self) -> np.ndarray:
        return np.array([s is not None for s in self.sliding])

    def mode(self) -> int:
        if any(s is not None for s in self.sliding):
            return 0
        return mode_index([s % 2 == 0 for s in self.sectors])

    def radii_at(self, y: np.ndarray) -> np.ndarray:
        mask = self.sliding_mask()
        base = self.base_radii()
        return self.plant.equivalent_radii(y, base, mask) if mask.any() else base

    def rebuild(self) -> None:
        plant = self.plant
        mask = self.sliding_mask()
        base = self.base_radii()
        if mask.any() and self.sliding_model == "filippov":
            lows = [s for s in self.sliding if s is not None]
            L_lo = np.array([plant.radius_of_sector(s) for s in lows])
            L_up = np.array([plant.radius_of_sector(s + 1) for s in lows])
            self.rhs = plant.filippov_rhs(base, mask, L_lo, L_up)
        elif mask.any():
            self.rhs = plant.sliding_rhs(base, mask)
        else:
            self.rhs = plant.fixed_rhs(tuple(base))
        rows, offs, meta = [], [], []
        w = plant.w
        for i in range(plant.N):
            lower = self.sliding[i]
            if lower is None:
                s = self.sectors[i]
                g = np.zeros(plant.n)
                g[6 + i] = -1.0
                rows.append(g)
                offs.append((s + 0.5) * w)
                meta.append((i, _UP))
                g = np.zeros(plant.n)
                g[6 + i] = 1.0
                rows.append(g)
                offs.append(-(s - 0.5) * w)
                meta.append((i, _LO))
            else:
                r_lo = plant.radius_of_sector(lower)
                r_up = plant.radius_of_sector(lower + 1)
                g = np.zeros(plant.n)
                g[3:5], g[5] = plant.dirs[i], r_lo
                rows.append(g)
                offs.append(0.0)
                meta.append((i, _EXIT_LO))
                g = np.zeros(plant.n)
                g[3:5], g[5] = -plant.dirs[i], -r_up
                rows.append(g)
                offs.append(0.0)
                meta.append((i, _EXIT_UP))
        self.G = np.array(rows)
        self.g0 = np.array(offs)
        self.meta = meta


class _FixedModel:
    """A model without events (the average model or one fixed mode)."""

    def __init__(self, plant: _Plant, radii: tuple[float, ...], index: int) -> None:
        self.rhs = plant.fixed_rhs(radii)
        self._radii = np.array(radii)
        self._mode = index
        self.G = np.zeros((0, plant.n))
        self.g0 = np.zeros(0)
        self.meta: list[tuple[int, int]] = []

    def mode(self) -> int:
        return self._mode

    def radii_at(self, y: np.ndarray) -> np.ndarray:
        return self._radii


def _check_time(t_final: float) -> float:
    if isinstance(t_final, bool) or not isinstance(t_final, (int, float, np.integer, np.floating)):
        raise ValueError(f"t_final must be a number of seconds; got {t_final!r}")
    t = float(t_final)
    if not math.isfinite(t) or t <= 0.0:
        raise ValueError(f"t_final must be finite and positive [s]; got {t_final!r}")
    return t


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be finite and positive; got {value!r}")
    return v


def _initial_state(
    plant: _Plant,
    signal: InputSignal,
    wheel_angles: Sequence[float] | np.ndarray | None,
    initial_state: Sequence[float] | np.ndarray | None,
) -> np.ndarray:
    N = plant.N
    if initial_state is not None:
        if wheel_angles is not None:
            raise ValueError(
                "give either initial_state (which holds the wheel angles) or wheel_angles"
            )
        x0 = np.asarray(initial_state, dtype=float)
        if x0.shape != (6 + N,):
            raise ValueError(
                f"initial_state has the wrong shape; expected ({6 + N},) "
                f"(x, y, theta, vx, vy, omega, phi1..phi{N}) instead of {x0.shape}"
            )
        if not np.all(np.isfinite(x0)):
            raise ValueError("initial_state must be finite")
        check_shaft_angles(x0[6:], "initial_state[6:]")
        return x0.copy()
    phi = np.zeros(N) if wheel_angles is None else np.asarray(wheel_angles, dtype=float)
    if phi.shape != (N,):
        raise ValueError(
            f"wheel_angles has the wrong shape; expected ({N},) instead of {phi.shape}"
        )
    check_shaft_angles(phi, "wheel_angles")
    if signal.reference is not None:
        return signal.reference.initial_state(phi)
    return np.concatenate([np.zeros(6), phi])


def _resolve_model(
    model: str | int | ContactMode, plant: _Plant, x0: np.ndarray, sliding: str
) -> tuple[str, _Hybrid | _FixedModel]:
    p = plant.p
    if isinstance(model, str) and model == "detailed":
        return "detailed", _Hybrid(plant, sector_index(x0[6:], p), sliding)
    if isinstance(model, str) and model == "average":
        return "average", _FixedModel(plant, (p.L_average,) * plant.N, 0)
    if isinstance(model, str) and not model.lower().startswith("mode:"):
        raise ValueError(f"model must be 'detailed', 'average' or 'mode:K'; got {model!r}")
    m = contact_mode(model, p)
    return f"mode:{m.index}", _FixedModel(plant, m.radii, m.index)


def simulate(
    params: RobotParameters,
    inputs: Any,
    t_final: float,
    *,
    model: str | int | ContactMode = "detailed",
    wheel_angles: Sequence[float] | np.ndarray | None = None,
    initial_state: Sequence[float] | np.ndarray | None = None,
    reset: str = "continuous",
    sliding: str = "equivalent",
    timepts: Sequence[float] | np.ndarray | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    max_step: float = math.inf,
    max_steps: int = 500_000,
    max_events: int = 100_000,
    zeno_events: int = 200,
    zeno_window: float = 1e-9,
    breakpoints: Sequence[float] | np.ndarray | None = None,
) -> SimulationResult:
    """Simulate the detailed switched model (or the average model, or one mode) exactly.

    Parameters
    ----------
    params : RobotParameters
        The robot.
    inputs : callable, Reference or array_like
        Motor voltages [V]: ``u(t) -> (N,)`` (e.g. :func:`inverse_dynamics_input`; called with
        an array of times when it supports that, which is faster); a :class:`Reference`, whose
        average-model inverse dynamics is used (the paper's open-loop input); a constant
        ``(N,)`` array; or an ``(N, len(timepts))`` array sampled on ``timepts``, linearly
        interpolated (the integrator steps onto every sample time).
    t_final : float
        End time [s], > 0. The simulation starts at 0.
    model : str, int or ContactMode
        ``"detailed"`` (the switched model, default), ``"average"`` (eq. 11), or one fixed
        mode (``"mode:3"``, ``3`` or a :class:`ContactMode`).
    wheel_angles : array_like, shape (N,), optional
        Initial shaft angles [rad]; default zeros (MODEL_NOTES §9).
    initial_state : array_like, shape (6 + N,), optional
        Full initial state. Default: the reference's pose and velocity at ``t = 0`` when the
        input came from a reference (the paper starts at ``(1 m, 0, 0)``), else rest at the
        origin; the wheel angles from ``wheel_angles``.
    reset : {"continuous", "impact"}
        Velocity at a switch: continuous (the paper's model (9)), or the plastic impact map of
        MODEL_NOTES §5.
    sliding : {"equivalent", "filippov"}
        Continuation on an attractive switching surface. ``"equivalent"`` (default,
        MODEL_NOTES §6): eq. (9) with the equivalent radius ``L*`` of each sliding wheel.
        ``"filippov"``: the convex combination of the two sectors' vector fields whose shaft
        rate vanishes — the limit of ever finer chattering. Both put ``L*`` at the same place
        and leave the surface at the same conditions, but differ in the velocity rate because
        eq. (9) is nonlinear in ``L``.
    timepts : array_like, optional
        Output times [s] in ``[0, t_final]``: the output is there plus at every event (and it
        is the sample grid of an array input). Default: every integrator step and event.
    rtol, atol : float
        Integrator tolerances. The defaults give event times and final states within 1e-8
        of a tightly converged solution on the paper's cases.
    max_step : float
        Largest step [s].
    max_steps : int
        Work budget: integrator steps (accepted and rejected, each 12 right-hand-side
        evaluations); exceeding it raises :class:`SimulationError` with the time reached. The
        default, about 3 minutes of work at most, is 250 times what the paper's 30 s cases
        need. Counts work, not wall-clock time, so results never depend on machine speed.
    max_events : int
        Event budget (switches, slide starts and ends); exceeding it raises
        :class:`SimulationError`. The paper's cases have about 300.
    zeno_events, zeno_window : int, float
        Raise :class:`ZenoError` when ``zeno_events`` events fall within ``zeno_window``
        seconds.
    breakpoints : array_like, optional
        Times [s] at which the input is discontinuous (PWM edges, steps): the integrator
        steps onto each one and restarts there with ``u(t_b)``, instead of hunting the jump
        with rejected steps. Times outside ``(0, t_final)`` are ignored.

    Returns
    -------
    SimulationResult
        Time grid with every event time (twice: just before and just after) and ``t_final``
        exactly; states, inputs, contact radii, Table I mode (0 while a wheel slides), events
        and sliding intervals.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> res = simulate(p, paper_case(1), 2.0)
    >>> float(res.time[-1]), res.states.shape[0]
    (2.0, 9)
    >>> all(e.kind in ("switch", "slide_start", "slide_end") for e in res.events)
    True
    """
    if not isinstance(params, RobotParameters):
        raise ValueError(f"params must be a RobotParameters; got {type(params).__name__}")
    t_final = _check_time(t_final)
    if reset not in ("continuous", "impact"):
        raise ValueError(f"reset must be 'continuous' or 'impact'; got {reset!r}")
    if sliding not in ("equivalent", "filippov"):
        raise ValueError(f"sliding must be 'equivalent' or 'filippov'; got {sliding!r}")
    settings = _Settings(
        t_final=t_final,
        reset=reset,
        rtol=_positive("rtol", rtol),
        atol=_positive("atol", atol),
        max_step=float(max_step),
        max_steps=_count("max_steps", max_steps, 1),
        max_events=_count("max_events", max_events, 1),
        zeno_events=_count("zeno_events", zeno_events, 2),
        zeno_window=_positive("zeno_window", zeno_window),
    )
    if settings.rtol < 1e-14:
        raise ValueError(f"rtol must be at least 1e-14 (double precision); got {rtol!r}")
    if not settings.max_step > 0.0:
        raise ValueError(f"max_step must be positive [s]; got {max_step!r}")
    tp = _check_timepts(timepts, t_final)
    plant = _Plant(params)
    signal = as_input_signal(inputs, params, t_final, tp)
    x0 = _initial_state(plant, signal, wheel_angles, initial_state)
    label, system = _resolve_model(model, plant, x0, sliding)
    sim = _Integrator(plant, system, signal, x0, settings, tp, _check_breakpoints(breakpoints))
    sim.run()
    return sim.result(label)


@dataclass(frozen=True)
class _Settings:
    """The validated options of one simulation."""

    t_final: float
    reset: str
    rtol: float
    atol: float
    max_step: float
    max_steps: int
    max_events: int
    zeno_events: int
    zeno_window: float


def _count(name: str, value: int, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {value!r}")
    return int(value)


def _check_timepts(
    timepts: Sequence[float] | np.ndarray | None, t_final: float
) -> np.ndarray | None:
    if timepts is None:
        return None
    tp = np.asarray(timepts, dtype=float)
    if tp.ndim != 1 or tp.size == 0:
        raise ValueError("timepts must be a non-empty 1-D array of times [s]")
    if not np.all(np.isfinite(tp)) or np.any(np.diff(tp) <= 0):
        raise ValueError("timepts must be finite and strictly increasing [s]")
    if tp[0] < 0.0 or tp[-1] > t_final:
        raise ValueError(f"timepts must lie in [0, t_final] = [0, {t_final:g}] s")
    return tp


def _check_breakpoints(breakpoints: Sequence[float] | np.ndarray | None) -> np.ndarray:
    if breakpoints is None:
        return np.zeros(0)
    try:
        bp = np.asarray(breakpoints, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"breakpoints must be a 1-D array of times [s]; got {breakpoints!r}"
        ) from exc
    if not np.all(np.isfinite(bp)):
        raise ValueError("breakpoints must be finite times [s]")
    return bp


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
    ) -> None:
        self.plant, self.sys, self.signal = plant, system, signal
        self.sliding_model = system.sliding_model if isinstance(system, _Hybrid) else "equivalent"
        self.settings = settings
        self.t_final, self.reset, self.timepts = settings.t_final, settings.reset, timepts
        self.rtol, self.atol, self.max_step = settings.rtol, settings.atol, settings.max_step
        self.max_steps = settings.max_steps
        self.zeno: deque[float] = deque(maxlen=settings.zeno_events)
        self.zeno_window = settings.zeno_window
        self.t = 0.0
        self.y = x0.copy()
        self.ws = rk.Workspace(plant.n)
        self.out_t: list[float] = []
        self.out_y: list[np.ndarray] = []
        self.out_r: list[np.ndarray] = []
        self.out_m: list[int] = []
        self.events: list[Event] = []
        self.n_steps = self.n_rejected = 0
        self.n_rhs = 0
        user = breakpoints[(breakpoints > 0.0) & (breakpoints < self.t_final)]
        self.stops = np.unique(np.concatenate([[self.t_final], signal.breakpoints, user]))
        self.breaks = set(user.tolist())  # input discontinuities: restart with u(t_b)
        self.next_tp = 0  # index of the next output time to record
        self._slope: np.ndarray | None = None  # G @ f at the current point, when known
        self._slope_next: np.ndarray | None = None

    # ------------------------------------------------------------------ output
    def _record(self, t: float, y: np.ndarray) -> None:
        self.out_t.append(t)
        self.out_y.append(y.copy())
        self.out_r.append(np.array(self.sys.radii_at(y), dtype=float))
        self.out_m.append(self.sys.mode())

    def _record_grid(
        self, t_end: float, dense: rk.DenseStep | None, y_end: np.ndarray, inclusive: bool
    ) -> None:
        """Record requested output times in (t, t_end] (or [t, t_end) when not inclusive)."""
        tp = self.timepts
        if tp is None:
            return
        j = self.next_tp
        while j < tp.size and (tp[j] < t_end or (inclusive and tp[j] == t_end)):
            tj = float(tp[j])
            if tj == t_end:
                self._record(tj, y_end)
            elif tj == self.t:
                self._record(tj, self.y)
            else:
                assert dense is not None
                self._record(tj, dense(tj))
            j += 1
        self.next_tp = j

    # ------------------------------------------------------------------ main loop
    def run(self) -> None:
        sys, _plant = self.sys, self.plant
        u_at = self.signal.at
        t_final = self.t_final
        if self.timepts is None:
            self._record(0.0, self.y)
        self._record_grid(0.0, None, self.y, inclusive=True)
        self.f = self._f(self.t, self.y)
        self._immediate_events()
        h = min(1e-3, t_final, self.max_step)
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
                    raise SimulationError(
                        f"work budget max_steps={self.max_steps} exhausted at t = {t:.9g} s of "
                        f"{self.t_final:g} s ({self.n_steps} steps accepted, {self.n_rejected} "
                        f"rejected, {len(self.events)} events); an input with many jumps "
                        "can be declared with breakpoints=, else raise max_steps or loosen "
                        "rtol/atol"
                    )
                h_try = min(h, self.max_step)
                last = t + h_try >= t_stop
                if last:
                    h_try = t_stop - t
                min_h = 16.0 * np.spacing(max(abs(t), 1.0))
                if h_try < min_h and not last:
                    raise SimulationError(
                        f"step size underflow at t = {t:.12g} s (h = {h_try:.3g} s); the "
                        "solution may be non-finite or the tolerances too tight"
                    )
                times = t + nodes * h_try
                if last and t_stop in self.breaks:  # the input's left limit at the jump
                    times = np.minimum(times, t_stop - _LIMIT_NUDGE * h_try)
                U = u_at(times)
                y1, f1 = rk.rk_step(sys.rhs, t, y, f, h_try, U, self.ws)
                self.n_rhs += 12
                scale = self.atol + self.rtol * np.maximum(np.abs(y), np.abs(y1))
                err = rk.error_norm(self.ws, h_try, scale)
                if not math.isfinite(err):
                    self.n_rejected += 1
                    h = 0.2 * h_try
                    continue
                if err <= 1.0:
                    factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
                    if rejected:
                        factor = min(1.0, factor)
                    # a step cut short to land on a stop does not shrink the next one
                    h = max(h_try * factor, h) if last else h_try * factor
                    break
                self.n_rejected += 1
                rejected = True
                h = h_try * max(0.2, 0.9 * err ** (-1.0 / 8.0))
            self.n_steps += 1
            t1 = t_stop if last else t + h_try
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
                    dense = rk.dense_step(sys.rhs, t, h_try, y, y1, f, f1, self.ws, u_at)
                    self.n_rhs += 3
                self._record_grid(t1, dense, y1, inclusive=True)
            else:
                self._record(t1, y1)
            self.t, self.y, self.f = t1, y1, f1
            self._slope = self._slope_next
            if last and t1 in self.breaks:
                # restart with the input's right limit (a jump may sit an ulp to either side)
                gap = float(self.stops[min(stop_idx + 1, self.stops.size - 1)]) - t1
                u_right = self.signal(t1 + _LIMIT_NUDGE * max(gap, 0.0))
                self.n_rhs += 1
                self.f = sys.rhs(t1, y1, u_right)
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
        return self.sys.rhs(t, y, self.signal(t))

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
        dense = rk.dense_step(self.sys.rhs, t, h, y, y1, f, f1, self.ws, self.signal.at)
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
            due = [r for r in np.nonzero((g <= 0.0) & (s < -tol))[0] if r not in touched]
            if not due:
                return
            if self._handle(int(due[0])):
                touched.clear()  # the rows were rebuilt
            else:
                touched.add(int(due[0]))  # a grazing touch: this row has been decided
        raise ZenoError(
            f"events keep falling due at t = {self.t:.12g} s without the state moving on; "
            "no consistent continuation was found"
        )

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
        if kind in (_UP, _LO):
            s = sys.sectors[i]
            new = s + 1 if kind == _UP else s - 1
            b = (s + 0.5) * w if kind == _UP else (s - 0.5) * w
            y[6 + i] = b
            radii_old = sys.radii_at(y)
            radii_new = radii_old.copy()
            radii_new[i] = plant.radius_of_sector(new)
            V_new = y[3:6].copy()
            if self.reset == "impact":
                V_new = self._impact_reset(radii_old, radii_new, y)
            direction = 1.0 if kind == _UP else -1.0  # sign of a shaft rate toward the surface
            rate_here = plant.dirs[i] @ y[3:5] + radii_old[i] * y[5]
            rate_there = plant.dirs[i] @ V_new[:2] + radii_new[i] * V_new[2]
            if direction * rate_there > 0.0:
                sys.sectors[i] = new
                y[3:6] = V_new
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
        self.events.append(
            Event(
                t,
                i + 1,
                ev_kind,
                float(b),
                r_before,
                float(sys.radii_at(y)[i]),
                mode_before,
                sys.mode(),
            )
        )
        self._record(t, y)
        self._zeno_check(t)
        if len(self.events) > self.settings.max_events:
            raise SimulationError(
                f"event budget max_events={self.settings.max_events} exhausted at t = {t:.9g} s "
                f"of {self.t_final:g} s ({self.events[-1].kind} of wheel {i + 1}); the motion "
                "switches contact too often for this horizon (very large inputs?): shorten "
                "t_final or raise max_events"
            )
        return True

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
        f = self.sys.rhs(self.t, y, self.signal(self.t))
        self.n_rhs += 1
        return bool(direction * (d @ f[3:5] + radii[i] * f[5]) < 0.0)

    def _impact_reset(
        self, radii_old: np.ndarray, radii_new: np.ndarray, y: np.ndarray
    ) -> np.ndarray:
        """The plastic impact map, with sliding wheels at their equivalent radius on both sides."""
        return _impact(self.plant.p, radii_old, radii_new, y[3:6])

    def _check_equivalent_radius(self, i: int, y: np.ndarray, lower: int) -> None:
        """A slide starts only where ``L*`` lies between the two sectors' radii (model §6)."""
        plant = self.plant
        a, b = sorted((plant.radius_of_sector(lower), plant.radius_of_sector(lower + 1)))
        with np.errstate(divide="ignore", invalid="ignore"):
            L_star = -float(plant.dirs[i] @ y[3:5]) / float(y[5])
        slack = 1e-9 * (b - a)
        if not (a - slack <= L_star <= b + slack):
            raise SimulationError(
                f"wheel {i + 1} would slide at t = {self.t:.12g} s with the equivalent radius "
                f"L* = {L_star:.6g} m outside [{a:g}, {b:g}] m; no consistent continuation"
            )

    def _zeno_check(self, t: float) -> None:
        self.zeno.append(t)
        if len(self.zeno) == self.zeno.maxlen and t - self.zeno[0] < self.zeno_window:
            recent = self.events[-len(self.zeno) :]
            kinds = ", ".join(
                f"{k} x{sum(e.kind == k for e in recent)}"
                for k in dict.fromkeys(e.kind for e in recent)
            )
            wheels = sorted({e.wheel for e in recent})
            raise ZenoError(
                f"{self.zeno.maxlen} events ({kinds}; wheels {wheels}) within "
                f"{t - self.zeno[0]:.3g} s at t = {t:.12g} s: a Zeno-like pile-up with no "
                "consistent continuation; check the parameters and inputs, or raise "
                "zeno_events/lower zeno_window if this is intended"
            )

    def result(self, label: str) -> SimulationResult:
        time = np.array(self.out_t)
        states = np.array(self.out_y).T
        inputs = self.signal.at(time) if time.size else np.zeros((self.plant.N, 0))
        return SimulationResult(
            time=time,
            states=states,
            inputs=inputs,
            contact_radius=np.array(self.out_r).T,
            mode=np.array(self.out_m, dtype=int),
            events=tuple(self.events),
            params=self.plant.p,
            model=label,
            reset=self.reset,
            t_final=self.t_final,
            sliding_model=self.sliding_model,
            stats={
                "n_steps": self.n_steps,
                "n_rejected": self.n_rejected,
                "n_rhs": self.n_rhs,
                "n_events": len(self.events),
            },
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


def _impact(
    p: RobotParameters, radii_old: np.ndarray, radii_new: np.ndarray, V: np.ndarray
) -> np.ndarray:
    """Plastic impact at the new contact (MODEL_NOTES §5)."""
    J_old = wheel_jacobian(radii_old, p)
    J_new = wheel_jacobian(radii_new, p)
    M2_new = moving_frame_matrices(radii_new, float(V[2]), p).M
    M1 = np.diag([p.m, p.m, p.Iv])
    return np.linalg.solve(M2_new, M1 @ V + p.p0 * J_new.T @ (J_old @ V))
