"""``model.md``: the parameters, derived constants and Table I's contact modes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.contact import contact_modes
from ..model.dynamics import moving_frame_matrices
from ..model.parameters import SCALAR_FIELDS, RobotParameters
from .tables import markdown_table

__all__ = ["model_report"]

_UNITS = {
    "m": "kg",
    "Iv": "kg·m²",
    "R": "m",
    "D_in": "m",
    "D_out": "m",
    "I0": "kg·m²",
    "kt": "N·m/A",
    "kb": "V·s/rad",
    "n": "–",
    "b0": "N·m·s/rad",
    "Ra": "Ω",
}


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def model_report(robot: RobotParameters) -> tuple[str, dict[str, Any]]:
    """The model report: parameters, derived constants, contact modes and their time constants.

    Parameters
    ----------
    robot : RobotParameters
        The robot.

    Returns
    -------
    (str, dict)
        The Markdown and the JSON-ready model summary.
    """
    modes = contact_modes(robot)
    lines = [
        "# Robot model",
        "",
        "The detailed model (eq. 9 of the paper) in each contact mode, and the average model "
        "(eq. 11). All values SI; `kb` is the back-emf constant in V·s/rad "
        f"(the paper's 328 rpm/V gives {robot.kb:.6g}).",
        "",
        "## Parameters",
        "",
        *markdown_table(
            ["parameter", "value", "unit"],
            [
                *([f"`{k}`", _fmt(getattr(robot, k)), _UNITS[k]] for k in SCALAR_FIELDS),
                [
                    "`psi` (traction directions)",
                    ", ".join(f"{np.degrees(a):.1f}°" for a in robot.psi),
                    "–",
                ],
                ["switches per shaft turn", robot.switches_per_turn, "–"],
            ],
            "lrl",
        ),
        "",
        "## Derived constants (eq. 9)",
        "",
        *markdown_table(
            ["constant", "formula", "value", "unit"],
            [
                ["`p0`", "n² I0 / R²", _fmt(robot.p0), "kg"],
                ["`p1`", "(n²/R²)(b0 + kt kb / Ra)", _fmt(robot.p1), "N·s/m"],
                ["`p2`", "n kt / (R Ra)", _fmt(robot.p2), "N/V"],
                ["`L_a`", "(D_in + D_out)/2", _fmt(robot.L_average), "m"],
            ],
            "llrl",
        ),
        "",
        "## Contact modes (Table I order)",
        "",
        "Time constants are those of the non-rotating velocity dynamics "
        "`V' = -M2⁻¹ C2 V` (ω = 0) of each mode: `1/λ` for the eigenvalues `λ` of `M2⁻¹ C2`.",
        "",
    ]
    table, rows = [], []
    entries = [(f"{m.index}", m.radii) for m in modes]
    entries.append(("average", (robot.L_average,) * robot.n_wheels))
    for label, radii in entries:
        M2, C2, _ = moving_frame_matrices(robot, radii, 0.0)
        lam = np.sort(np.linalg.eigvals(np.linalg.solve(M2, C2)).real)
        tau_ms = 1e3 / lam
        table.append({"mode": label, "radii": list(radii), "time_constants_s": list(1 / lam)})
        rows.append([label, *(_fmt(r) for r in radii), ", ".join(f"{t:.2f}" for t in tau_ms)])
    header = ["mode", *(f"L{i} [m]" for i in range(1, robot.n_wheels + 1)), "time constants [ms]"]
    lines += markdown_table(header, rows, "l" + "r" * robot.n_wheels + "l")
    lines.append("")
    data = {
        "parameters": robot.to_dict(),
        "derived": {
            "p0": robot.p0,
            "p1": robot.p1,
            "p2": robot.p2,
            "L_average": robot.L_average,
        },
        "modes": table,
    }
    return "\n".join(lines), data
