"""The rattle map figure (of a map table, from the book or the command line)."""

from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ._style import (
    for_the_page,
    use_book_style,
)

__all__ = ['rattle_map']


REGIME_COLORS = {"no-impact": "#dfe7ee", "single-sided": "#f4a259", "double-sided": "#c0392b"}


@for_the_page
def rattle_map(frame: pd.DataFrame, x: str = "omega_bar", y: str | None = None,
               points: list[tuple[float, float, str]] | None = None, title: str = "",
               load: str | None = None, order: int | None = None) -> Figure:
    """A rattle map: the impact regime of every grid point (colours) and the rattle index (contours, W);
    one panel per value of the third axis when the map varies both the amplitude and the mean torque.
    A point without a steady state (regime ``"failed"``) is drawn as a hatched cell. The index's
    contours are drawn inside the impact region only (where it varies; at the boundary of the region it
    jumps from zero and every level would stack there). With ``x = "omega_bar"`` a second axis on top
    gives the excitation frequency in Hz (from the table's ``frequency_Hz``).

    ``points``: (x, y, label) markers such as the paper's operating points.

    Parameters
    ----------
    frame : DataFrame
        A map's table (:func:`driveline.rattle.rattle_map`).
    x : str, optional
        The column along x: ``omega_bar``, ``speed_rpm`` or ``frequency_Hz``; default ``'omega_bar'``.
    y : str or None, optional
        The column along y (default the amplitude if it varies, else the mean torque).
    points : list[tuple[float, float, str]] or None, optional
        (x, y, label) markers such as the paper's operating points.
    title : str, optional
        The title of each panel; default ``''``.
    load, order : str and int, optional
        The load whose order the amplitude axis is (a map's ``settings["at"]`` and
        ``settings["order"]``), named on the axis.

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    import matplotlib.patches as mpatches

    def edges(v: np.ndarray) -> np.ndarray:
        """The cell edges around sorted grid values (half-way between neighbours)."""
        if len(v) == 1:
            h = 0.05 * abs(v[0]) or 0.5
            return np.array([v[0] - h, v[0] + h])
        mid = 0.5 * (v[1:] + v[:-1])
        return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])

    use_book_style()
    amp = next(c for c in frame.columns if c.startswith("amplitude_"))
    mean = next(c for c in frame.columns if c.startswith("mean_"))
    if y is None:
        y = amp if frame[amp].nunique() > 1 else mean
    other = mean if y == amp else amp
    panels = sorted(frame[other].unique())[:4]
    fig, axes = plt.subplots(1, len(panels), figsize=(6.2 * len(panels) + 1.6, 4.6), squeeze=False,
                             layout="constrained")
    handles: dict[str, object] = {}
    for ax, val in zip(axes[0], panels):
        d = frame[frame[other] == val]
        xs, ys = np.sort(d[x].unique()), np.sort(d[y].unique())
        code = {k: i for i, k in enumerate(REGIME_COLORS)}
        Z = np.full((len(ys), len(xs)), np.nan)
        RI = np.full((len(ys), len(xs)), np.nan)
        for r in d.itertuples():
            i, j = np.searchsorted(ys, getattr(r, y)), np.searchsorted(xs, getattr(r, x))
            if r.success and r.regime in code:
                Z[i, j] = code[r.regime]
                RI[i, j] = r.rattle_index_W
        cmap = matplotlib.colors.ListedColormap(list(REGIME_COLORS.values()))
        ax.pcolormesh(xs, ys, Z, cmap=cmap, vmin=-0.5, vmax=len(REGIME_COLORS) - 0.5, shading="nearest")
        bad = d[~d["success"].astype(bool)]
        if len(bad):
            ex, ey = edges(xs), edges(ys)
            for r in bad.itertuples():
                i, j = np.searchsorted(ys, getattr(r, y)), np.searchsorted(xs, getattr(r, x))
                ax.add_patch(mpatches.Rectangle((ex[j], ey[i]), ex[j + 1] - ex[j], ey[i + 1] - ey[i], fill=False,
                                                hatch="////", edgecolor="0.35", lw=0.0))
        pos = RI[np.isfinite(RI) & (RI > 0)]
        if pos.size and len(xs) > 1 and len(ys) > 1:
            # three decades below the largest: lower levels only trace the edge of the impact region
            top = np.floor(np.log10(pos.max()))
            levels = 10.0 ** np.arange(max(top - 2, np.floor(np.log10(pos.min()))), top + 1)
            # each level its own line style, named in the legend (labels on the lines would collide where
            # the levels crowd together, on the regime boundaries)
            styles = [":", "--", "-"][-len(levels):] if len(levels) <= 3 else None
            inside = np.ma.masked_where(~(np.isfinite(RI) & (RI > 0)), RI)
            ax.contour(xs, ys, inside, levels=levels, colors="k", linewidths=0.8, linestyles=styles)
            for v, ls in zip(levels, styles or ["-"] * len(levels)):
                handles.setdefault(f"rattle index {v:g} W", Line2D([], [], color="k", lw=0.8, ls=ls))
        for k, (px, py, lab) in enumerate(points or []):
            ax.plot(px, py, "o", mfc="white", mec="k", ms=7)
            # labels alternately above and below their points, so that neighbours do not run together
            ax.annotate(lab, (px, py), textcoords="offset points", xytext=(0, 7 if k % 2 == 0 else -7),
                        fontsize=8, ha="center", va="bottom" if k % 2 == 0 else "top",
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
        for k, c in REGIME_COLORS.items():
            handles.setdefault(k, mpatches.Patch(color=c))
        if len(bad):
            handles.setdefault("failed (no steady state)", mpatches.Patch(fill=False, hatch="////", ec="0.35"))
        ax.set_xlabel({"omega_bar": r"$\bar\omega$", "speed_rpm": "engine speed [rpm]",
                       "frequency_Hz": "excitation frequency [Hz]"}.get(x, x))
        what, unit = y.split("_", 1)
        force = "force" if unit == "N" else "torque"
        name = {"amplitude": f"{force} amplitude", "mean": f"mean {force}"}.get(what, what)
        if what == "amplitude" and order is not None:
            name = f"order {order} amplitude"
        if load is not None:
            name += f" of the load on {load}"
        ax.set_ylabel(name + f" [{unit.replace('_', ' ')}]")
        if x == "omega_bar" and "frequency_Hz" in d and (d["omega_bar"] > 0).all():
            f_ref = float(np.median(d["frequency_Hz"] / d["omega_bar"]))
            top = ax.secondary_xaxis("top", functions=(lambda w, f=f_ref: w * f, lambda h, f=f_ref: h / f))
            top.set_xlabel("excitation frequency [Hz]", fontsize=9)
        ax.set_title(title + (f" ({other.split('_')[0]} {val:g})" if len(panels) > 1 else ""), fontsize=10)
        ax.grid(False)
    # beside the map, which fills its axes
    fig.legend(list(handles.values()), list(handles), loc="outside right upper", fontsize=7)
    return fig
