"""Reproduce the paper's open-loop study (Section IV, Figs. 6-10) for Cases 1 and 2.

Usage: python examples/open_loop_study.py [OUT_DIR]   (default: open_loop_figures/)

Writes one PNG per figure and case, and prints the numbers the paper only shows.
"""

import sys
from pathlib import Path

import omni_analysis as oa
from omni_analysis.plotting import save_figure
from omni_analysis.reporting.paper_statements import check_paper_statements
from omni_analysis.studies.open_loop import open_loop_study

out = Path(sys.argv[1] if len(sys.argv) > 1 else "open_loop_figures")
out.mkdir(parents=True, exist_ok=True)
params = oa.RobotParameters.paper()

studies = {case: open_loop_study(params, case, wheel_angles=(0.0, 0.0, 0.0)) for case in (1, 2)}
for case, study in studies.items():
    for name, kind in [
        ("fig6_pose", "pose"),
        ("fig7_path", "path"),
        ("fig8_velocity", "velocity"),
        ("fig9_voltages", "inputs"),
        ("fig10_contact_radius", "contact_radius"),
    ]:
        save_figure(study.plot(kind), out / f"case{case}_{name}.png")  # 150 dpi
    print(
        f"{study.name}: switches per wheel {study.switch_counts}, "
        f"{len(study.detailed.sliding)} sliding episodes, max |detailed - average| "
        f"x, y, theta = {study.pose_error_max.round(4).tolist()} [m, m, rad]"
    )

for check in check_paper_statements(params, studies[1], studies[2]):
    print(f"- {check.statement}: {check.verdict}\n    {check.measured}")
print(f"figures in {out}/")
