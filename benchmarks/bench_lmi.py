"""Benchmark: the LMI stage, today's paths side by side with the previous ones, run by hand.

1. One solve of the common-Lyapunov LMI of the 8 non-rotating modes: the direct Clarabel
   program (``backend="direct"``) against the compiled cvxpy problem (``backend="cvxpy"``, the
   path before issue 11), same Clarabel underneath.
2. The largest common decay rate of those modes: direct with central feasibility problems
   (certified jumps work) against cvxpy with least-condition-number problems.
3. The report's 5 x 5 envelope map of the rotating linearisations (25 sets of 32 matrices):
   today's ``envelope_map`` (direct, each point warm-started from its neighbour's ``P``)
   against the previous loop (cvxpy bisection from scratch at every point).
4. ``average_dwell_time`` on the non-rotating modes of 3 and 5 wheels (8 and 32 modes):
   the previous implementation (12 rates, cvxpy, pairwise ``P_i <= mu P_j``), run from a
   worktree of the commit before issue 11 when ``--baseline`` is given, against today's
   pairwise search and the box relaxation.

Usage::

    git worktree add /tmp/lmibase c60d2b4   # the commit before issue 11
    python benchmarks/bench_lmi.py --baseline /tmp/lmibase [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from _timing import timed

import omni_analysis as oa
from omni_analysis.certify.linear import envelope_map
from omni_analysis.lmi import max_common_decay_rate
from omni_analysis.lmi.common import _CommonLMI
from omni_analysis.lmi.dwell import average_dwell_time
from omni_analysis.model.linearization import default_envelope, nonrotating_lti

BASELINE_ADT = """
import json, sys, time
import numpy as np
import omni_analysis as oa
from omni_analysis.lmi.dwell import average_dwell_time
from omni_analysis.model.linearization import nonrotating_lti
out = []
for n_wheels in (3, 5):
    psi = tuple(np.linspace(0.0, 2 * np.pi, n_wheels, endpoint=False) + 2 * np.pi / 3)
    p = oa.RobotParameters.paper(psi=psi) if n_wheels != 3 else oa.RobotParameters.paper()
    mats = [np.asarray(nonrotating_lti(m, p).A) for m in oa.contact_modes(p)]
    t0 = time.perf_counter()
    r = average_dwell_time(mats)
    out.append([len(mats), time.perf_counter() - t0, r.bound, r.n_solves, r.verified])
print(json.dumps(out))
"""


def modes_of(n_wheels: int) -> list[np.ndarray]:
    psi = tuple(np.linspace(0.0, 2 * np.pi, n_wheels, endpoint=False) + 2 * np.pi / 3)
    p = oa.RobotParameters.paper(psi=psi) if n_wheels != 3 else oa.RobotParameters.paper()
    return [np.asarray(nonrotating_lti(p, m).A) for m in oa.contact_modes(p)]


def previous_envelope(p: oa.RobotParameters) -> tuple[float, int]:
    """The envelope loop before issue 11: cvxpy bisection from scratch at every point."""
    from omni_analysis.model.linearization import linearize_mode

    v_max, w_max = default_envelope(p, 24.0)
    dirs = np.linspace(0.0, 2.0 * np.pi, 4, endpoint=False)
    modes = oa.contact_modes(p)
    worst, n = np.inf, 0
    for w in np.linspace(0.0, w_max, 5):
        for v in np.linspace(0.0, v_max, 5):
            V0s = [(v * np.cos(d), v * np.sin(d), w) for d in (dirs if v > 0 else dirs[:1])]
            mats = [linearize_mode(p, m, velocity=V0).A for m in modes for V0 in V0s]
            res = max_common_decay_rate(mats, tol=1e-3, backend="cvxpy")
            n += res.n_solves
            worst = min(worst, res.decay_rate)
    return float(worst), n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--baseline", help="worktree of the commit before issue 11")
    ap.add_argument("--json", default=str(Path(__file__).with_name("results") / "lmi.json"))
    args = ap.parse_args()
    rows: list[dict[str, object]] = []

    def row(stage: str, method: str, t: float, **extra: object) -> None:
        rows.append({"stage": stage, "method": method, "time": t, **extra})

    mats8 = modes_of(3)
    for backend in ("direct", "cvxpy"):  # 1. one solve
        lmi = _CommonLMI(mats8, 1e-7, backend)
        lmi.solve(5.0, "CLARABEL")
        best, _, _ = timed(lambda lmi=lmi: [lmi.solve(5.0, "CLARABEL") for _ in range(20)], 3)
        row("one solve, 8 modes", backend, best / 20)
    for backend in ("direct", "cvxpy"):  # 2. decay rate
        best, _, res = timed(
            lambda b=backend: max_common_decay_rate(mats8, tol=1e-6, backend=b), args.repeats
        )
        row(
            "largest common decay rate, 8 modes, tol 1e-6",
            backend,
            best,
            decay_rate=res.decay_rate,
            solves=res.n_solves,
            verified=res.verified,
        )
    p = oa.RobotParameters.paper()
    for _ in range(2):  # 3. envelope map, interleaved
        t_new, _, env = timed(lambda: envelope_map(p), 1)
        t_old, _, (worst, n_old) = timed(lambda: previous_envelope(p), 1)
    row(
        "envelope map 5 x 5 (32 matrices per point)",
        "direct, warm-started",
        t_new,
        decay_rate=env.min_decay_rate,
        solves=env.n_solves,
        verified=env.all_certified,
    )
    row(
        "envelope map 5 x 5 (32 matrices per point)",
        "cvxpy, from scratch",
        t_old,
        decay_rate=worst,
        solves=n_old,
    )
    for n_wheels in (3, 5):  # 4. average dwell time
        mats = modes_of(n_wheels)
        for rel in ("pairwise", "box"):
            t, _, res = timed(lambda m=mats, r=rel: average_dwell_time(m, relaxation=r), 1)
            row(
                f"average dwell time, {len(mats)} modes",
                rel,
                t,
                bound=res.bound,
                solves=res.n_solves,
                verified=res.verified,
            )
    if args.baseline:
        env_vars = {**os.environ, "PYTHONPATH": args.baseline}
        out = subprocess.run(
            [sys.executable, "-c", BASELINE_ADT],
            capture_output=True,
            text=True,
            env=env_vars,
            check=True,
        )
        for modes, t, bound, solves, verified in json.loads(out.stdout):
            row(
                f"average dwell time, {modes} modes",
                "previous (12 rates, cvxpy)",
                t,
                bound=bound,
                solves=solves,
                verified=verified,
            )

    print("| stage | method | time [s] | solves | result |")
    print("|---|---|---:|---:|---:|")
    for r in rows:
        result = r.get("decay_rate", r.get("bound", ""))
        print(
            f"| {r['stage']} | {r['method']} | {r['time']:.4f} | {r.get('solves', '')} | "
            f"{result if result == '' else f'{result:.7g}'} |"
        )
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
