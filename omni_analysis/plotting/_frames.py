"""The frames of the robot's animation: the still picture once, the moving parts per frame.

Private to the plotting layer (:mod:`.animation` writes them). The axes, the reference and
the legend are drawn once by matplotlib; each frame draws the body, the wheels coloured by
their contact radius, the trail, the average model's ghost and the shaft dials on that
picture with Pillow, and maps it onto one fixed palette holding the exact wheel colours.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from PIL import Image, ImageDraw, ImageFont

from ..model.references import Reference
from ..simulation.results import SimulationResult
from ._style import RADIUS_COLORS

__all__ = ["CLEAR", "FrameRenderer"]

_BLUE, _ORANGE, _GREY = "#0072B2", "#E69F00", "#999999"
#: the average model's ghost body is a dashed circle: a dash and a gap in every this many degrees
_DASH_DEGREES = 30
#: the palette index of "unchanged since the previous frame" (transparent in the GIF)
CLEAR = 255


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
        self.mode = result.mode[k]  # at the same right limits as the radii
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
            handles.append(
                Line2D([], [], color=_ORANGE, ls="--", lw=1.5, label="average model (ghost)")
            )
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
        free = 255 - len(exact)  # index 255 is kept for "unchanged" (CLEAR)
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
        if len(trail) > 1:
            d.line([tuple(q) for q in trail], fill=_hex(_BLUE), width=2)
        self._body(d, self.pose[:3, k], scale, (90, 90, 90), fill=(255, 255, 255))
        if self.ghost is not None:  # dashed, over the body: both show where they coincide
            self._body(d, self.ghost[:, k], scale, _hex(_ORANGE), fill=None, dashed=True)
        self._wheels(d, k, scale)
        self._dials(d, k)
        mode = int(self.mode[k])
        label = f"t = {self.times[k]:5.2f} s   " + (f"mode {mode}" if mode else "a wheel slides")
        d.text((6, int(0.035 * self.size[1])), label, fill=(0, 0, 0), font=self.font)
        return img

    def _body(
        self,
        d: ImageDraw.ImageDraw,
        pose: np.ndarray,
        scale: float,
        color: Any,
        fill: Any,
        dashed: bool = False,
    ) -> None:
        (c,) = self.to_pixels(pose[None, :2])
        r = self.body_radius * scale
        box = [c[0] - r, c[1] - r, c[0] + r, c[1] + r]
        if dashed:
            for start in range(0, 360, _DASH_DEGREES):
                d.arc(box, start, start + _DASH_DEGREES // 2, fill=color, width=2)
        else:
            d.ellipse(box, outline=color, width=2, fill=fill)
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
