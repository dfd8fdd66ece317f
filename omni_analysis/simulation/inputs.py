"""Input signals for the simulator: one vectorised form for callables, references and arrays."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.parameters import RobotParameters
from ..model.references import (
    InverseDynamicsInput,
    LineReference,
    Reference,
    inverse_dynamics_input,
)

__all__ = ["InputSignal", "as_input_signal", "held_input"]


@dataclass(frozen=True)
class InputSignal:
    """Motor voltages ``u(t)`` [V] in the form the simulator uses.

    Attributes
    ----------
    at : callable
        ``at(times) -> ndarray (N, len(times))`` for a 1-D array of times [s].
    n_inputs : int
        Number of inputs N.
    breakpoints : ndarray
        Times where the signal is not smooth (grid points of a sampled input); the integrator
        steps onto each of them.
    jumps : bool
        The signal jumps at its breakpoints (a held input): the integrator evaluates the steps
        before each one with its left-hand value and restarts with its right-hand one.
    reference : Reference or None
        The reference the input came from, if any (sets the default initial state).
    description : str
        What the signal is, for reports.
    builtin : tuple or None
        The signal in closed form for the compiled core: ``("harmonic", coef, rate, phase)``
        (a circle's inverse dynamics, ``coef @ [1, cos chi, sin chi]`` with
        ``chi = rate t + phase``), ``("line", (K_acc, K_damp, K_cor), start, rate)`` (a
        line's), ``("constant", u)``, ``("sampled", T, U)`` (linear interpolation) or
        ``("held", T, U)`` (zero-order hold, :func:`held_input`); None for a user's callable.
    """

    at: Callable[[np.ndarray], np.ndarray]
    n_inputs: int
    breakpoints: np.ndarray
    reference: Reference | None
    description: str
    builtin: tuple[Any, ...] | None = None
    jumps: bool = False

    def __call__(self, t: float) -> np.ndarray:
        """Input at one time, shape (N,)."""
        return self.at(np.array([float(t)]))[:, 0]


def _real_array(value: object, where: str) -> np.ndarray:
    """``value`` as a float array; complex, boolean-free non-numeric values are refused."""
    arr = np.asarray(value)
    if arr.dtype.kind == "c":
        raise ValueError(
            f"input u(t) returned complex values (dtype {arr.dtype}) {where}; expected real "
            "voltages [V]"
        )
    if arr.dtype.kind not in "biuf":
        raise ValueError(
            f"input u(t) returned non-numeric values (dtype {arr.dtype}) {where}; expected "
            "real voltages [V]"
        )
    return arr.astype(float, copy=False)


def _checked(fn: Callable[[np.ndarray], np.ndarray], n: int) -> Callable[[np.ndarray], np.ndarray]:
    def at(times: np.ndarray) -> np.ndarray:
        U = fn(times)
        if U.shape != (n, np.size(times)):
            raise ValueError(
                f"input u(t) has the wrong shape for {np.size(times)} times; expected "
                f"({n}, {np.size(times)}) instead of {U.shape}"
            )
        if not np.isfinite(U).all():
            bad = times[~np.all(np.isfinite(U), axis=0)]
            raise ValueError(
                f"input u(t) is not finite at t = {float(bad[0]):.9g} s; expected finite "
                "voltages [V]"
            )
        return U

    return at


def as_input_signal(
    robot: RobotParameters,
    inputs: object,
    t_final: float,
    timepts: np.ndarray | None = None,
    t0: float = 0.0,
) -> InputSignal:
    """Normalise ``inputs`` (callable, reference, constant or sampled array) to an InputSignal.

    Parameters
    ----------
    robot : RobotParameters
        Robot parameters (N wheels).
    inputs : callable, Reference, or array_like
        ``u(t) -> (N,)`` voltages [V]; a :class:`Reference` (its average-model inverse dynamics,
        as in the paper); a constant ``(N,)`` array; an ``(N, len(timepts))`` array sampled
        on ``timepts`` and interpolated linearly between them (python-control's convention);
        or an :class:`InputSignal` such as :func:`held_input` (samples held constant).
    t_final : float
        End of the simulation [s]; a sampled input must cover ``[0, t_final]``.
    timepts : ndarray, optional
        Sample times of an array input [s].
    t0 : float
        Start of the simulation [s]; a sampled input must cover ``[t0, t_final]``.

    Returns
    -------
    InputSignal
        The voltages in the simulator's form.
    """
    N = robot.n_wheels
    if isinstance(inputs, InputSignal):
        return _checked_signal(inputs, N, t0)
    if isinstance(inputs, Reference):
        inputs = _inverse_dynamics(inputs, robot)
    if isinstance(inputs, InverseDynamicsInput):
        if inputs.params != robot:
            raise ValueError(
                "the input was built for other robot parameters than the ones simulated; "
                "build it with inverse_dynamics_input(reference, params)"
            )
        # analytic in t, finite for valid parameters: no per-call checks on the hot path
        return InputSignal(
            inputs.evaluate,
            N,
            np.empty(0),
            inputs.reference,
            f"inverse dynamics of the {inputs.model} model along {inputs.reference.name}",
            _closed_form(inputs),
        )
    if callable(inputs):
        return _callable_signal(inputs, N)
    try:
        U = np.asarray(inputs, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            "inputs must be a callable u(t) -> (N,), a Reference, or an array of voltages; "
            f"got {type(inputs).__name__}"
        ) from exc
    if not np.all(np.isfinite(U)):
        raise ValueError("input values must be finite voltages [V]")
    if U.shape == (N,):
        const = U.copy()
        return InputSignal(
            lambda times: np.repeat(const[:, None], np.size(times), axis=1),
            N,
            np.empty(0),
            None,
            "constant voltages",
            ("constant", const),
        )
    if U.ndim != 2 or U.shape[0] != N:
        raise ValueError(
            f"input array has the wrong shape; expected ({N},) or ({N}, len(timepts)) "
            f"instead of {U.shape}"
        )
    if timepts is None:
        raise ValueError("a sampled input array needs timepts, the times of its columns [s]")
    T = np.asarray(timepts, dtype=float)
    if T.shape != (U.shape[1],):
        raise ValueError(
            f"timepts has the wrong shape; expected ({U.shape[1]},) to match the input "
            f"columns instead of {T.shape}"
        )
    if not np.all(np.isfinite(T)) or np.any(np.diff(T) <= 0):
        raise ValueError("timepts must be finite and strictly increasing [s]")
    if T[0] > t0 or T[-1] < t_final:
        raise ValueError(
            f"timepts must cover [t0, t_final] = [{t0:g}, {t_final:g}] s; got [{T[0]:g}, {T[-1]:g}]"
        )

    def interp(times: np.ndarray) -> np.ndarray:
        return np.vstack([np.interp(times, T, row) for row in U])

    inner = T[(T > t0) & (T < t_final)]
    return InputSignal(
        interp, N, inner, None, "sampled voltages (linear interpolation)", ("sampled", T, U)
    )


def held_input(times: Any, voltages: Any) -> InputSignal:
    """Voltages held constant from each sample to the next (a zero-order hold, as drives log).

    The simulator steps onto every sample time and never mixes two samples in one step, in
    both cores; before the first sample the first one applies, after the last the last one.

    Parameters
    ----------
    times : array_like, shape (K,)
        Sample times [s], finite and strictly increasing.
    voltages : array_like, shape (N, K)
        The voltage of each motor [V] from ``times[k]`` until ``times[k + 1]``.

    Returns
    -------
    InputSignal
        The held voltages, for the ``inputs`` argument of :func:`~omni_analysis.simulate`.

    Examples
    --------
    >>> import numpy as np
    >>> u = held_input([0.0, 1.0], np.array([[1.0, 2.0], [0.0, 0.0], [-1.0, 3.0]]))
    >>> u(0.999).tolist(), u(1.0).tolist()
    ([1.0, 0.0, -1.0], [2.0, 0.0, 3.0])
    """
    T, U = _numbers(times, "times"), _numbers(voltages, "voltages")
    if T.ndim != 1 or T.size < 1:
        raise ValueError(f"times must be a 1-D array of sample times [s]; got shape {T.shape}")
    if U.ndim != 2 or U.shape[1] != T.size:
        raise ValueError(
            f"voltages has the wrong shape; expected (N, {T.size}) to match times instead of "
            f"{U.shape}"
        )
    if not (np.all(np.isfinite(T)) and np.all(np.isfinite(U))):
        raise ValueError("times and voltages must be finite (seconds and volts)")
    if np.any(np.diff(T) <= 0):
        k = int(np.nonzero(np.diff(T) <= 0)[0][0]) + 1
        raise ValueError(f"times must be strictly increasing; times[{k}] = {T[k]!r} is not")
    T, U = T.copy(), U.copy()
    T.setflags(write=False)
    U.setflags(write=False)

    def at(when: np.ndarray) -> np.ndarray:
        idx = np.maximum(np.searchsorted(T, when, side="right") - 1, 0)
        return U[:, idx]

    return InputSignal(at, U.shape[0], T[1:], None, "held voltages", ("held", T, U), jumps=True)


def _numbers(value: object, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged
        raise ValueError(f"{name} must be an array of real numbers; got {value!r:.80}") from exc
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be an array of real numbers; got dtype {arr.dtype}")
    return arr.astype(float)


def _checked_signal(signal: InputSignal, N: int, t0: float) -> InputSignal:
    """An :class:`InputSignal` given directly: its size, and its breakpoints after ``t0``."""
    if signal.n_inputs != N:
        raise ValueError(
            f"inputs: the signal drives {signal.n_inputs} motors; the robot has {N} wheels"
        )
    inner = signal.breakpoints[signal.breakpoints > t0]
    return dataclasses.replace(signal, breakpoints=inner)


@functools.lru_cache(maxsize=32)
def _cached_inverse_dynamics(reference: Reference, robot: RobotParameters) -> InverseDynamicsInput:
    return inverse_dynamics_input(robot, reference)


def _inverse_dynamics(reference: Reference, robot: RobotParameters) -> InverseDynamicsInput:
    """The reference's average-model inverse dynamics, built once per (reference, robot).

    Both are immutable, so a sweep or a benchmark that simulates one reference many times does
    not rebuild it each time; a reference that cannot be hashed is built anew.
    """
    try:
        return _cached_inverse_dynamics(reference, robot)
    except TypeError:  # an unhashable user-defined reference
        return inverse_dynamics_input(robot, reference)


def _closed_form(inputs: InverseDynamicsInput) -> tuple[Any, ...] | None:
    """The inverse-dynamics input in the compiled core's closed form, if it has one."""
    harmonic = inputs.harmonic
    if harmonic is not None:
        coef, rate, phase = harmonic
        return ("harmonic", coef, rate, phase)
    ref = inputs.reference
    if type(ref) is LineReference:
        return ("line", inputs.gains, ref.start, ref.rate)
    return None


def _callable_signal(fn: Callable[..., object], N: int) -> InputSignal:
    try:
        raw = fn(0.0)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"input u(t) failed at t = 0: {exc}") from exc
    u0 = _real_array(raw, "at t = 0")
    if u0.shape != (N,):
        raise ValueError(f"input u(t) has the wrong shape; expected ({N},) instead of {u0.shape}")
    # Use a vectorised call when the callable supports one and agrees with scalar calls.
    probe = np.array([0.0, 0.5, 1.0])
    vectorised = False
    try:
        Up = _real_array(fn(probe), "for an array of times")
        if Up.shape == (N, probe.size):
            scalar = np.column_stack([_real_array(fn(t), "") for t in probe])
            vectorised = bool(np.allclose(Up, scalar, rtol=1e-12, atol=1e-12, equal_nan=True))
    except Exception:
        vectorised = False

    if vectorised:

        def at(times: np.ndarray) -> np.ndarray:
            return _real_array(fn(times), "for an array of times")
    else:

        def at(times: np.ndarray) -> np.ndarray:
            out = np.empty((N, np.size(times)))
            for k, t in enumerate(np.asarray(times).reshape(-1)):
                uk = _real_array(fn(float(t)), f"at t = {t:g} s")
                if uk.shape != (N,):
                    raise ValueError(
                        f"input u(t) has the wrong shape at t = {t:g} s; expected ({N},) "
                        f"instead of {uk.shape}"
                    )
                out[:, k] = uk
            return out

    return InputSignal(_checked(at, N), N, np.empty(0), None, "user-supplied u(t)")
