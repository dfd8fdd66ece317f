"""The best constant contact radius, found continuously, and the kinematic choice beside it.

The paper replaces each switching radius by the average ``L_a = (D_in + D_out)/2``. Any
constant ``L`` between ``D_in`` and ``D_out`` gives a model of the same form
(``simulate(model="constant:L")``); the one that matches the detailed robot best is found
here by a bounded 1-D optimisation (Brent's method, :func:`scipy.optimize.minimize_scalar`)
to 0.1 mm inside the bracket a grid of radii gives (the error need not be unimodal over the
whole of ``[D_in, D_out]``). The kinematic choice the paper cites for these wheels (an
"optimal scale factor") is the constant radius that best matches the wheel speeds: with
``R phi_i' = cos(psi_i) vx + sin(psi_i) vy + L_i omega`` (docs/model.md §1), the least-squares
constant ``L`` over a run is the ``omega**2``-weighted mean of the radii the wheels had.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.parameters import RobotParameters
from ..simulation.driver import simulate
from ..simulation.results import SimulationResult, sample

__all__ = [
    "RADIUS_TOLERANCE",
    "RadiusChoice",
    "constant_trajectory",
    "kinematic_radius",
    "minimise",
    "position_error",
    "rms_position_error",
]

#: The optimum's tolerance [m] (0.1 mm).
RADIUS_TOLERANCE = 1e-4


@dataclass(frozen=True)
class RadiusChoice:
    """A constant radius chosen for a run or a set of runs, and what it buys.

    Attributes
    ----------
    statistic : str
        What is minimised: ``"largest error of the run"``, ``"p95 over the draws"`` or
        ``"max over the draws"``.
    radius : float
        The best constant radius [m], to :data:`RADIUS_TOLERANCE`.
    error, average_error : float
        The statistic at ``radius`` and at the average radius [m].
    rms_error, average_rms_error : float or None
        For one run: the RMS position error over time at ``radius`` and at the average [m].
    kinematic_radius : float
        The constant radius that best matches the wheel speeds [m] (for draws: their mean).
    kinematic_error : float
        The statistic at the kinematic radius [m].
    evaluations : int
        Runs of the constant-radius model the optimisation took.
    error_ci95, average_error_ci95 : tuple of float or None
        For a percentile over draws: its bootstrap 95 % interval at ``radius`` and at the
        average (for one run, or the worst of the draws: None).
    """

    statistic: str
    radius: float
    error: float
    average_error: float
    rms_error: float | None
    average_rms_error: float | None
    kinematic_radius: float
    kinematic_error: float
    evaluations: int
    error_ci95: tuple[float, float] | None = None
    average_error_ci95: tuple[float, float] | None = None

    @property
    def gain(self) -> float:
        """``1 - error / average_error``: the share of the average's error the radius removes."""
        return 1.0 - self.error / self.average_error if self.average_error else 0.0

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Every attribute and the gain.
        """
        return {
            "statistic": self.statistic,
            "radius": self.radius,
            "error": self.error,
            "average_error": self.average_error,
            "gain": self.gain,
            "rms_error": self.rms_error,
            "average_rms_error": self.average_rms_error,
            "kinematic_radius": self.kinematic_radius,
            "kinematic_error": self.kinematic_error,
            "evaluations": self.evaluations,
            "error_ci95": None if self.error_ci95 is None else list(self.error_ci95),
            "average_error_ci95": (
                None if self.average_error_ci95 is None else list(self.average_error_ci95)
            ),
        }


def position_error(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance between two planar paths [m].

    Parameters
    ----------
    a, b : ndarray, shape (2, T)
        ``x, y`` on one time grid [m].

    Returns
    -------
    float
        ``max_t |a(t) - b(t)|``.

    Examples
    --------
    >>> import numpy as np
    >>> from omni_analysis.studies.design_radius import position_error
    >>> position_error(np.zeros((2, 3)), np.array([[0.0, 3.0, 0.0], [0.0, 4.0, 1.0]]))
    5.0
    """
    return float(np.hypot(a[0] - b[0], a[1] - b[1]).max())


def rms_position_error(a: np.ndarray, b: np.ndarray) -> float:
    """The RMS over time of the distance between two planar paths [m].

    Parameters
    ----------
    a, b : ndarray, shape (2, T)
        ``x, y`` on one uniform time grid [m].

    Returns
    -------
    float
        ``sqrt(mean_t |a(t) - b(t)|**2)``.

    Examples
    --------
    >>> import numpy as np
    >>> from omni_analysis.studies.design_radius import rms_position_error
    >>> rms_position_error(np.zeros((2, 2)), np.array([[3.0, 0.0], [4.0, 0.0]]))  # sqrt(25/2)
    3.5355339059327378
    """
    return float(np.sqrt(np.mean((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2)))


def constant_trajectory(
    robot: RobotParameters, u: Any, grid: np.ndarray, radius: float
) -> np.ndarray:
    """The constant-radius model's ``x, y`` on ``grid`` under the input ``u``.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    u : callable or InputSignal
        The motor voltages.
    grid : ndarray
        Output times [s], from 0.
    radius : float
        The constant contact radius [m].

    Returns
    -------
    ndarray, shape (2, len(grid))
        The path [m].
    """
    res = simulate(robot, u, float(grid[-1]), model=f"constant:{float(radius)!r}", timepts=grid)
    return sample(res, grid)[:2]


def kinematic_radius(result: SimulationResult, grid: np.ndarray) -> float:
    """The constant radius that best matches a run's wheel speeds (least squares) [m].

    ``R phi_i' - cos(psi_i) vx - sin(psi_i) vy = L_i omega``: the constant ``L`` minimising
    the squared mismatch summed over the wheels and the grid is
    ``sum L_i omega**2 / (N sum omega**2)``.

    Parameters
    ----------
    result : SimulationResult
        A detailed run with ``grid`` among its output times.
    grid : ndarray
        The times summed over [s] (uniform).

    Returns
    -------
    float
        The kinematic radius [m]; the average radius when the robot never rotates.
    """
    t = np.asarray(grid, dtype=float)
    ks = np.searchsorted(result.time, t, side="right") - 1
    omega = result.states[5, ks]
    radii = result.contact_radius[:, ks]
    weight = float(np.sum(omega**2))
    if weight == 0.0:
        return float(result.params.L_average)
    return float(np.sum(radii * omega**2) / (radii.shape[0] * weight))


def minimise(
    objective: Callable[[float], float],
    radii: np.ndarray,
    on_grid: np.ndarray,
    tolerance: float = RADIUS_TOLERANCE,
) -> tuple[float, float, int]:
    """The radius minimising ``objective``: bracketed by a grid, then Brent's method.

    Parameters
    ----------
    objective : callable
        ``objective(L) -> float`` [m -> m].
    radii : ndarray, shape (K,)
        The grid of radii, increasing [m].
    on_grid : ndarray, shape (K,)
        ``objective`` at each grid radius.
    tolerance : float
        The optimum's tolerance [m].

    Returns
    -------
    tuple
        ``(radius, objective there, evaluations)``; the best grid radius when Brent's
        search inside the bracket finds nothing lower.

    Examples
    --------
    >>> import numpy as np
    >>> from omni_analysis.studies.design_radius import minimise
    >>> radii = np.linspace(0.2, 0.3, 5)
    >>> L, value, _ = minimise(lambda L: (L - 0.2537) ** 2, radii, (radii - 0.2537) ** 2)
    >>> round(L, 4)
    0.2537
    """
    from scipy.optimize import minimize_scalar

    k = int(np.argmin(on_grid))
    lo, hi = float(radii[max(k - 1, 0)]), float(radii[min(k + 1, len(radii) - 1)])
    found = minimize_scalar(
        objective,
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": tolerance, "maxiter": 200},
    )
    if float(found.fun) < float(on_grid[k]):
        return float(found.x), float(found.fun), int(found.nfev)
    return float(radii[k]), float(on_grid[k]), int(found.nfev)
