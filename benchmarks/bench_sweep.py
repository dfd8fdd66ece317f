"""Benchmark: 1,000 runs of the paper's Case 2 with random initial wheel angles, run by hand.

Each task is the open-loop study of one draw (the detailed and the average model over 30 s,
compared on a 10 ms grid). The same task table runs serially, on a local pool of 2 processes
and on a Dask ``LocalCluster`` with 2 worker processes; runs per second and the parallel
efficiency (speed-up over serial divided by the workers) of each, and a check that all three
give the same rows.

Usage::

    python benchmarks/bench_sweep.py [--count 1000] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np

import omni_analysis as oa
from omni_analysis.sweep import expand_study, run_sweep

HERE = Path(__file__).resolve().parent
MEASURES = ["n_events", "n_switches", "sliding_time", "position_error_max"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    p = oa.RobotParameters.paper()
    tasks = expand_study({"seed": 1, "defaults": {"case": 2}, "random": {"count": args.count}}, p)
    run_sweep(tasks[:2], progress=False)  # warm the compiled core's cache
    rows, frames = [], {}

    def record(label: str, workers: int, df, elapsed: float) -> None:
        frames[label] = df
        rate = len(tasks) / elapsed
        rows.append({"executor": label, "workers": workers, "time_s": elapsed, "runs_per_s": rate})
        print(f"{label:32s} {elapsed:7.2f} s  {rate:6.1f} runs/s", flush=True)

    t0 = time.perf_counter()
    serial = run_sweep(tasks, progress=False)
    record("serial", 1, serial, time.perf_counter() - t0)
    t0 = time.perf_counter()
    pooled = run_sweep(tasks, workers=args.workers, progress=False)
    record(f"process pool ({args.workers})", args.workers, pooled, time.perf_counter() - t0)
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=args.workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # any free port: never collide with a running Dask
            silence_logs=logging.CRITICAL,
        ) as cluster,
        Client(cluster) as client,
    ):
        run_sweep(tasks[:2], executor=client.get_executor(), progress=False)  # warm workers
        t0 = time.perf_counter()
        dasked = run_sweep(tasks, executor=client.get_executor(), progress=False)
        record(
            f"Dask LocalCluster ({args.workers})", args.workers, dasked, time.perf_counter() - t0
        )
    base = rows[0]["runs_per_s"]
    for r in rows:
        r["efficiency"] = r["runs_per_s"] / base / r["workers"]
    same = all(
        np.array_equal(f[MEASURES].to_numpy(), serial[MEASURES].to_numpy()) for f in frames.values()
    )
    failed = int((serial["status"] != "ok").sum())
    print(f"same rows on every executor: {same}; failed tasks: {failed}")
    for r in rows:
        rate, eff = r["runs_per_s"], r["efficiency"]
        print(f"| {r['executor']} | {r['time_s']:.1f} | {rate:.1f} | {eff:.2f} |")
    err = serial["position_error_max"]
    q50, q95 = err.quantile([0.5, 0.95]).to_list()
    print(
        f"Case 2, {len(tasks)} draws of phi(0): position error (detailed - average) median "
        f"{q50:.3f} m, 95th percentile {q95:.3f} m, worst {err.max():.3f} m"
    )
    out = HERE / "results" / "sweep.json"
    out.write_text(
        json.dumps({"count": len(tasks), "rows": rows, "same_rows": same}, indent=2) + "\n",
        encoding="utf-8",
    )
    print(f"written {out}")


if __name__ == "__main__":
    main()
