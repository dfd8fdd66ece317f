"""Checks a reader would make of a figure: no legend over the data."""

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.transforms import Bbox


def _line_points(line, step=4.0):
    """A line's points in display pixels, with its long segments filled in every ``step``."""
    xy = np.asarray(line.get_transform().transform(np.asarray(line.get_xydata(), float)))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy) < 2 or line.get_linestyle() in ("None", "none", "", " "):
        return xy
    gaps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    long = np.nonzero(gaps > step)[0][:2000]  # cap the work on dense curves
    fill = [np.linspace(xy[k], xy[k + 1], int(gaps[k] // step) + 2) for k in long]
    return np.vstack([xy, *fill]) if fill else xy


def _artist_boxes(ax, renderer):
    """Display boxes of the bars, shaded spans and meshes of ``ax``."""
    boxes = []
    for patch in ax.patches:
        boxes.append(patch.get_window_extent(renderer))
    for coll in ax.collections:
        try:
            boxes.append(coll.get_window_extent(renderer))
        except Exception:  # some collections have no extent before they are drawn
            continue
    return [b for b in boxes if np.all(np.isfinite(b.get_points()))]


def _inside(box, xy):
    (x0, y0), (x1, y1) = box.get_points()
    return (xy[:, 0] > x0) & (xy[:, 0] < x1) & (xy[:, 1] > y0) & (xy[:, 1] < y1)


def legend_overlaps(fig):
    """Each legend that covers plotted data, as ``"<legend> over <axes>"`` (empty: none)."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    legends += list(fig.legends)
    found = []
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for k, ax in enumerate(fig.axes):
            frame = ax.get_window_extent(renderer)
            area = Bbox.intersection(box, frame)
            if area is None or area.width <= 0 or area.height <= 0:
                continue  # the legend is off this axes
            hit = any(
                np.any(_inside(area, _line_points(line)))
                for line in ax.get_lines()
                if line.get_visible()
            ) or any(
                (o := Bbox.intersection(b, area)) is not None and o.width > 0 and o.height > 0
                for b in _artist_boxes(ax, renderer)
            )
            if hit:
                found.append(f"legend {[t.get_text() for t in leg.get_texts()][:2]} over axes {k}")
    return found


def readable(fig):
    """What a reader would stumble on: an axes without a y label, a figure without an x label
    or a title, a legend over the data (empty list: nothing)."""
    problems = list(legend_overlaps(fig))
    axes = [a for a in fig.axes if a.get_label() != "<colorbar>"]
    problems += [f"axes {k} has no y label" for k, a in enumerate(axes) if not a.get_ylabel()]
    if not any(a.get_xlabel() for a in axes) and not any(a.get_xticklabels() for a in axes):
        problems.append("no x label")
    if not (fig.get_suptitle() or any(a.get_title() or a.get_title(loc="left") for a in axes)):
        problems.append("no title")
    return problems
