"""Track the paper's Case 2 with and without knowing the switching, at 100 Hz.

Usage: python examples/closed_loop.py [OUT_DIR]   (default: closed_loop_figures/)

Runs the detailed (switched) robot under the computed-torque controller designed on the average
model and under the switching-aware one, both sampled at 100 Hz with the voltage saturated at
24 V, starting 5 cm off the reference; prints the RMS pose error and writes one figure.
"""

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import omni_analysis as oa
from omni_analysis.studies.closed_loop import pose_error

out = Path(sys.argv[1] if len(sys.argv) > 1 else "closed_loop_figures")
out.mkdir(parents=True, exist_ok=True)
p = oa.RobotParameters.paper()
ref = oa.paper_case(2)
x0 = ref.initial_state((0.0, 0.0, 0.0))
x0[0] += 0.05  # start 5 cm off in x
T = np.linspace(0.0, 10.0, 1001)

fig = Figure(figsize=(8, 4), layout="constrained")
ax = fig.subplots()
for model in ("average", "switching"):
    ctrl = oa.computed_torque(p, ref, model=model, dt=0.01)
    res = oa.simulate(p, None, 10.0, initial_state=x0, controller=ctrl, saturation=24.0, timepts=T)
    k = np.searchsorted(res.time, T)  # the grid times (events are recorded in between)
    e = pose_error(ref, T, res.states[:, k])
    late = T > 2.0
    rms = np.sqrt(np.mean(e[:, late] ** 2, axis=1))
    print(
        f"{model:9s} controller: RMS pose error after 2 s x, y = {1e3 * rms[0]:.3f}, "
        f"{1e3 * rms[1]:.3f} mm, theta = {1e3 * rms[2]:.3f} mrad; "
        f"{len(res.events)} events, {len(res.sliding)} sliding episodes"
    )
    label = "switching-aware controller" if model == "switching" else "average-model controller"
    ax.semilogy(T, np.maximum(np.hypot(e[0], e[1]), 1e-9) * 1e3, lw=0.9, label=label)
ax.set_xlabel("time t [s]")
ax.set_ylabel("position error [mm]")
ax.set_ylim(bottom=1e-3)
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
ax.grid(alpha=0.3, which="both")
fig.savefig(out / "case2_tracking_error.png", dpi=110)
print(f"figure in {out}/")
