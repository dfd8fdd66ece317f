"""The certified detailed-vs-average bound next to the error two simulations actually show.

Beside the certified bound on a box, :func:`error_bound_study` evaluates the same
inequality with the run's own ``g(t)`` at each of its integrator steps: an *estimate*
(``g`` is known at the steps only), computed on the run's steps so that it does not depend
on an output grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._plotting import Plottable
from .._repr import short_repr
from ..certify.bound import ErrorBound, error_bound
from ..certify.components import TARGETS
from ..certify.contraction import contraction_certificate
from ..model.parameters import RobotParameters
from ..model.velocity_box import VelocityBox
from ..simulation.results import SimulationResult
from .perturbation import perturbation_study

__all__ = ["ErrorBoundStudy", "error_bound_study"]

COMPONENTS = ("vx", "vy", "omega", "speed")

FITTED_BOX = (
    "runs whose velocities stay in the box; the box is fitted around these two runs (which "
    "stay in it at every integrator step), so this is not an a-priori proof that another "
    "run does (the invariant ellipsoid of lmi.invariant_set is one, larger)"
)


@dataclass(frozen=True)
class ErrorBoundStudy(Plottable):
    """Certified bound and measured error of one pair of runs (detailed, average).

    Figure: ``.plot()`` draws ``"bounds"``.

    Attributes
    ----------
    box : VelocityBox
        The box fitted around both runs (velocities and input, with a margin).
    bound : ErrorBound
        The certified bound on that box.
    measured : dict of str to float
        Largest ``|e_vx|``, ``|e_vy|`` [m/s], ``|e_omega|`` [rad/s], planar speed error [m/s]
        over the run.
    measured_heading, measured_position : float
        Largest heading [rad] and position [m] error over the run.
    heading_bound, position_bound : float
        Certified bounds of those at the end of the run.
    horizon : float
        Length of the run [s].
    radii : str
        ``"modes"`` or ``"continuum"`` (the run slid with the equivalent radius).
    run_estimate : dict of str to float
        The same inequality with the run's own ``g(t)`` in place of the box's worst case,
        an estimate: ``int_0^t exp(-lambda (t - s)) ||g(s)||_P ds`` in each component's
        metric, largest over the run, with ``g`` at every integrator step of the detailed
        run (each interval taking its larger end value), plus ``||V+ - V-||_P`` at each
        velocity jump of ``reset="impact"``, and the heading and position at the end.
    reset : str
        The detailed run's reset map.
    allowance : dict of str to float
        The two runs' stated simulation error (``SimulationResult.stated_accuracy``) of
        each measured error: :attr:`holds` compares ``measured <= bound + allowance``.
    """

    __repr__ = short_repr

    box: VelocityBox
    bound: ErrorBound
    measured: dict[str, float]
    measured_heading: float
    measured_position: float
    heading_bound: float
    position_bound: float
    horizon: float
    radii: str
    run_estimate: dict[str, float]
    reset: str
    allowance: dict[str, float]

    @property
    def valid_from(self) -> str:
        """What the box bound assumes: the box is fitted around these two runs, so it holds
        for them (they stay in it at every integrator step) and for any run that stays in
        the box; it is not an a-priori proof that a run does."""
        return FITTED_BOX

    @property
    def box_bound_applies(self) -> bool:
        """The box bound covers this run (not with the velocity jumps of the impact reset)."""
        return self.reset == "continuous"

    @property
    def holds(self) -> bool | None:
        """Every measured error is within its certified box bound plus the allowance.

        None when the box bound does not apply (``reset="impact"``): nothing certified
        is compared then.
        """
        if not self.box_bound_applies:
            return None
        bounds = {k: self.bound.components[k].bound for k in COMPONENTS}
        bounds |= {"heading": self.heading_bound, "position": self.position_bound}
        return all(self._measured(k) <= b + self.allowance[k] for k, b in bounds.items())

    @property
    def estimate_covers(self) -> bool:
        """Every measured error is within the run's estimate plus the allowance."""
        return all(
            self._measured(k) <= self.run_estimate[k] + self.allowance[k] for k in self.allowance
        )

    def _measured(self, name: str) -> float:
        if name == "heading":
            return self.measured_heading
        if name == "position":
            return self.measured_position
        return self.measured[name]

    def ratio(self, name: str) -> float:
        """Certified bound over measured error of a component (``inf`` if none measured).

        Parameters
        ----------
        name : str
            The component: ``"vx"``, ``"vy"``, ``"omega"``, ``"speed"``.

        Returns
        -------
        float
            The ratio (>= 1 when the bound holds).
        """
        m = self.measured[name]
        return self.bound.components[name].bound / m if m > 0 else math.inf

    def summary(self) -> dict[str, object]:
        """JSON-ready numbers.

        Returns
        -------
        dict
            Box, bounds, measured errors and ratios (strict JSON: no infinities).
        """
        comps = {}
        for k in COMPONENTS:
            c = self.bound.components[k]
            r = self.ratio(k)
            comps[k] = {
                "certified": c.bound,
                "measured": self.measured[k],
                "ratio": r if math.isfinite(r) else None,
                "decay_rate": c.decay_rate,
            }
        return {
            "box": {"v_bar": self.box.v_bar, "w_bar": self.box.w_bar, "u_max": self.box.u_max},
            "radii": self.radii,
            "horizon": self.horizon,
            "components": comps,
            "heading": {"certified": self.heading_bound, "measured": self.measured_heading},
            "position": {"certified": self.position_bound, "measured": self.measured_position},
            "run_estimate": self.run_estimate,
            "reset": self.reset,
            "box_bound_applies": self.box_bound_applies,
            "allowance": self.allowance,
            "valid_from": self.valid_from,
            "holds": self.holds,
            "estimate_covers": self.estimate_covers,
            "verified": self.bound.verified,
        }


def _on_grid(res: SimulationResult, t: np.ndarray) -> np.ndarray:
    """States at times ``t`` (the last sample of duplicated event times wins)."""
    keep = np.concatenate([res.time[1:] != res.time[:-1], [True]])
    return np.array([np.interp(t, res.time[keep], row[keep]) for row in res.states[:6]])


def error_bound_study(
    robot: RobotParameters,
    detailed: SimulationResult,
    average: SimulationResult,
    *,
    margin: float = 1.05,
    dt: float = 0.01,
    steps: SimulationResult | None = None,
) -> ErrorBoundStudy:
    """Fit a box around two runs, certify the bound there, and measure the actual error.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    detailed, average : SimulationResult
        The same input and initial velocity. With ``reset="impact"`` the box bound does
        not cover the velocity jumps (:attr:`ErrorBoundStudy.box_bound_applies` is False);
        the run's estimate adds each jump's size.
    margin : float
        Factor (>= 1) on the largest velocities and voltage of the runs for the box.
    dt : float
        Comparison grid [s] of the measured errors (the runs are sampled on it exactly when
        they were simulated with it as ``timepts``).
    steps : SimulationResult, optional
        The detailed run at every integrator step (simulated without ``timepts``), for the
        run's estimate; default ``detailed`` itself, which must then hold every step.

    Returns
    -------
    ErrorBoundStudy
        Bound, measured errors, the run's estimate and the box.

    Examples
    --------
    >>> from omni_analysis.studies import error_bound_study
    >>> p, ref = RobotParameters.paper(), paper_case(1)
    >>> grid = np.linspace(0.0, 3.0, 301)
    >>> det = simulate(p, ref, 3.0, timepts=grid)
    >>> avg = simulate(p, ref, 3.0, timepts=grid, model="average")
    >>> chk = error_bound_study(p, det, avg, steps=simulate(p, ref, 3.0))
    >>> chk.holds and chk.estimate_covers
    True
    """
    if not (math.isfinite(margin) and margin >= 1.0):
        raise ValueError(f"margin must be finite and >= 1; got {margin!r}")
    if not np.allclose(detailed.states[3:6, 0], average.states[3:6, 0], atol=1e-12):
        raise ValueError("the two runs must start from the same velocity")
    if detailed.feedforward is not None or average.feedforward is not None:
        raise ValueError("the runs must be open loop (the same input to both models)")
    steps = detailed if steps is None else steps
    _check_steps(detailed, steps)
    # the detailed run at its own steps (and the smooth average run on its grid)
    V = np.concatenate([steps.states[3:6], detailed.states[3:6], average.states[3:6]], axis=1)
    v_bar = float(np.abs(V[:2]).max()) * margin
    w_bar = float(np.abs(V[2]).max()) * margin
    u_max = float(np.abs(steps.inputs).max())  # the input both runs share, at every step
    box = VelocityBox(v_bar, w_bar, max(u_max * margin, 1e-9))
    radii = "continuum" if detailed.sliding and detailed.sliding_model == "equivalent" else "modes"
    cert = contraction_certificate(robot, box, which="average")
    bound = error_bound(robot, cert, radii=radii)
    t_end = min(detailed.t_final, average.t_final)
    t = np.arange(0.0, t_end + 0.5 * dt, dt) + detailed.t0
    t = t[t <= t_end + detailed.t0]
    e = _on_grid(detailed, t) - _on_grid(average, t)
    measured = {
        "vx": float(np.abs(e[3]).max()),
        "vy": float(np.abs(e[4]).max()),
        "omega": float(np.abs(e[5]).max()),
        "speed": float(np.hypot(e[3], e[4]).max()),
    }
    speed = float(np.hypot(average.states[3], average.states[4]).max())
    heading, position = bound.pose_at(np.array([t_end]), speed)
    post = _run_estimate(steps, bound, speed)
    return ErrorBoundStudy(
        box,
        bound,
        measured,
        float(np.abs(e[2]).max()),
        float(np.hypot(e[0], e[1]).max()),
        float(heading[0]),
        float(position[0]),
        float(t_end),
        radii,
        post,
        detailed.reset,
        _allowance(detailed, average),
    )


def _check_steps(detailed: SimulationResult, steps: SimulationResult) -> None:
    """``steps`` is the detailed run at every integrator step."""
    if not steps.every_step:
        raise ValueError(
            "the run's estimate needs the detailed run at every integrator step: give "
            "steps=simulate(...) without timepts (or a detailed run without timepts)"
        )
    same = (
        steps.reset == detailed.reset
        and steps.sliding_model == detailed.sliding_model
        and steps.t_final == detailed.t_final
        and np.array_equal(steps.states[:, 0], detailed.states[:, 0])
    )
    if not same:
        raise ValueError(
            "steps must be the same run as detailed (initial state, t_final, reset and "
            "sliding model), simulated without timepts"
        )


def _allowance(detailed: SimulationResult, average: SimulationResult) -> dict[str, float]:
    """The stated error of ``detailed - average`` per measured component."""
    acc = detailed.stated_accuracy()[:6] + average.stated_accuracy()[:6]
    return {
        "vx": float(acc[3]),
        "vy": float(acc[4]),
        "omega": float(acc[5]),
        "speed": math.hypot(acc[3], acc[4]),
        "heading": float(acc[2]),
        "position": math.hypot(acc[0], acc[1]),
    }


def _run_estimate(detailed: SimulationResult, bound: ErrorBound, speed: float) -> dict[str, float]:
    """The inequality with the run's ``g(t)`` (moving frame) at every step instead of the
    box's worst case."""
    trace = perturbation_study(detailed)
    t = trace.time
    theta = np.interp(t, detailed.time, detailed.states[2])
    c, s_ = np.cos(theta), np.sin(theta)
    g = np.array([c * trace.g[0] + s_ * trace.g[1], -s_ * trace.g[0] + c * trace.g[1], trace.g[2]])
    dt = np.diff(t)
    # velocity jumps (impact reset): an event's two samples share a time
    if t.size == detailed.time.size and np.array_equal(t, detailed.time):
        V = detailed.states[3:6]
        jumps = np.where(dt == 0.0, 1.0, 0.0)[None, :] * (V[:, 1:] - V[:, :-1])
    else:
        jumps = np.zeros((3, dt.size))
    out: dict[str, float] = {}
    curves: dict[str, np.ndarray] = {}
    for name, comp in bound.components.items():
        idx = list(TARGETS[name])
        E = np.eye(3)[:, idx]
        spread = math.sqrt(float(np.linalg.eigvalsh(E.T @ np.linalg.inv(comp.P) @ E)[-1]))
        gP = np.sqrt(np.einsum("im,ij,jm->m", g, comp.P, g))
        peak = np.maximum(gP[1:], gP[:-1])  # each interval takes its larger end value
        lam = comp.decay_rate
        decay = np.exp(-lam * dt)
        kick = np.sqrt(np.einsum("im,ij,jm->m", jumps, comp.P, jumps))
        b = np.zeros(t.size)
        for k in range(dt.size):  # b' = -lam b + |g|_P, exactly over the interval
            b[k + 1] = decay[k] * b[k] + peak[k] * (1.0 - decay[k]) / lam + kick[k]
        curves[name] = b * spread
        out[name] = float(curves[name].max())
    heading = float(np.sum(np.maximum(curves["omega"][1:], curves["omega"][:-1]) * dt))
    theta_curve = np.concatenate(
        [[0.0], np.cumsum(np.maximum(curves["omega"][1:], curves["omega"][:-1]) * dt)]
    )
    speed_curve = curves["speed"] + speed * theta_curve
    out["heading"] = heading
    out["position"] = float(np.sum(np.maximum(speed_curve[1:], speed_curve[:-1]) * dt))
    return out
