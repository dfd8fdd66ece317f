"""Benchmark: the largest common decay rate of the non-rotating contact modes, run by hand.

``omni_analysis.max_common_decay_rate`` (one compiled cvxpy problem, the rate a DPP
parameter, bisection with certified jumps) against the naive loop that builds and solves a
new cvxpy problem at every bisection step, both with Clarabel to a relative tolerance of 1e-6;
then the growth with the number of modes (4, 5, 6 wheels: 16, 32, 64 modes).

Usage::

    python benchmarks/bench_lmi.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import cvxpy as cp
import numpy as np

import omni_analysis as oa
from omni_analysis.linearization import nonrotating_lti
from omni_analysis.lmi import max_common_decay_rate


def modes_of(n_wheels: int) -> list[np.ndarray]:
    psi = tuple(np.linspace(0.0, 2 * np.pi, n_wheels, endpoint=False) + 2 * np.pi / 3)
    p = oa.RobotParameters.paper(psi=psi) if n_wheels != 3 else oa.RobotParameters.paper()
    return [np.asarray(nonrotating_lti(m, p).A) for m in oa.contact_modes(p)]


def naive(mats: list[np.ndarray], tol: float = 1e-6, margin: float = 1e-7) -> tuple[float, int]:
    """Textbook bisection: a fresh problem (parse, canonicalise, solve) at every step."""
    n = mats[0].shape[0]
    s = max(np.linalg.norm(A, 2) for A in mats)
    scaled = [A / s for A in mats]
    lo, hi = 0.0, min(-np.linalg.eigvals(A).real.max() for A in mats) / s
    solves = 0
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        P = cp.Variable((n, n), symmetric=True)
        t = cp.Variable()
        cons = [P >> np.eye(n), P << t * np.eye(n)]
        cons += [A.T @ P + P @ A + 2 * mid * P << -margin * np.eye(n) for A in scaled]
        prob = cp.Problem(cp.Minimize(t), cons)
        prob.solve(solver=cp.CLARABEL)
        solves += 1
        if prob.status == cp.OPTIMAL:
            lo = mid
        else:
            hi = mid
    return lo * s, solves


def best_of(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=str(Path(__file__).with_name("results") / "lmi.json"))
    args = ap.parse_args()

    mats8 = modes_of(3)
    max_common_decay_rate(mats8)  # warm imports
    t_ours, ours = best_of(lambda: max_common_decay_rate(mats8, tol=1e-6), args.repeats)
    t_naive, (rate_naive, n_naive) = best_of(lambda: naive(mats8), args.repeats)
    rows = [
        {
            "method": "max_common_decay_rate (compiled once, DPP)",
            "modes": 8,
            "time": t_ours,
            "decay_rate": ours.decay_rate,
            "solves": ours.n_solves,
            "verified": ours.verified,
        },
        {
            "method": "naive loop (new problem every step)",
            "modes": 8,
            "time": t_naive,
            "decay_rate": rate_naive,
            "solves": n_naive,
            "verified": False,
        },
    ]
    for n_wheels in (4, 5, 6):
        mats = modes_of(n_wheels)
        t, res = best_of(
            lambda mats=mats: max_common_decay_rate(mats, tol=1e-6), max(1, args.repeats // 2)
        )
        rows.append(
            {
                "method": "max_common_decay_rate (compiled once, DPP)",
                "modes": len(mats),
                "time": t,
                "decay_rate": res.decay_rate,
                "solves": res.n_solves,
                "verified": res.verified,
            }
        )

    print("| method | modes | time [s] | solves | decay rate [1/s] | verified |")
    print("|---|---:|---:|---:|---:|---|")
    for r in rows:
        print(
            f"| {r['method']} | {r['modes']} | {r['time']:.3f} | {r['solves']} | "
            f"{r['decay_rate']:.7g} | {'yes' if r['verified'] else 'not checked'} |"
        )
    print(
        f"\nspeed-up on the 8 modes: {t_naive / t_ours:.1f}x; rates agree to "
        f"{abs(ours.decay_rate - rate_naive) / ours.decay_rate:.1e} relative"
    )
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
