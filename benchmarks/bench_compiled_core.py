"""Benchmark: the compiled simulator core against the interpreted one, run by hand.

In one run, on one core (pin it with ``taskset -c 0``):

1. the paper's 30 s cases (detailed model, default tolerances) and the average model, with
   ``core="python"`` (the interpreted reference core) and ``core="compiled"`` after warm-up,
   interleaved (one interpreted run, ten compiled ones, repeated; best of each);
   each result's final-state error against a tightly converged (``rtol=1e-13``) run of the
   interpreted core, so the speed-up is at the same accuracy;
2. the compiled core's first call: compiling into an empty cache (a fresh machine), and
   loading the cache in a new process;
3. the full ``omni-analysis report`` of this checkout against a checkout of the commit before
   the compiled core (``--baseline``, a git worktree), each in a fresh process.

Usage (the baseline is the last commit before the compiled core, 7eb46f0)::

    git worktree add /tmp/base 7eb46f0
    taskset -c 0 python benchmarks/bench_compiled_core.py [--repeats 7] \\
        [--baseline /tmp/base] [--skip-report]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _timing import timed

import omni_analysis as oa

HERE = Path(__file__).resolve().parent
FIRST_CALL = (
    "import time; t = time.perf_counter(); import omni_analysis as oa; "
    "p = oa.RobotParameters.paper(); oa.simulate(p, oa.paper_case(1), 1.0, core='compiled'); "
    "print(time.perf_counter() - t)"
)


def _cases() -> list[tuple[str, dict]]:
    return [
        ("case 1, detailed", {"inputs": oa.paper_case(1)}),
        ("case 2, detailed", {"inputs": oa.paper_case(2)}),
        (
            "case 1, impact reset, Filippov sliding",
            {"inputs": oa.paper_case(1), "reset": "impact", "sliding": "filippov"},
        ),
        ("case 1, average model", {"inputs": oa.paper_case(1), "model": "average"}),
    ]


def bench_cores(repeats: int) -> list[dict]:
    """Interpreted vs compiled core on the paper's cases, with their errors."""
    p = oa.RobotParameters.paper()
    rows = []
    for label, kw in _cases():
        kw = dict(kw)
        inputs = kw.pop("inputs")
        tight = oa.simulate(
            p, inputs, 30.0, core="python", **kw, tolerances=oa.Tolerances(rtol=1e-13, atol=1e-15)
        )
        oa.simulate(p, inputs, 30.0, core="compiled", **kw)  # warm-up (compile or load)

        def run(core, inputs=inputs, kw=kw):
            return oa.simulate(p, inputs, 30.0, core=core, **kw)

        # interleaved (one interpreted run, then ten compiled ones, repeated), so that a
        # change in the machine's load affects both alike
        py_times, c_times = [], []
        for _ in range(repeats):
            py_best_k, _, py = timed(lambda: run("python"), 1)
            c_best_k, _, c = timed(lambda: run("compiled"), 10)
            py_times.append(py_best_k)
            c_times.append(c_best_k)
        py_best, py_med = min(py_times), statistics.median(py_times)
        c_best, c_med = min(c_times), statistics.median(c_times)
        same_events = [(e.kind, e.wheel, e.mode_after) for e in py.events] == [
            (e.kind, e.wheel, e.mode_after) for e in c.events
        ]
        rows.append(
            {
                "case": label,
                "python_s": py_best,
                "python_median_s": py_med,
                "compiled_s": c_best,
                "compiled_median_s": c_med,
                "speedup": py_best / c_best,
                "python_error": float(np.abs(py.states[:, -1] - tight.states[:, -1]).max()),
                "compiled_error": float(np.abs(c.states[:, -1] - tight.states[:, -1]).max()),
                "cores_differ_by": float(np.abs(py.states[:, -1] - c.states[:, -1]).max()),
                "same_events": same_events,
                "n_events": len(c.events),
                "n_steps": c.stats["n_steps"],
            }
        )
        print(
            f"{label:40s} python {py_best * 1e3:7.1f} ms  compiled {c_best * 1e3:6.2f} ms  "
            f"x{py_best / c_best:5.1f}  errors {rows[-1]['python_error']:.1e} / "
            f"{rows[-1]['compiled_error']:.1e}  same events: {same_events}",
            flush=True,
        )
    return rows


def bench_first_call() -> dict:
    """Compile into an empty cache, then load it in a new process."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        run = [sys.executable, "-c", FIRST_CALL]
        cold = float(
            subprocess.run(run, env=env, capture_output=True, text=True, check=True).stdout.strip()
        )
        warm = float(
            subprocess.run(run, env=env, capture_output=True, text=True, check=True).stdout.strip()
        )
    print(f"first call: compile {cold:.1f} s (once per machine), cached load {warm:.2f} s")
    return {"compile_s": cold, "cached_first_call_s": warm}


def _report_time(checkout: Path) -> float:
    with tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "PYTHONPATH": str(checkout)}
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "omni_analysis", "report", "--out", out, "--quiet"],
            env=env,
            check=True,
            cwd=out,
        )
        return time.perf_counter() - t0


def bench_report(baseline: Path) -> dict:
    """The full report of this checkout against the baseline checkout (fresh processes)."""
    _report_time(HERE.parent)  # warm the compiled core's cache for this checkout
    new = _report_time(HERE.parent)
    old = _report_time(baseline)
    print(f"omni-analysis report: baseline {old:.1f} s, now {new:.1f} s, x{old / new:.2f}")
    return {"baseline_s": old, "now_s": new, "speedup": old / new, "baseline": str(baseline)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--baseline", type=Path, default=Path("/tmp/base"))
    ap.add_argument("--skip-report", action="store_true")
    args = ap.parse_args()
    results = {"cores": bench_cores(args.repeats), "first_call": bench_first_call()}
    if not args.skip_report:
        results["report"] = bench_report(args.baseline)
    out = HERE / "results" / "compiled_core.json"
    out.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    print(f"written {out}")


if __name__ == "__main__":
    main()
