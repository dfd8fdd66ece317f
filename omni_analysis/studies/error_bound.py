"""The certified detailed-vs-average bound next to the error two simulations actually show."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._repr import short_repr
from ..certify.bound import TARGETS, ErrorBound, error_bound
from ..certify.contraction import contraction_certificate
from ..model.parameters import RobotParameters
from ..model.velocity_box import VelocityBox
from ..simulation.results import SimulationResult
from .perturbation import PerturbationStudy, perturbation_study

__all__ = ["ErrorBoundStudy", "error_bound_study"]

COMPONENTS = ("vx", "vy", "omega", "speed")


@dataclass(frozen=True)
class ErrorBoundStudy:
    """Certified bound and measured error of one pair of runs (detailed, average).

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
    a_posteriori : dict of str to float
        The same bounds with the run's own ``g(t)`` in place of the box's worst case:
        ``int_0^t exp(-lambda (t - s)) ||g(s)||_P ds`` in each component's metric, largest
        over the run (``g`` sampled on the detailed run's output grid, each interval taking
        the larger end value), plus ``||V+ - V-||_P`` at each velocity jump of
        ``reset="impact"``, and the heading and position bounds at the end.
    reset : str
        The detailed run's reset map.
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
    a_posteriori: dict[str, float]
    reset: str = "continuous"

    @property
    def box_bound_applies(self) -> bool:
        """The box bound covers this run (not with the velocity jumps of the impact reset)."""
        return self.reset == "continuous"

    @property
    def holds(self) -> bool:
        """Every measured error is within each bound that applies (as the proofs say)."""
        post = self.a_posteriori
        ok = all(self.measured[k] <= post[k] for k in COMPONENTS)
        ok = ok and self.measured_heading <= post["heading"]
        ok = ok and self.measured_position <= post["position"]
        if self.box_bound_applies:
            ok = ok and all(self.measured[k] <= self.bound.components[k].bound for k in COMPONENTS)
            ok = ok and self.measured_heading <= self.heading_bound
            ok = ok and self.measured_position <= self.position_bound
        return ok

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
            "a_posteriori": self.a_posteriori,
            "reset": self.reset,
            "box_bound_applies": self.box_bound_applies,
            "holds": self.holds,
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
    trace: PerturbationStudy | None = None,
) -> ErrorBoundStudy:
    """Fit a box around two runs, certify the bound there, and measure the actual error.

    Parameters
    ----------
    robot : RobotParameters
        The robot.
    detailed, average : SimulationResult
        The same input and initial velocity. With ``reset="impact"`` only the bound from
        the run's own ``g(t)`` applies (it adds each velocity jump's size); the box bound
        does not cover jumps and :attr:`ErrorBoundStudy.box_bound_applies` is False.
    margin : float
        Factor (>= 1) on the largest velocities and voltage of the runs for the box.
    dt : float
        Comparison grid [s].
    trace : PerturbationStudy, optional
        ``perturbation_study(detailed)``, if already computed.

    Returns
    -------
    ErrorBoundStudy
        Bound, measured errors and the box.
    """
    if not (math.isfinite(margin) and margin >= 1.0):
        raise ValueError(f"margin must be finite and >= 1; got {margin!r}")
    if not np.allclose(detailed.states[3:6, 0], average.states[3:6, 0], atol=1e-12):
        raise ValueError("the two runs must start from the same velocity")
    if detailed.feedforward is not None or average.feedforward is not None:
        raise ValueError("the runs must be open loop (the same input to both models)")
    V = np.concatenate([detailed.states[3:6], average.states[3:6]], axis=1)
    v_bar = float(np.abs(V[:2]).max()) * margin
    w_bar = float(np.abs(V[2]).max()) * margin
    u_max = float(np.abs(np.concatenate([detailed.inputs, average.inputs], axis=1)).max())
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
    post = _a_posteriori(detailed, bound, speed, trace)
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
    )


def _a_posteriori(
    detailed: SimulationResult,
    bound: ErrorBound,
    speed: float,
    trace: PerturbationStudy | None,
) -> dict[str, float]:
    """The bounds with the run's ``g(t)`` (moving frame) instead of the box's worst case."""
    trace = perturbation_study(detailed) if trace is None else trace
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
