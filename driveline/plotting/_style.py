"""The book's figure style and what every drawing shares.

Plotting never computes: every drawing takes a :class:`driveline.studies.Study`
(or its frames) and draws. Displacements are shown in mm and forces in N, as
in the paper; the data stay in SI.

Every figure is drawn for the page: a drawing is decorated with
:func:`for_the_page`, which fits a figure wider than :data:`PAGE_WIDTH` to it
(its fonts keep their size, so they read at the page's scale instead of
shrinking with the image); in a notebook figures are shown as 2x PNGs, crisp
on a high-resolution screen. The browser test checks each figure's rendered
width against the book's content width.
"""

from __future__ import annotations

import functools

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..claims import STATUS_COLOURS
from ..tables import noted_table

__all__ = ["MM", "PAGE_WIDTH", "DPI", "COLORS", "STYLES", "LEGEND_PLACES", "use_book_style", "fit_page",
           "for_the_page", "show_claims", "sweep_lines", "band_lines", "legend", "place_legends"]

MM = 1e3  # m -> mm

#: the width of the book's content column [in] at the figures' dpi (676 px at 110 dpi, less a margin)
PAGE_WIDTH = 6.0

DPI = 110

COLORS = {"I": "tab:blue", "II": "black", "III": "tab:red", "exact": "0.6"}

STYLES = {"I": ":", "II": "--", "III": "-."}

#: where :func:`legend` tries a legend, in this order, inside its axes
LEGEND_PLACES = ("upper right", "upper left", "lower left", "lower right", "center left", "center right",
                 "upper center", "lower center", "center")


def use_book_style() -> None:
    """Matplotlib settings shared by every figure of the book."""
    plt.rcParams.update(
        {
            "figure.dpi": DPI,
            "savefig.dpi": 150,
            "font.size": 10,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "legend.frameon": False,
            "lines.linewidth": 1.6,
            "legend.fontsize": 8.5,
            "axes.titlesize": 10,
        }
    )
    try:  # in a notebook: 2x PNGs (crisp, displayed at the figure's size)
        from IPython import get_ipython
        from matplotlib_inline.backend_inline import set_matplotlib_formats

        if get_ipython() is not None:
            set_matplotlib_formats("retina")
    except ImportError:  # pragma: no cover - no IPython: nothing to display to
        pass

def fit_page(fig: Figure, width: float = PAGE_WIDTH) -> Figure:
    """Fit a figure wider than ``width`` [in] to it; its fonts keep their size.

    The height shrinks by the fourth root of the width's factor (and not
    below 2.8 in), so panels keep room for their labels; the layout is redone.

    Parameters
    ----------
    fig : Figure
        The figure.
    width : float, optional
        The page's content width [in]; default ``6.0``.

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    w, h = fig.get_size_inches()
    if w > width * 1.001:
        s = width / w
        fig.set_size_inches(width, max(h * s ** 0.25, min(h, 2.8)))
        _fit_titles(fig)
        _relayout(fig)
    # the saved image is the tight box of everything drawn (a legend outside the axes widens it)
    for _ in range(3):
        if isinstance(fig.get_layout_engine(), matplotlib.layout_engine.ConstrainedLayoutEngine):
            fig.draw_without_rendering()  # a constrained layout is done at draw time
        tight = fig.get_tightbbox(fig.canvas.get_renderer()).width
        if tight <= width * 1.001:
            break
        w, h = fig.get_size_inches()
        fig.set_size_inches(w - (tight - width) - 0.02, h)
        _relayout(fig)
    place_legends(fig)
    return fig


def legend(ax, *args, places: tuple[str, ...] = LEGEND_PLACES, **kwargs):
    """An axes legend placed where it covers no data and no text, once the figure has its final size.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes whose entries the legend shows.
    *args, **kwargs
        What :meth:`matplotlib.axes.Axes.legend` takes (not ``loc``).
    places : tuple of str
        The locations to try, in order (:data:`LEGEND_PLACES`); :func:`place_legends`
        (called by :func:`fit_page`) keeps the first where the legend covers
        nothing, else the one where it covers least.

    Returns
    -------
    matplotlib.legend.Legend
    """
    leg = ax.legend(*args, loc=places[0], **kwargs)
    leg._driveline_places = tuple(places)
    return leg


def place_legends(fig: Figure) -> Figure:
    """Move every legend made by :func:`legend` to the first of its places where it covers nothing.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A laid-out figure (its size and layout final).

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``, its legends moved.
    """
    from .check import legend_clashes

    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    legends = [leg for leg in legends if getattr(leg, "_driveline_places", None)]
    if not legends:
        return fig
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for leg in legends:
        best = None
        for place in leg._driveline_places:
            leg.set_loc(place)
            n = legend_clashes(leg, fig, renderer)
            if best is None or n < best[0]:
                best = (n, place)
            if n == 0:
                break
        leg.set_loc(best[1])
    return fig

def _relayout(fig: Figure) -> None:
    if not isinstance(fig.get_layout_engine(), matplotlib.layout_engine.ConstrainedLayoutEngine):
        fig.tight_layout()

def _fit_titles(fig: Figure, smallest: float = 7.5) -> None:
    """Axes titles wider than their axes: a smaller font (down to ``smallest`` pt), then two lines."""
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        room = ax.get_window_extent(renderer).width * 1.04
        for t in (ax.title, ax._left_title, ax._right_title):
            text = t.get_text()
            if not text:
                continue
            while t.get_window_extent(renderer).width > room and t.get_fontsize() > smallest:
                t.set_fontsize(t.get_fontsize() - 0.5)
            if t.get_window_extent(renderer).width > room and "$" not in text and " " in text:
                cut = text.rfind(" ", 0, len(text) // 2 + 8)
                cut = cut if cut > 0 else text.find(" ")
                t.set_text(text[:cut] + "\n" + text[cut + 1:])

def for_the_page(fn):
    """Decorate a drawing function: its figure fitted to the page (:func:`fit_page`).

    Parameters
    ----------
    fn
        A drawing function returning a figure.

    Returns
    -------
    object
        The drawing function, its figure fitted to the page.
    """
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return fit_page(fn(*args, **kwargs))
    return wrapper

def show_claims(claims: pd.DataFrame):
    """The "paper vs this book" table: where, statement, paper, ours and the status (coloured) as columns,
    the tolerance and the note in a row of their own below each claim (collapsed when long).

    Parameters
    ----------
    claims : DataFrame
        A study's claims (``driveline.studies.Study.claims``): columns
        ``where``, ``statement``, ``paper``, ``ours``, ``tolerance``,
        ``status`` and ``note``.

    Returns
    -------
    driveline.tables.NotedTable
        An object a notebook shows as an HTML table.
    """
    colours = STATUS_COLOURS
    t = claims.reindex(columns=["where", "statement", "paper", "ours", "tolerance", "status", "note"])
    t = t.astype(str).replace({"nan": "", "None": ""})
    return noted_table(t, ["where", "statement", "paper", "ours", "status"], notes=["tolerance", "note"],
                       colours={"status": colours})


def sweep_lines(ax, df: pd.DataFrame, col: str, color, ls, label=None, scale=MM) -> None:
    """One sweep column against omega_bar; unstable stretches thin and dotted, gaps left open."""
    w = df["omega_bar"].to_numpy()
    y = df[col].to_numpy() * scale
    stable = df["stable"].astype("boolean").fillna(True).to_numpy(dtype=bool)
    # break the line where the sweep skipped a stretch (restart after a failure)
    gap = np.concatenate([[False], np.diff(df["segment"].to_numpy()) != 0])
    seg_id = np.cumsum(gap | np.concatenate([[False], stable[1:] != stable[:-1]]))
    first = True
    for sid in np.unique(seg_id):
        m = seg_id == sid
        idx = np.nonzero(m)[0]
        if idx[0] > 0 and not gap[idx[0]]:
            idx = np.concatenate([[idx[0] - 1], idx])  # join to the previous segment
        st = stable[idx[-1]]
        ax.plot(w[idx], y[idx], color=color, ls=ls if st else ":", lw=1.6 if st else 0.9,
                label=label if first else None)
        first = False

def band_lines(ax, b_m: float) -> None:
    for yv in (0.5 * b_m * MM, -0.5 * b_m * MM):
        ax.axhline(yv, color="0.5", lw=0.8, ls="-", alpha=0.6)
