"""The ``omni-analysis lmi`` certificates as JSON (schema ``omni_analysis.lmi/3``).

The ``--json`` output of the command and the ``stability`` section of ``summary.json``:
strict JSON, unavailable numbers ``null`` with a ``*_reason``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..certify.stability import CHECKS, SCOPES, StabilityChecks
from ..lmi.certificate import VERIFY_TOL
from ..lmi.common import DecayRateResult

__all__ = ["SCHEMA", "stability_summary"]

SCHEMA = "omni_analysis.lmi/3"

_CONVENTION = "decay rate alpha: A^T P + P A <= -2 alpha P (||x|| <= k e^{-alpha t})"
_SCOPE = (
    "Three certificates of linear models of the robot (LTI modes, linearisations at "
    "grid points) and one of the nonlinear velocity dynamics of every mode on a "
    "velocity box (velocity_box_contraction, under state-independent switching); none "
    "of them is a certificate of the robot's state-dependent switching or sliding."
)


def stability_summary(checks: StabilityChecks) -> dict[str, Any]:
    """The certificates and the requirement as a JSON-ready dict.

    Parameters
    ----------
    checks : StabilityChecks
        The output of :func:`~omni_analysis.certify.stability.stability_checks`.

    Returns
    -------
    dict
        ``schema``, ``solver``, ``convention``, ``scope``, one entry per check (``proves``,
        ``verified``, ``decay_rate``, ``passed``, ...), ``all_verified``,
        ``min_decay_rate`` and ``all_passed``.

    Examples
    --------
    >>> from omni_analysis.certify import stability_checks
    >>> from omni_analysis.reporting.stability_json import stability_summary
    >>> out = stability_summary(stability_checks(RobotParameters.paper(), envelope_points=2))
    >>> out["schema"], out["all_passed"]
    ('omni_analysis.lmi/3', True)
    """
    out: dict[str, Any] = {
        "schema": SCHEMA,
        "solver": checks.solver,
        "convention": _CONVENTION,
        "scope": _SCOPE,
        "verification": (
            "eigvalsh in the original coordinates: P > 0 and every LMI negative by the relative "
            f"margin {VERIFY_TOL:g} (docs/model.md §10)"
        ),
        "nonrotating_velocity_modes": _entry(
            checks, "nonrotating_velocity_modes", checks.nonrotating
        ),
        "lqr_heading0_linearisation": _lqr(checks),
        "rotating_linearisation_grid": _grid(checks),
        "velocity_box_contraction": _box(checks),
    }
    out["all_verified"] = checks.all_verified
    out["min_decay_rate"] = float(checks.min_decay_rate)
    for key in CHECKS:
        out[key]["meets_min_decay_rate"] = checks.passed(key)
        out[key]["passed"] = checks.passed(key)
    out["all_passed"] = checks.all_passed
    return out


def _entry(checks: StabilityChecks, key: str, res: DecayRateResult | None) -> dict[str, Any]:
    """One check's entry: what it proves and its certificate."""
    verified = checks.verified(key)
    cert = res.certificate if res is not None else None
    entry: dict[str, Any] = {
        "proves": SCOPES[key],
        "feasible": bool(cert is not None and cert.feasible) if res is not None else verified,
        "verified": verified,
        "decay_rate": checks.decay_rate(key),
    }
    if not verified:
        entry["decay_rate_reason"] = "no certificate was verified"
    if res is not None:
        entry.update(
            {
                "upper_bound": res.upper_bound,
                "status": cert.status if cert is not None else "no certificate",
                "n_solves": res.n_solves,
                "solve_time": res.solve_time,
                "min_eig_P": cert.min_eig_P if cert is not None else None,
                "max_eig_lmi": list(cert.max_eig_lmi) if cert is not None else None,
                "balancing": cert.balancing.tolist() if cert is not None else None,
            }
        )
    return entry


def _lqr(checks: StabilityChecks) -> dict[str, Any]:
    lqr = _entry(checks, "lqr_heading0_linearisation", checks.lqr.decay)
    lqr["K"] = checks.lqr.K.tolist()
    lqr["closed_loop_abscissa"] = list(checks.lqr.closed_loop_abscissa)
    lqr["closed_loop_abscissa_by_heading"] = [
        {"heading": h, "max_abscissa": a} for h, a in checks.lqr_by_heading
    ]
    return lqr


def _grid(checks: StabilityChecks) -> dict[str, Any]:
    env = checks.envelope
    grid = _entry(checks, "rotating_linearisation_grid", None)
    grid.update(
        {
            "u_max": env.u_max,
            "speeds": env.speeds.tolist(),
            "omegas": env.omegas.tolist(),
            "directions": env.directions.tolist(),
            "map": [[r if np.isfinite(r) else None for r in row] for row in env.decay_rate],
            "admissible": env.admissible.tolist(),
            "boundary": [[v, w if np.isfinite(w) else None] for v, w in env.boundary()],
            "n_solves": env.n_solves,
        }
    )
    return grid


def _box(checks: StabilityChecks) -> dict[str, Any]:
    c = checks.contraction
    box = _entry(checks, "velocity_box_contraction", None)
    box.update(
        {
            "v_bar": checks.box.v_bar,
            "w_bar": checks.box.w_bar,
            "box_invariant": checks.box_invariant,
            "vertex_jacobians": c.n_vertices,
            "condition_number": c.condition_number if c.verified else None,
            "max_eig_lmi": c.max_eig_lmi if c.verified else None,
            "n_solves": c.n_solves,
        }
    )
    return box
