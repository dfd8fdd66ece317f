"""The switching robot as a movie: :func:`animate` writes a GIF (Pillow) or an MP4 (ffmpeg).

A top-down view at true scale: the body, each wheel at its contact point (at ``L_i`` from the
centre, across its traction direction) coloured by its contact radius (``D_in``, ``D_out``,
or sliding at the equivalent radius ``L*``), the pose's trail, the reference path and the
average model's ghost; below, one dial per wheel with its shaft angle turning over the
contact sectors (coloured as the wheels), so the switches are seen to follow the shaft.

The axes, the reference and the legend are drawn once by matplotlib; each frame draws the
moving parts on that picture with Pillow and maps it onto one fixed palette holding the exact
wheel colours, which keeps a 30 s run at 10 frames per second well under 3 MB as a GIF and
quick to write (``benchmarks/``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from .._files import write_atomic
from ..model.references import Reference
from ..simulation.results import SimulationResult
from ._frames import CLEAR, FrameRenderer

__all__ = [
    "MAX_FPS",
    "MAX_FRAMES",
    "MAX_FRAME_WIDTHS",
    "MAX_SIZE",
    "Animation",
    "FrameRenderer",
    "animate",
    "ffmpeg_program",
    "gif_bytes",
]

#: Largest frame rate [1/s] and frame width [px] :func:`animate` takes, and most frames.
MAX_FPS = 30.0
MAX_SIZE = 1000
MAX_FRAMES = 1800
#: Most frames times width [px]: what keeps a GIF under 3 MB. A 30 s run fits at 10 frames
#: per second up to 1,000 px wide, or at 30 up to 444 px; measured at that budget, the paper's
#: 30 s cases took 2.1 to 2.4 MB.
MAX_FRAME_WIDTHS = 400_000


@dataclass(frozen=True)
class Animation:
    """What :func:`animate` wrote.

    Attributes
    ----------
    path : Path
        The file.
    writer : str
        ``"pillow"`` (GIF) or ``"ffmpeg"`` (MP4, with the ffmpeg found at ``ffmpeg``).
    frames : int
        Frames written.
    fps : float
        Frames per second of the file.
    speed : float
        Simulated seconds per second of the file.
    size : tuple of int
        Width and height [px].
    nbytes : int
        Size of the file [bytes].
    ffmpeg : str or None
        The ffmpeg program used (MP4 only).
    """

    path: Path
    writer: str
    frames: int
    fps: float
    speed: float
    size: tuple[int, int]
    nbytes: int
    ffmpeg: str | None = None


def _frame_times(
    result: SimulationResult, speed: float, fps: float, t_max: float | None, width: int
) -> np.ndarray:
    end = result.t_final if t_max is None else min(float(t_max), result.t_final)
    n = int(np.floor((end - result.t0) / speed * fps + 1e-9)) + 1
    if n > MAX_FRAMES:
        raise ValueError(
            f"the animation would have {n} frames, more than {MAX_FRAMES}: raise speed "
            f"(now {speed:g}), lower fps (now {fps:g}) or pass t_max"
        )
    if n * width > MAX_FRAME_WIDTHS:
        raise ValueError(
            f"the animation would have {n} frames {width} px wide: frames times width must "
            f"stay within {MAX_FRAME_WIDTHS} (a file under 3 MB; 30 s fit at 10 fps up to "
            f"1000 px, at 30 fps up to 444 px): lower fps (now {fps:g}) or width, raise "
            f"speed (now {speed:g}) or pass t_max"
        )
    return result.t0 + np.arange(n) * speed / fps


def _check(result: Any, speed: Any, fps: Any, width: Any, reference: Any, average: Any) -> None:
    if not isinstance(result, SimulationResult):
        raise ValueError(f"result must be a SimulationResult; got {type(result).__name__}")
    if result.t_final <= result.t0:
        raise ValueError("result: the run is empty (t_final = t0); nothing to animate")
    for name, value, hi in (("speed", speed, 1e4), ("fps", fps, MAX_FPS)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= hi:
            raise ValueError(f"{name} must be a number in (0, {hi:g}]; got {value!r}")
    if isinstance(width, bool) or not isinstance(width, int) or not 120 <= width <= MAX_SIZE:
        raise ValueError(
            f"width must be a whole number of pixels from 120 to {MAX_SIZE}; got {width!r}"
        )
    if reference is not None and not isinstance(reference, Reference):
        raise ValueError(f"reference must be a Reference; got {type(reference).__name__}")
    if average is not None and not isinstance(average, SimulationResult):
        raise ValueError(f"average must be a SimulationResult; got {type(average).__name__}")


def _renderer(
    result: Any,
    speed: Any,
    fps: Any,
    width: Any,
    t_max: float | None,
    reference: Any,
    average: Any,
    title: str,
) -> FrameRenderer:
    """The frames of a checked request (what :func:`animate` and :func:`gif_bytes` share)."""
    _check(result, speed, fps, width, reference, average)
    times = _frame_times(result, float(speed), float(fps), t_max, width)
    return FrameRenderer(result, times, width, reference, average, title)


def ffmpeg_program() -> str | None:
    """The ffmpeg program for an MP4: matplotlib's (``rcParams["animation.ffmpeg_path"]``),
    else the one the ``imageio-ffmpeg`` package ships (``pip install omni_analysis[video]``).

    Returns
    -------
    str or None
        Its path, or None when there is none.

    Examples
    --------
    >>> from omni_analysis.plotting.animation import ffmpeg_program
    >>> program = ffmpeg_program()  # a path, or None: then only GIFs
    >>> program is None or "ffmpeg" in program
    True
    """
    import matplotlib

    found = shutil.which(str(matplotlib.rcParams["animation.ffmpeg_path"]))
    if found is not None:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:  # the package without its binary
        return None


def _write_gif(renderer: FrameRenderer, fps: float, target: Any) -> None:
    """Every frame on the common palette; after the first, pixels that did not change are
    transparent (index :data:`CLEAR`, drawn over the previous frame), which the GIF's LZW
    code packs into almost nothing."""
    frames, previous = [], None
    for k in range(len(renderer.times)):
        now = np.asarray(renderer.indexed(k))
        shown = now.copy()
        if previous is not None:
            shown[now == previous] = CLEAR
        frame = Image.fromarray(shown, mode="P")
        frame.putpalette(renderer.palette.getpalette() or [])
        frames.append(frame)
        previous = now
    frames[0].save(
        target,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=round(1000.0 / fps),  # GIF stores centiseconds: 10 fps is exact
        loop=0,
        optimize=False,
        disposal=1,
        transparency=CLEAR,
    )


def _write_mp4(renderer: FrameRenderer, fps: float, target: Path, program: str) -> None:
    w, h = renderer.size
    w2, h2 = w - w % 2, h - h % 2  # yuv420p needs even sides
    cmd = [
        program, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
        "-s", f"{w2}x{h2}", "-r", f"{fps:g}", "-i", "-", "-an", "-vcodec", "libx264",
        "-pix_fmt", "yuv420p", "-f", "mp4", str(target),
    ]  # fmt: skip
    with subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        assert proc.stdin is not None
        try:
            for k in range(len(renderer.times)):
                proc.stdin.write(renderer.frame(k).crop((0, 0, w2, h2)).tobytes())
        finally:
            proc.stdin.close()
        err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
        if proc.wait(timeout=120) != 0:
            raise RuntimeError(f"ffmpeg ({program}) failed writing {target}: {err.strip()}")


def animate(
    result: SimulationResult,
    path: str | os.PathLike[str],
    *,
    speed: float = 1.0,
    reference: Reference | None = None,
    average: SimulationResult | None = None,
    fps: float = 10.0,
    width: int = 360,
    t_max: float | None = None,
    title: str = "",
) -> Animation:
    """Write a movie of the switching robot seen from above: GIF (Pillow) or MP4 (ffmpeg).

    Each wheel is drawn at its contact point and coloured by its contact radius (``D_in``,
    ``D_out``, or sliding at ``L*``); the pose leaves a trail; the reference path and the
    average model's ghost are drawn when given; below, a dial per wheel shows its shaft
    angle turning over the contact sectors (coloured as the wheels).

    Parameters
    ----------
    result : SimulationResult
        The run to show (the detailed model's).
    path : path-like
        The file: ``.gif`` (always possible) or ``.mp4`` (needs ffmpeg: :func:`ffmpeg_program`
        says which). Its folder must exist; the file appears whole or not at all.
    speed : float
        Simulated seconds per second of the movie.
    reference : Reference, optional
        The reference path to draw.
    average : SimulationResult, optional
        The average model's run under the same input, drawn as a ghost.
    fps : float
        Frames per second, at most :data:`MAX_FPS` (at most :data:`MAX_FRAMES` frames).
    width : int
        Frame width [px], 120 to :data:`MAX_SIZE`; the height is 1.3 times it. Frames
        times width is at most :data:`MAX_FRAME_WIDTHS`, which keeps a file under 3 MB.
    t_max : float, optional
        Last simulated time to show [s].
    title : str
        A line above the picture (default none).

    Returns
    -------
    Animation
        The file, the writer used (``"pillow"`` or ``"ffmpeg"``), frames and size.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p, ref = RobotParameters.paper(), paper_case(1)
    >>> res = simulate(p, ref, 2.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     movie = animate(res, pathlib.Path(tmp) / "robot.gif", reference=ref, width=200)
    >>> movie.writer, movie.frames
    ('pillow', 21)
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"path must end in .gif or .mp4; got {str(path)!r}")
    if not target.parent.is_dir():
        raise ValueError(f"path: the folder {str(target.parent)!r} does not exist")
    program = ffmpeg_program() if suffix == ".mp4" else None
    if suffix == ".mp4" and program is None:
        raise ValueError(
            "path: an .mp4 needs ffmpeg and none was found (matplotlib's "
            "rcParams['animation.ffmpeg_path'], or the imageio-ffmpeg package: "
            "pip install 'omni_analysis[video]'); install one or write a .gif"
        )
    renderer = _renderer(result, speed, fps, width, t_max, reference, average, title)
    if program is None:
        write_atomic(target, lambda tmp: _write_gif(renderer, float(fps), tmp))
    else:
        write_atomic(target, lambda tmp: _write_mp4(renderer, float(fps), tmp, program))
    return Animation(
        path=target,
        writer="pillow" if program is None else "ffmpeg",
        frames=len(renderer.times),
        fps=float(fps),
        speed=float(speed),
        size=renderer.size,
        nbytes=target.stat().st_size,
        ffmpeg=program,
    )


def gif_bytes(
    result: SimulationResult,
    *,
    speed: float = 1.0,
    reference: Reference | None = None,
    average: SimulationResult | None = None,
    fps: float = 10.0,
    width: int = 360,
    t_max: float | None = None,
    title: str = "",
) -> bytes:
    """The GIF :func:`animate` would write, as bytes (for writers of their own).

    Parameters
    ----------
    result, speed, reference, average, fps, width, t_max, title
        As for :func:`animate`.

    Returns
    -------
    bytes
        The GIF file.
    """
    import io

    renderer = _renderer(result, speed, fps, width, t_max, reference, average, title)
    buffer = io.BytesIO()
    _write_gif(renderer, float(fps), buffer)  # type: ignore[arg-type]
    return buffer.getvalue()
