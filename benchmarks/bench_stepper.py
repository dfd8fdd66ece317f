"""Benchmark: the robot stepped at 10 ms communication steps, four ways, side by side.

Case 1's inverse-dynamics voltages sampled every 10 ms and held over each step, 30 s:
``oa.Stepper.advance`` per step (the compiled loop paused at each communication point);
``simulate`` chained per step (``t0=t_k``, the last state as the next initial state: what a
master had to do before the stepper); and one ``simulate`` of the whole run with
``held_input`` (the reference: the stepper's states equal its states at every communication
point, the largest difference is stored); and FMPy's ``simulate_fmu`` running the FMU that
``omni-analysis fmu`` builds (timed too, in a fresh process), with the voltages as its input
table, each repeat in a fresh process (one pythonfmu FMU per Python process) that loads the
core before the timed call. Each is timed ``--repeats`` times, alternating (median); the
first compiled run is done before the timing.

Usage::

    python benchmarks/bench_stepper.py [--repeats 3]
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import omni_analysis as oa  # noqa: E402
from omni_analysis.simulation.results import sample  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "stepper.json"

FMPY_RUN = """
import sys, time
import numpy as np, fmpy
import omni_analysis as oa
p, ref = oa.RobotParameters.paper(), oa.paper_case(1)
oa.Stepper(p).advance(0.01, [0.0, 0.0, 0.0])  # the core loaded, as by the other sides
dt, t_final = float(sys.argv[2]), 30.0
times = np.round(np.arange(0.0, t_final + dt / 2, dt), 12)
u = oa.inverse_dynamics_input(p, ref)
volts = np.array([u(t) for t in times]).T
dtype = [("time", float)] + [(f"u{i}", float) for i in (1, 2, 3)]
table = np.array(list(zip(times, *volts)), dtype=dtype)
x0 = ref.initial_state((0.0, 0.0, 0.0))
names = ["x", "y", "theta", "vx", "vy", "omega", "phi1", "phi2", "phi3"]
start = {f"{s}_0": float(v) for s, v in zip(names, x0)}
t0 = time.perf_counter()
out = fmpy.simulate_fmu(sys.argv[1], start_values=start, stop_time=t_final, step_size=dt,
                        output_interval=dt, input=table, output=names)
print("SECONDS", time.perf_counter() - t0, flush=True)
import os; os._exit(0)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--json", default=str(RESULTS))
    args = ap.parse_args()
    p, ref = oa.RobotParameters.paper(), oa.paper_case(1)
    t_final, dt = 30.0, args.dt
    times = np.round(np.arange(0.0, t_final + dt / 2, dt), 12)
    u = oa.inverse_dynamics_input(p, ref)
    volts = np.array([u(t) for t in times[:-1]]).T
    x0 = ref.initial_state((0.0, 0.0, 0.0))

    def stepper() -> np.ndarray:
        robot = oa.Stepper(p, initial_state=x0)
        return np.array(
            [robot.advance(times[k + 1], volts[:, k]).state for k in range(len(times) - 1)]
        ).T

    def chained() -> np.ndarray:
        x, out = x0, []
        for k in range(len(times) - 1):
            x = oa.simulate(p, volts[:, k], times[k + 1], t0=times[k], initial_state=x).states[
                :, -1
            ]
            out.append(x)
        return np.array(out).T

    def whole() -> np.ndarray:
        res = oa.simulate(
            p, oa.held_input(times[:-1], volts), t_final, initial_state=x0, timepts=times
        )
        return sample(res, times[1:])

    sides = {
        "oa.Stepper.advance per step": stepper,
        "simulate chained per step": chained,
        "one simulate with held_input (reference)": whole,
    }
    for fn in sides.values():
        fn()  # compiled, warm
    spent: dict[str, list[float]] = {name: [] for name in sides}
    states: dict[str, np.ndarray] = {}
    for _ in range(args.repeats):
        for name, fn in sides.items():
            t0 = time.perf_counter()
            states[name] = fn()
            spent[name].append(time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as tmp:
        fmu = Path(tmp) / "robot.fmu"
        t0 = time.perf_counter()  # the command in a fresh process, imports included
        subprocess.run(
            [sys.executable, "-m", "omni_analysis", "fmu", "--out", str(fmu), "-q"],
            check=True,
            timeout=600,
        )
        build = time.perf_counter() - t0
        fmpy_times = []
        for _ in range(args.repeats):
            done = subprocess.run(
                [sys.executable, "-c", FMPY_RUN, str(fmu), str(dt)],
                capture_output=True, text=True, timeout=600, check=True,
            )  # fmt: skip
            fmpy_times.append(float(done.stdout.split("SECONDS")[1]))
    reference = states["one simulate with held_input (reference)"]
    rows = [
        {
            "method": name,
            "time": statistics.median(spent[name]),
            "steps": len(times) - 1,
            "max_state_difference": float(np.abs(states[name] - reference).max()),
        }
        for name in sides
    ]
    rows.append(
        {
            "method": "FMPy simulate_fmu of the FMU",
            "time": statistics.median(fmpy_times),
            "steps": len(times) - 1,
            "max_state_difference": None,  # tests/test_fmu.py compares the FMU's states
        }
    )
    data = {
        "case": 1,
        "t_final": t_final,
        "dt": dt,
        "repeats": args.repeats,
        "fmu_build_s": build,
        "rows": rows,
    }
    Path(args.json).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    for r in rows:
        print(f"{r['method']:44s} {r['time']:7.3f} s  max |dx| {r['max_state_difference']}")
    print(f"FMU built in {build:.2f} s")


if __name__ == "__main__":
    main()
