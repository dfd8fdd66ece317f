"""Benchmark: the user's own controllers in the loop of the switched robot, run by hand.

The paper's Case 2 (30 s, starting 5 cm off the reference), the methods for one controller
measured interleaved in one process (``--repeats`` rounds, the median quoted; a single
process, so one core):

- a plain 100 Hz state feedback ``control.nlsys(None, outfcn, dt=0.01)`` (a velocity gain,
  no reference: the cheapest Python controller) and a 100 Hz LQR as such an ``nlsys`` (pose
  and velocity error to the reference in Python, the reference's feedforward sampled with
  it), each in the loop on the compiled core (the plant compiled between the sample
  instants, Python called at the instants), on the interpreted core, and chained by hand
  (``simulate`` once per sample period, 3,000 calls, the held voltage constant in each);
- the same LQR as a ``numba.njit`` ``k(t, x)`` (evaluated continuously), compiled against the
  interpreted core (which calls its Python function);
- a continuous ``control.ss`` controller (filtered velocity feedback), compiled against the
  interpreted core;
- a Monte-Carlo of the 100 Hz Python LQR over ``--draws`` random initial wheel angles on a
  process pool of ``--workers`` (the sweep machinery, ``user_controllers:lqr_factory``), and the
  same with the numba LQR, both timed once (the wall time of the whole sweep).

Each method's final state is compared with the in-loop compiled run's (same controller).

Usage::

    python benchmarks/bench_user_controllers.py [--repeats 5] [--draws 1000]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import user_controllers as uc  # noqa: E402

import omni_analysis as oa  # noqa: E402

T_FINAL = 30.0


def _x0() -> np.ndarray:
    x0 = uc.CASE2.initial_state(np.zeros(3))
    x0[0] += 0.05
    return x0


def chained(x0: np.ndarray, ctrl: Any, names: list[str]) -> np.ndarray:
    """Per sample: the controller's output from the last state, then one period of
    ``simulate`` with it held (the controller reads the states ``names``)."""
    index = [oa.state_names(uc.P.n_wheels).index(n) for n in names]
    x = x0.copy()
    for k in range(round(T_FINAL / uc.DT)):
        tk = k * uc.DT
        held = np.asarray(ctrl.output(tk, np.zeros(0), x[index])).reshape(-1)
        x = oa.simulate(uc.P, held, tk + uc.DT, t0=tk, initial_state=x).states[:, -1]
    return x


def _interleaved(methods: dict[str, Callable[[], Any]], repeats: int) -> dict[str, Any]:
    times: dict[str, list[float]] = {name: [] for name in methods}
    finals: dict[str, np.ndarray] = {}
    for _ in range(repeats):
        for name, fn in methods.items():
            t0 = time.perf_counter()
            out = fn()
            times[name].append(time.perf_counter() - t0)
            finals[name] = out if isinstance(out, np.ndarray) else out.states[:, -1]
    return {n: {"median_s": statistics.median(t), "best_s": min(t)} for n, t in times.items()} | {
        "_finals": finals
    }


def _pair_rows(x0: np.ndarray, repeats: int) -> list[dict[str, Any]]:
    p, ref = uc.P, uc.CASE2
    nl = uc.lqr_nlsys(ref, with_feedforward=True)
    sf = uc.velocity_feedback_nlsys()
    filt = uc.filtered_damping()
    names6 = oa.state_names(p.n_wheels)[:6]
    groups = {
        "100 Hz nlsys state feedback": {
            "compiled core": lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=sf),
            "interpreted core": lambda: oa.simulate(
                p, None, T_FINAL, initial_state=x0, controller=sf, core="python"
            ),
            "chaining simulate per sample": lambda: chained(x0, sf, ["vx", "vy", "omega"]),
        },
        "100 Hz nlsys LQR": {
            "compiled core": lambda: oa.simulate(p, None, T_FINAL, initial_state=x0, controller=nl),
            "interpreted core": lambda: oa.simulate(
                p, None, T_FINAL, initial_state=x0, controller=nl, core="python"
            ),
            "chaining simulate per sample": lambda: chained(x0, nl, names6),
        },
        "numba.njit k(t, x) LQR": {
            "compiled core": lambda: oa.simulate(
                p, ref, T_FINAL, initial_state=x0, controller=uc.lqr_numba
            ),
            "interpreted core": lambda: oa.simulate(
                p, ref, T_FINAL, initial_state=x0, controller=uc.lqr_numba, core="python"
            ),
        },
        "continuous control.ss": {
            "compiled core": lambda: oa.simulate(
                p, ref, T_FINAL, initial_state=x0, controller=filt
            ),
            "interpreted core": lambda: oa.simulate(
                p, ref, T_FINAL, initial_state=x0, controller=filt, core="python"
            ),
        },
    }
    rows = []
    for group, methods in groups.items():
        for fn in methods.values():
            fn()  # compile or load everything once: the timed rounds find warm caches
        got = _interleaved(methods, repeats)
        finals = got.pop("_finals")
        base = got["compiled core"]["median_s"]
        for name, r in got.items():
            diff = float(np.abs(finals[name] - finals["compiled core"]).max())
            rows.append(
                {
                    "controller": group,
                    "method": name,
                    "median_s": r["median_s"],
                    "best_s": r["best_s"],
                    "ratio_to_compiled": r["median_s"] / base,
                    "final_state_difference": diff,
                }
            )
            print(
                f"{group:24s} {name:30s} {r['median_s']:8.3f} s  x{r['median_s'] / base:6.1f}"
                f"  diff {diff:.1e}",
                flush=True,
            )
    return rows


def _monte_carlo(draws: int, workers: int) -> list[dict[str, Any]]:
    import os

    from omni_analysis.sweep import expand_study, run_sweep

    os.environ["PYTHONPATH"] = os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")])
    rows = []
    for label, controller in (
        ("100 Hz nlsys LQR (Python output)", "user_controllers:lqr_factory"),
        ("numba.njit k(t, x) LQR", "user_controllers:numba_factory"),
    ):
        study = {
            "seed": 1,
            "defaults": {"case": 2, "controller": controller, "offset": 0.05},
            "random": {"count": draws},
        }
        tasks = expand_study(study, uc.P)
        run_sweep(tasks[:2], workers=1, progress=False)  # warm this process's caches
        t0 = time.perf_counter()
        df = run_sweep(tasks, workers=workers, progress=False)
        elapsed = time.perf_counter() - t0
        failed = int((df["status"] != "ok").sum())
        rows.append(
            {
                "controller": label,
                "draws": draws,
                "workers": workers,
                "wall_s": elapsed,
                "runs_per_s": draws / elapsed,
                "failed_rows": failed,
                "position_error_max_second_half_median_m": float(
                    df["position_error_max_second_half"].median()
                ),
            }
        )
        print(f"Monte-Carlo {label:36s} {draws} draws {elapsed:7.1f} s, {failed} failed")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--json", default=str(HERE / "results" / "user_controllers.json"), help="result file"
    )
    args = ap.parse_args()
    result = {
        "case": "paper case 2, 30 s, 5 cm initial offset",
        "repeats": args.repeats,
        "in_the_loop": _pair_rows(_x0(), args.repeats),
        "monte_carlo": _monte_carlo(args.draws, args.workers) if args.draws else [],
    }
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
