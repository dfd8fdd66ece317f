"""``model.md``: the parameters, derived constants and Table I's contact modes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.contact import contact_modes
from ..model.dynamics import moving_frame_matrices
from ..model.parameters import SCALAR_FIELDS, RobotParameters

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
        "| parameter | value | unit |",
        "|---|---:|---|",
    ]
    lines += [f"| `{k}` | {_fmt(getattr(robot, k))} | {_UNITS[k]} |" for k in SCALAR_FIELDS]
    psi_deg = ", ".join(f"{np.degrees(a):.1f}°" for a in robot.psi)
    lines += [
        f"| `psi` (traction directions) | {psi_deg} | – |",
        f"| switches per shaft turn | {robot.switches_per_turn} | – |",
        "",
        "## Derived constants (eq. 9)",
        "",
        "| constant | formula | value | unit |",
        "|---|---|---:|---|",
        f"| `p0` | n² I0 / R² | {_fmt(robot.p0)} | kg |",
        f"| `p1` | (n²/R²)(b0 + kt kb / Ra) | {_fmt(robot.p1)} | N·s/m |",
        f"| `p2` | n kt / (R Ra) | {_fmt(robot.p2)} | N/V |",
        f"| `L_a` | (D_in + D_out)/2 | {_fmt(robot.L_average)} | m |",
        "",
        "## Contact modes (Table I order)",
        "",
        "Time constants are those of the non-rotating velocity dynamics "
        "`V' = -M2⁻¹ C2 V` (ω = 0) of each mode: `1/λ` for the eigenvalues `λ` of `M2⁻¹ C2`.",
        "",
        "| mode | "
        + " | ".join(f"L{i} [m]" for i in range(1, robot.n_wheels + 1))
        + " | time constants [ms] |",
        "|---|" + "---:|" * robot.n_wheels + "---|",
    ]
    table = []
    entries = [(f"{m.index}", m.radii) for m in modes]
    entries.append(("average", (robot.L_average,) * robot.n_wheels))
    for label, radii in entries:
        M2, C2, _ = moving_frame_matrices(robot, radii, 0.0)
        lam = np.sort(np.linalg.eigvals(np.linalg.solve(M2, C2)).real)
        tau_ms = 1e3 / lam
        table.append({"mode": label, "radii": list(radii), "time_constants_s": list(1 / lam)})
        lines.append(
            f"| {label} | "
            + " | ".join(_fmt(r) for r in radii)
            + " | "
            + ", ".join(f"{t:.2f}" for t in tau_ms)
            + " |"
        )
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
