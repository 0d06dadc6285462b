"""A figure as a reader sees it: labels that collide, legends on the data, text cut by the edge.

:func:`figure_problems` draws a figure and returns what a reader would stumble
on, one sentence each (an empty list for a clean figure):

* **colliding texts**: the boxes of two visible text artists come closer
  than :data:`GAP_PX` (they touch, so they read as one run of text, or they
  overlap): titles (of axes and of the figure), axis labels, tick labels,
  the offset text (``1e-3``), legend entries and titles, annotations,
  contour labels. A text is never compared with itself, nor the entries of
  one legend with each other, and an axis' offset text is not compared with
  the tick labels of the same axis (matplotlib sets it beside them); the
  tick labels of one axis, which matplotlib spaces evenly and may set close,
  count only when they really overlap (by more than :data:`OVERLAP_PX` in
  both directions);
* **a legend on the data**: the content box of a legend (its entries, not
  the empty padding around them) holds a vertex of a plotted line, a marker,
  a point of a collection (scatter points, contour lines) or the centre of a
  filled cell of an image or mesh, of any axes of the figure. Line segments
  are sampled every :data:`SAMPLE_PX` pixels between their vertices, so a
  line drawn straight under a legend counts too. Only what is inside its
  axes (what is drawn) counts;
* **a legend on a text**: a legend's content box overlaps a text artist
  that is not its own (a tick label, a title, an annotation);
* **clipped text**: a visible text artist not inside the figure's box (the
  saved image would cut it, or it only shows because the notebook's image is
  cropped to what is drawn).

The check is what ``tests/test_figures.py`` applies to every drawing of
:mod:`driveline.plotting` on the committed results.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import Collection, PathCollection, QuadMesh
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.legend import Legend
from matplotlib.text import Annotation, Text
from matplotlib.transforms import Bbox

__all__ = ["figure_problems", "legend_clashes", "GAP_PX", "OVERLAP_PX", "SAMPLE_PX", "EDGE_PX"]

#: two texts collide when their boxes are closer than this [px at the figure's dpi]
GAP_PX = 2.0

#: two tick labels of one axis collide when they overlap by more than this in both directions [px]
OVERLAP_PX = 1.0

#: the spacing of the points sampled along a line segment under a legend [px]
SAMPLE_PX = 3.0

#: how far a text may reach past the figure's edge (antialiasing, rounding) [px]
EDGE_PX = 1.0


@dataclass
class _Item:
    """A visible text artist (or a legend's content box) with its box and where it belongs."""

    artist: object
    bbox: Bbox
    what: str
    group: object  # texts of one group are not compared (a legend's own entries and its box)
    axis: object = None  # the matplotlib Axis of a tick label or an offset text
    offset: bool = False


def _name(ax: Axes, fig: Figure) -> str:
    i = fig.axes.index(ax) if ax in fig.axes else -1
    t = (ax.get_title() or ax.get_title(loc="left") or ax.get_title(loc="right")).replace("\n", " ")
    return f"axes {i}" + (f" ({t[:40]!r})" if t else "")


def _shown(t: Text) -> bool:
    return t.get_visible() and bool(t.get_text().strip()) and t.get_alpha() != 0


def _texts(fig: Figure, renderer) -> list[_Item]:
    items: list[_Item] = []

    def add(t: Text, what: str, group: object = None, axis: object = None, offset: bool = False) -> None:
        if not _shown(t):
            return
        if isinstance(t, Annotation) and not t._check_xy(renderer):
            return  # an annotation whose point is outside its axes is not drawn
        bb = t.get_window_extent(renderer)
        if bb.width > 0 and bb.height > 0:
            items.append(_Item(t, bb, what, group if group is not None else t, axis, offset))

    for t in fig.texts:
        add(t, f"figure text {t.get_text()!r}")
    for leg in fig.legends:
        _legend_texts(leg, "figure legend", add)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        name = _name(ax, fig)
        for t, loc in ((ax.title, "title"), (ax._left_title, "left title"), (ax._right_title, "right title")):
            add(t, f"{loc} {t.get_text()!r} of {name}")
        contour_labels = {id(t) for c in ax.collections if isinstance(c, ContourSet)
                          for t in getattr(c, "labelTexts", [])}
        for axis, xy in ((ax.xaxis, "x"), (ax.yaxis, "y")):
            if not axis.get_visible() or not ax.axison:  # ax.axis("off") hides both axes
                continue
            add(axis.label, f"{xy} label {axis.label.get_text()!r} of {name}")
            add(axis.get_offset_text(), f"{xy} offset text of {name}", axis=axis, offset=True)
            for tick in axis._update_ticks():
                for lab in (tick.label1, tick.label2):
                    if lab.get_visible():
                        add(lab, f"{xy} tick label {lab.get_text()!r} of {name}", axis=axis)
        for t in ax.texts:
            kind = "contour label" if id(t) in contour_labels else (
                "annotation" if isinstance(t, Annotation) else "text")
            add(t, f"{kind} {t.get_text()!r} of {name}")
        leg = ax.get_legend()
        if leg is not None:
            _legend_texts(leg, f"legend of {name}", add)
    return items


def _legend_texts(leg: Legend, name: str, add) -> None:
    if not leg.get_visible():
        return
    add(leg.get_title(), f"title of the {name}", group=leg)
    for t in leg.get_texts():
        add(t, f"entry {t.get_text()!r} of the {name}", group=leg)


def _legend_box(leg: Legend, renderer) -> Bbox:
    """The box of a legend's entries and title, without its padding."""
    return leg._legend_box.get_window_extent(renderer)


def _collides(a: Bbox, b: Bbox, tol: float = OVERLAP_PX) -> bool:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w > tol and h > tol


def _densify(xy: np.ndarray, step: float = SAMPLE_PX) -> np.ndarray:
    """Points every ``step`` pixels along a polyline in display coordinates (its vertices included)."""
    xy = xy[np.isfinite(xy).all(axis=1)] if len(xy) else xy
    if len(xy) < 2:
        return xy
    seg = np.diff(xy, axis=0)
    n = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step).astype(int), 1)
    n = np.minimum(n, 2000)
    parts = [xy[i] + np.outer(np.arange(k) / k, seg[i]) for i, k in enumerate(n)]
    return np.vstack([*parts, xy[-1:]])


def _data_points(ax: Axes) -> list[tuple[str, np.ndarray]]:
    """What an axes draws, as (description, points in display coordinates inside the axes)."""
    out: list[tuple[str, np.ndarray]] = []
    for line in ax.lines:
        if not line.get_visible() or len(line.get_xydata()) == 0:
            continue
        pts = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
        connected = line.get_linestyle() not in ("None", "none", "", " ") and line.get_linewidth() > 0
        pts = _densify(pts) if connected else pts
        label = line.get_label()
        out.append((f"line {label!r}" if label and not label.startswith("_") else "a line", pts))
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        out.append((_collection_name(coll), _collection_points(coll)))
    for im in ax.images:
        if im.get_visible():
            out.append(("an image", _image_points(im)))
    box = ax.bbox
    inside = []
    for what, pts in out:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        keep = (pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1)
        inside.append((what, pts[keep]))
    return inside


def _collection_name(coll: Collection) -> str:
    if isinstance(coll, ContourSet):
        return "contour lines"
    if isinstance(coll, QuadMesh):
        return "a mesh"
    label = coll.get_label()
    return f"collection {label!r}" if label and not label.startswith("_") else type(coll).__name__


def _collection_points(coll: Collection) -> np.ndarray:
    if isinstance(coll, QuadMesh):
        c = np.asarray(coll.get_coordinates(), dtype=float)
        centres = 0.25 * (c[:-1, :-1] + c[1:, :-1] + c[:-1, 1:] + c[1:, 1:]).reshape(-1, 2)
        arr = coll.get_array()
        if arr is not None and np.ma.isMaskedArray(arr):
            centres = centres[~np.ma.getmaskarray(arr).ravel()[: len(centres)]]
        elif arr is not None:
            centres = centres[np.isfinite(np.asarray(arr, dtype=float)).ravel()[: len(centres)]]
        return coll.get_transform().transform(centres) if len(centres) else np.zeros((0, 2))
    if isinstance(coll, PathCollection) or len(coll.get_offsets()) > 1:
        offs = np.asarray(coll.get_offsets(), dtype=float)
        if len(offs):
            return coll.get_offset_transform().transform(offs)
    pts = [_densify(coll.get_transform().transform(p.vertices)) for p in coll.get_paths() if len(p.vertices)]
    return np.vstack(pts) if pts else np.zeros((0, 2))


def _image_points(im: AxesImage) -> np.ndarray:
    a = im.get_array()
    if a is None:
        return np.zeros((0, 2))
    ny, nx = a.shape[:2]
    x0, x1, y0, y1 = im.get_extent()
    xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
    ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    if im.origin == "upper":
        ys = ys[::-1]
    X, Y = np.meshgrid(xs, ys)
    ok = ~np.ma.getmaskarray(a)[..., 0] if a.ndim == 3 else ~np.ma.getmaskarray(np.ma.masked_invalid(a))
    return im.axes.transData.transform(np.column_stack([X[ok], Y[ok]]))


def legend_clashes(leg: Legend, fig: Figure, renderer=None) -> int:
    """How many sampled data points and texts of ``fig`` the content box of ``leg`` covers where it is now.

    Parameters
    ----------
    leg : matplotlib.legend.Legend
        A legend of ``fig`` (of an axes or of the figure).
    fig : matplotlib.figure.Figure
        The figure, laid out (drawn at least once, so that the positions are final).
    renderer : optional
        The canvas' renderer (default ``fig.canvas.get_renderer()``).

    Returns
    -------
    int
        Data points under the legend plus texts it overlaps (0: the legend is in an empty place).
    """
    renderer = renderer if renderer is not None else fig.canvas.get_renderer()
    box = _legend_box(leg, renderer)
    n = 0
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for _, pts in _data_points(ax):
            if len(pts):
                n += int(((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                          & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)).sum())
    n += sum(1 for t in _texts(fig, renderer) if t.group is not leg and _collides(box, t.bbox, -GAP_PX))
    return n


def figure_problems(fig: Figure) -> list[str]:
    """What a reader of ``fig`` would stumble on: colliding texts, legends on data or text, clipped text.

    The figure is drawn first (``fig.canvas.draw()``), so the layout, the
    ticks and the positions are the ones a saved image has.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure as a drawing function returns it (fitted to the page).

    Returns
    -------
    list of str
        One sentence per problem, naming the artists (empty when the figure
        is clean).
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    items = _texts(fig, renderer)
    problems: list[str] = []
    # texts against texts
    for i, a in enumerate(items):
        for b in items[i + 1:]:
            if a.group is b.group:
                continue
            if a.axis is not None and a.axis is b.axis and (a.offset or b.offset):
                continue  # an axis' offset text sits by its own tick labels
            ticks = a.axis is not None and a.axis is b.axis
            if _collides(a.bbox, b.bbox, OVERLAP_PX if ticks else -GAP_PX):
                problems.append(f"{a.what} {'overlaps' if _collides(a.bbox, b.bbox, 0) else 'touches'} {b.what}")
    # legends against the data and against other texts
    legends = [(leg, f"figure legend {k}") for k, leg in enumerate(fig.legends)]
    legends += [(ax.get_legend(), f"legend of {_name(ax, fig)}") for ax in fig.axes
                if ax.get_visible() and ax.get_legend() is not None]
    data = [(ax, _data_points(ax)) for ax in fig.axes if ax.get_visible()]
    for leg, name in legends:
        if not leg.get_visible():
            continue
        box = _legend_box(leg, renderer)
        for ax, parts in data:
            for what, pts in parts:
                if not len(pts):
                    continue
                hit = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                       & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
                if hit.any():
                    problems.append(f"the {name} covers {int(hit.sum())} sampled points of {what} "
                                    f"in {_name(ax, fig)}")
        for t in items:
            if t.group is not leg and _collides(box, t.bbox):
                problems.append(f"the {name} overlaps {t.what}")
    # texts against the figure's edge
    edge = fig.bbox
    for t in items:
        bb = t.bbox
        if bb.x0 < edge.x0 - EDGE_PX or bb.y0 < edge.y0 - EDGE_PX or bb.x1 > edge.x1 + EDGE_PX \
                or bb.y1 > edge.y1 + EDGE_PX:
            problems.append(f"{t.what} is cut by the figure's edge (its box {_fmt(bb)}, the figure's "
                            f"{_fmt(edge)})")
    return problems


def _fmt(bb: Bbox) -> str:
    return f"[{bb.x0:.0f}, {bb.x1:.0f}] x [{bb.y0:.0f}, {bb.y1:.0f}] px"

