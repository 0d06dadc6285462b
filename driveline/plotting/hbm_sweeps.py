"""The figures of the harmonic balance sweeps (Figs 7 and 13)."""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from ..studies import Study
from ._style import (
    COLORS,
    MM,
    STYLES,
    band_lines,
    for_the_page,
    legend,
    sweep_lines,
    use_book_style,
)

__all__ = ['fig07_model_sweeps', 'fig13_eps2_effect']


@for_the_page
def fig07_model_sweeps(study: Study) -> Figure:
    """Fig. 7: delta2 max/mean/min against omega_bar for Models I, II, III.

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
    df = study.frames["sweep"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for key in ("I", "II", "III"):
        d = df[df["model"] == key]
        for col in ("delta2_max", "delta2_mean", "delta2_min"):
            sweep_lines(ax, d, col, COLORS[key], STYLES[key], label=f"Model {key}" if col == "delta2_max" else None)
    band_lines(ax, study.settings["b_m"])
    ax.set_xlabel(r"$\bar\omega$")
    ax.set_ylabel(r"$\delta_2$ max, mean, min [mm]")
    ax.set_title(f"HBM, N = {study.settings['harmonics']} (thin dotted: unstable by Hill's method)",
                 fontsize=10)
    legend(ax)
    fig.tight_layout()
    return fig


@for_the_page
def fig13_eps2_effect(study: Study) -> Figure:
    """Fig. 13: (a) delta2 max/mean/min and (b) RMS for several eps2.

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
    df = study.frames["sweep"]
    fig, (a, bx) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    colors = ["tab:blue", "tab:red", "black"]
    styles = ["-", ":", "--"]
    for e, c, ls in zip(df["eps2_m"].unique(), colors, styles):
        d = df[df["eps2_m"] == e]
        label = rf"$\varepsilon_2$ = {e * MM:g} mm"
        for col in ("delta2_max", "delta2_mean", "delta2_min"):
            sweep_lines(a, d, col, c, ls, label=label if col == "delta2_max" else None)
        sweep_lines(bx, d, "delta2_rms", c, ls, label=label)
    band_lines(a, study.settings["b_m"])
    a.set_title(r"(a) $\delta_2$ max, mean, min", fontsize=10)
    bx.set_title(r"(b) $\delta_2$ RMS", fontsize=10)
    for ax in (a, bx):
        ax.set_xlabel(r"$\bar\omega$")
        ax.set_ylabel("[mm]")
    # below the panels: neither has an empty corner
    fig.legend(*bx.get_legend_handles_labels(), loc="outside lower center", ncol=3)
    return fig
