"""A sweep: how much do unknown initial wheel angles change the average model's error?

Runs Case 2 from 40 random initial wheel angles for each of three ratios D_in/D_out at the
paper's mean radius, on 2 worker processes, into a resumable CSV file, and prints the median
and 95th percentile of the largest position error per ratio. Run it again with the same file
and it reuses every finished run.

Usage::

    python examples/wheel_angle_sweep.py [results.csv]
"""

from __future__ import annotations

import sys

import omni_analysis as oa
from omni_analysis.sweep import expand_study, run_sweep


def main(out: str) -> None:
    p = oa.RobotParameters.paper()
    La = p.L_average
    ratios = (0.6, 2 / 3, 0.8)  # the paper's robot has D_in/D_out = 0.2/0.3
    study = {
        "seed": 11,
        "defaults": {"case": 2},
        "grid": {
            "params.D_in": [2 * La * r / (1 + r) for r in ratios],
        },
        "random": {"count": 40},
    }
    tasks = expand_study(study, p)
    # D_out follows D_in so that the mean radius stays La
    for task in tasks:
        d_in = task["params"]["D_in"]
        task["params"] = {"D_in": d_in, "D_out": 2 * La - d_in}
    df = run_sweep(tasks, workers=2, out=out)
    info = df.attrs["sweep"]
    print(
        f"{info['tasks']} tasks: {info['ok']} ok, {info['failed']} failed, {info['reused']} reused"
    )
    df["ratio"] = df["param_D_in"] / df["param_D_out"]
    stats = df.groupby("ratio")["position_error_max"].quantile([0.5, 0.95]).unstack()
    for ratio, row in stats.iterrows():
        print(
            f"D_in/D_out = {ratio:.3f}: largest position error median {1e3 * row[0.5]:.0f} mm, "
            f"95th percentile {1e3 * row[0.95]:.0f} mm"
        )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "wheel_angle_sweep.csv")
