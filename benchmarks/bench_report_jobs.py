"""Benchmark: the whole ``omni-analysis report`` on one process against ``--jobs`` processes.

Each run is a fresh process (``python -m omni_analysis report --quiet --jobs N`` into an
empty folder), so imports, loading the compiled core and drawing the figures all count. The
two commands alternate ``--repeats`` times after one warm-up each; the medians of the wall
time and of the CPU time (the report's process and its workers) are stored, and the files of
the last two runs are compared byte for byte (the manifest aside).

Usage::

    python benchmarks/bench_report_jobs.py [--repeats 3] [--jobs 2]
"""

from __future__ import annotations

import argparse
import filecmp
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "report_jobs.json"


def _run(out: Path, jobs: int) -> tuple[float, float]:
    """One report in a fresh process; return (wall, CPU of it and its workers) [s]."""
    cmd = [sys.executable, "-m", "omni_analysis", "report", "--out", str(out), "--quiet"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([*cmd, "--jobs", str(jobs)], cwd=ROOT, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _same_files(a: Path, b: Path) -> bool:
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    if files != sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file()):
        return False
    return all(
        filecmp.cmp(a / f, b / f, shallow=False)
        for f in files
        if f.name != ".omni-analysis-manifest.json"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", default=str(RESULTS))
    args = ap.parse_args()
    sides = {"--jobs 1": 1, f"--jobs {args.jobs}": args.jobs}
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in sides}
    with tempfile.TemporaryDirectory() as tmp:
        for jobs in sides.values():  # warm-up: caches, bytecode, fonts
            _run(Path(tmp) / f"warm{jobs}", jobs)
        for k in range(args.repeats):
            for name, jobs in sides.items():
                times[name].append(_run(Path(tmp) / f"{jobs}-{k}", jobs))
                print(f"{name:10s} {times[name][-1][0]:7.2f} s wall", flush=True)
        last = args.repeats - 1
        identical = _same_files(Path(tmp) / f"1-{last}", Path(tmp) / f"{args.jobs}-{last}")
    rows = {
        name: {
            "jobs": sides[name],
            "median_s": statistics.median(w for w, _ in t),
            "best_s": min(w for w, _ in t),
            "median_cpu_s": statistics.median(c for _, c in t),
        }
        for name, t in times.items()
    }
    result = {"repeats": args.repeats, "identical_files": identical, "rows": rows}
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    one, many = rows["--jobs 1"]["median_s"], rows[f"--jobs {args.jobs}"]["median_s"]
    print(f"speed-up {one / many:.2f}x, identical files: {identical}; wrote {args.json}")


if __name__ == "__main__":
    main()
