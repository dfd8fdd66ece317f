"""Benchmark: the animation of Case 2 (30 s at 10 frames per second, 360 px wide).

Side by side in one run: ``oa.animate`` to a GIF (the still picture drawn once by matplotlib,
the moving parts by Pillow on one palette, unchanged pixels transparent) and to an MP4 (ffmpeg,
when there is one), against the way a matplotlib user would write it — ``FuncAnimation`` with
``PillowWriter``, redrawing the figure for every frame — on the same scene (body, wheels
coloured by their radius, trail, ghost). Each is timed ``--repeats`` times (median); the file
sizes are stored too. The 30 s simulations are run once, before the timing.

Usage::

    python benchmarks/bench_animation.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import omni_analysis as oa  # noqa: E402
from omni_analysis.plotting import animation  # noqa: E402
from omni_analysis.plotting._style import RADIUS_COLORS  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "animation.json"


def matplotlib_gif(res, avg, ref, path: Path, fps: float = 10.0, width: int = 360) -> None:
    """The same scene with ``FuncAnimation`` and ``PillowWriter`` (a full redraw per frame)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    times = np.arange(int(res.t_final * fps) + 1) / fps
    renderer = animation.FrameRenderer(res, times, width, ref, avg)  # the same states
    fig = Figure(figsize=(width / 100, 1.3 * width / 100), dpi=100)
    ax = fig.add_axes((0.17, 0.41, 0.78, 0.5))
    pose = ref.pose(np.linspace(0, res.t_final, 721))
    ax.plot(pose[0], pose[1], color="0.6", ls=":")
    ax.set_xlim(-1.6, 1.6)
    ax.set_ylim(-1.6, 1.6)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    (trail,) = ax.plot([], [], color="#0072B2")
    (ghost_trail,) = ax.plot([], [], color="#E69F00")
    body = ax.add_patch(Circle((0, 0), renderer.body_radius, fill=False))
    ghost = ax.add_patch(Circle((0, 0), renderer.body_radius, fill=False, ec="#E69F00"))
    wheels = ax.scatter([0, 0, 0], [0, 0, 0], marker="s", s=40)

    def draw(k: int) -> None:
        x, y = renderer.pose[:2, : k + 1]
        trail.set_data(x, y)
        ghost_trail.set_data(*renderer.ghost[:2, : k + 1])
        body.center = (x[-1], y[-1])
        ghost.center = tuple(renderer.ghost[:2, k])
        L = renderer.radius[:, k]
        a = renderer.pose[2, k] + np.asarray(res.params.psi) - np.pi / 2
        wheels.set_offsets(np.column_stack([x[-1] + L * np.cos(a), y[-1] + L * np.sin(a)]))
        wheels.set_color([RADIUS_COLORS[s] for s in renderer.state_of(k)])

    FuncAnimation(fig, draw, frames=len(times)).save(path, writer=PillowWriter(fps=fps))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=str(RESULTS))
    args = ap.parse_args()
    p, ref = oa.RobotParameters.paper(), oa.paper_case(2)
    res = oa.simulate(p, ref, 30.0)
    avg = oa.simulate(p, ref, 30.0, model="average")
    sides = {
        "oa.animate, GIF (Pillow)": lambda f: oa.animate(res, f, reference=ref, average=avg),
        "matplotlib FuncAnimation + PillowWriter, GIF": lambda f: matplotlib_gif(res, avg, ref, f),
    }
    if animation.ffmpeg_program() is not None:
        sides["oa.animate, MP4 (ffmpeg)"] = lambda f: oa.animate(res, f, reference=ref, average=avg)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        times: dict[str, list[float]] = {name: [] for name in sides}
        for _ in range(args.repeats):  # the sides alternate
            for name, write in sides.items():
                target = Path(tmp) / ("a.mp4" if "MP4" in name else "a.gif")
                t0 = time.perf_counter()
                write(target)
                times[name].append(time.perf_counter() - t0)
                size = target.stat().st_size
                times[name + " bytes"] = [size]  # type: ignore[list-item]
        for name in sides:
            rows.append(
                {
                    "method": name,
                    "time": statistics.median(times[name]),
                    "bytes": int(times[name + " bytes"][0]),
                    "frames": 301,
                }
            )
    data = {"case": 2, "t_final": 30.0, "fps": 10.0, "width": 360, "rows": rows}
    Path(args.json).write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    for r in rows:
        print(f"{r['method']:48s} {r['time']:6.2f} s {r['bytes'] / 1e6:6.2f} MB")


if __name__ == "__main__":
    main()
