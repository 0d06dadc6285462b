"""The figures of the smoothing functions (Figs 3-6)."""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..studies import Study
from ._style import (
    COLORS,
    MM,
    STYLES,
    for_the_page,
    legend,
    use_book_style,
)

__all__ = ['fig03_unit_steps', 'fig04_model3_order', 'fig05_model3_eps2', 'fig06_model_comparison']


def _exact(ax, rho_m, F, label="exact (Eq. 4)"):
    ax.plot(rho_m * MM, F, color=COLORS["exact"], lw=3, alpha=0.6, label=label)


def _model3_panels(
    study: Study, labels: dict[str, str], xname: str, xunit_scale: float
) -> tuple[Figure, Axes]:
    use_book_style()
    curves, eps1 = study.frames["curves"], study.frames["eps1"]
    fig, (a, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    _exact(a, curves["rho_m"], curves["F_exact_N"])
    styles = [":", "-.", "--", "-"]
    for (col, lab), ls in zip(labels.items(), styles):
        a.plot(curves["rho_m"] * MM, curves[col], ls=ls, label=lab)
    a.set_xlabel(r"$\rho_u$ [mm]")
    a.set_ylabel(r"$F_{gu}$ [N]")
    a.set_title("(a) Model III near b/2")
    legend(a)
    bx.plot(eps1[xname] * xunit_scale, eps1["eps1_m"] * MM, "o-", color="k", ms=3)
    bx.set_ylabel(r"$\varepsilon_1$ [mm]")
    bx.set_title(r"(b) $\varepsilon_1 = (n-1)\,\varepsilon_2$")
    fig.tight_layout()
    return fig, bx


@for_the_page
def fig03_unit_steps(study: Study) -> Figure:
    """Fig. 3: U1 (tanh) and U2 (arctan).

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
    df = study.frames["curves"]
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(df["theta_r1_m"] * MM, df["U1"], color="tab:blue", label=r"$U_1$ (tanh)")
    ax.plot(df["theta_r1_m"] * MM, df["U2"], color="tab:red", ls=":", label=r"$U_2$ (arctan)")
    ax.set_xlabel(r"$\theta_{r1}$ [mm]")
    ax.set_ylabel("U [-]")
    ax.set_title(rf"Smoothed unit steps, $\sigma_g$ = {study.settings['sigma_per_m']:.0e} 1/m")
    legend(ax)
    fig.tight_layout()
    return fig


@for_the_page
def fig04_model3_order(study: Study) -> Figure:
    """Fig. 4: Model III for orders n (a) and eps1 against n (b).

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    labels = {f"F_n{n}_N": f"n = {n}" for n in study.settings["n_values"]}
    fig, bx = _model3_panels(study, labels, "n", 1.0)
    bx.set_xlabel("order n")
    fig.suptitle(rf"Model III, $\varepsilon_2$ = {study.settings['eps2_m'] * MM:g} mm")
    fig.tight_layout()
    return fig


@for_the_page
def fig05_model3_eps2(study: Study) -> Figure:
    """Fig. 5: Model III for several eps2 (a) and eps1 against eps2 (b).

    Parameters
    ----------
    study : Study
        The study to draw, as its chapter computed it (or rebuilt from its results files).

    Returns
    -------
    Figure
        The figure, fitted to the page (:func:`~driveline.plotting.fit_page`).
    """
    labels = {
        f"F_eps2_{e:.0e}_N": rf"$\varepsilon_2$ = {e * MM:g} mm" for e in study.settings["eps2_values_m"]
    }
    fig, bx = _model3_panels(study, labels, "eps2_m", MM)
    bx.set_xlabel(r"$\varepsilon_2$ [mm]")
    bx.set_xscale("log")
    bx.set_yscale("log")
    fig.suptitle(f"Model III, n = {study.settings['n']}")
    fig.tight_layout()
    return fig


@for_the_page
def fig06_model_comparison(study: Study) -> Figure:
    """Fig. 6: Models I, II, III; rows: each sigma; columns: full range, -b/2, +b/2.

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
    sigmas = study.settings["sigmas_per_m"]
    fig, axes = plt.subplots(len(sigmas), 3, figsize=(6, 2.5 * len(sigmas) + 0.9), squeeze=False,
                             layout="constrained")
    titles = {"full": "(a) whole range", "left": "(b) near $-b/2$", "right": "(c) near $+b/2$"}
    half_b = study.settings["b_m"] / 2
    # zoom panels: x as the distance from the contact point, in micrometres
    xmap = {
        "full": (lambda r: r * MM, r"$\rho_u$ [mm]"),
        "left": (lambda r: (r + half_b) * 1e6, r"$\rho_u + b/2$ [$\mu$m]"),
        "right": (lambda r: (r - half_b) * 1e6, r"$\rho_u - b/2$ [$\mu$m]"),
    }
    for row, s in zip(axes, sigmas):
        for ax, key in zip(row, ("full", "left", "right")):
            df = study.frames[key]
            fx, xlabel = xmap[key]
            x = fx(df["rho_m"])
            ax.plot(x, df["F_exact_N"], color=COLORS["exact"], lw=3, alpha=0.6, label="exact (Eq. 4)")
            ax.plot(x, df[f"F_I_s{s:.0e}_N"], ls=STYLES["I"], color=COLORS["I"], label="Model I")
            ax.plot(x, df[f"F_II_s{s:.0e}_N"], ls=STYLES["II"], color=COLORS["II"], label="Model II")
            ax.plot(x, df["F_III_N"], ls=STYLES["III"], color=COLORS["III"], label="Model III")
            if ax in axes[0]:
                ax.set_title(titles[key], fontsize=9)
            ax.set_xlabel(xlabel)
        row[0].set_ylabel(f"$\\sigma_g$ = {s:.0e} 1/m\n" + r"$F_{gu}$ [N]")
        for ax in row[1:]:
            ax.set_ylim(-12, 12)
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncol=4)
    fig.suptitle(
        rf"Models I, II ($\sigma_g$ by row) and III ($\varepsilon_2$ = {study.settings['eps2_m'] * MM:g} mm, "
        f"n = {study.settings['n']})",
        fontsize=10,
    )
    return fig
