"""Benchmark: what the design section costs the report, against the report's one-minute target.

Each run is a fresh process (``python -m omni_analysis report --quiet --jobs N`` into an
empty folder; imports, the compiled core and the figures count): the whole report, and the
report with ``--skip design``, alternating ``--repeats`` times after one warm-up each. The
design section's cost is the difference of the medians. Beside them, in this process, the
design section's three studies alone on a local pool of ``--jobs`` workers (the report's
sizes): the three maps of the design, the Sobol' indices, one wheel-angle study.

Usage::

    python benchmarks/bench_design.py [--repeats 2] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "design.json"
#: the report's time target [s] (the whole report, default size, every core)
TARGET_S = 60.0


def _run(out: Path, jobs: int, extra: list[str]) -> tuple[float, float]:
    """One report in a fresh process; return (wall, CPU of it and its workers) [s]."""
    cmd = [sys.executable, "-m", "omni_analysis", "report", "--out", str(out), "--quiet"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([*cmd, "--jobs", str(jobs), *extra], cwd=ROOT, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _studies(jobs: int) -> dict[str, dict[str, float]]:
    """The design section's studies alone, at the report's sizes, on ``jobs`` workers."""
    from omni_analysis import RobotParameters
    from omni_analysis.reporting.analyses import DESIGN_SIZES
    from omni_analysis.studies import paper_design_maps, sensitivity_study, wheel_angle_study

    robot, size = RobotParameters.paper(), DESIGN_SIZES["report"]
    wheel_angle_study(robot, 1, draws=2)  # the compiled core loaded before the clock starts
    pieces = {
        "maps": lambda: paper_design_maps(robot, size.map_size, draws=size.map_draws, workers=jobs),
        "sobol": lambda: sensitivity_study(
            robot, base_samples=size.sobol_samples, max_samples=size.sobol_max, workers=jobs
        ),
        "wheel angles, one case": lambda: wheel_angle_study(robot, 1, draws=size.wheel_angle_draws),
    }
    out = {}
    for name, piece in pieces.items():
        t0 = time.perf_counter()
        result = piece()
        out[name] = {"wall_s": time.perf_counter() - t0}
        if name == "maps":
            out[name]["runs"] = float(sum(m.errors.size for m in result))
        if name == "sobol":
            out[name]["runs"] = float(result.runs)
            out[name]["base_samples"] = float(result.base_samples)
        print(f"{name:24s} {out[name]['wall_s']:7.2f} s", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", default=str(RESULTS))
    args = ap.parse_args()
    sides = {"report": [], "report --skip design": ["--skip", "design"]}
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in sides}
    with tempfile.TemporaryDirectory() as tmp:
        for extra in sides.values():  # warm-up: caches, bytecode, fonts
            _run(Path(tmp) / f"warm-{len(extra)}", args.jobs, extra)
        for k in range(args.repeats):
            for name, extra in sides.items():
                times[name].append(_run(Path(tmp) / f"{len(extra)}-{k}", args.jobs, extra))
                print(f"{name:22s} {times[name][-1][0]:7.2f} s wall", flush=True)
    rows = {
        name: {
            "median_s": statistics.median(w for w, _ in t),
            "best_s": min(w for w, _ in t),
            "median_cpu_s": statistics.median(c for _, c in t),
        }
        for name, t in times.items()
    }
    result = {
        "repeats": args.repeats,
        "jobs": args.jobs,
        "target_s": TARGET_S,
        "rows": rows,
        "studies": _studies(args.jobs),
    }
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    whole, rest = rows["report"]["median_s"], rows["report --skip design"]["median_s"]
    print(f"design section {whole - rest:.1f} s of {whole:.1f} s (target {TARGET_S:g} s)")


if __name__ == "__main__":
    main()
