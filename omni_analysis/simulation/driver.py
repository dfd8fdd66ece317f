"""``simulate``: validates the options and drives the event loop."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..model.contact import ContactMode, check_shaft_angles, contact_mode, sector_index
from ..model.parameters import RobotParameters
from ._hybrid import ModelSpec
from ._integrator import _Integrator, _Settings
from ._plant import _Plant
from .inputs import InputSignal, as_input_signal
from .loop import FeedbackLaw
from .options import Budgets, Tolerances
from .results import SimulationResult

__all__ = ["compiled_core_is_cached", "simulate"]


def compiled_core_is_cached() -> bool:
    """Whether this machine already holds the compiled simulator core.

    The first compiled run on a machine compiles the core (tens of seconds, once); the command
    line says so before it starts. Best effort, from numba's cache index.

    Returns
    -------
    bool
        False when the next compiled run will compile the core; True when it is cached,
        numba is missing, or it cannot be told.
    """
    from . import _compiled

    return _compiled.is_cached()


def _check_time(t_final: float, t0: float = 0.0) -> tuple[float, float]:
    for name, value in (("t_final", t_final), ("t0", t0)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ValueError(f"{name} must be a number of seconds; got {value!r}")
        if not math.isfinite(float(value)):
            qualifier = "finite and positive" if name == "t_final" and t0 == 0.0 else "finite"
            raise ValueError(f"{name} must be {qualifier} [s]; got {value!r}")
    if float(t_final) <= float(t0):
        if float(t0) == 0.0:
            raise ValueError(f"t_final must be finite and positive [s]; got {t_final!r}")
        raise ValueError(f"t_final must be after t0 = {t0!r} s; got {t_final!r}")
    return float(t_final), float(t0)


def _robot_with(robot: RobotParameters, params: Mapping[str, Any] | None) -> RobotParameters:
    if not isinstance(robot, RobotParameters):
        raise ValueError(f"robot must be a RobotParameters; got {type(robot).__name__}")
    if params is None:
        return robot
    if not isinstance(params, Mapping):
        raise ValueError(
            "params must be a dict of the robot's fields to override (python-control's "
            f"params=), e.g. {{'m': 40.0}}; got {type(params).__name__}"
        )
    return robot.replace(**params)


def _settings(
    t_final: float, t0: float, reset: str, sliding: str, tolerances: Tolerances, budgets: Budgets
) -> _Settings:
    if reset not in ("continuous", "impact"):
        raise ValueError(f"reset must be 'continuous' or 'impact'; got {reset!r}")
    if sliding not in ("equivalent", "filippov"):
        raise ValueError(f"sliding must be 'equivalent' or 'filippov'; got {sliding!r}")
    if not isinstance(tolerances, Tolerances):
        raise ValueError(f"tolerances must be a Tolerances; got {type(tolerances).__name__}")
    if not isinstance(budgets, Budgets):
        raise ValueError(f"budgets must be a Budgets; got {type(budgets).__name__}")
    return _Settings(
        t_final=t_final,
        t0=t0,
        reset=reset,
        rtol=float(tolerances.rtol),
        atol=float(tolerances.atol),
        max_step=float(tolerances.max_step),
        max_steps=int(budgets.max_steps),
        max_events=int(budgets.max_events),
        zeno_events=int(budgets.zeno_events),
        zeno_window=float(budgets.zeno_window),
        max_back_emf=float(budgets.max_back_emf),
    )


def _initial_state(
    plant: _Plant,
    signal: InputSignal,
    wheel_angles: Sequence[float] | np.ndarray | None,
    initial_state: Sequence[float] | np.ndarray | None,
    t0: float = 0.0,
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
        return signal.reference.initial_state(phi, t0)
    return np.concatenate([np.zeros(6), phi])


def _constant_radius(model: str, plant: _Plant) -> tuple[str, None, tuple[float, ...]]:
    """``"constant:0.26"``: every wheel on one contact radius [m] (the average model's form)."""
    text = model.split(":", 1)[1].strip()
    try:
        L = float(text)
    except ValueError:
        raise ValueError(
            f"model 'constant:L' needs a radius in m, e.g. 'constant:0.25'; got {model!r}"
        ) from None
    if not math.isfinite(L) or L <= 0.0:
        raise ValueError(f"the constant contact radius must be finite and positive [m]; got {text}")
    return f"constant:{L:g}", None, (L,) * plant.N


def _resolve_model(
    model: str | int | ContactMode, plant: _Plant, x0: np.ndarray, sliding: str
) -> ModelSpec:
    p = plant.p
    if isinstance(model, str) and model == "detailed":
        return ModelSpec("detailed", sector_index(p, x0[6:]), None, 0, sliding)
    if isinstance(model, str) and model == "average":
        return ModelSpec("average", None, (p.L_average,) * plant.N, 0, "equivalent")
    if isinstance(model, str) and model.lower().startswith("constant:"):
        return ModelSpec(*_constant_radius(model, plant), 0, "equivalent")
    if isinstance(model, str) and not model.lower().startswith("mode:"):
        raise ValueError(
            f"model must be 'detailed', 'average', 'constant:L' or 'mode:K'; got {model!r}"
        )
    m = contact_mode(p, model)
    return ModelSpec(f"mode:{m.index}", None, tuple(m.radii), m.index, "equivalent")


def simulate(
    robot: RobotParameters,
    inputs: Any,
    t_final: float,
    *,
    model: str | int | ContactMode = "detailed",
    wheel_angles: Sequence[float] | np.ndarray | None = None,
    initial_state: Sequence[float] | np.ndarray | None = None,
    reset: str = "continuous",
    sliding: str = "equivalent",
    timepts: Sequence[float] | np.ndarray | None = None,
    breakpoints: Sequence[float] | np.ndarray | None = None,
    controller: object = None,
    saturation: float | Sequence[float] | np.ndarray | None = None,
    controller_state0: Sequence[float] | np.ndarray | None = None,
    controller_dt: float | None = None,
    t0: float = 0.0,
    tolerances: Tolerances = Tolerances(),  # noqa: B008 - a frozen value, safe to share
    budgets: Budgets = Budgets(),  # noqa: B008
    core: str = "auto",
    params: Mapping[str, Any] | None = None,
) -> SimulationResult:
    """Simulate the switched model (or the average, or one mode), each switch located exactly.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    inputs : callable, Reference, array_like or None
        Motor voltages [V], the feedforward when a ``controller`` is given: ``u(t) -> (N,)``
        (e.g. :func:`inverse_dynamics_input`), a :class:`Reference` (its average-model inverse
        dynamics, the paper's open-loop input), a constant ``(N,)`` array, an ``(N,
        len(timepts))`` array sampled on ``timepts`` (linearly interpolated), or None (zero).
    t_final : float
        End time [s], after ``t0``.
    model : str, int or ContactMode
        ``"detailed"`` (the switched model, default), ``"average"`` (eq. 11), one fixed mode
        (``"mode:3"``, ``3`` or a :class:`ContactMode`), or ``"constant:L"``: every wheel on
        the constant contact radius ``L`` [m].
    wheel_angles : array_like, shape (N,), optional
        Initial shaft angles [rad]; default zeros (docs/model.md §9).
    initial_state : array_like, shape (6 + N,), optional
        Full initial state; default the reference's pose and velocity at ``t0`` when the input
        came from a reference, else rest at the origin, with the wheels at ``wheel_angles``.
    reset : {"continuous", "impact"}
        Velocity at a switch: kept (the paper's eq. 9) or the plastic impact (docs/model.md §5).
    sliding : {"equivalent", "filippov"}
        Continuation on an attractive switching surface (docs/model.md §6): eq. (9) with the
        equivalent radius ``L*``, or the convex combination of the two sectors' fields.
    timepts : array_like, optional
        Output times [s] in ``[t0, t_final]`` (events are added); default every step and event.
    breakpoints : array_like, optional
        Times [s] at which the input jumps (PWM edges, steps): the integrator steps onto each.
    controller : callable or control.InputOutputSystem, optional
        In the loop, added to the input: ``k(t, x) -> (N,)`` volts on the plant state
        ``x = (x, y, theta, vx, vy, omega, phi1..phiN)``, or a python-control system (inputs
        matched by name to ``x .. phiN, L1..LN``, N volt outputs; discrete ones are held).
    saturation : float or sequence of float, optional
        Limit of the applied voltage per motor [V] (clipped to ``±saturation``).
    controller_state0 : array_like, optional
        Initial state of a python-control controller (default zeros).
    controller_dt : float, optional
        Sample period [s] of a callable ``controller``: evaluated at ``t0 + k*dt`` and held.
    t0 : float
        Start time [s] of the clock, the input and a sampled controller's instants.
    tolerances : Tolerances
        The integrator's ``rtol``, ``atol`` and ``max_step``.
    budgets : Budgets
        Caps on steps and events, the Zeno guard (:class:`SimulationError`, :class:`ZenoError`).
    core : {"auto", "compiled", "python"}
        The numba core, the interpreted reference core, or ``"auto"``: compiled where it
        applies (docs/guide/simulation.md lists what it runs; ``res.stats["compiled"]`` says
        which core ran, ``res.stats["python_controller_calls"]`` how often it called Python).
    params : dict, optional
        Overrides of the robot's fields, as python-control's ``params=``.

    Returns
    -------
    SimulationResult
        Every event time twice (just before and after) and ``t_final`` exactly; states,
        inputs, contact radii, Table I mode (0 while a wheel slides), events, sliding.

    Examples
    --------
    >>> p = RobotParameters.paper()
    >>> res = simulate(p, paper_case(1), 2.0)
    >>> float(res.time[-1]), res.states.shape[0]
    (2.0, 9)
    """
    robot = _robot_with(robot, params)
    t_final, t0 = _check_time(t_final, t0)
    settings = _settings(t_final, t0, reset, sliding, tolerances, budgets)
    tp = _check_timepts(timepts, t_final, t0)
    plant = _Plant(robot)
    law = FeedbackLaw(controller, plant.N, plant.n, saturation, controller_state0, controller_dt)
    signal = as_input_signal(robot, _feedforward(inputs, controller, plant.N), t_final, tp, t0)
    x0 = _initial_state(plant, signal, wheel_angles, initial_state, t0)
    spec = _resolve_model(model, plant, x0, sliding)
    return _run(core, plant, spec, signal, x0, settings, tp, _check_breakpoints(breakpoints), law)


#: rejected steps at least this many, and more than the accepted ones, draw a warning
REJECTED_STEPS_WARNING = 1000


def _warn_if_rejections_dominate(res: SimulationResult) -> SimulationResult:
    """Warn when most steps were rejected (the input or controller has jumps the integrator
    hunts for); returns ``res``."""
    accepted, rejected = res.stats["n_steps"], res.stats["n_rejected"]
    if rejected >= REJECTED_STEPS_WARNING and rejected > accepted:
        warnings.warn(
            f"the integrator rejected {rejected} steps and accepted {accepted}: the input "
            "(or the controller's output) likely jumps at instants the integrator does not "
            "know (PWM, steps). Declare them with breakpoints= (the jump times) and it steps "
            "onto each one instead of hunting for it",
            RuntimeWarning,
            stacklevel=4,
        )
    return res


def _feedforward(inputs: Any, controller: object, n_wheels: int) -> Any:
    if inputs is None:
        if controller is None:
            raise ValueError("inputs may be None only with a controller (zero feedforward)")
        return np.zeros(n_wheels)
    return inputs


def _run(
    core: str,
    plant: _Plant,
    spec: ModelSpec,
    signal: InputSignal,
    x0: np.ndarray,
    settings: _Settings,
    tp: np.ndarray | None,
    bps: np.ndarray,
    law: FeedbackLaw,
) -> SimulationResult:
    """Integrate with the compiled core where it applies (and ``core`` allows), else the
    interpreted one."""
    ctl = _compiled_plan(core, law, signal, settings, tp, plant)
    if ctl is not None:
        from ._compiled.bridge import input_arrays, simulate_compiled

        inp = input_arrays(signal, plant.N)
        assert inp is not None  # plan() accepted the input: it has a closed form
        res = simulate_compiled(plant, spec, signal, inp, x0, settings, tp, bps, law, ctl)
    else:
        sim = _Integrator(plant, spec.build(plant), signal, x0, settings, tp, bps, law)
        sim.run()
        res = sim.result(spec.label)
    return _warn_if_rejections_dominate(res)


def _compiled_plan(
    core: str,
    law: FeedbackLaw,
    signal: InputSignal,
    settings: _Settings,
    tp: np.ndarray | None,
    plant: _Plant,
) -> tuple[Any, ...] | None:
    """The compiled core's controller arrays when it runs this simulation, else None."""
    if core not in ("auto", "compiled", "python"):
        raise ValueError(f"core must be 'auto', 'compiled' or 'python'; got {core!r}")
    if core == "python":
        return None
    from ._compiled import plan

    reason, ctl = plan(law, signal, settings, tp, plant)
    if reason is not None and core == "compiled":
        raise ValueError(f"core='compiled' cannot run this simulation: {reason}")
    return ctl


def _check_timepts(
    timepts: Sequence[float] | np.ndarray | None, t_final: float, t0: float = 0.0
) -> np.ndarray | None:
    if timepts is None:
        return None
    tp = np.asarray(timepts, dtype=float)
    if tp.ndim != 1 or tp.size == 0:
        raise ValueError("timepts must be a non-empty 1-D array of times [s]")
    if not np.all(np.isfinite(tp)) or np.any(np.diff(tp) <= 0):
        raise ValueError("timepts must be finite and strictly increasing [s]")
    if tp[0] < t0 or tp[-1] > t_final:
        raise ValueError(f"timepts must lie in [t0, t_final] = [{t0:g}, {t_final:g}] s")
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
