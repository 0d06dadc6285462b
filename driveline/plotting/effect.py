"""The figures beyond the paper: the exact solution, the convergence of the smoothings, their cost."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..studies import Study
from ._style import (
    COLORS,
    MM,
    STYLES,
    band_lines,
    for_the_page,
    use_book_style,
)

__all__ = ['exact_reference', 'smoothing_convergence', 'smoothing_effect']


@for_the_page
def exact_reference(study: Study, smoothed: pd.DataFrame | None = None) -> Figure:
    """The exact backlash swept up (line) and down (markers): delta2 and F_gu extremes against omega_bar;
    ``smoothed``, a sweep table, is drawn beneath it (broad grey) when given.

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).
    smoothed : DataFrame or None, optional
        A sweep table drawn beneath (broad grey), labelled by its ``case``.

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    use_book_style()
    df = study.frames["sweep"]
    fig, (a, bx) = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
    for ax, cols, scale, unit in ((a, ("delta2_max", "delta2_mean", "delta2_min"), MM, "mm"),
                                  (bx, ("force_max", "force_min"), 1.0, "N")):
        if smoothed is not None:
            for j, col in enumerate(cols):
                ax.plot(smoothed["omega_bar"], smoothed[col] * scale, color="0.75", lw=4, alpha=0.7,
                        label=smoothed["case"].iloc[0] if j == 0 else None)
        up, down = df[df["direction"] == "up"], df[df["direction"] == "down"]
        for j, col in enumerate(cols):
            ax.plot(up["omega_bar"], up[col] * scale, color="tab:purple", label="exact, up" if j == 0 else None)
            ax.plot(down["omega_bar"], down[col] * scale, "x", ms=3.5, color="tab:orange",
                    label="exact, down" if j == 0 else None)
        ax.set_xlabel(r"$\bar\omega$")
        ax.set_ylabel(("$\\delta_2$ max, mean, min" if unit == "mm" else "$F_{gu}$ max, min") + f" [{unit}]")
    band_lines(a, study.settings["b_m"])
    a.set_title("(a) unloaded gears' relative displacement", fontsize=10)
    bx.set_title("(b) mesh force", fontsize=10)
    # one legend for both, below them: the extremes fill every corner of each panel
    fig.legend(*a.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8)
    return fig


@for_the_page
def smoothing_convergence(study: Study) -> Figure:
    """(a) Model III's NS error against eps2, (b) Models I, II's against 1/sigma_g, log-log, with the
    observed orders.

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
    ns, orders = study.frames["ns"], study.frames["orders"]
    # (a) and (b) side by side, their legends in a row of their own below
    fig = plt.figure(figsize=(6, 5.4), layout="constrained")
    gs = fig.add_gridspec(2, 2, height_ratios=(3.2, 1.0))
    axes, keys = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])], fig.add_subplot(gs[1, :])
    marks = {w: m for w, m in zip(sorted(ns["omega_bar"].unique()), ("o", "s", "^", "v"))}
    for ax, models, xl in ((axes[0], ("III",), r"$\varepsilon_2$ [mm]"),
                           (axes[1], ("I", "II"), r"$1/\sigma_g$ [mm]")):
        for m in models:
            for w, mk in marks.items():
                d = ns[(ns["model"] == m) & (ns["omega_bar"] == w)].sort_values("value")
                x = (d["value"] if m == "III" else 1.0 / d["value"]).to_numpy() * MM
                y = d["err_delta2_min"].to_numpy()
                # the observed order in the legend (labels on the lines would collide where they crowd)
                o = orders[(orders["model"] == m) & (orders["omega_bar"] == w)]["order_delta2_min"]
                order = f", order {float(o.iloc[0]):.2f}" if len(o) else ""
                ax.loglog(x, y, marker=mk, ms=4, color=COLORS[m], ls=STYLES[m],
                          label=f"({'a' if m == 'III' else 'b'}) Model {m}, $\\bar\\omega$ = {w:g}{order}")
        ax.set_xlabel(xl)
        ax.set_ylabel(r"$|\delta_{2,\min} - \delta_{2,\min}^{exact}|$ / (b/2)")
    axes[0].set_title("(a) NS, Model III," "\n" r"$\varepsilon_2 \to 0$", fontsize=10)
    axes[1].set_title("(b) NS, Models I, II," "\n" r"$\sigma_g \to \infty$", fontsize=10)
    keys.axis("off")
    entries = [h for ax in axes for h in zip(*ax.get_legend_handles_labels())]
    keys.legend([h for h, _ in entries], [lab for _, lab in entries], loc="center", fontsize=7, ncol=2)
    return fig


@for_the_page
def smoothing_effect(study: Study, timing: pd.DataFrame | None = None, limit: float = 0.01) -> Figure:
    """(a) Accuracy against cost: the largest error of the delta2 and F_gu peaks of every setting and
    method against its sweep's time (``timing``, this run's), the cheapest within ``limit`` of the
    peaks and the band edges ringed; (b) the error along omega_bar for Model III at the paper's eps2.

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).
    timing : DataFrame or None, optional
        The time of each sweep (default the study's ``cost`` frame: the timings of the run that
        wrote the results, with its machine; else its ``timing`` frame).
    limit : float, optional
        The relative error the cheapest setting must stay within; default ``0.01``.

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    use_book_style()
    acc, prof = study.frames["accuracy"], study.frames["profiles"]
    tim = timing if timing is not None else study.frames.get("cost", study.frames.get("timing"))
    machine = str(tim["machine"].iloc[0]) if tim is not None and "machine" in tim and len(tim) else "this machine"
    if tim is not None:
        tim = tim[["model", "setting", "value", "method", "seconds"]]
    # stacked, each legend beside its panel: the points and the curves fill the panels
    fig, (a, bx) = plt.subplots(2, 1, figsize=(6, 7.4), layout="constrained")
    d = acc.merge(tim, on=["model", "setting", "value", "method"]) if tim is not None else acc.assign(seconds=np.nan)
    mk = {"NS": "s"}
    for r in d.itertuples():
        m = mk.get(r.method, {"HBM N=6": "o", "HBM N=8": "^", "HBM N=10": "v", "HBM N=12": "D"}.get(r.method, "o"))
        a.loglog(r.seconds, max(r.err_peaks, 1e-7), m, color=COLORS[r.model], ms=5,
                 mfc=COLORS[r.model] if r.sweep_ok else "none", alpha=0.85)
    for lab, m in (("NS", "s"), ("HBM N=6", "o"), ("HBM N=8", "^"), ("HBM N=10", "v"), ("HBM N=12", "D")):
        a.plot([], [], m, color="0.3", label=lab)
    for k in ("I", "II", "III"):
        a.plot([], [], "o", color=COLORS[k], label=f"Model {k}")
    a.plot([], [], "o", mfc="none", color="0.3", label="sweep incomplete")
    a.axhline(limit, color="tab:green", lw=1)
    good = d[(d["err_peaks"] <= limit) & (d["err_band_edges"] <= limit)]
    if len(good) and good["seconds"].notna().any():
        g = good.loc[good["seconds"].idxmin()]
        a.plot(g["seconds"], g["err_peaks"], "o", ms=14, mfc="none", color="tab:green")
        a.plot([], [], "o", ms=9, mfc="none", color="tab:green",
               label=f"cheapest within {limit:.0%}:\n{g['method']}, Model {g['model']}\n"
                     f"({g['setting']} {g['value']:g})")
    a.set_xlabel(f"time of the sweep [s] ({machine})")
    a.set_ylabel(r"largest error of the $\delta_2$, $F_{gu}$ peaks (relative)")
    a.set_title("(a) accuracy against cost, against the exact solution", fontsize=10)
    a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    p = prof[(prof["model"] == "III") & (prof["setting"] == "eps2") & np.isclose(prof["value"], 1e-8)]
    styles = {"NS": ("tab:red", "-"), "HBM N=6": ("tab:blue", "-"), "HBM N=12": ("tab:blue", "--")}
    floor = 1e-6  # errors below it (outside the impact band every method is near exact) drawn on it
    for meth, (col, ls) in styles.items():
        q = p[p["method"] == meth]
        bx.semilogy(q["omega_bar"], q["err_delta2_min"].clip(lower=floor), color=col, ls=ls,
                    label=f"{meth}: $\\delta_{{2,\\min}}$")
        bx.semilogy(q["omega_bar"], q["err_force_max"].clip(lower=floor), color=col, ls=ls, lw=0.8, alpha=0.5,
                    label=f"{meth}: $F_{{gu,\\max}}$")
    bx.axhline(limit, color="tab:green", lw=1)
    bx.set_xlabel(r"$\bar\omega$")
    bx.set_ylabel("error against the exact solution (relative)")
    bx.set_ylim(floor * 0.7, 3)
    bx.set_title(r"(b) Model III at the paper's $\varepsilon_2$ = 1e-5 mm", fontsize=10)
    bx.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
