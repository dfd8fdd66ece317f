"""Benchmark: the paper's 30 s Case 1 with the detailed switched model, run by hand.

Compares, in one run on one core:

- ``omni_analysis.simulate`` (event-accurate, default tolerances), input = the average model's
  inverse dynamics as a callable;
- ``control.input_output_response`` on ``switched_system`` (the obvious alternative), at
  ``rtol=1e-6`` and tighter, with the input sampled on a 10 ms grid (python-control takes
  arrays and holds them linearly in between);
- ``simulate`` on that same sampled-input problem, for an apples-to-apples comparison.

Accuracy is the max-norm error of the final state against a tightly converged
(``rtol=1e-13``) event-accurate solution of the same problem. Each python-control run goes in
a subprocess with a time cap, so a run that grinds is reported as such.

Usage::

    python benchmarks/bench_simulation.py [--repeats 7] [--cap 600] [--rtols 1e-6 1e-8]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _timing import timed

import omni_analysis as oa

T_FINAL = 30.0
GRID = np.linspace(0.0, T_FINAL, 3001)


def _problem():
    p = oa.RobotParameters.paper()
    ref = oa.paper_case(1)
    u = oa.inverse_dynamics_input(p, ref)
    return p, ref, u, ref.initial_state((0.0, 0.0, 0.0))


def _timed(fn, repeats):
    return timed(fn, repeats)


def worker_ioresp(rtol: float) -> None:
    import control

    p, _, u, x0 = _problem()
    sys_ = oa.switched_system(p)
    U = u(GRID)
    t0 = time.perf_counter()
    resp = control.input_output_response(
        sys_, GRID, U, x0, solve_ivp_kwargs=dict(rtol=rtol, atol=rtol * 1e-2)
    )
    elapsed = time.perf_counter() - t0
    print(json.dumps({"time": elapsed, "final": resp.states[:, -1].tolist()}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--cap", type=float, default=600.0, help="seconds per python-control run")
    ap.add_argument("--rtols", type=float, nargs="+", default=[1e-6, 1e-8])
    ap.add_argument("--json", default=str(Path(__file__).with_name("results") / "simulation.json"))
    ap.add_argument("--worker-ioresp", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker_ioresp is not None:
        worker_ioresp(args.worker_ioresp)
        return

    p, _ref, u, x0 = _problem()
    oa.simulate(p, u, 1.0)  # warm caches and imports
    rows = []

    # 1. omni_analysis.simulate with the callable input
    best, med, res = _timed(lambda: oa.simulate(p, u, T_FINAL), args.repeats)
    tight = oa.simulate(p, u, T_FINAL, tolerances=oa.Tolerances(rtol=1e-13, atol=1e-15))
    err = float(np.abs(res.states[:, -1] - tight.states[:, -1]).max())
    ev_err = float(
        np.abs(
            np.array([e.time for e in res.events]) - np.array([e.time for e in tight.events])
        ).max()
    )
    rows.append(
        dict(
            method="simulate, callable input (default rtol=1e-9)",
            time=best,
            median=med,
            error=err,
            event_time_error=ev_err,
            **res.stats,
        )
    )

    # 2. the sampled-input problem python-control solves, and its exact solution
    U = u(GRID)
    exact = oa.simulate(
        p,
        U,
        T_FINAL,
        timepts=GRID,
        initial_state=x0,
        tolerances=oa.Tolerances(rtol=1e-13, atol=1e-15),
    )
    # A chattering integrator tends to the Filippov continuation on sliding surfaces, not to
    # the equivalent-radius one (docs/model.md §6): measure against both.
    filippov = oa.simulate(
        p,
        U,
        T_FINAL,
        timepts=GRID,
        initial_state=x0,
        sliding="filippov",
        tolerances=oa.Tolerances(rtol=1e-13, atol=1e-15),
    )
    best_s, med_s, res_s = _timed(
        lambda: oa.simulate(p, U, T_FINAL, timepts=GRID, initial_state=x0), args.repeats
    )
    err_s = float(np.abs(res_s.states[:, -1] - exact.states[:, -1]).max())
    rows.append(
        dict(
            method="simulate, sampled input on the 10 ms grid",
            time=best_s,
            median=med_s,
            error=err_s,
            **res_s.stats,
        )
    )

    for rtol in args.rtols:
        cmd = [sys.executable, __file__, "--worker-ioresp", repr(rtol)]
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.cap, check=True)
            data = json.loads(out.stdout.strip().splitlines()[-1])
            e = float(np.abs(np.array(data["final"]) - exact.states[:, -1]).max())
            e_fil = float(np.abs(np.array(data["final"]) - filippov.states[:, -1]).max())
            rows.append(
                dict(
                    method=f"control.input_output_response, rtol={rtol:g}",
                    time=data["time"],
                    error=e,
                    error_vs_filippov=e_fil,
                )
            )
        except subprocess.TimeoutExpired:
            rows.append(
                dict(
                    method=f"control.input_output_response, rtol={rtol:g}",
                    time=None,
                    error=None,
                    note=f"did not finish in {args.cap:g} s",
                )
            )

    fast, same = rows[0], rows[1]
    print(
        f"\nCase 1, {T_FINAL:g} s, detailed switched model "
        f"({res.stats['n_events']} events, {len(res.sliding)} sliding episodes)\n"
    )
    print(
        "| method | time [s] | final-state error | time / simulate (callable) "
        "| time / simulate (sampled) |"
    )
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        t = "–" if r["time"] is None else f"{r['time']:.3f}"
        e = r.get("note", "–") if r["error"] is None else f"{r['error']:.1e}"
        r1 = "–" if r["time"] is None else f"{r['time'] / fast['time']:.1f}"
        r2 = "–" if r["time"] is None else f"{r['time'] / same['time']:.1f}"
        print(f"| {r['method']} | {t} | {e} | {r1} | {r2} |")
    for r in rows:
        if "error_vs_filippov" in r:
            print(
                f"{r['method']}: error against the Filippov continuation "
                f"{r['error_vs_filippov']:.1e}"
            )
    gap = float(np.abs(exact.states[:, -1] - filippov.states[:, -1]).max())
    print(f"equivalent-radius vs Filippov continuation, final state: {gap:.1e}")
    print(
        f"\nsimulate event-time error vs rtol=1e-13: {ev_err:.1e} s; "
        f"median times {med:.3f} s and {med_s:.3f} s"
    )
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
