"""Benchmark: a 10 kHz PWM input with and without declared breakpoints, run by hand.

The detailed model driven by a 30 %-duty PWM on three motors for 0.2 s (4,000 edges), on one
core, best of ``--repeats``:

- ``simulate(..., breakpoints=edges)``: the integrator steps onto each edge and restarts with
  the input's right-hand limit;
- ``simulate(...)`` without them: the step-size control has to find each jump by rejecting
  steps (the obvious alternative, and what a user gets who does not declare them).

Accuracy is the max-norm final-state error against ``rtol=1e-12`` with breakpoints.

Usage::

    python benchmarks/bench_breakpoints.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from _timing import timed

import omni_analysis as oa

PWM_HZ = 10e3
T_FINAL = 0.2


def pwm(t):
    t = np.asarray(t, dtype=float)
    on = (t * PWM_HZ - np.floor(t * PWM_HZ)) < 0.3
    v = np.where(on, 12.0, -4.0)
    gains = np.array([1.0, -1.0, 0.5])
    return v * gains[:, None] if t.ndim else v * gains


def edges() -> np.ndarray:
    k = np.arange(round(T_FINAL * PWM_HZ))
    return np.sort(np.concatenate([k / PWM_HZ, (k + 0.3) / PWM_HZ]))


def best_of(fn, repeats):
    best, _, out = timed(fn, repeats)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=str(Path(__file__).with_name("results") / "breakpoints.json"))
    args = ap.parse_args()
    p = oa.RobotParameters.paper()
    bp = edges()
    ref = oa.simulate(
        p, pwm, T_FINAL, breakpoints=bp, tolerances=oa.Tolerances(rtol=1e-12, atol=1e-14)
    )
    rows = []
    for label, kwargs in (("with breakpoints=", {"breakpoints": bp}), ("without", {})):
        t, res = best_of(lambda kwargs=kwargs: oa.simulate(p, pwm, T_FINAL, **kwargs), args.repeats)
        rows.append(
            {
                "method": f"simulate, 10 kHz PWM, {label}",
                "time": t,
                "steps": res.stats["n_steps"],
                "rejected": res.stats["n_rejected"],
                "events": len(res.events),
                "error": float(np.abs(res.states[:, -1] - ref.states[:, -1]).max()),
            }
        )
    print("| method | time [s] | steps | rejected | events | final-state error |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['method']} | {r['time']:.3f} | {r['steps']} | {r['rejected']} | "
            f"{r['events']} | {r['error']:.1e} |"
        )
    print(f"\nbreakpoints= is {rows[1]['time'] / rows[0]['time']:.1f}x faster")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
