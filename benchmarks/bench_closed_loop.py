"""Benchmark: a 100 Hz controller in the loop of the switched robot, run by hand.

The paper's Case 2 (30 s) with the switching-aware computed-torque controller, on one core:

- ``simulate(..., controller=<discrete controller, dt = 0.01>)``: one event-located run, the
  sample instants as time events, in the compiled core (the default) and in the interpreted
  one (``core="python"``);
- chaining ``simulate`` per sample (3,000 calls, the output held in each): the obvious way
  without controller support — it must give the same answer (to 1e-9);
- python-control: ``interconnect`` of ``switched_system`` with the *continuous* controller and
  ``input_output_response`` (python-control cannot mix a discrete controller with a
  continuous plant), at its default tolerance and at ``rtol=1e-6``, against the continuous
  ``simulate`` run; each in a subprocess with a time cap.

Usage::

    python benchmarks/bench_closed_loop.py [--repeats 3] [--cap 600]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from _timing import timed

import omni_analysis as oa
from omni_analysis.control.synthesis import synthesize_velocity_feedback
from omni_analysis.control.tracking import cascade_tracking, computed_torque

T_FINAL = 30.0
DT = 0.01


def _problem():
    p = oa.RobotParameters.paper()
    ref = oa.paper_case(2)
    return p, ref, ref.initial_state(np.zeros(3))


def chained(p, ref, x0):
    """Per sample: measure, compute the held output, simulate one period from the last state."""
    ctrl = computed_torque(p, ref, model="switching", dt=DT)
    x = x0.copy()
    radii = oa.contact_radius(p, x[6:])  # the plant's contact radii (L* while sliding)
    n = round(T_FINAL / DT)
    for k in range(n):
        tk = k * DT
        held = np.asarray(ctrl.output(tk, np.zeros(0), np.concatenate([x[:6], radii])))
        seg = oa.simulate(p, held.reshape(-1), tk + DT, t0=tk, initial_state=x)
        x, radii = seg.states[:, -1], seg.contact_radius[:, -1]
    return x


def worker_ioresp(rtol: str) -> None:
    import control

    p, ref, x0 = _problem()
    plant = oa.switched_system(p)
    ctrl = computed_torque(p, ref, model="switching")
    closed = control.interconnect([plant, ctrl], inputs=[], outputs=plant.output_labels)
    T = np.linspace(0.0, T_FINAL, 3001)
    kwargs = {} if rtol == "default" else {"solve_ivp_kwargs": {"rtol": float(rtol)}}
    t0 = __import__("time").perf_counter()
    resp = control.input_output_response(closed, T, 0, x0, **kwargs)
    elapsed = __import__("time").perf_counter() - t0
    print(json.dumps({"time": elapsed, "final": resp.states[:, -1].tolist()}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cap", type=float, default=600.0, help="seconds per python-control run")
    ap.add_argument("--json", default=str(Path(__file__).with_name("results") / "closed_loop.json"))
    args = ap.parse_args()
    p, ref, x0 = _problem()
    sampled = computed_torque(p, ref, model="switching", dt=DT)
    t_sim, _, res = timed(
        lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=sampled), args.repeats
    )
    t_sim_py, _, res_py = timed(
        lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=sampled, core="python"),
        1,
    )
    t_chain, _, x_chain = timed(lambda: chained(p, ref, x0), 1)
    continuous = computed_torque(p, ref, model="switching")
    t_cont, _, res_c = timed(
        lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=continuous),
        args.repeats,
    )
    t_cont_py, _, res_c_py = timed(
        lambda: oa.simulate(
            p, None, T_FINAL, initial_state=x0, controller=continuous, core="python"
        ),
        1,
    )
    # the LMI cascade law (issue 11), sampled, in both cores
    gain = synthesize_velocity_feedback(p).K
    cascade = cascade_tracking(p, ref, gain, model="switching", dt=DT)
    t_cas, _, res_cas = timed(
        lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=cascade),
        args.repeats,
    )
    t_cas_py, _, res_cas_py = timed(
        lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=cascade, core="python"),
        1,
    )
    rows = [
        dict(method="simulate, 100 Hz controller in the loop", time=t_sim, diff=0.0),
        dict(
            method="simulate, 100 Hz controller, interpreted core",
            time=t_sim_py,
            diff=float(np.abs(res_py.states[:, -1] - res.states[:, -1]).max()),
        ),
        dict(
            method="chaining simulate per sample (3,000 calls)",
            time=t_chain,
            diff=float(np.abs(x_chain - res.states[:, -1]).max()),
        ),
        dict(method="simulate, continuous controller in the loop", time=t_cont, diff=0.0),
        dict(
            method="simulate, continuous controller, interpreted core",
            time=t_cont_py,
            diff=float(np.abs(res_c_py.states[:, -1] - res_c.states[:, -1]).max()),
        ),
    ]
    cascade_rows = [
        dict(method="simulate, 100 Hz LMI cascade law", time=t_cas, diff=0.0),
        dict(
            method="simulate, 100 Hz LMI cascade law, interpreted core",
            time=t_cas_py,
            diff=float(np.abs(res_cas_py.states[:, -1] - res_cas.states[:, -1]).max()),
        ),
    ]
    for rtol in ("default", "1e-6"):
        cmd = [sys.executable, __file__, "--worker", rtol]
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=args.cap, check=True)
            data = json.loads(out.stdout.strip().splitlines()[-1])
            diff = float(np.abs(np.array(data["final"]) - res_c.states[:, -1]).max())
            rows.append(
                dict(
                    method=f"python-control interconnect, rtol={rtol}", time=data["time"], diff=diff
                )
            )
        except subprocess.TimeoutExpired:
            rows.append(
                dict(method=f"python-control interconnect, rtol={rtol}", time=None, diff=None)
            )
    rows += cascade_rows
    print(
        "| method (Case 2, 30 s, switching-aware controller) | time [s] | final-state difference |"
    )
    print("|---|---:|---:|")
    for r in rows:
        t = f"{r['time']:.3f}" if r["time"] is not None else f"> {args.cap:g}"
        d = f"{r['diff']:.1e}" if r["diff"] is not None else "–"
        print(f"| {r['method']} | {t} | {d} |")
    print(f"\nsimulate vs chaining: {t_chain / t_sim:.1f}x")
    print(f"compiled vs interpreted: {t_sim_py / t_sim:.1f}x (100 Hz), {t_cont_py / t_cont:.1f}x")
    print(f"LMI cascade, compiled vs interpreted: {t_cas_py / t_cas:.1f}x")
    for r in rows[5:-2]:
        if r["time"] is not None:
            print(f"continuous simulate vs {r['method']}: {r['time'] / t_cont:.1f}x")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--worker":
        worker_ioresp(sys.argv[2])
    else:
        main()
