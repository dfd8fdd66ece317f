"""Benchmark: the whole ``omni-analysis report``, today against a baseline commit, run by hand.

Each run is a fresh process (``python -m omni_analysis report --quiet`` into an empty
folder), so imports, loading the compiled core from its cache and drawing the figures all
count, as they do for a user. Three commands, interleaved, ``--repeats`` times each, after one
warm-up of each (numba's cache, Python's bytecode, matplotlib's font cache):

- ``baseline``: the report of the baseline commit (default 7eb46f0, the commit before the
  compiled core: open loop, switching, perturbation, linear-model LMIs, the closed loop with
  the two computed-torque controllers), run from a worktree of it;
- ``like-for-like``: today's report of the same sections (``--skip certificates,design``;
  they do more than the baseline's: the open-loop section draws the two animations, the
  closed-loop section also runs the three LMI cascade controllers and their bounds);
- ``full``: today's whole report (with the certificates of the nonlinear velocity dynamics
  and the design studies, which the baseline does not have).

Pin it to one core (``taskset -c 1 python benchmarks/bench_report.py``): the children inherit
the affinity. The baseline worktree is made (and removed) with ``git worktree`` unless
``--baseline-dir`` points to one.

``--breakdown`` then times the phases of one like-for-like report in a fresh process, on one
process (``jobs=1``): the imports, loading the compiled core, each analysis (between the
progress messages), and of the writing, drawing the figures and the animations.

Usage::

    taskset -c 1 python benchmarks/bench_report.py [--baseline 7eb46f0] [--repeats 5] \\
        [--breakdown]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "report.json"


def _run(cwd: Path, extra: list[str]) -> tuple[float, float]:
    """One report in a fresh process; return (wall, CPU of the child) [s]."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "omni_analysis", "report", "--out", f"{tmp}/r", "--quiet"]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run([*cmd, *extra], cwd=cwd, check=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _measure(baseline: Path, repeats: int) -> dict[str, dict[str, float]]:
    """Interleaved runs of the three commands; best and median wall time, median CPU."""
    commands = {
        "baseline": (baseline, []),
        "like-for-like": (ROOT, ["--skip", "certificates,design"]),
        "full": (ROOT, []),
    }
    for cwd, extra in commands.values():  # warm-up: caches of numba, Python and matplotlib
        _run(cwd, extra)
    walls: dict[str, list[float]] = {k: [] for k in commands}
    cpus: dict[str, list[float]] = {k: [] for k in commands}
    for _ in range(repeats):
        for name, (cwd, extra) in commands.items():
            wall, cpu = _run(cwd, extra)
            walls[name].append(wall)
            cpus[name].append(cpu)
    return {
        k: {
            "best_s": min(walls[k]),
            "median_s": statistics.median(walls[k]),
            "median_cpu_s": statistics.median(cpus[k]),
        }
        for k in commands
    }


# One like-for-like report in a fresh process on one process (jobs=1: every piece runs where
# it is submitted), timed between its progress messages; the figures' and the animations' time
# is what drawing them takes (the figures are drawn while the reports are written).
_PHASES = """
import json, tempfile, time
t0 = time.perf_counter()
from omni_analysis.cli._common import warm_up
import omni_analysis.reporting.build as build
from omni_analysis.model.parameters import RobotParameters
from omni_analysis.reporting import write_reports
phases = {"imports": time.perf_counter() - t0}
t = time.perf_counter()
warm_up(RobotParameters.paper(), lambda msg: None)
phases["loading the compiled core"] = time.perf_counter() - t
spent = {"figures": 0.0, "animations": 0.0}
def timed(fn, key):
    def run(*args, **kwargs):
        t = time.perf_counter()
        out = fn(*args, **kwargs)
        spent[key] += time.perf_counter() - t
        return out
    return run
build.render_figure = timed(build.render_figure, "figures")
build.gif_bytes = timed(build.gif_bytes, "animations")
last = [time.perf_counter(), "start"]
def say(msg):
    now = time.perf_counter()
    phases[last[1]] = now - last[0]
    last[:] = [now, msg]
with tempfile.TemporaryDirectory() as tmp:
    skip = ["certificates", "design"]
    write_reports(RobotParameters.paper(), tmp + "/r", skip=skip, progress=say, jobs=1)
phases[last[1]] = time.perf_counter() - last[0]
phases.pop("start", None)
phases["of which drawing the figures"] = spent["figures"]
phases["of which drawing the animations"] = spent["animations"]
phases["total"] = time.perf_counter() - t0
print(json.dumps(phases))
"""


def _breakdown() -> dict[str, float]:
    """The phases of one like-for-like report in a fresh process [s]."""
    out = subprocess.run(
        [sys.executable, "-c", _PHASES], cwd=ROOT, check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    """Run the benchmark, print a Markdown table and write ``benchmarks/results/report.json``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="7eb46f0", help="commit to compare with")
    ap.add_argument("--baseline-dir", type=Path, default=None, help="an existing worktree")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--breakdown", action="store_true", help="also time the phases")
    args = ap.parse_args()
    made = None
    if args.baseline_dir is None:
        made = Path(tempfile.mkdtemp(prefix="omni-report-baseline-"))
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(made), args.baseline],
            cwd=ROOT,
            check=True,
            capture_output=True,
        )
    try:
        rows = _measure(args.baseline_dir or made, args.repeats)
    finally:
        if made is not None:
            subprocess.run(["git", "worktree", "remove", "--force", str(made)], cwd=ROOT)
    base = rows["baseline"]["median_s"]
    print(f"one process per report, {args.repeats} interleaved runs each, affinity", end=" ")
    print(sorted(os.sched_getaffinity(0)))
    print("| report | best [s] | median [s] | median CPU [s] | baseline / this (median) |")
    print("|---|---:|---:|---:|---:|")
    for name, r in rows.items():
        ratio = base / r["median_s"]
        print(
            f"| {name} | {r['best_s']:.2f} | {r['median_s']:.2f} | {r['median_cpu_s']:.2f} "
            f"| {ratio:.2f}x |"
        )
    result: dict[str, object] = {"baseline": args.baseline, "repeats": args.repeats, "rows": rows}
    if args.breakdown:
        phases = _breakdown()
        print("\n| phase of the like-for-like report | time [s] |\n|---|---:|")
        for name, seconds in phases.items():
            print(f"| {name} | {seconds:.2f} |")
        result["breakdown"] = phases
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
