"""The figures of the harmonic balance against the numerical simulation (Figs 8-12, the NS accuracy)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..studies import Study
from ._style import (
    MM,
    band_lines,
    for_the_page,
    legend,
    sweep_lines,
    use_book_style,
)

__all__ = ['fig08_hbm_vs_ns', 'fig09_time_histories', 'fig10_mesh_force', 'fig11_spectra_delta2', 'fig12_spectra_force', 'ns_accuracy']


def _pair_panels(study: Study, cols: list[tuple[str, str, str, float]], ylabel_units: list[str]) -> Figure:
    use_book_style()
    th = study.frames["time"]
    ws = study.settings["omega_bars"]
    fig, axes = plt.subplots(len(cols), len(ws), figsize=(5.5 * len(ws), 3.0 * len(cols)), squeeze=False)
    for j, w in enumerate(ws):
        d = th[th["omega_bar"] == w]
        t = d["t_s"].to_numpy() * 1e3
        for i, (ns_col, hb_col, name, scale) in enumerate(cols):
            ax = axes[i, j]
            ax.plot(t, d[ns_col] * scale, color="tab:blue", lw=1.4, label="NS")
            ax.plot(t, d[hb_col] * scale, color="tab:red", ls="--", lw=1.4, label="HBM")
            ax.set_ylabel(f"{name} [{ylabel_units[i]}]")
            ax.set_title(rf"$\bar\omega$ = {w}", fontsize=10)
        axes[-1, j].set_xlabel("t [ms]")
    legend(axes[0, 0])
    fig.tight_layout()
    return fig


def _spectrum_panels(study: Study, name: str, unit: str, scale: float) -> Figure:
    use_book_style()
    spec = study.frames["spectrum"]
    ws = study.settings["omega_bars"]
    fig, axes = plt.subplots(2, len(ws), figsize=(5.5 * len(ws), 5.5), squeeze=False)
    for j, w in enumerate(ws):
        d = spec[(spec["omega_bar"] == w) & (spec["harmonic"] >= 1)]
        k = d["harmonic"].to_numpy()
        si = study.settings["unit"]
        axes[0, j].plot(k, d[f"amp_ns_{si}"] * scale, "s-", color="tab:red", mfc="none", label="NS")
        axes[0, j].plot(k, d[f"amp_hbm_{si}"] * scale, "o-", color="tab:blue", mfc="none", label="HBM")
        axes[1, j].plot(k, d["phase_ns_rad"], "s-", color="tab:red", mfc="none")
        axes[1, j].plot(k, d["phase_hbm_rad"], "o-", color="tab:blue", mfc="none")
        axes[0, j].set_title(rf"{name}, $\bar\omega$ = {w}", fontsize=10)
        axes[0, j].set_ylabel(f"amplitude [{unit}]")
        axes[1, j].set_ylabel("phase [rad]")
        axes[1, j].set_xlabel("harmonic")
        axes[1, j].set_ylim(-np.pi * 1.05, np.pi * 1.05)
    legend(axes[0, 0])
    fig.tight_layout()
    return fig


@for_the_page
def fig08_hbm_vs_ns(study: Study) -> Figure:
    """Fig. 8: delta2 max/mean/min, HBM against NS (up and down).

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
    d = df[df["method"] == "HBM"]
    hb = d["case"].iloc[0]
    for col in ("delta2_max", "delta2_mean", "delta2_min"):
        sweep_lines(ax, d, col, "tab:blue", "-", label=hb if col == "delta2_max" else None)
    for direction, mk, c in (("up", "o", "tab:red"), ("down", "x", "tab:orange")):
        d = df[(df["method"] == "NS") & (df["direction"] == direction)]
        case = f"NS {direction}"
        for col in ("delta2_max", "delta2_mean", "delta2_min"):
            ax.plot(d["omega_bar"], d[col] * MM, mk, ms=3.5, mfc="none", color=c,
                    label=case if col == "delta2_max" else None)
    band_lines(ax, study.settings["b_m"])
    ax.set_xlabel(r"$\bar\omega$")
    ax.set_ylabel(r"$\delta_2$ max, mean, min [mm]")
    ax.set_title("Harmonic balance (Model III) against numerical simulation", fontsize=10)
    legend(ax)
    fig.tight_layout()
    return fig


@for_the_page
def fig09_time_histories(study: Study) -> Figure:
    """Fig. 9: delta1(t) and delta2(t), NS (solid) against HBM (dashed).

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    fig = _pair_panels(study, [("delta1_ns_rad", "delta1_hbm_rad", r"$\delta_1$", 1.0),
                               ("delta2_ns_m", "delta2_hbm_m", r"$\delta_2$", MM)], ["rad", "mm"])
    b2 = 0.5 * study.settings["b_m"] * MM
    for ax in fig.axes[len(study.settings["omega_bars"]):]:
        ax.axhline(b2, color="0.5", lw=0.8)
        ax.axhline(-b2, color="0.5", lw=0.8)
    return fig


@for_the_page
def fig10_mesh_force(study: Study) -> Figure:
    """Fig. 10: F_gu(t), NS (solid) against HBM (dashed).

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    return _pair_panels(study, [("F_ns_N", "F_hbm_N", r"$F_{gu}$", 1.0)], ["N"])


@for_the_page
def fig11_spectra_delta2(study: Study) -> Figure:
    """Fig. 11: harmonics of delta2, NS against HBM.

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    return _spectrum_panels(study, r"$\delta_2$", "mm", MM)


@for_the_page
def fig12_spectra_force(study: Study) -> Figure:
    """Fig. 12: harmonics of F_gu, NS against HBM.

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    return _spectrum_panels(study, r"$F_{gu}$", "N", 1.0)


@for_the_page
def ns_accuracy(study: Study) -> Figure:
    """Relative error of the NS extremes against the step (points per contact-mode period).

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
    tab = study.frames["refinement"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for w, mk in zip(tab["omega_bar"].unique(), ("o", "s", "^")):
        d = tab[tab["omega_bar"] == w]
        for col, ls in (("err_F_max", "-"), ("err_delta2_max", "--")):
            ax.loglog(d["points_per_mode"], np.abs(d[col]).clip(1e-12), ls, marker=mk,
                      label=rf"{col.replace('err_', '')}, $\bar\omega$ = {w}")
    ax.axhline(5e-3, color="0.4", lw=0.8, ls=":")
    ax.annotate("0.5 % target", (tab["points_per_mode"].min(), 5e-3), xytext=(2, 3),
                textcoords="offset points", fontsize=8)
    ax.set_xlabel("RK4 steps per period of the 4.2 kHz contact mode")
    ax.set_ylabel("|relative error|")
    legend(ax, fontsize=7)
    fig.tight_layout()
    return fig
