"""The figure of the chapter on harmonic balance without smoothing."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..studies import Study
from ._style import for_the_page, use_book_style

__all__ = ["hbm_without_smoothing"]


@for_the_page
def hbm_without_smoothing(study: Study) -> Figure:
    """(a) The peak mesh force along the exact branch and the analytical HBM branches; (b) the error of the
    peak force against N, beside the contact mode's harmonic; (c) the folds of each N-harmonic branch;
    (d) the cost of a default sweep against N.

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure.
    """
    use_book_style()
    sw, acc, summ = study.frames["sweep"], study.frames["accuracy"], study.frames["summary"]
    fig, axes = plt.subplots(2, 2, figsize=(10.5, 7.6))
    (a, b), (c, d) = axes
    ex = sw[sw["method"] == "exact"]
    a.plot(ex["omega_bar"], ex["force_max"], color="0.55", lw=4, alpha=0.7, label="exact branch")
    hb = sw[sw["method"] == "HBM"]
    shown = sorted(hb["harmonics"].dropna().unique())
    for N, col in zip([n for n in shown if n in (6, 12, max(shown))], ("tab:blue", "tab:orange", "tab:red")):
        g = hb[hb["harmonics"] == N]
        for _, seg in g.groupby("segment"):
            a.plot(seg["omega_bar"], seg["force_max"], color=col, lw=0.9, label=None)
        a.plot([], [], color=col, lw=0.9, label=f"analytical HBM, N = {int(N)}")
    pts = study.frames["points"]
    top = pts[pts["harmonics"] == pts["harmonics"].max()]
    a.set_xlabel(r"$\bar\omega$")
    a.set_ylabel(r"peak mesh force $F_{gu,\max}$ [N]")
    a.set_title(f"(a) peaks; the largest N = {int(top['harmonics'].iloc[0])} at the grid is in (b)", fontsize=9)
    a.legend(fontsize=7, loc="upper left")
    for col, key, lab in (("tab:red", "err_force_max", r"$F_{gu,\max}$"), ("tab:purple", "err_delta2_max",
                                                                          r"$\delta_{2,\max}$")):
        b.loglog(acc["harmonics"], acc[key], "o-", color=col, ms=4, label=lab)
    b.axvline(study.settings["contact_harmonic"], color="0.4", ls="--", lw=1)
    b.annotate("contact mode", (study.settings["contact_harmonic"], b.get_ylim()[0]), xytext=(3, 6),
               textcoords="offset points", fontsize=7, rotation=90, va="bottom")
    b.set_xlabel("number of harmonics N")
    b.set_ylabel("largest error over the grid [-]")
    b.set_title(f"(b) error of the peaks; beyond the contact mode N^{study.settings['rate']:.2f}", fontsize=9)
    b.legend(fontsize=7, loc="lower left")
    un = summ[summ["model"] == "unsmoothed"]
    m3 = summ[summ["model"] == "Model III"]
    c.plot(un["harmonics"], un["folds"], "o-", color="tab:red", ms=4, label="analytical HBM, unsmoothed")
    c.plot(m3["harmonics"], m3["folds"], "s", color="tab:blue", ms=6, mfc="none", label=r"Model III, $\varepsilon_2$ = 1e-5 mm")
    c.axhline(len(study.frames["exact_folds"]), color="0.4", lw=2, alpha=0.6, label="exact branch")
    c.set_xlabel("number of harmonics N")
    c.set_ylabel("folds over [0.5, 1.5]")
    c.set_title("(c) folds of the branch", fontsize=9)
    c.legend(fontsize=7, loc="upper left")
    tm = study.frames.get("timing")
    if tm is not None and len(tm):
        for model, col, mk in (("unsmoothed", "tab:red", "o-"), ("Model III", "tab:blue", "s")):
            g = tm[tm["model"] == model]
            d.semilogy(g["harmonics"], g["seconds"], mk, color=col, ms=4, mfc="none" if mk == "s" else None,
                       label="analytical, unsmoothed" if model == "unsmoothed" else "sampled, Model III")
        e = tm[tm["model"] == "exact"]
        if len(e):
            d.axhline(float(e["seconds"].iloc[0]), color="0.4", lw=2, alpha=0.6, label="exact branch")
        d.legend(fontsize=7, loc="upper left")
    d.set_xlabel("number of harmonics N")
    d.set_ylabel("wall time of the sweep [s]")
    d.set_title("(d) cost (this build's machine)", fontsize=9)
    for ax in (b, c, d):
        ax.set_xticks(sorted(set(np.asarray(acc["harmonics"], dtype=int)) if ax is b else
                             sorted(set(np.asarray(summ["harmonics"], dtype=int)))), minor=False)
        if ax is b:
            ax.set_xticklabels([str(int(v)) for v in sorted(set(np.asarray(acc["harmonics"], dtype=int)))],
                               fontsize=7)
    fig.tight_layout()
    return fig
