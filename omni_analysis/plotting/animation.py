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
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from PIL import Image, ImageDraw, ImageFont

from .._files import write_atomic
from ..model.references import Reference
from ..simulation.results import SimulationResult
from ._style import RADIUS_COLORS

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

_BLUE, _ORANGE, _GREY = "#0072B2", "#E69F00", "#999999"
#: the palette index of "unchanged since the previous frame" (transparent)
_CLEAR = 255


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


def _hex(color: str) -> tuple[int, int, int]:
    c = color.lstrip("#")
    return int(c[0:2], 16), int(c[2:4], 16), int(c[4:6], 16)


class FrameRenderer:
    """Draws the frames of one run: the background once, the moving parts per frame.

    Parameters
    ----------
    result : SimulationResult
        The run (the detailed model's, for its switches and slides).
    times : ndarray
        The frames' simulated times [s].
    width : int
        Frame width [px]; the height is 1.3 times it.
    reference : Reference, optional
        The reference path to draw.
    average : SimulationResult, optional
        The average model's run, drawn as a ghost.
    title : str
        A line above the picture.
    """

    def __init__(
        self,
        result: SimulationResult,
        times: np.ndarray,
        width: int,
        reference: Reference | None = None,
        average: SimulationResult | None = None,
        title: str = "",
    ) -> None:
        self.result, self.times, self.average = result, np.asarray(times, float), average
        self.title = title
        p = result.params
        self.params = p
        self.body_radius = 1.15 * p.D_out
        self.pose = self._states(result, self.times)
        self.ghost = None if average is None else self._states(average, self.times)[:3]
        k = np.searchsorted(result.time, self.times, side="right") - 1  # right limits
        k = np.clip(k, 0, result.time.size - 1)
        self.radius = result.contact_radius[:, k]
        self.sliding = result.sliding_flags()[:, k]
        self.colors = [_hex(RADIUS_COLORS[n]) for n in ("D_in", "D_out", "sliding")]
        self._background(width, reference)

    @staticmethod
    def _states(res: SimulationResult, t: np.ndarray) -> np.ndarray:
        return np.array([np.interp(t, res.time, x) for x in res.states])

    # ------------------------------------------------------------------ the still picture
    def _background(self, width: int, reference: Reference | None) -> None:
        height = round(1.3 * width)
        fig = Figure(figsize=(width / 100, height / 100), dpi=100)
        canvas = FigureCanvasAgg(fig)
        box = (0.17, 0.41, 0.78, 0.50)
        ax = fig.add_axes(box)
        strip = fig.add_axes((0.0, 0.0, 1.0, 0.2))
        strip.set_axis_off()
        x, y = self.pose[0], self.pose[1]
        if reference is not None:
            ref = reference.pose(np.linspace(self.times[0], self.times[-1], 721))
            ax.plot(ref[0], ref[1], color=_GREY, ls=":", lw=1.5)
            x, y = np.r_[x, ref[0]], np.r_[y, ref[1]]
        r = self.body_radius * 1.1
        (x0, x1), (y0, y1) = (x.min() - r, x.max() + r), (y.min() - r, y.max() + r)
        ratio = (box[2] * width) / (box[3] * height)  # the axes' width over height [px]
        if (x1 - x0) / (y1 - y0) < ratio:  # widen x, else heighten y: one metre, one scale
            grow = 0.5 * ((y1 - y0) * ratio - (x1 - x0))
            x0, x1 = x0 - grow, x1 + grow
        else:
            grow = 0.5 * ((x1 - x0) / ratio - (y1 - y0))
            y0, y1 = y0 - grow, y1 + grow
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_xlabel("x [m]", fontsize=8)
        ax.set_ylabel("y [m]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if self.title:
            fig.text(0.5, 0.99, self.title, ha="center", va="top", fontsize=8)
        handles = [
            Patch(color=RADIUS_COLORS["D_in"], label=f"on D_in = {self.params.D_in * 1e3:g} mm"),
            Patch(color=RADIUS_COLORS["D_out"], label=f"on D_out = {self.params.D_out * 1e3:g} mm"),
            Patch(color=RADIUS_COLORS["sliding"], label="sliding, at L*"),
            Line2D([], [], color=_BLUE, lw=1.5, label="detailed model's path"),
        ]
        if reference is not None:
            handles.append(Line2D([], [], color=_GREY, ls=":", lw=1.5, label="reference"))
        if self.ghost is not None:
            handles.append(Line2D([], [], color=_ORANGE, lw=1.5, label="average model (ghost)"))
        fig.legend(
            handles=handles,
            loc="lower center",
            bbox_to_anchor=(0.5, 0.2),
            ncols=2,
            fontsize=6.5,
            frameon=False,
        )
        canvas.draw()
        self.image = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        self.size = self.image.size
        self.transform = ax.transData
        n = self.params.n_wheels
        self.dial_radius = min(0.4 * width / n, 0.07 * height)
        self.dial_centres = [(width * (i + 0.5) / n, height - 0.1 * height) for i in range(n)]
        self.font = ImageFont.load_default(size=max(9, width // 36))
        self.palette = self._palette()

    def _palette(self) -> Image.Image:
        """One palette for every frame: the picture's colours and the exact drawing colours."""
        exact = [*self.colors, _hex(_BLUE), _hex(_ORANGE), (0, 0, 0), (255, 255, 255)]
        exact += [(200, 225, 240), (250, 225, 175), (90, 90, 90)]
        free = 255 - len(exact)  # index 255 is kept for "unchanged" (_CLEAR)
        base = self.image.quantize(colors=free, method=Image.Quantize.MEDIANCUT)
        pal = (base.getpalette() or [])[: 3 * free]
        pal += [0, 0, 0] * (free - len(pal) // 3)
        pal += [v for c in exact for v in c] + [255, 0, 255]
        out = Image.new("P", (1, 1))
        out.putpalette(pal)
        return out

    # ------------------------------------------------------------------ geometry, in pixels
    def to_pixels(self, xy: np.ndarray) -> np.ndarray:
        """World points [m], shape (K, 2), as image pixels (x right, y down).

        Parameters
        ----------
        xy : ndarray, shape (K, 2)
            Points in the plane [m].

        Returns
        -------
        ndarray, shape (K, 2)
            Pixel coordinates.
        """
        d = self.transform.transform(np.asarray(xy, float).reshape(-1, 2))
        d[:, 1] = self.size[1] - d[:, 1]
        return d

    def contact_points(self, k: int) -> np.ndarray:
        """Each wheel's contact point in frame ``k`` [px], shape (N, 2).

        The contact of wheel ``i`` lies at ``L_i`` from the centre, at ``psi_i - pi/2`` in
        the moving frame (so that ``L_i omega`` is its speed along ``psi_i``, eq. (7)).

        Parameters
        ----------
        k : int
            Frame number.

        Returns
        -------
        ndarray, shape (N, 2)
            Pixel coordinates.
        """
        return self.to_pixels(self._wheel_points(k, self.radius[:, k]))

    def _wheel_points(self, k: int, radii: np.ndarray) -> np.ndarray:
        x, y, th = self.pose[:3, k]
        a = th + np.asarray(self.params.psi) - np.pi / 2
        return np.column_stack([x + radii * np.cos(a), y + radii * np.sin(a)])

    def state_of(self, k: int) -> list[str]:
        """Each wheel's contact state in frame ``k``: ``"D_in"``, ``"D_out"`` or ``"sliding"``.

        Parameters
        ----------
        k : int
            Frame number.

        Returns
        -------
        list of str
            One per wheel.
        """
        out = []
        for i in range(self.params.n_wheels):
            if self.sliding[i, k]:
                out.append("sliding")
            else:
                near_in = abs(self.radius[i, k] - self.params.D_in)
                out.append(
                    "D_in" if near_in < abs(self.radius[i, k] - self.params.D_out) else "D_out"
                )
        return out

    # ------------------------------------------------------------------ one frame
    def frame(self, k: int) -> Image.Image:
        """Frame ``k`` as an RGB picture.

        Parameters
        ----------
        k : int
            Frame number.

        Returns
        -------
        PIL.Image.Image
            The frame.
        """
        img = self.image.copy()
        d = ImageDraw.Draw(img)
        scale = float(np.linalg.norm(self.to_pixels([[1.0, 0.0]]) - self.to_pixels([[0.0, 0.0]])))
        trail = self.to_pixels(self.pose[:2, : k + 1].T)
        if self.ghost is not None:
            g = self.to_pixels(self.ghost[:2, : k + 1].T)
            if len(g) > 1:
                d.line([tuple(q) for q in g], fill=_hex(_ORANGE), width=1)
            self._body(d, self.ghost[:, k], scale, _hex(_ORANGE), fill=None)
        if len(trail) > 1:
            d.line([tuple(q) for q in trail], fill=_hex(_BLUE), width=2)
        self._body(d, self.pose[:3, k], scale, (90, 90, 90), fill=(255, 255, 255))
        self._wheels(d, k, scale)
        self._dials(d, k)
        mode = int(
            self.result.mode[
                min(
                    np.searchsorted(self.result.time, self.times[k], side="right") - 1,
                    self.result.mode.size - 1,
                )
            ]
        )
        label = f"t = {self.times[k]:5.2f} s   " + (f"mode {mode}" if mode else "a wheel slides")
        d.text((6, int(0.035 * self.size[1])), label, fill=(0, 0, 0), font=self.font)
        return img

    def _body(
        self, d: ImageDraw.ImageDraw, pose: np.ndarray, scale: float, color: Any, fill: Any
    ) -> None:
        (c,) = self.to_pixels(pose[None, :2])
        r = self.body_radius * scale
        d.ellipse([c[0] - r, c[1] - r, c[0] + r, c[1] + r], outline=color, width=2, fill=fill)
        tip = self.to_pixels(
            [
                [
                    pose[0] + self.body_radius * np.cos(pose[2]),
                    pose[1] + self.body_radius * np.sin(pose[2]),
                ]
            ]
        )[0]
        d.line([tuple(c), tuple(tip)], fill=color, width=2)

    def _wheels(self, d: ImageDraw.ImageDraw, k: int, scale: float) -> None:
        p = self.params
        half = max(3.0, 0.045 * scale)  # half a wheel's size [px]
        states = self.state_of(k)
        for i, (inner, outer) in enumerate(
            zip(
                self.to_pixels(self._wheel_points(k, np.full(p.n_wheels, p.D_in))),
                self.to_pixels(self._wheel_points(k, np.full(p.n_wheels, p.D_out))),
                strict=True,
            )
        ):
            for q in (inner, outer):  # both rows of the wheel, as outlines
                d.rectangle(
                    [q[0] - half, q[1] - half, q[0] + half, q[1] + half], outline=(90, 90, 90)
                )
            (q,) = self.to_pixels(self._wheel_points(k, self.radius[:, k])[i : i + 1])
            color = self.colors[("D_in", "D_out", "sliding").index(states[i])]
            d.rectangle([q[0] - half, q[1] - half, q[0] + half, q[1] + half], fill=color)

    def _dials(self, d: ImageDraw.ImageDraw, k: int) -> None:
        p = self.params
        w = p.sector_width
        r = self.dial_radius
        light = {"D_in": (200, 225, 240), "D_out": (250, 225, 175)}
        phis = self.pose[6:, k]
        states = self.state_of(k)
        for i, (cx, cy) in enumerate(self.dial_centres):
            box = [cx - r, cy - r, cx + r, cy + r]
            for s in range(p.switches_per_turn):
                lo, hi = w * (s - 0.5), w * (s + 0.5)  # sector s, ccw from east
                kind = "D_out" if s % 2 == 0 else "D_in"
                d.pieslice(box, -np.degrees(hi), -np.degrees(lo), fill=light[kind])
            ring = self.colors[("D_in", "D_out", "sliding").index(states[i])]
            d.ellipse(box, outline=ring, width=3)
            a = float(phis[i])
            d.line(
                [(cx, cy), (cx + 0.9 * r * np.cos(a), cy - 0.9 * r * np.sin(a))],
                fill=(0, 0, 0),
                width=2,
            )
            d.text((cx - r, cy - r - 12), f"wheel {i + 1} shaft", fill=(0, 0, 0), font=self.font)

    def indexed(self, k: int) -> Image.Image:
        """Frame ``k`` on the common palette (what the GIF stores).

        Parameters
        ----------
        k : int
            Frame number.

        Returns
        -------
        PIL.Image.Image
            A palette ("P") picture.
        """
        return self.frame(k).quantize(palette=self.palette, dither=Image.Dither.NONE)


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
    transparent (index :data:`_CLEAR`, drawn over the previous frame), which the GIF's LZW
    code packs into almost nothing."""
    frames, previous = [], None
    for k in range(len(renderer.times)):
        now = np.asarray(renderer.indexed(k))
        shown = now.copy()
        if previous is not None:
            shown[now == previous] = _CLEAR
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
        transparency=_CLEAR,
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
    _check(result, speed, fps, width, reference, average)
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
    times = _frame_times(result, float(speed), float(fps), t_max, width)
    renderer = FrameRenderer(result, times, width, reference, average, title)
    if program is None:
        write_atomic(target, lambda tmp: _write_gif(renderer, float(fps), tmp))
    else:
        write_atomic(target, lambda tmp: _write_mp4(renderer, float(fps), tmp, program))
    return Animation(
        path=target,
        writer="pillow" if program is None else "ffmpeg",
        frames=len(times),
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

    _check(result, speed, fps, width, reference, average)
    times = _frame_times(result, float(speed), float(fps), t_max, width)
    renderer = FrameRenderer(result, times, width, reference, average, title)
    buffer = io.BytesIO()
    _write_gif(renderer, float(fps), buffer)  # type: ignore[arg-type]
    return buffer.getvalue()
