"""Benchmark: fitting a 20 s log on one core, and how well the fit recovers the truth.

Each log is the simulator's (``tests/test_identification.py``'s lab cases: a true robot with
``m, Iv, b0, D_in, D_out`` up to 20 % off the paper's, random encoder offsets, 20 s at 100 Hz,
10,000-count encoders, 1 mm / 1 mrad motion capture), fitted from the paper's robot as the
first guess; with motion capture and from the encoders alone. One process, one BLAS thread;
the CPU time of each fit (``time.process_time``), its model runs, and its largest relative
error over the fitted fields and offset error are stored, with the median and the slowest.

Usage::

    python benchmarks/bench_identification.py [--seeds 10]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

from threadpoolctl import threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "identification.json"
sys.path.insert(0, str(ROOT))

import omni_analysis as oa  # noqa: E402
from tests.test_identification import FIT, PAPER, lab_case, offset_error  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--json", default=str(RESULTS))
    args = ap.parse_args()
    rows: dict[str, list[dict[str, float]]] = {"with motion capture": [], "encoders alone": []}
    with threadpool_limits(1), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        oa.identify(lab_case(0)[2], PAPER, ("m",), max_evaluations=100)  # load the core
        for seed in range(args.seeds):
            for label, pose in (("with motion capture", True), ("encoders alone", False)):
                truth, offsets, log = lab_case(200 + seed, pose=pose)
                t0 = time.process_time()
                res = oa.identify(log, PAPER, FIT)
                cpu = time.process_time() - t0
                err = max(abs(res.estimates[n] / getattr(truth, n) - 1) for n in FIT)
                off = float(
                    offset_error(res.encoder_offsets, offsets, 2 * PAPER.sector_width).max()
                )
                inside = sum(
                    res.intervals[n][0] <= getattr(truth, n) <= res.intervals[n][1] for n in FIT
                )
                rows[label].append(
                    {"cpu_s": cpu, "runs": res.evaluations, "max_rel_error": err,
                     "max_offset_error": off, "inside": inside, "converged": res.converged}
                )  # fmt: skip
                print(f"{label:20s} seed {seed}: {cpu:6.1f} CPU-s, {res.evaluations} runs, "
                      f"error {err:.1e}, offsets {off:.1e} rad", flush=True)  # fmt: skip
    summary = {
        label: {
            "median_cpu_s": statistics.median(r["cpu_s"] for r in rs),
            "max_cpu_s": max(r["cpu_s"] for r in rs),
            "median_runs": statistics.median(r["runs"] for r in rs),
            "max_rel_error": max(r["max_rel_error"] for r in rs),
            "max_offset_error": max(r["max_offset_error"] for r in rs),
            "inside": sum(r["inside"] for r in rs),
            "values": len(rs) * len(FIT),
            "converged": sum(r["converged"] for r in rs),
        }
        for label, rs in rows.items()
    }
    data = {"seeds": args.seeds, "log_s": 20.0, "samples": 2000, "summary": summary, "runs": rows}
    Path(args.json).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
