"""Benchmark: the largest common decay rate of the non-rotating contact modes, run by hand.

``omni_analysis.max_common_decay_rate`` (one compiled cvxpy problem whose matrices and rate
are DPP parameters, bisection with certified jumps) against the naive loop that builds and
solves a new cvxpy problem at every bisection step, both with Clarabel to a relative
tolerance of 1e-6. The compiled problem is shared by every call with the same size and number
of matrices, so the first call ("cold", compiling) and later ones ("warm") are timed apart.
Then the growth with the number of modes (4, 5, 6 wheels: 16, 32, 64 modes, cold), and the
5 x 5 envelope map of the rotating linearisations (25 sets of 32 matrices, one compilation).

Usage::

    python benchmarks/bench_lmi.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cvxpy as cp
import numpy as np
from _timing import timed

import omni_analysis as oa
from omni_analysis.linearization import nonrotating_lti
from omni_analysis.lmi import max_common_decay_rate
from omni_analysis.lmi.common import _compiled
from omni_analysis.stability import envelope_map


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
    best, _, out = timed(fn, repeats)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=str(Path(__file__).with_name("results") / "lmi.json"))
    args = ap.parse_args()

    mats8 = modes_of(3)
    max_common_decay_rate(mats8)  # warm imports

    def cold(mats):
        _compiled.cache_clear()
        return max_common_decay_rate(mats, tol=1e-6)

    t_cold, ours = best_of(lambda: cold(mats8), args.repeats)
    t_ours, ours = best_of(lambda: max_common_decay_rate(mats8, tol=1e-6), args.repeats)
    t_naive, (rate_naive, n_naive) = best_of(lambda: naive(mats8), args.repeats)

    def row(method, modes, t, rate, solves, verified):
        return dict(
            method=method, modes=modes, time=t, decay_rate=rate, solves=solves, verified=verified
        )

    rows = [
        row(
            "max_common_decay_rate, cold (compiles)",
            8,
            t_cold,
            ours.decay_rate,
            ours.n_solves,
            ours.verified,
        ),
        row(
            "max_common_decay_rate, warm (compiled problem reused)",
            8,
            t_ours,
            ours.decay_rate,
            ours.n_solves,
            ours.verified,
        ),
        row("naive loop (new problem every step)", 8, t_naive, rate_naive, n_naive, False),
    ]
    for n_wheels in (4, 5, 6):
        mats = modes_of(n_wheels)
        t, res = best_of(lambda mats=mats: cold(mats), max(1, args.repeats // 2))
        rows.append(
            row(
                "max_common_decay_rate, cold (compiles)",
                len(mats),
                t,
                res.decay_rate,
                res.n_solves,
                res.verified,
            )
        )
    p = oa.RobotParameters.paper()
    _compiled.cache_clear()
    t_env, env = best_of(lambda: envelope_map(p), 1)
    rows.append(
        row(
            "envelope_map 5 x 5 (25 points x 32 matrices, first call)",
            32,
            t_env,
            env.min_decay_rate,
            env.n_solves,
            env.all_certified,
        )
    )

    print("| method | modes | time [s] | solves | decay rate [1/s] | verified |")
    print("|---|---:|---:|---:|---:|---|")
    for r in rows:
        print(
            f"| {r['method']} | {r['modes']} | {r['time']:.3f} | {r['solves']} | "
            f"{r['decay_rate']:.7g} | {'yes' if r['verified'] else 'not checked'} |"
        )
    print(
        f"\nspeed-up on the 8 modes: {t_naive / t_ours:.1f}x warm, {t_naive / t_cold:.1f}x cold; "
        "rates agree to "
        f"{abs(ours.decay_rate - rate_naive) / ours.decay_rate:.1e} relative"
    )
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
