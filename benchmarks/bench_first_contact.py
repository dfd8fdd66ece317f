"""Benchmark: a new process's first ``simulate`` (warm cache), today against a baseline commit.

Three commands, each a new Python process, interleaved ``--repeats`` times (medians quoted):

- ``this``: ``import omni_analysis; simulate(paper, paper_case(2), 30.0)`` from this tree;
- ``baseline``: the same from a worktree of the baseline commit (default f350642, before the
  open-loop path stopped importing python-control and ``scipy.integrate``);
- ``numba floor``: importing numba and calling one trivial cached ``njit`` function — what any
  program that loads numba-compiled code pays in a new process, whatever it computes.

Each side runs once first, untimed, so that its compiled core is cached. The baseline worktree is
made (and removed) with ``git worktree`` unless ``--baseline-dir`` points to one.

Usage::

    taskset -c 1 python benchmarks/bench_first_contact.py [--baseline f350642] [--repeats 7]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RUN = "import omni_analysis as oa; oa.simulate(oa.RobotParameters.paper(), oa.paper_case(2), 30.0)"
FLOOR = "import numba, numpy as np, _floor; _floor.f(np.ones(3))"
FLOOR_MODULE = "import numba\n\n\n@numba.njit(cache=True)\ndef f(x):\n    return x.sum()\n"


def _wall(code: str, path: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", code], check=True, cwd=path, env={"PYTHONPATH": str(path)}
    )
    return time.perf_counter() - t0


def _measure(baseline: Path, floor: Path, repeats: int) -> dict[str, dict[str, float]]:
    sides = {"this": (RUN, ROOT), "baseline": (RUN, baseline), "numba floor": (FLOOR, floor)}
    for code, path in sides.values():
        _wall(code, path)  # compile (or load) once: the timed runs find a warm cache
    times: dict[str, list[float]] = {name: [] for name in sides}
    for _ in range(repeats):
        for name, (code, path) in sides.items():
            times[name].append(_wall(code, path))
    return {n: {"best_s": min(t), "median_s": statistics.median(t)} for n, t in times.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default="f350642", help="commit to compare with")
    ap.add_argument("--baseline-dir", type=Path, default=None, help="an existing worktree")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument(
        "--json", default=str(Path(__file__).with_name("results") / "first_contact.json")
    )
    args = ap.parse_args()
    made = None
    if args.baseline_dir is None:
        made = Path(tempfile.mkdtemp(prefix="omni-first-contact-"))
        subprocess.run(
            ["git", "worktree", "add", "--detach", str(made), args.baseline], cwd=ROOT, check=True
        )
    try:
        with tempfile.TemporaryDirectory() as floor:
            (Path(floor) / "_floor.py").write_text(FLOOR_MODULE)
            rows = _measure(args.baseline_dir or made, Path(floor), args.repeats)
    finally:
        if made is not None:
            subprocess.run(["git", "worktree", "remove", "--force", str(made)], cwd=ROOT)
    for name, r in rows.items():
        print(f"{name:12s} best {r['best_s']:.3f} s  median {r['median_s']:.3f} s")
    result = {"baseline": args.baseline, "repeats": args.repeats, "rows": rows}
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
