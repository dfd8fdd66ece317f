"""Markdown tables of the stored benchmark results (``benchmarks/results/*.json``).

The docs' benchmark page prints these; no number on it is typed by hand. Each function reads
one result file written by one ``bench_*.py`` script and returns Markdown: the measured rows
side by side, and the ratios computed from them.

Run ``python benchmarks/tables.py`` to print every table.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omni_analysis.reporting.tables import markdown_table

RESULTS = Path(__file__).resolve().parent / "results"


def _load(name: str) -> Any:
    return json.loads((RESULTS / f"{name}.json").read_text(encoding="utf-8"))


def _s(x: float | None) -> str:
    if x is None:
        return "–"
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def _e(x: float | None) -> str:
    return "–" if x is None else f"{x:.1e}"


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.1f}×"


def _lines(*blocks: list[str] | str) -> str:
    out: list[str] = []
    for b in blocks:
        out += [b] if isinstance(b, str) else b
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def simulation() -> str:
    """The detailed model of Case 2, 30 s: ``simulate`` against python-control."""
    rows = _load("simulation")
    table = markdown_table(
        ["method", "best time [s]", "final-state error", "steps", "events"],
        [
            [
                r["method"],
                _s(r["time"]),
                _e(r["error"]),
                r.get("n_steps", "–"),
                r.get("n_events", "–"),
            ]
            for r in rows
        ],
    )
    ours, theirs = rows[0], rows[2]
    return _lines(
        table,
        f"`simulate` is **{_ratio(theirs['time'], ours['time'])}** faster than "
        f"`control.input_output_response` at `rtol=1e-6`, and its final state is "
        f"{theirs['error'] / ours['error']:.0e} times closer to the converged solution.",
    )


def compiled_core() -> str:
    """The compiled (numba) core against the interpreted one, same events."""
    data = _load("compiled_core")
    table = markdown_table(
        [
            "run (30 s)",
            "interpreted [s]",
            "compiled [s]",
            "ratio",
            "cores differ by",
            "same events",
        ],
        [
            [
                c["case"],
                _s(c["python_s"]),
                _s(c["compiled_s"]),
                _ratio(c["python_s"], c["compiled_s"]),
                _e(c["cores_differ_by"]),
                "yes" if c["same_events"] else "no",
            ]
            for c in data["cores"]
        ],
    )
    first = data["first_call"]
    return _lines(
        table,
        f"The first run on a machine compiles the core in {first['compile_s']:.0f} s; a new "
        f"process loads it from numba's cache in {first['cached_first_call_s']:.1f} s.",
    )


def closed_loop() -> str:
    """Controllers in the loop of Case 2, 30 s."""
    rows = {r["method"]: r for r in _load("closed_loop")}
    table = markdown_table(
        ["method", "time [s]", "differs from the compiled run by"],
        [[m, _s(r["time"]), _e(r["diff"])] for m, r in rows.items()],
    )
    sampled = rows["simulate, 100 Hz controller in the loop"]["time"]
    chained = rows["chaining simulate per sample (3,000 calls)"]["time"]
    cont = rows["simulate, continuous controller in the loop"]["time"]
    pc = rows["python-control interconnect, rtol=1e-6"]["time"]
    casc = rows["simulate, 100 Hz LMI cascade law"]["time"]
    casc_py = rows["simulate, 100 Hz LMI cascade law, interpreted core"]["time"]
    return _lines(
        table,
        f"A 100 Hz loop is {_ratio(chained, sampled)} faster than chaining `simulate` per "
        f"sample; the continuous loop {_ratio(pc, cont)} faster than python-control at "
        f"`rtol=1e-6`; the LMI cascade law {_ratio(casc_py, casc)} faster compiled than "
        "interpreted.",
    )


def breakpoints() -> str:
    """A 10 kHz PWM input with and without ``breakpoints=``."""
    rows = _load("breakpoints")
    table = markdown_table(
        ["method", "time [s]", "steps", "rejected", "error"],
        [[r["method"], _s(r["time"]), r["steps"], r["rejected"], _e(r["error"])] for r in rows],
    )
    return _lines(
        table,
        f"Declaring the jumps is {_ratio(rows[1]['time'], rows[0]['time'])} faster and "
        f"{rows[1]['error'] / rows[0]['error']:.0e} times more accurate.",
    )


def sweep() -> str:
    """A sweep of open-loop runs on each executor."""
    data = _load("sweep")
    table = markdown_table(
        ["executor", "workers", "time [s]", "runs per second", "parallel efficiency"],
        [
            [
                r["executor"],
                r["workers"],
                _s(r["time_s"]),
                f"{r['runs_per_s']:.1f}",
                f"{r['efficiency']:.2f}",
            ]
            for r in data["rows"]
        ],
    )
    same = "the same rows" if data["same_rows"] else "different rows (a defect)"
    return _lines(table, f"{data['count']} tasks; every executor wrote {same}.")


def lmi() -> str:
    """LMI programs handed to Clarabel directly against the same problems in cvxpy."""
    rows = _load("lmi")
    table = markdown_table(
        ["stage", "path", "time [s]", "solves", "result"],
        [
            [
                r["stage"],
                r["method"],
                _s(r["time"]),
                r.get("solves", 1),
                _e(r.get("bound"))
                if "bound" in r
                else (f"{r['decay_rate']:.5f}" if "decay_rate" in r else "–"),
            ]
            for r in rows
        ],
        "llrrr",
    )
    stages: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        stages.setdefault(r["stage"], []).append(r)
    ratios = [
        f"{stage}: {_ratio(max(r['time'] for r in rs), min(r['time'] for r in rs))}"
        for stage, rs in stages.items()
    ]
    return _lines(table, "Slowest over fastest path per stage: " + "; ".join(ratios) + ".")


def report() -> str:
    """``omni-analysis report`` against the commit before the compiled core."""
    data = _load("report")
    rows = data["rows"]
    table = markdown_table(
        ["report", "best [s]", "median [s]", "baseline median / this"],
        [
            [
                name,
                _s(r["best_s"]),
                _s(r["median_s"]),
                _ratio(rows["baseline"]["median_s"], r["median_s"]),
            ]
            for name, r in rows.items()
        ],
    )
    return _lines(
        table,
        f"Medians of {data['repeats']} interleaved runs, one process each; baseline "
        f"{data['baseline']}. *like-for-like* leaves out the sections the baseline did not "
        "have (`--skip certificates,design`); what it keeps does more than the baseline's (the "
        "two animations, the closed loop's three LMI cascade controllers and their bounds).",
    )


def first_contact() -> str:
    """A new process's first ``simulate`` against a baseline commit and numba's floor."""
    data = _load("first_contact")
    rows = data["rows"]
    table = markdown_table(
        ["process", "best [s]", "median [s]"],
        [[name, _s(r["best_s"]), _s(r["median_s"])] for name, r in rows.items()],
    )
    return _lines(
        table,
        f"Medians of {data['repeats']} interleaved new processes, warm caches; baseline "
        f"{data['baseline']}. The first `simulate` is "
        f"{_ratio(rows['baseline']['median_s'], rows['this']['median_s'])} faster than the "
        "baseline's; *numba floor* is what loading any cached numba function costs a new "
        "process here.",
    )


def user_controllers() -> str:
    """The user's controllers in the loop: compiled core, interpreted core, chaining; and a
    Monte-Carlo of the user's LQR over wheel angles."""
    data = _load("user_controllers")
    table = markdown_table(
        ["controller (Case 2, 30 s)", "method", "median [s]", "× compiled", "final-state diff"],
        [
            [
                r["controller"],
                r["method"],
                _s(r["median_s"]),
                f"{r['ratio_to_compiled']:.1f}×",
                _e(r["final_state_difference"]),
            ]
            for r in data["in_the_loop"]
        ],
    )
    blocks: list[list[str] | str] = [
        table,
        f"Medians of {data['repeats']} interleaved rounds in one process; "
        f"{data['case']}. *× compiled* is each method's time over the compiled core's for "
        "the same controller.",
    ]
    if data["monte_carlo"]:
        blocks.append(
            markdown_table(
                ["Monte-Carlo over wheel angles", "draws", "workers", "wall [s]", "runs/s"],
                [
                    [
                        r["controller"],
                        str(r["draws"]),
                        str(r["workers"]),
                        _s(r["wall_s"]),
                        _s(r["runs_per_s"]),
                    ]
                    for r in data["monte_carlo"]
                ],
            )
        )
    return _lines(*blocks)


def report_jobs() -> str:
    """The whole report on one process against several (``--jobs``)."""
    data = _load("report_jobs")
    rows = data["rows"]
    one = rows["--jobs 1"]["median_s"]
    table = markdown_table(
        ["command", "median wall [s]", "best [s]", "median CPU [s]", "speed-up"],
        [
            [
                f"`omni-analysis report {name}`",
                _s(r["median_s"]),
                _s(r["best_s"]),
                _s(r["median_cpu_s"]),
                _ratio(one, r["median_s"]),
            ]
            for name, r in rows.items()
        ],
    )
    same = "byte-identical" if data["identical_files"] else "NOT identical"
    return _lines(
        table,
        f"Medians of {data['repeats']} alternating fresh processes; CPU counts the report's "
        f"process and its workers. The files of the two were {same}.",
    )


def design() -> str:
    """What the design section costs the report, against the report's target."""
    data = _load("design")
    rows = data["rows"]
    whole, rest = rows["report"]["median_s"], rows["report --skip design"]["median_s"]
    table = markdown_table(
        ["command", "median wall [s]", "best [s]", "median CPU [s]"],
        [
            [
                f"`omni-analysis report {name[len('report') :].strip()}`".replace(" `", "`"),
                _s(r["median_s"]),
                _s(r["best_s"]),
                _s(r["median_cpu_s"]),
            ]
            for name, r in rows.items()
        ],
    )
    studies = markdown_table(
        ["study (the report's size)", "wall [s]", "runs"],
        [
            [name, _s(r["wall_s"]), f"{r['runs']:.0f}" if "runs" in r else "–"]
            for name, r in data["studies"].items()
        ],
    )
    verdict = "within" if whole <= data["target_s"] else "OVER"
    return _lines(
        table,
        f"Medians of {data['repeats']} alternating fresh processes, `--jobs {data['jobs']}`. "
        f"The design section costs {whole - rest:.1f} s of the report's {whole:.1f} s: "
        f"{verdict} the report's target of {data['target_s']:.0f} s "
        f"({whole / data['target_s']:.0%} of it).",
        studies,
        f"Each study alone in one process on a local pool of {data['jobs']} workers (the maps "
        "and the Sobol' indices; the wheel-angle study runs serially, one per case in the "
        "report).",
    )


def identification() -> str:
    """Fitting a 20 s log on one core, and the truth recovered."""
    data = _load("identification")
    table = markdown_table(
        ["log", "median CPU [s]", "slowest [s]", "median model runs", "largest error",
         "largest offset error [rad]", "true values inside 95 %"],
        [
            [
                label,
                _s(r["median_cpu_s"]),
                _s(r["max_cpu_s"]),
                f"{r['median_runs']:.0f}",
                f"{100 * r['max_rel_error']:.3g} %",
                _e(r["max_offset_error"]),
                f"{r['inside']} of {r['values']}",
            ]
            for label, r in data["summary"].items()
        ],
    )  # fmt: skip
    return _lines(
        table,
        f"{data['seeds']} logs each ({data['log_s']:g} s, {data['samples']} samples), fitted "
        "from the paper's robot with every fitted field up to 20 % off; one process, one BLAS "
        "thread.",
    )


def animation() -> str:
    """The animation of Case 2: ``oa.animate`` against matplotlib's ``FuncAnimation``."""
    data = _load("animation")
    rows = data["rows"]
    ours = rows[0]
    table = markdown_table(
        ["writer", "median time [s]", "file [MB]", "frames", "time against oa.animate"],
        [
            [
                r["method"],
                _s(r["time"]),
                f"{r['bytes'] / 1e6:.2f}",
                r["frames"],
                _ratio(r["time"], ours["time"]),
            ]
            for r in rows
        ],
    )
    return _lines(
        table,
        f"Case {data['case']}, {data['t_final']:g} s at {data['fps']:g} frames per second, "
        f"{data['width']} px wide, the simulations done before the timing. `oa.animate` writes "
        f"the GIF in {_s(ours['time'])} s and {ours['bytes'] / 1e6:.2f} MB (targets: under "
        "10 s and 3 MB).",
    )


def stepper() -> str:
    """The robot stepped at communication points: ``Stepper`` against chained ``simulate``."""
    data = _load("stepper")
    rows = data["rows"]
    chained = next(r for r in rows if r["method"].startswith("simulate chained"))
    ours = rows[0]
    table = markdown_table(
        ["method", "median time [s]", "steps", "largest state difference", "speed-up"],
        [
            [
                r["method"],
                _s(r["time"]),
                r["steps"],
                _e(r["max_state_difference"]) if r["max_state_difference"] is not None else "–",
                _ratio(chained["time"], r["time"]),
            ]
            for r in rows
        ],
    )
    return _lines(
        table,
        f"Case {data['case']}, {data['t_final']:g} s at {data['dt'] * 1e3:g} ms steps, the "
        f"voltages held over each step. The stepper is "
        f"**{_ratio(chained['time'], ours['time'])}** faster than chaining `simulate` per "
        "step; the state difference is against the one `simulate` run (the FMU's states are "
        "compared in tests/test_fmu.py). "
        + (
            f"`omni-analysis fmu` built the FMU in {_s(data['fmu_build_s'])} s (a fresh "
            "process, imports included)."
            if "fmu_build_s" in data
            else ""
        ),
    )


TABLES: dict[str, Callable[[], str]] = {
    "simulation": simulation,
    "compiled_core": compiled_core,
    "closed_loop": closed_loop,
    "breakpoints": breakpoints,
    "sweep": sweep,
    "lmi": lmi,
    "report": report,
    "first_contact": first_contact,
    "user_controllers": user_controllers,
    "report_jobs": report_jobs,
    "design": design,
    "identification": identification,
    "animation": animation,
    "stepper": stepper,
}

if __name__ == "__main__":
    for name, fn in TABLES.items():
        print(f"## {name}\n\n{fn()}")
