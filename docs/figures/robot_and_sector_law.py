"""The figure that explains the robot: wheel geometry and the contact law (README, docs).

Run ``python docs/figures/robot_and_sector_law.py docs/_static/robot_and_sector_law.png``;
everything drawn is computed by the package (directions, radii, the sector law).
"""

import sys

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

import omni_analysis as oa


def draw(path: str) -> None:
    p = oa.RobotParameters.paper()
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    geo, law = fig.subplots(1, 2, width_ratios=(1, 1.6))
    # left: the robot seen from above, each wheel's drive direction and its two lever arms
    geo.add_patch(Circle((0, 0), p.D_out * 1.15, fill=False, lw=1.0, color="0.5"))
    for i, psi in enumerate(p.psi):
        d = np.array([np.cos(psi), np.sin(psi)])
        n = np.array([np.sin(psi), -np.cos(psi)])  # contact point: R phi_dot = d.v + L omega
        for L, style in ((p.D_in, "C1"), (p.D_out, "C0")):
            c = n * L
            geo.plot(*c, "o", color=style, ms=6)
        c = n * p.D_out
        geo.plot([0, c[0]], [0, c[1]], color="0.6", lw=0.8)
        geo.annotate("", c + 0.12 * d, c, arrowprops=dict(arrowstyle="->", color="k", lw=1.2))
        geo.text(
            *(c * 1.28),
            f"wheel {i + 1}\nψ = {np.degrees(psi):.0f}°",
            ha="center",
            va="center",
            fontsize=9,
        )
    geo.plot([], [], "o", color="C0", label=f"contact at D_out = {p.D_out * 1e3:.0f} mm")
    geo.plot([], [], "o", color="C1", label=f"contact at D_in = {p.D_in * 1e3:.0f} mm")
    geo.annotate("", (0.16, 0), (0, 0), arrowprops=dict(arrowstyle="->", color="C2"))
    geo.text(0.17, 0.0, "x_M", color="C2", va="center", fontsize=9)
    geo.set_aspect("equal")
    lim = p.D_out * 1.9
    geo.set_xlim(-lim, lim)
    geo.set_ylim(-lim, lim)
    geo.set_xlabel("x in the moving frame [m]")
    geo.set_ylabel("y in the moving frame [m]")
    geo.set_title("Three MY wheel-II assemblies (the paper's robot)")
    geo.legend(loc="upper left", fontsize=8, frameon=False)
    # right: the contact law L(phi) and the switching angles
    phi = np.linspace(0.0, 2 * np.pi, 4001)
    L = oa.contact_radius(p, phi)
    law.step(
        np.degrees(phi), L * 1e3, where="post", color="C0", lw=1.4, label="contact radius L_i(φ_i)"
    )
    law.axhline(
        p.L_average * 1e3,
        color="C1",
        ls="--",
        lw=1.2,
        label=f"average model: (D_in + D_out)/2 = {p.L_average * 1e3:.1f} mm",
    )
    for k in range(8):
        law.axvline((k + 0.5) * 45.0, color="0.8", lw=0.6, zorder=0)
    law.set_xlabel("wheel shaft angle φ_i [deg] (switching angles (k + ½)·45° in grey)")
    law.set_ylabel("lever arm L_i [mm]")
    law.set_xticks(np.arange(0, 361, 45))
    law.set_ylim(p.D_in * 1e3 - 25, p.D_out * 1e3 + 50)
    law.set_xlim(0, 360)
    law.set_title("The contact law: eight switches per shaft turn")
    law.legend(loc="upper right", fontsize=8, ncols=1)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    draw(sys.argv[1] if len(sys.argv) > 1 else "robot_and_sector_law.png")
