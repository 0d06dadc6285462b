"""The figure of the chapter on why the harmonic balance fails."""

from __future__ import annotations

import matplotlib.pyplot as plt
import matplotlib.transforms as mtransforms
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..studies import Study
from ._style import (
    MM,
    band_lines,
    for_the_page,
    sweep_lines,
    use_book_style,
)

__all__ = ['why_hbm_fails']

#: the colour of each mechanism of a stop (:data:`driveline.studies.stops.MECHANISMS`)
MECHANISM_COLOURS = {"fold": "black", "step": "tab:green", "iterations": "tab:purple", "sampling": "tab:brown",
                     "step or iterations": "tab:red", "step or sampling": "tab:olive",
                     "iterations or sampling": "tab:pink", "step or iterations or sampling": "tab:cyan",
                     "unattributed": "0.6"}


@for_the_page
def why_hbm_fails(study: Study) -> Figure:
    """The branch of Model III with its folds, the exact branch's grazings and the stops of natural stepping
    coloured by their tested mechanism (N as in the study), and delta2(t) at a fold.

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    use_book_style()
    df, folds, graz = study.frames["sweep"], study.frames["folds"], study.frames["grazing"]
    fails = study.frames["failures"]
    if "harmonics" in graz.columns:   # results written before the grazings were the exact branch's
        graz = graz.drop_duplicates("omega_bar")
    mech = fails["mechanism"] if "mechanism" in fails.columns else pd.Series("not tested", index=fails.index)
    kinds = [m for m in dict.fromkeys(mech)]
    colour = {m: MECHANISM_COLOURS.get(m, f"C{i + 3}") for i, m in enumerate(kinds)}
    Ns = study.settings["figure_harmonics"]
    fig = plt.figure(figsize=(6, 2.6 * (len(Ns) + 1) + 0.9), layout="constrained")
    gs = fig.add_gridspec(len(Ns) + 1, 2)
    axes = [fig.add_subplot(gs[i, :]) for i in range(len(Ns))]
    for ax, N in zip(axes, Ns):
        d = df[df["harmonics"] == N]
        sweep_lines(ax, d, "delta2_min", "tab:blue", "-", label=r"$\delta_{2,\min}$ (HBM branch, Model III)")
        f = folds[folds["harmonics"] == N]
        ax.plot(f["omega_bar"], f["delta2_min"] * MM, "k|", ms=14, mew=1.5, label="folds")
        # the exact branch's grazings: ticks along the top edge
        top = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
        ax.plot(graz["omega_bar"], np.full(len(graz), 0.97), "|", color="tab:orange", ms=8, mew=1.0,
                transform=top, clip_on=True, label="grazings of the exact branch")
        # the stops of natural stepping at this N: triangles along the bottom edge, by mechanism
        here = fails["harmonics"] == N
        for m in kinds:
            sel = here & (mech == m)
            ax.plot(fails.loc[sel, "omega_bar_failed"], np.full(int(sel.sum()), 0.05), "v", color=colour[m],
                    ms=7, mec="k", mew=0.5, transform=top, clip_on=True, label=f"stop: {m}")
        band_lines(ax, study.settings["b_m"])
        ax.set_xlim(0.7, 1.25)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo - 0.12 * (hi - lo), hi + 0.12 * (hi - lo))   # room for the ticks and the stops
        ax.set_ylabel(r"$\delta_{2,\min}$ [mm]")
        ax.set_title(f"N = {N}", fontsize=10)
    axes[-1].set_xlabel(r"$\bar\omega$")
    # one legend for the branch panels, above them (the branch fills every corner of each); every
    # mechanism once, whichever panel it occurs in
    handles = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.legend(list(handles.values()), list(handles), loc="outside upper center", ncol=2, fontsize=8)
    at = study.frames["at_fold"]
    if len(at):
        full, zoom = fig.add_subplot(gs[-1, 0]), fig.add_subplot(gs[-1, 1])
        t = at["t_s"].to_numpy() * 1e3
        d2 = at["delta2_m"].to_numpy()
        h, B1, B2 = 0.5 * study.settings["b_m"], study.settings["B1_m"], study.settings["B2_m"]
        full.plot(t, d2 * MM, color="tab:blue")
        for sgn in (1, -1):
            full.axhline(sgn * h * MM, color="0.4", lw=0.8)
        full.set_title(rf"(a) $\delta_2(t)$ at the fold" "\n"
                       rf"$\bar\omega$ = {at['omega_bar'].iloc[0]:.5f}, N = {Ns[0]}", fontsize=10)
        full.set_xlabel("t [ms]")
        full.set_ylabel(r"$\delta_2$ [mm]")
        # the back-flank contact, in micrometres from -b/2, against the smoothing zone [-B2, -B1]
        near = np.abs(d2 + h) < 3 * (B2 - B1)
        zoom.plot(t[near], (d2[near] + h) * 1e6, ".", ms=2, color="tab:blue")
        # -b/2 and -B2 lie a hundredth of a micrometre apart: one label above its line, one below
        for y, lab, ls, dy in ((h - B1, "$-B_1$", ":", 0), (0.0, "$-b/2$", "-", 2), (h - B2, "$-B_2$", "--", -2)):
            zoom.axhline(y * 1e6, color="0.3", lw=0.9, ls=ls)
            zoom.annotate(lab, (t[near].max() if near.any() else 0, y * 1e6), xytext=(3, dy),
                          textcoords="offset points", fontsize=8,
                          va={0: "center", 2: "bottom", -2: "top"}[dy])
        zoom.set_title("(b) on the back flank:\n" r"$\delta_2 + b/2$ against the smoothing zone", fontsize=10)
        zoom.set_xlabel("t [ms]")
        zoom.set_ylabel(r"$\delta_2 + b/2$ [$\mu$m]")
    return fig
