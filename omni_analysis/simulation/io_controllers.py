"""python-control systems as controllers in the loop of the simulator.

A controller is any ``control.InputOutputSystem`` (``NonlinearIOSystem``, ``StateSpace``; a
``TransferFunction`` is converted with ``control.ss``):

- its inputs are matched **by name** to the plant's outputs ``x, y, theta, vx, vy, omega,
  phi1..phiN, L1..LN`` (the states, then the contact radii, ``L*`` while a wheel slides);
- its outputs are the motor voltages: matched by name when they are ``u1..uN``, else taken in
  order (there must be N of them);
- a continuous-time controller's states are integrated together with the plant's, in the same
  event-located integrator;
- a discrete-time one (``dt > 0``) is a zero-order hold updated at ``k*dt``: its output is
  computed from the plant's outputs at each sample instant and held until the next.
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..model.systems import input_names, output_names
from ._compiled.user_functions import is_numba_function

__all__ = ["IOController"]


def _realise(tf: control.TransferFunction) -> control.StateSpace:
    """A state-space realisation of a (MIMO) transfer function without slycot.

    Each entry is realised on its own (``control.ss`` of a SISO transfer function needs no
    slycot) and the realisations are stacked block-diagonally: not minimal, but exact.
    """
    blocks = []
    for i in range(tf.noutputs):
        for j in range(tf.ninputs):
            num, den = tf.num_array[i, j], tf.den_array[i, j]
            blocks.append((i, j, control.ss(control.tf(num, den, tf.dt))))
    n = sum(b.nstates for _, _, b in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, tf.ninputs))
    C = np.zeros((tf.noutputs, n))
    D = np.zeros((tf.noutputs, tf.ninputs))
    k = 0
    for i, j, b in blocks:
        m = b.nstates
        A[k : k + m, k : k + m] = b.A
        B[k : k + m, j] = np.asarray(b.B)[:, 0]
        C[i, k : k + m] = np.asarray(b.C)[0]
        D[i, j] += float(np.asarray(b.D)[0, 0])
        k += m
    return control.ss(
        A, B, C, D, tf.dt, inputs=tf.input_labels, outputs=tf.output_labels, name=tf.name
    )


class IOController:
    """A python-control system wired to the plant by signal names.

    Parameters
    ----------
    system : control.InputOutputSystem
        The controller (a ``TransferFunction`` is converted to state space).
    n_wheels : int
        Number of motors N of the plant.
    """

    def __init__(self, system: object, n_wheels: int) -> None:
        if isinstance(system, control.TransferFunction):
            system = _realise(system)
        if not isinstance(system, control.InputOutputSystem):
            raise ValueError(
                "controller must be a callable k(t, x) or a python-control system; "
                f"got {type(system).__name__}"
            )
        self.system = system
        self.name = system.name
        plant_out = output_names(n_wheels)
        missing = [s for s in system.input_labels if s not in plant_out]
        if missing:
            raise ValueError(
                f"controller {self.name!r} has input(s) {missing} that the plant does not "
                f"output; expected names among {plant_out}"
            )
        self.input_index = np.array([plant_out.index(s) for s in system.input_labels], dtype=int)
        volts = input_names(n_wheels)
        if sorted(system.output_labels) == sorted(volts):
            self.output_order = np.array([system.output_labels.index(v) for v in volts], dtype=int)
        elif system.noutputs == n_wheels:
            self.output_order = np.arange(n_wheels)
        else:
            raise ValueError(
                f"controller {self.name!r} has {system.noutputs} output(s); expected "
                f"{n_wheels} motor voltages (named {volts}, or taken in order)"
            )
        self.nstates = int(system.nstates)
        # numba functions of an nlsys: python-control would pass them its parameter dict,
        # which numba cannot take; they are called with params=None (as the compiled core does)
        out_fn, update_fn = getattr(system, "outfcn", None), getattr(system, "updfcn", None)
        self._numba_out = out_fn if is_numba_function(out_fn) else None
        self._numba_update = update_fn if is_numba_function(update_fn) else None
        dt = system.dt
        if (
            dt is not None
            and not isinstance(dt, bool)
            and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt >= 0)
        ):  # NaN or a negative dt is neither continuous (0) nor a sample time
            raise ValueError(
                f"controller {self.name!r} has dt={dt!r}: expected 0 or None (continuous time) "
                "or a sample time dt > 0 [s]"
            )
        if system.isdtime(strict=True):
            dt = system.dt
            if dt is True or not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
                raise ValueError(
                    f"discrete-time controller {self.name!r} needs a sample time dt > 0 [s]; "
                    f"got dt={dt!r}"
                )
            self.dt: float | None = float(dt)
        else:
            self.dt = None

    @property
    def discrete(self) -> bool:
        """A sampled controller (zero-order hold)."""
        return self.dt is not None

    def plant_outputs(self, x: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """The controller's inputs from the plant's states and contact radii.

        Parameters
        ----------
        x : ndarray
            Plant state (further entries are ignored).
        radii : ndarray, shape (N,)
            Contact radii [m].

        Returns
        -------
        ndarray
            The controller's input vector.
        """
        y = np.concatenate([x[: 6 + radii.size], radii])
        return y[self.input_index]

    def _checked(self, value: object, what: str, t: float, size: int) -> np.ndarray:
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":  # booleans (and strings, objects) are not volts
            raise ValueError(
                f"controller {self.name!r}: its {what} is not real numbers (dtype {raw.dtype}) "
                f"at t = {t:.9g} s; expected real values"
            )
        v = raw.astype(float).reshape(-1)
        if v.size != size:
            raise ValueError(
                f"controller {self.name!r}: its {what} has {v.size} entries; expected {size}"
            )
        if not np.all(np.isfinite(v)):
            bad = int(np.nonzero(~np.isfinite(v))[0][0])
            label = (
                self.system.output_labels[bad]
                if what == "output"
                else (self.system.state_labels[bad] if self.nstates else "?")
            )
            raise ValueError(
                f"controller {self.name!r}: its {what} {label!r} is not finite at t = {t:.9g} s"
            )
        return v

    def output(self, t: float, xc: np.ndarray, uc: np.ndarray) -> np.ndarray:
        """Motor voltages [V] in the plant's input order.

        Parameters
        ----------
        t : float
            Time [s].
        xc : ndarray
            Controller state.
        uc : ndarray
            Controller input.

        Returns
        -------
        ndarray, shape (N,)
            Volts.
        """
        raw = (
            self._numba_out(t, xc, uc, None)
            if self._numba_out is not None
            else self.system.output(t, xc, uc)
        )
        y = self._checked(raw, "output", t, self.output_order.size)
        return y[self.output_order]

    def derivative(self, t: float, xc: np.ndarray, uc: np.ndarray) -> np.ndarray:
        """``dxc/dt`` of a continuous-time controller (or its next state if discrete).

        Parameters
        ----------
        t : float
            Time [s].
        xc : ndarray
            Controller state.
        uc : ndarray
            Controller input.

        Returns
        -------
        ndarray
            The state derivative (continuous) or the next state (discrete).
        """
        if self.nstates == 0:
            return np.zeros(0)
        raw = (
            self._numba_update(t, xc, uc, None)
            if self._numba_update is not None
            else self.system.dynamics(t, xc, uc)
        )
        return self._checked(raw, "state", t, self.nstates)
