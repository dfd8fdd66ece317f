"""The best constant contact radius, found continuously, and the kinematic choice beside it.

The paper replaces each switching radius by the average ``L_a = (D_in + D_out)/2``. Any
constant ``L`` between ``D_in`` and ``D_out`` gives a model of the same form
(``simulate(model="constant:L")``); the one that matches the detailed robot best is found
here by a bounded 1-D optimisation (Brent's method, :func:`scipy.optimize.minimize_scalar`)
to 0.1 mm inside the bracket a grid of radii gives (the error need not be unimodal over the
whole of ``[D_in, D_out]``). The kinematic choice the paper cites for these wheels (an
"optimal scale factor") is the constant radius that best matches the wheel speeds: with
``R phi_i' = cos(psi_i) vx + sin(psi_i) vy + L_i omega`` (docs/model.md §2), the least-squares
constant ``L`` over a run is the ``omega**2``-weighted mean of the radii the wheels had.

Why the average model errs (:func:`lever_arm_drift`): the same kinematics differ from the
average model's by ``(L_i - L_a) omega``. Where a wheel's radius alternates quickly this
averages out; where a wheel dwells on one radius while the robot rotates (a wheel turning
slowly, or few switches per turn) its integral grows, and the robot's position with it.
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
    "COMPARISON_TIME",
    "RADIUS_TOLERANCE",
    "RadiusChoice",
    "comparison_grid",
    "constant_trajectory",
    "kinematic_radius",
    "lever_arm_drift",
    "minimise",
    "position_error",
    "rms_position_error",
]

#: The optimum's tolerance [m] (0.1 mm).
RADIUS_TOLERANCE = 1e-4
#: How long every design study runs the models it compares [s].
COMPARISON_TIME = 30.0
#: The comparison's output step [s].
COMPARISON_STEP = 0.01


def comparison_grid(t_final: float = COMPARISON_TIME) -> np.ndarray:
    """The output times on which the design studies compare two models [s].

    Parameters
    ----------
    t_final : float
        The run's length [s].

    Returns
    -------
    ndarray
        ``0, 0.01, ..., t_final``.
    """
    return np.linspace(0.0, t_final, round(t_final / COMPARISON_STEP) + 1)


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

    @property
    def gain_resolved(self) -> bool | None:
        """Whether the gain stands out of the Monte-Carlo noise: the 95 % interval at
        ``radius`` lies wholly below the one at the average radius (None without intervals)."""
        if self.error_ci95 is None or self.average_error_ci95 is None:
            return None
        return bool(self.error_ci95[1] < self.average_error_ci95[0])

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


def lever_arm_drift(result: SimulationResult) -> np.ndarray:
    """How far each wheel's contact radius has rolled away from the average model's [m].

    A wheel's kinematics ``R phi_i' = cos(psi_i) vx + sin(psi_i) vy + L_i omega``
    (docs/model.md §2) differ from the average model's by ``(L_i - L_a) omega``; the drift of
    wheel ``i`` is the largest ``|integral from t0 to t of (L_i - L_a) omega ds|`` over the
    run: the rolling distance by which its radius, where it did not average out, departed from
    the average geometry (``L*`` while it slides). It is zero for a robot that does not rotate,
    which then errs by other terms. An explanation of the error's size, not a bound: over the
    design report's maps, where the robot rotates, the error is about 1 to 4 times the largest
    drift (the report measures it).

    Parameters
    ----------
    result : SimulationResult
        A run of any model. Exact where a radius holds between two output times (the angle
        turned times the radius' offset); trapezoids on the output times where it changes
        between them (a switch between two output times, or sliding).

    Returns
    -------
    ndarray, shape (N,)
        The drift of each wheel [m].

    Examples
    --------
    A constant radius of ``D_out`` drifts by ``(D_out - L_a)`` times the angle turned:

    >>> import numpy as np
    >>> import omni_analysis as oa
    >>> from omni_analysis.studies.design_radius import lever_arm_drift
    >>> p = oa.RobotParameters.paper()
    >>> res = oa.simulate(p, oa.paper_case(1), 10.0, model=f"constant:{p.D_out}")
    >>> turned = np.abs(res.state("theta") - res.state("theta")[0]).max()
    >>> bool(np.allclose(lever_arm_drift(res), (p.D_out - p.L_average) * turned))
    True
    """
    offset = result.contact_radius - result.params.L_average
    # exact where the radius holds (omega = theta'): the offset times the angle turned; where
    # it changes between two output times (sliding, L* moves with the velocity) trapezoids
    exact = offset[:, :-1] * np.diff(result.states[2])
    rate = offset * result.states[5]
    trapezoid = 0.5 * (rate[:, 1:] + rate[:, :-1]) * np.diff(result.time)
    steps = np.where(offset[:, 1:] == offset[:, :-1], exact, trapezoid)
    return np.abs(np.cumsum(steps, axis=1)).max(axis=1, initial=0.0)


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
