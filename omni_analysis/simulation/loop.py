"""Controllers in the loop of the simulator: ``u = sat(u_ff(t) + controller output)``.

The controller is one of

- a memoryless state feedback ``k(t, x) -> (N,)`` volts on the plant state
  ``x = (x, y, theta, vx, vy, omega, phi1..phiN)``;
- a continuous-time python-control system (:class:`~.controllers.IOController`), whose states
  are integrated together with the plant's;
- a discrete-time python-control system, a zero-order hold updated at ``k*dt``.

Continuous controllers are evaluated at every stage of the integrator, so the closed loop is
integrated as one system with the events located exactly (no chattering, sliding handled as in
open loop). The applied voltage may be saturated to ``±saturation`` volts per motor.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .io_controllers import IOController

__all__ = ["ControllerSamples", "FeedbackLaw", "time_saturated"]

RadiiAt = Callable[[np.ndarray], np.ndarray]


def _saturation_limits(
    saturation: float | Sequence[float] | np.ndarray | None, n: int
) -> np.ndarray | None:
    if saturation is None:
        return None
    try:
        lim = np.broadcast_to(np.asarray(saturation, dtype=float), (n,)).copy()
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"saturation must be a positive voltage or {n} of them [V]; got {saturation!r}"
        ) from exc
    if not np.all(np.isfinite(lim)) or np.any(lim <= 0):
        raise ValueError(f"saturation must be finite and positive [V]; got {saturation!r}")
    return lim


def _is_python_control(obj: object) -> bool:
    """A python-control system (told without importing python-control: a program that made
    one has imported it)."""
    control = sys.modules.get("control")
    return control is not None and isinstance(
        obj, (control.InputOutputSystem, control.TransferFunction)
    )


def checked_feedback(k: Callable[..., object], t: float, x: np.ndarray, n: int) -> np.ndarray:
    """``k(t, x)`` as N finite volts, or a ValueError naming what is wrong.

    Parameters
    ----------
    k : callable
        The state feedback ``k(t, x) -> (N,)``.
    t : float
        Time [s].
    x : ndarray
        Plant state (copied: the controller never holds the live state).
    n : int
        Number of motors N.

    Returns
    -------
    ndarray, shape (N,)
        Volts.
    """
    state = np.array(x, dtype=float)
    state.flags.writeable = False
    try:
        raw = k(t, state)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"controller k(t, x) failed at t = {t:.9g} s: {exc}") from exc
    v = np.asarray(raw)
    if v.dtype.kind not in "iuf":  # booleans are not volts
        raise ValueError(
            f"controller k(t, x) returned non-real values (dtype {v.dtype}) at "
            f"t = {t:.9g} s; expected real voltages [V]"
        )
    if v.shape != (n,):
        raise ValueError(
            f"controller k(t, x) has the wrong shape; expected ({n},) volts instead of {v.shape}"
        )
    v = v.astype(float, copy=False)
    if not np.all(np.isfinite(v)):
        raise ValueError(
            f"controller k(t, x) is not finite at t = {t:.9g} s; expected finite volts"
        )
    return v


class SampledFeedback:
    """A callable ``k(t, x)`` sampled every ``dt`` seconds and held (zero-order hold).

    It offers the discrete-time face of :class:`~.io_controllers.IOController` (no states; its
    inputs are the plant state), so the loop samples it as a discrete python-control system.

    Parameters
    ----------
    k : callable
        ``k(t, x) -> (N,)`` volts on the plant state.
    dt : float
        Sample period [s], positive and finite.
    n_inputs : int
        Number of motors N.
    n_plant : int
        Size of the plant state, ``6 + N``.
    """

    nstates = 0
    system = None
    name = "k(t, x)"
    discrete = True

    def __init__(self, k: Callable[..., object], dt: object, n_inputs: int, n_plant: int):
        if (
            isinstance(dt, bool)
            or not isinstance(dt, (int, float))
            or not (math.isfinite(dt) and dt > 0)
        ):
            raise ValueError(f"controller_dt must be a sample period > 0 [s]; got {dt!r}")
        self.k, self.dt, self.n, self.n_plant = k, float(dt), n_inputs, n_plant
        self.input_index = np.arange(n_plant)
        self.output_order = np.arange(n_inputs)

    def plant_outputs(self, x: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """The controller's input: the plant state.

        Parameters
        ----------
        x : ndarray
            Plant state (further entries are ignored).
        radii : ndarray
            Contact radii (unused).

        Returns
        -------
        ndarray, shape (6 + N,)
            The plant state.
        """
        return np.asarray(x[: self.n_plant])

    def output(self, t: float, xc: np.ndarray, uc: np.ndarray) -> np.ndarray:
        """``k(t, x)`` at the sample instant, checked.

        Parameters
        ----------
        t : float
            The sample instant [s].
        xc : ndarray
            Controller state (empty).
        uc : ndarray
            The plant state.

        Returns
        -------
        ndarray, shape (N,)
            Volts.
        """
        return checked_feedback(self.k, t, uc, self.n)

    def derivative(self, t: float, xc: np.ndarray, uc: np.ndarray) -> np.ndarray:
        """No state: an empty next state.

        Parameters
        ----------
        t : float
            Time [s].
        xc, uc : ndarray
            Controller state and input (unused).

        Returns
        -------
        ndarray, shape (0,)
            The next state.
        """
        return np.zeros(0)


@dataclass(frozen=True)
class ControllerSamples:
    """What a discrete-time controller did at its sample instants.

    Attributes
    ----------
    time : ndarray, shape (K,)
        Sample instants ``k*dt`` [s].
    states : ndarray, shape (nstates, K)
        Controller state *after* the update at each instant.
    outputs : ndarray, shape (N, K)
        Controller output [V] computed at each instant and held until the next.
    """

    time: np.ndarray
    states: np.ndarray
    outputs: np.ndarray


class FeedbackLaw:
    """The applied voltage of a (possibly) closed loop: feedforward plus controller, saturated.

    Parameters
    ----------
    controller : callable, control.InputOutputSystem or None
        ``k(t, x) -> (N,)``, a python-control system (continuous or discrete), or None.
    n_inputs : int
        Number of motors N.
    n_plant : int
        Size of the plant state, ``6 + N``.
    saturation : float or sequence of float, optional
        Voltage limit per motor [V]; None for no limit.
    initial_state : array_like, optional
        Initial state of a python-control controller (default zeros).
    sample_time : float, optional
        Sample period [s] of a callable ``controller`` (then held between its instants).
    """

    def __init__(
        self,
        controller: object,
        n_inputs: int,
        n_plant: int,
        saturation: float | Sequence[float] | np.ndarray | None = None,
        initial_state: Sequence[float] | np.ndarray | None = None,
        sample_time: float | None = None,
    ) -> None:
        self.n, self.n_plant = n_inputs, n_plant
        self.limits = _saturation_limits(saturation, n_inputs)
        self.k: Callable[[float, np.ndarray], object] | None = None
        self.io: IOController | SampledFeedback | None = None
        if sample_time is not None:
            if controller is None or _is_python_control(controller) or not callable(controller):
                raise ValueError(
                    "controller_dt is the sample period of a callable controller k(t, x); "
                    "a python-control system has its own dt"
                )
            self.io = SampledFeedback(controller, sample_time, n_inputs, n_plant)
        elif _is_python_control(controller):
            from .io_controllers import IOController  # python-control only when it is used

            self.io = IOController(controller, n_inputs)
        elif controller is not None and callable(controller):
            self.k = controller
        elif controller is not None:
            raise ValueError(
                "controller must be a callable k(t, x) -> (N,) volts or a python-control "
                f"system; got {type(controller).__name__}"
            )
        nc = self.io.nstates if self.io is not None else 0
        if initial_state is not None and (self.io is None or isinstance(self.io, SampledFeedback)):
            raise ValueError("controller_state0 needs a python-control controller")
        x0 = np.zeros(nc) if initial_state is None else np.asarray(initial_state, dtype=float)
        if x0.shape != (nc,) or not np.all(np.isfinite(x0)):
            raise ValueError(
                f"controller_state0 must be {nc} finite numbers (the controller's states); "
                f"got {initial_state!r}"
            )
        self.x0 = x0
        self.n_extra = nc if self.io is not None and not self.io.discrete else 0
        # discrete-time controller: its state and held output, and the record of samples
        self.xd = x0.copy()
        self.held = np.zeros(n_inputs)
        self._samples: list[tuple[float, np.ndarray, np.ndarray]] = []

    @property
    def is_open_loop(self) -> bool:
        """No controller and no saturation: the input is applied as given."""
        return self.k is None and self.io is None and self.limits is None

    @property
    def sample_time(self) -> float | None:
        """``dt`` of a discrete-time controller [s], else None."""
        return self.io.dt if self.io is not None else None

    def _memoryless(self, t: float, x: np.ndarray) -> np.ndarray:
        assert self.k is not None
        return checked_feedback(self.k, t, x, self.n)

    def feedback(self, t: float, Y: np.ndarray, radii_at: RadiiAt) -> np.ndarray:
        """The controller's output [V] at time ``t`` and (augmented) state ``Y``.

        Parameters
        ----------
        t : float
            Time [s].
        Y : ndarray
            Plant state, followed by a continuous controller's state.
        radii_at : callable
            Contact radii of the plant at a state.

        Returns
        -------
        ndarray, shape (N,)
            Volts (zeros without a controller).
        """
        if self.k is not None:
            return self._memoryless(t, Y[: self.n_plant])
        if self.io is None:
            return np.zeros(self.n)
        if self.io.discrete:
            return self.held
        uc = self.io.plant_outputs(Y, radii_at(Y))
        return self.io.output(t, Y[self.n_plant :], uc)

    def applied(self, t: float, Y: np.ndarray, u_ff: np.ndarray, radii_at: RadiiAt) -> np.ndarray:
        """The applied voltage ``sat(u_ff + feedback)``.

        Parameters
        ----------
        t : float
            Time [s].
        Y : ndarray
            Augmented state.
        u_ff : ndarray, shape (N,)
            Feedforward voltage [V].
        radii_at : callable
            Contact radii of the plant at a state.

        Returns
        -------
        ndarray, shape (N,)
            The applied voltage [V].
        """
        u = u_ff if (self.k is None and self.io is None) else u_ff + self.feedback(t, Y, radii_at)
        return self._saturate(u)

    def _saturate(self, u: np.ndarray) -> np.ndarray:
        return u if self.limits is None else np.clip(u, -self.limits, self.limits)

    def wrap(self, rhs: Callable[..., np.ndarray], radii_at: RadiiAt) -> Callable[..., np.ndarray]:
        """The closed loop's right-hand side ``f(t, Y, u_ff)`` from the plant's ``rhs(t, x, u)``.

        Parameters
        ----------
        rhs : callable
            The plant's right-hand side (it reads the plant part of ``Y`` only).
        radii_at : callable
            Contact radii of the plant at a state.

        Returns
        -------
        callable
            The closed loop's right-hand side (the plant's own when open loop).
        """
        if self.is_open_loop:
            return rhs
        io, n = self.io, self.n_plant
        if io is not None and self.n_extra:

            def augmented(t: float, Y: np.ndarray, u_ff: np.ndarray) -> np.ndarray:
                uc = io.plant_outputs(Y, radii_at(Y))
                xc = Y[n:]
                u = self._saturate(u_ff + io.output(t, xc, uc))
                return np.concatenate([rhs(t, Y, u), io.derivative(t, xc, uc)])

            return augmented

        def closed(t: float, Y: np.ndarray, u_ff: np.ndarray) -> np.ndarray:
            return rhs(t, Y, self.applied(t, Y, u_ff, radii_at))

        return closed

    def sample(self, t: float, Y: np.ndarray, radii: np.ndarray) -> None:
        """Update a discrete-time controller at its sample instant ``t`` (zero-order hold).

        Parameters
        ----------
        t : float
            The sample instant [s].
        Y : ndarray
            Plant state at ``t``.
        radii : ndarray, shape (N,)
            Contact radii at ``t``.

        Returns
        -------
        None
        """
        assert self.io is not None and self.io.discrete
        uc = self.io.plant_outputs(Y, radii)
        self.held = self.io.output(t, self.xd, uc)
        self.xd = self.io.derivative(t, self.xd, uc)
        self._samples.append((t, self.xd.copy(), self.held.copy()))

    def samples(self) -> ControllerSamples | None:
        """The discrete controller's record (None for other controllers).

        Returns
        -------
        ControllerSamples or None
            Times, states after each update, and held outputs.
        """
        if self.io is None or not self.io.discrete:
            return None
        nc, k = self.io.nstates, len(self._samples)
        states = np.zeros((nc, k))
        outputs = np.zeros((self.n, k))
        for j, (_, xd, held) in enumerate(self._samples):
            states[:, j], outputs[:, j] = xd, held
        return ControllerSamples(np.array([s[0] for s in self._samples]), states, outputs)

    def saturated(self, u: np.ndarray) -> np.ndarray:
        """Which columns of an applied-voltage trace ``u`` (N, M) sit on a limit.

        Parameters
        ----------
        u : ndarray, shape (N, M)
            Applied voltages [V].

        Returns
        -------
        ndarray of bool, shape (M,)
            True where some motor is at its limit.
        """
        if self.limits is None:
            return np.zeros(u.shape[1], dtype=bool)
        return np.any(np.abs(u) >= self.limits[:, None] * (1.0 - 1e-12), axis=0)


def time_saturated(time: np.ndarray, saturated: np.ndarray) -> float:
    """Time [s] spent with some motor on its limit, on an output grid (left-point rule).

    Parameters
    ----------
    time : ndarray, shape (M,)
        Output times [s].
    saturated : ndarray of bool, shape (M,)
        Saturation flags at those times.

    Returns
    -------
    float
        The saturated time [s].

    Examples
    --------
    >>> from omni_analysis.simulation.loop import time_saturated
    >>> t, flags = np.array([0.0, 1.0, 2.0, 3.0]), np.array([False, True, True, False])
    >>> time_saturated(t, flags)  # the samples at 1 s and 2 s count for the steps they start
    2.0
    """
    if time.size < 2:
        return 0.0
    dt = np.diff(time)
    return float(math.fsum(dt[saturated[:-1]].tolist()))
