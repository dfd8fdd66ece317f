"""State feedback in the loop of the simulator: ``u = sat(u_ff(t) + k(t, x))``.

A memoryless controller ``k(t, x) -> (N,)`` volts reads the plant state
``x = (x, y, theta, vx, vy, omega, phi1..phiN)`` and is evaluated at every stage of the
integrator, so the closed loop is integrated as one system with the events located exactly
(no chattering, sliding handled as in open loop). The applied voltage may be saturated to
``±saturation`` volts per motor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["FeedbackLaw"]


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


class FeedbackLaw:
    """The applied voltage of a closed loop: feedforward plus feedback, saturated.

    Parameters
    ----------
    controller : callable or None
        ``k(t, x) -> (N,)`` volts (memoryless state feedback), or None (open loop).
    n_inputs : int
        Number of motors N.
    saturation : float or sequence of float, optional
        Voltage limit per motor [V]; None for no limit.
    """

    def __init__(
        self,
        controller: Callable[[float, np.ndarray], object] | None,
        n_inputs: int,
        saturation: float | Sequence[float] | np.ndarray | None = None,
    ) -> None:
        if controller is not None and not callable(controller):
            raise ValueError(
                "controller must be a callable k(t, x) -> (N,) volts; "
                f"got {type(controller).__name__}"
            )
        self.controller = controller
        self.n = n_inputs
        self.limits = _saturation_limits(saturation, n_inputs)

    @property
    def is_open_loop(self) -> bool:
        """No controller and no saturation: the input is applied as given."""
        return self.controller is None and self.limits is None

    def feedback(self, t: float, x: np.ndarray) -> np.ndarray:
        """The controller's output at ``(t, x)``, checked.

        Parameters
        ----------
        t : float
            Time [s].
        x : ndarray
            Plant state.

        Returns
        -------
        ndarray, shape (N,)
            Volts (zeros without a controller).
        """
        if self.controller is None:
            return np.zeros(self.n)
        try:
            raw = self.controller(t, x)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"controller k(t, x) failed at t = {t:.9g} s: {exc}") from exc
        v = np.asarray(raw)
        if v.dtype.kind not in "biuf":
            raise ValueError(
                f"controller k(t, x) returned non-real values (dtype {v.dtype}) at t = {t:.9g} s; "
                "expected real voltages [V]"
            )
        if v.shape != (self.n,):
            raise ValueError(
                f"controller k(t, x) has the wrong shape; expected ({self.n},) volts instead "
                f"of {v.shape}"
            )
        v = v.astype(float, copy=False)
        if not np.all(np.isfinite(v)):
            raise ValueError(
                f"controller k(t, x) is not finite at t = {t:.9g} s; expected finite volts"
            )
        return v

    def __call__(self, t: float, x: np.ndarray, u_ff: np.ndarray) -> np.ndarray:
        """The applied voltage ``sat(u_ff + k(t, x))``.

        Parameters
        ----------
        t : float
            Time [s].
        x : ndarray
            Plant state.
        u_ff : ndarray, shape (N,)
            Feedforward voltage [V].

        Returns
        -------
        ndarray, shape (N,)
            The applied voltage [V].
        """
        u = u_ff + self.feedback(t, x) if self.controller is not None else u_ff
        if self.limits is not None:
            u = np.clip(u, -self.limits, self.limits)
        return u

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

    def wrap(self, rhs: Callable[..., np.ndarray]) -> Callable[..., np.ndarray]:
        """``rhs(t, x, u_ff)`` of the closed loop from the plant's ``rhs(t, x, u)``.

        Parameters
        ----------
        rhs : callable
            The plant's right-hand side.

        Returns
        -------
        callable
            The closed loop's right-hand side (the plant's own when open loop).
        """
        if self.is_open_loop:
            return rhs

        def closed(t: float, x: np.ndarray, u_ff: np.ndarray) -> np.ndarray:
            return rhs(t, x, self(t, x, u_ff))

        return closed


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
    """
    if time.size < 2:
        return 0.0
    dt = np.diff(time)
    return float(math.fsum(dt[saturated[:-1]].tolist()))
