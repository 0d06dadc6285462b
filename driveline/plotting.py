"""The book's figure style, and functions that draw a study's results.

Plotting never computes: every function takes a :class:`driveline.studies.Study`
(or its frames) and draws. Displacements are shown in mm and forces in N, as
in the paper; the data stay in SI.

Every figure is drawn for the page: a figure wider than :data:`PAGE_WIDTH`
is fitted to it (its fonts keep their size, so they read at the page's
scale instead of shrinking with the image), and in a notebook figures are
shown as 2x PNGs, crisp on a high-resolution screen. The browser test checks
each figure's rendered width against the book's content width.
"""

from __future__ import annotations

import functools
import inspect

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .studies import Study
from .tables import table

__all__ = ["use_book_style", "show_claims", "fig02", "fig03", "fig04", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10",
           "fig11", "fig12", "fig13", "fig14",
           "ns_accuracy", "table3_map", "table3_sigma", "table4", "why", "exact_sweep", "convergence", "effect", "rattle_map"]

MM = 1e3  # m -> mm

#: the width of the book's content column [in] at the figures' dpi (676 px at 110 dpi, less a margin)
PAGE_WIDTH = 6.0
DPI = 110

COLORS = {"I": "tab:blue", "II": "black", "III": "tab:red", "exact": "0.6"}
STYLES = {"I": ":", "II": "--", "III": "-."}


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
    """
    w, h = fig.get_size_inches()
    if w > width * 1.001:
        s = width / w
        fig.set_size_inches(width, max(h * s ** 0.25, min(h, 2.8)))
        _fit_titles(fig)
        _relayout(fig)
    # the saved image is the tight box of everything drawn (a legend outside the axes widens it)
    for _ in range(3):
        tight = fig.get_tightbbox(fig.canvas.get_renderer()).width
        if tight <= width * 1.001:
            break
        w, h = fig.get_size_inches()
        fig.set_size_inches(w - (tight - width) - 0.02, h)
        _relayout(fig)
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


def _for_the_page(fn):
    """Decorate a drawing function: its figure fitted to the page (:func:`fit_page`)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return fit_page(fn(*args, **kwargs))
    return wrapper


def show_claims(claims: pd.DataFrame):
    """The "paper vs this book" table, with the status coloured."""
    colours = {"reproduced": "#d4edda", "differs": "#f8d7da", "not reproducible": "#fff3cd",
               "confirmed": "#d4edda", "refuted": "#f8d7da"}
    cols = ["where", "statement", "paper", "ours", "tolerance", "status", "note"]
    t = claims[cols].astype(str).replace({"nan": "", "None": ""})
    return table(t, colours={"status": colours}, max_columns=len(cols))


def _exact(ax, rho_m, F, label="exact (Eq. 4)"):
    ax.plot(rho_m * MM, F, color=COLORS["exact"], lw=3, alpha=0.6, label=label)


def fig02(study: Study) -> Figure:
    """Fig. 2b: the expected (exact) mesh force against rho."""
    use_book_style()
    df = study.frames["force"]
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(df["rho_m"] * MM, df["F_N"] / 1e3, color="k")
    b2 = study.settings["b_m"] / 2 * MM
    for x in (-b2, b2):
        ax.axvline(x, color="0.5", ls=":", lw=1)
    ax.annotate("no contact", (0, 0), xytext=(0, 4), textcoords="offset points", ha="center")
    ax.set_xlabel(r"$\rho_u$ [mm]")
    ax.set_ylabel(r"$F_{gu}$ [kN]")
    ax.set_title(r"Exact backlash force, $k_g\,\delta(\rho_u)$ (Eq. 4)")
    fig.tight_layout()
    return fig


def fig03(study: Study) -> Figure:
    """Fig. 3: U1 (tanh) and U2 (arctan)."""
    use_book_style()
    df = study.frames["curves"]
    fig, ax = plt.subplots(figsize=(5.5, 3.5))
    ax.plot(df["theta_r1_m"] * MM, df["U1"], color="tab:blue", label=r"$U_1$ (tanh)")
    ax.plot(df["theta_r1_m"] * MM, df["U2"], color="tab:red", ls=":", label=r"$U_2$ (arctan)")
    ax.set_xlabel(r"$\theta_{r1}$ [mm]")
    ax.set_ylabel("U [-]")
    ax.set_title(rf"Smoothed unit steps, $\sigma_g$ = {study.settings['sigma_per_m']:.0e} 1/m")
    ax.legend()
    fig.tight_layout()
    return fig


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
    a.legend()
    bx.plot(eps1[xname] * xunit_scale, eps1["eps1_m"] * MM, "o-", color="k", ms=3)
    bx.set_ylabel(r"$\varepsilon_1$ [mm]")
    bx.set_title(r"(b) $\varepsilon_1 = (n-1)\,\varepsilon_2$")
    fig.tight_layout()
    return fig, bx


def fig04(study: Study) -> Figure:
    """Fig. 4: Model III for orders n (a) and eps1 against n (b)."""
    labels = {f"F_n{n}_N": f"n = {n}" for n in study.settings["n_values"]}
    fig, bx = _model3_panels(study, labels, "n", 1.0)
    bx.set_xlabel("order n")
    fig.suptitle(rf"Model III, $\varepsilon_2$ = {study.settings['eps2_m'] * MM:g} mm", y=1.02)
    return fig


def fig05(study: Study) -> Figure:
    """Fig. 5: Model III for several eps2 (a) and eps1 against eps2 (b)."""
    labels = {
        f"F_eps2_{e:.0e}_N": rf"$\varepsilon_2$ = {e * MM:g} mm" for e in study.settings["eps2_values_m"]
    }
    fig, bx = _model3_panels(study, labels, "eps2_m", MM)
    bx.set_xlabel(r"$\varepsilon_2$ [mm]")
    bx.set_xscale("log")
    bx.set_yscale("log")
    fig.suptitle(f"Model III, n = {study.settings['n']}", y=1.02)
    return fig


def fig06(study: Study) -> Figure:
    """Fig. 6: Models I, II, III; rows: each sigma; columns: full range, -b/2, +b/2."""
    use_book_style()
    sigmas = study.settings["sigmas_per_m"]
    fig, axes = plt.subplots(len(sigmas), 3, figsize=(12, 3.4 * len(sigmas)), squeeze=False)
    titles = {"full": "(a) whole range", "left": "(b) near -b/2", "right": "(c) near +b/2"}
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
            ax.set_title(f"{titles[key]}, sigma = {s:.0e} 1/m", fontsize=9)
            ax.set_xlabel(xlabel)
        row[0].set_ylabel(r"$F_{gu}$ [N]")
        for ax in row[1:]:
            ax.set_ylim(-12, 12)
    axes[0, 0].legend(loc="upper left")
    fig.suptitle(
        rf"Models I, II (sigma as marked) and III ($\varepsilon_2$ = {study.settings['eps2_m'] * MM:g} mm, "
        f"n = {study.settings['n']})",
        y=1.0,
    )
    fig.tight_layout()
    return fig


def _sweep_lines(ax, df: pd.DataFrame, col: str, color, ls, label=None, scale=MM) -> None:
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


def _band_lines(ax, b_m: float) -> None:
    for yv in (0.5 * b_m * MM, -0.5 * b_m * MM):
        ax.axhline(yv, color="0.5", lw=0.8, ls="-", alpha=0.6)


def fig07(study: Study) -> Figure:
    """Fig. 7: delta2 max/mean/min against omega_bar for Models I, II, III."""
    use_book_style()
    df = study.frames["sweep"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for key in ("I", "II", "III"):
        d = df[df["model"] == key]
        for col in ("delta2_max", "delta2_mean", "delta2_min"):
            _sweep_lines(ax, d, col, COLORS[key], STYLES[key], label=f"Model {key}" if col == "delta2_max" else None)
    _band_lines(ax, study.settings["b_m"])
    ax.set_xlabel(r"$\bar\omega$")
    ax.set_ylabel(r"$\delta_2$ max, mean, min [mm]")
    ax.set_title(f"HBM, N = {study.settings['harmonics']} (thin dotted: unstable by Hill's method)",
                 fontsize=10)
    ax.legend(loc="lower left")
    fig.tight_layout()
    return fig


def fig13(study: Study) -> Figure:
    """Fig. 13: (a) delta2 max/mean/min and (b) RMS for several eps2."""
    use_book_style()
    df = study.frames["sweep"]
    fig, (a, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    colors = ["tab:blue", "tab:red", "black"]
    styles = ["-", ":", "--"]
    for e, c, ls in zip(df["eps2_m"].unique(), colors, styles):
        d = df[df["eps2_m"] == e]
        label = rf"$\varepsilon_2$ = {e * MM:g} mm"
        for col in ("delta2_max", "delta2_mean", "delta2_min"):
            _sweep_lines(a, d, col, c, ls, label=label if col == "delta2_max" else None)
        _sweep_lines(bx, d, "delta2_rms", c, ls, label=label)
    _band_lines(a, study.settings["b_m"])
    a.set_title(r"(a) $\delta_2$ max, mean, min", fontsize=10)
    bx.set_title(r"(b) $\delta_2$ RMS", fontsize=10)
    for ax in (a, bx):
        ax.set_xlabel(r"$\bar\omega$")
        ax.set_ylabel("[mm]")
    a.legend(loc="lower left")
    fig.tight_layout()
    return fig


def fig08(study: Study) -> Figure:
    """Fig. 8: delta2 max/mean/min, HBM against NS (up and down)."""
    use_book_style()
    df = study.frames["sweep"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    d = df[df["method"] == "HBM"]
    hb = d["case"].iloc[0]
    for col in ("delta2_max", "delta2_mean", "delta2_min"):
        _sweep_lines(ax, d, col, "tab:blue", "-", label=hb if col == "delta2_max" else None)
    for direction, mk, c in (("up", "o", "tab:red"), ("down", "x", "tab:orange")):
        d = df[(df["method"] == "NS") & (df["direction"] == direction)]
        case = f"NS {direction}"
        for col in ("delta2_max", "delta2_mean", "delta2_min"):
            ax.plot(d["omega_bar"], d[col] * MM, mk, ms=3.5, mfc="none", color=c,
                    label=case if col == "delta2_max" else None)
    _band_lines(ax, study.settings["b_m"])
    ax.set_xlabel(r"$\bar\omega$")
    ax.set_ylabel(r"$\delta_2$ max, mean, min [mm]")
    ax.set_title("Harmonic balance (Model III) against numerical simulation", fontsize=10)
    ax.legend(loc="lower left")
    fig.tight_layout()
    return fig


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
    axes[0, 0].legend(loc="best")
    fig.tight_layout()
    return fig


def fig09(study: Study) -> Figure:
    """Fig. 9: delta1(t) and delta2(t), NS (solid) against HBM (dashed)."""
    fig = _pair_panels(study, [("delta1_ns_rad", "delta1_hbm_rad", r"$\delta_1$", 1.0),
                               ("delta2_ns_m", "delta2_hbm_m", r"$\delta_2$", MM)], ["rad", "mm"])
    b2 = 0.5 * study.settings["b_m"] * MM
    for ax in fig.axes[len(study.settings["omega_bars"]):]:
        ax.axhline(b2, color="0.5", lw=0.8)
        ax.axhline(-b2, color="0.5", lw=0.8)
    return fig


def fig10(study: Study) -> Figure:
    """Fig. 10: F_gu(t), NS (solid) against HBM (dashed)."""
    return _pair_panels(study, [("F_ns_N", "F_hbm_N", r"$F_{gu}$", 1.0)], ["N"])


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
    axes[0, 0].legend()
    fig.tight_layout()
    return fig


def fig11(study: Study) -> Figure:
    """Fig. 11: harmonics of delta2, NS against HBM."""
    return _spectrum_panels(study, r"$\delta_2$", "mm", MM)


def fig12(study: Study) -> Figure:
    """Fig. 12: harmonics of F_gu, NS against HBM."""
    return _spectrum_panels(study, r"$F_{gu}$", "N", 1.0)


def ns_accuracy(study: Study) -> Figure:
    """Relative error of the NS extremes against the step (points per contact-mode period)."""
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
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _min_eps2_panel(ax, tab: pd.DataFrame, natural: list[str], n: int, b_m: float) -> None:
    """Smallest feasible eps2 [mm] against N: the natural-stepping settings as a band, the others as
    lines, the paper's Table 4, and Model III's validity limit."""
    Ns = sorted(tab["harmonics"].unique())
    nat = tab[tab["procedure"].isin(natural)].pivot_table(index="harmonics", columns="procedure",
                                                           values="eps2_min_m")
    ax.fill_between(nat.index, nat.min(axis=1) * MM, nat.max(axis=1) * MM, color="tab:blue", alpha=0.25,
                    label="natural stepping (range over the settings)")
    for proc, d in nat.items():
        ax.plot(nat.index, d * MM, "-", color="tab:blue", lw=0.8, alpha=0.7)
    styles = {"restart": ("tab:green", "^-"), "arclength": ("tab:purple", "v-")}
    for fam, (c, mk) in styles.items():
        d = tab[tab["family"] == fam].sort_values("harmonics")
        if len(d):
            ax.plot(d["harmonics"], d["eps2_min_m"] * MM, mk, color=c, label=d["procedure"].iloc[0])
    paper = tab.drop_duplicates("harmonics").sort_values("harmonics")
    ax.plot(paper["harmonics"], paper["paper_eps2_m"] * MM, "s", color="tab:red", ms=8, mfc="none", mew=2,
            label="paper, Table 4")
    limit = float(tab["limit_n20_m"].iloc[0])   # the study's ModelIII.eps2_limit(b, n)
    ax.axhline(limit * MM, color="0.3", ls="--", lw=1)
    ax.annotate(f"Model III's limit for n = {n}: (n-1) $\\varepsilon_2$ < b/2", (Ns[0], limit * MM),
                xytext=(2, 3), textcoords="offset points", fontsize=8)
    ax.set_yscale("log")
    ax.set_xticks(Ns)
    ax.set_xlabel("number of harmonics N")
    ax.set_ylabel(r"smallest feasible $\varepsilon_2$ [mm]")
    ax.legend(fontsize=7, loc="lower right")


def fig14(study: Study) -> Figure:
    """Fig. 14: (a) delta1 max/mean/min of each N at its Table 4 eps2, with the NS;
    (b) the smallest feasible eps2 against N."""
    use_book_style()
    df = study.frames["sweep"]
    fig, (a, bx) = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [1.6, 1]})
    colors = {6: "tab:blue", 8: "tab:red", 10: "black", 12: "tab:green"}
    styles = {6: "-", 8: ":", 10: "--", 12: "-."}
    for N in sorted(df["harmonics"].unique()):
        d = df[df["harmonics"] == N]
        for col in ("delta1_max", "delta1_mean", "delta1_min"):
            _sweep_lines(a, d, col, colors.get(N, "0.4"), styles.get(N, "-"), scale=1.0,
                         label=d["case"].iloc[0] if col == "delta1_max" else None)
    ns_sweep = study.objects.get("ns")
    if ns_sweep is not None:
        nd = ns_sweep.to_frame()
        for col in ("delta1_max", "delta1_mean", "delta1_min"):
            a.plot(nd["omega_bar"], nd[col], "o", ms=2.5, mfc="none", color="0.5",
                   label="NS (eps2 = 1e-5 mm)" if col == "delta1_max" else None)
    a.set_xlabel(r"$\bar\omega$")
    a.set_ylabel(r"$\delta_1$ max, mean, min [rad]")
    a.set_title("(a) each N at the paper's Table 4 $\\varepsilon_2$", fontsize=10)
    a.legend(fontsize=7)
    _min_eps2_panel(bx, study.frames["min_eps2"], study.settings["natural"], study.settings["n"],
                    study.settings["b_m"])
    bx.set_title("(b) smallest feasible $\\varepsilon_2$ (Table 4)", fontsize=10)
    fig.tight_layout()
    return fig


def table4(study: Study) -> Figure:
    """Table 4 as a figure: the smallest feasible eps2 against N for every procedure family."""
    use_book_style()
    fig, ax = plt.subplots(figsize=(7, 4.6))
    _min_eps2_panel(ax, study.frames["min_eps2"], study.settings["natural"], study.settings["n"],
                    study.settings["b_m"])
    fig.tight_layout()
    return fig


def table3_map(study: Study) -> Figure:
    """The procedure map: one panel per setting family; rows the procedures, columns model and N;
    green accomplished, red not; a black frame where the cell differs from the paper's Table 3."""
    use_book_style()
    from .studies.feasibility_study import paper_table3

    mp = study.frames["map"]
    paper_sigma = mp.loc[mp["model"] == "I", "sigma_per_m"].max()
    mp = mp[mp["sigma_per_m"].isna() | (mp["sigma_per_m"] == paper_sigma)]
    Ns = sorted(mp["harmonics"].unique())
    variants = ["I", "II", "III at Table 4", "III"]
    paper = paper_table3()
    fams = list(dict.fromkeys(mp["family"]))
    heights = [mp[mp["family"] == f]["procedure"].nunique() for f in fams]
    fig, axes = plt.subplots(len(fams), 1, figsize=(11, 0.55 * sum(heights) + 1.6 * len(fams)),
                             gridspec_kw={"height_ratios": heights}, squeeze=False)
    for ax, fam in zip(axes[:, 0], fams):
        d = mp[mp["family"] == fam]
        procs = list(dict.fromkeys(d["procedure"]))
        grid = np.full((len(procs), len(variants) * len(Ns)), np.nan)
        for r in d.itertuples():
            grid[procs.index(r.procedure), variants.index(r.model) * len(Ns) + Ns.index(r.harmonics)] = r.accomplished
        ax.imshow(grid, cmap=matplotlib.colors.ListedColormap(["#f4b6b6", "#b9e4b9"]), vmin=0, vmax=1,
                  aspect="auto")
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                if np.isnan(grid[i, j]):
                    continue
                m, N = variants[j // len(Ns)], Ns[j % len(Ns)]
                ax.text(j, i, "O" if grid[i, j] else "x", ha="center", va="center", fontsize=9)
                key = {"I": "I", "II": "II", "III at Table 4": "III"}.get(m)
                if key and bool(grid[i, j]) != paper.get((key, N)):
                    ax.add_patch(matplotlib.patches.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, lw=1.8,
                                                              ec="black"))
        ax.set_yticks(range(len(procs)), procs, fontsize=8)
        ax.set_xticks(range(grid.shape[1]), [str(N) for _ in variants for N in Ns], fontsize=8)
        for k in range(1, len(variants)):
            ax.axvline(k * len(Ns) - 0.5, color="white", lw=3)
        ax.set_title(f"{fam}", fontsize=9, loc="left")
        ax.grid(False)
    top = axes[0, 0]
    for k, m in enumerate(variants):
        label = {"I": "Model I", "II": "Model II", "III at Table 4": "Model III, Table 4 $\\varepsilon_2$",
                 "III": "Model III, $\\varepsilon_2$ = 1e-5 mm"}[m]
        top.text(k * len(Ns) + (len(Ns) - 1) / 2, -0.9, label, ha="center", va="bottom", fontsize=9)
    axes[-1, 0].set_xlabel("number of harmonics N (framed: differs from the paper's Table 3)")
    fig.tight_layout()
    return fig


def table3_sigma(study: Study) -> Figure:
    """Models I and II at three sigma_g: how many natural-stepping settings accomplish each N."""
    use_book_style()
    mp = study.frames["map"]
    nat = mp[mp["procedure"].isin(study.settings["natural"]) & mp["model"].isin(["I", "II"])]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for ax, m in zip(axes, ("I", "II")):
        d = nat[nat["model"] == m].pivot_table(index="harmonics", columns="sigma_per_m", values="accomplished",
                                                aggfunc="sum")
        for k, (sg, col) in enumerate(d.items()):
            ax.bar(np.arange(len(d)) + 0.25 * (k - 1), col, width=0.25, label=f"$\\sigma_g$ = {sg:.0e} 1/m")
        ax.set_xticks(range(len(d)), [str(N) for N in d.index])
        ax.set_xlabel("number of harmonics N")
        ax.set_title(f"Model {m}", fontsize=10)
    axes[0].set_ylabel(f"settings accomplished (of {len(study.settings['natural'])})")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def why(study: Study) -> Figure:
    """The branch of Model III with its folds and grazing events (N as in the study), and delta2(t) at a fold."""
    use_book_style()
    df, folds, graz = study.frames["sweep"], study.frames["folds"], study.frames["grazing"]
    fails = study.frames["failures"]
    Ns = study.settings["figure_harmonics"]
    fig = plt.figure(figsize=(10, 3.3 * (len(Ns) + 1)))
    gs = fig.add_gridspec(len(Ns) + 1, 2)
    axes = [fig.add_subplot(gs[i, :]) for i in range(len(Ns))]
    for ax, N in zip(axes, Ns):
        d = df[df["harmonics"] == N]
        _sweep_lines(ax, d, "delta2_min", "tab:blue", "-", label=r"$\delta_{2,\min}$ (HBM branch)")
        f = folds[folds["harmonics"] == N]
        ax.plot(f["omega_bar"], f["delta2_min"] * MM, "k|", ms=14, mew=1.5, label="folds")
        g = graz[graz["harmonics"] == N]
        for w in g["omega_bar"]:
            ax.axvline(w, color="tab:orange", lw=0.8, alpha=0.8)
        for r in fails[fails["harmonics"] == N].itertuples():
            ax.axvline(r.omega_bar_failed, color="tab:red", ls="--", lw=1.2)
        ax.plot([], [], color="tab:orange", lw=0.8, label="grazing events")
        ax.plot([], [], color="tab:red", ls="--", label="natural stepping stops")
        _band_lines(ax, study.settings["b_m"])
        ax.set_xlim(0.7, 1.25)
        ax.set_ylabel(r"$\delta_{2,\min}$ [mm]")
        ax.set_title(f"N = {N}", fontsize=10)
        ax.legend(fontsize=7, loc="lower left")
    axes[-1].set_xlabel(r"$\bar\omega$")
    at = study.frames["at_fold"]
    if len(at):
        full, zoom = fig.add_subplot(gs[-1, 0]), fig.add_subplot(gs[-1, 1])
        t = at["t_s"].to_numpy() * 1e3
        d2 = at["delta2_m"].to_numpy()
        h, B1, B2 = 0.5 * study.settings["b_m"], study.settings["B1_m"], study.settings["B2_m"]
        full.plot(t, d2 * MM, color="tab:blue")
        for sgn in (1, -1):
            full.axhline(sgn * h * MM, color="0.4", lw=0.8)
        full.set_title(rf"(a) $\delta_2(t)$ at the fold $\bar\omega$ = {at['omega_bar'].iloc[0]:.5f}, "
                       f"N = {Ns[0]}", fontsize=10)
        full.set_xlabel("t [ms]")
        full.set_ylabel(r"$\delta_2$ [mm]")
        # the back-flank contact, in micrometres from -b/2, against the smoothing zone [-B2, -B1]
        near = np.abs(d2 + h) < 3 * (B2 - B1)
        zoom.plot(t[near], (d2[near] + h) * 1e6, ".", ms=2, color="tab:blue")
        for y, lab, ls in ((h - B1, "$-B_1$", ":"), (0.0, "$-b/2$", "-"), (h - B2, "$-B_2$", "--")):
            zoom.axhline(y * 1e6, color="0.3", lw=0.9, ls=ls)
            zoom.annotate(lab, (t[near].max() if near.any() else 0, y * 1e6), xytext=(3, 0),
                          textcoords="offset points", fontsize=8, va="center")
        zoom.set_title(r"(b) on the back flank: $\delta_2 + b/2$ against the smoothing zone", fontsize=10)
        zoom.set_xlabel("t [ms]")
        zoom.set_ylabel(r"$\delta_2 + b/2$ [$\mu$m]")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------------------------
# Beyond the paper: the exact backlash and the effect of each smoothing


def exact_sweep(study: Study, smoothed: pd.DataFrame | None = None) -> Figure:
    """The exact backlash swept up (line) and down (markers): delta2 and F_gu extremes against omega_bar;
    ``smoothed``, a sweep table, is drawn beneath it (broad grey) when given."""
    use_book_style()
    df = study.frames["sweep"]
    fig, (a, bx) = plt.subplots(1, 2, figsize=(12, 4.4))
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
        ax.legend(fontsize=8, loc="lower left" if unit == "mm" else "upper left")
    _band_lines(a, study.settings["b_m"])
    a.set_title("(a) relative displacement of the unloaded gears", fontsize=10)
    bx.set_title("(b) mesh force", fontsize=10)
    fig.tight_layout()
    return fig


def _slope_label(ax, x, y, order, color):
    ok = np.isfinite(y) & (y > 0)
    if ok.sum() >= 2:
        i = np.nonzero(ok)[0][len(np.nonzero(ok)[0]) // 2]
        ax.annotate(f"order {order:.2f}", (x[i], y[i]), textcoords="offset points", xytext=(6, -12),
                    fontsize=7, color=color)


def convergence(study: Study) -> Figure:
    """(a) Model III's NS error against eps2, (b) Models I, II's against 1/sigma_g, log-log, with the
    observed orders; (c) the HBM of the exact law against N, with the best an N-term series can do."""
    use_book_style()
    ns, orders, hb = study.frames["ns"], study.frames["orders"], study.frames["hbm_exact"]
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.3))
    marks = {w: m for w, m in zip(sorted(ns["omega_bar"].unique()), ("o", "s", "^", "v"))}
    for ax, models, xl in ((axes[0], ("III",), r"$\varepsilon_2$ [mm]"),
                           (axes[1], ("I", "II"), r"$1/\sigma_g$ [mm]")):
        for m in models:
            for w, mk in marks.items():
                d = ns[(ns["model"] == m) & (ns["omega_bar"] == w)].sort_values("value")
                x = (d["value"] if m == "III" else 1.0 / d["value"]).to_numpy() * MM
                y = d["err_delta2_min"].to_numpy()
                ax.loglog(x, y, marker=mk, ms=4, color=COLORS[m], ls=STYLES[m],
                          label=f"Model {m}, $\\bar\\omega$ = {w:g}")
                o = orders[(orders["model"] == m) & (orders["omega_bar"] == w)]["order_delta2_min"]
                if len(o):
                    _slope_label(ax, x, y, float(o.iloc[0]), COLORS[m])
        ax.set_xlabel(xl)
        ax.set_ylabel(r"$|\delta_{2,\min} - \delta_{2,\min}^{exact}|$ / (b/2)")
        ax.legend(fontsize=7)
    axes[0].set_title("(a) NS of Model III as $\\varepsilon_2 \\to 0$", fontsize=10)
    axes[1].set_title("(b) NS of Models I, II as $\\sigma_g \\to \\infty$", fontsize=10)
    c = axes[2]
    ok = hb[hb["success"]]
    c.loglog(ok["harmonics"], ok["rms_delta2_rel"], "o-", color="tab:blue", label="HBM of the exact law")
    c.loglog(hb["harmonics"], hb["rms_truncation_delta2_rel"], "--", color="0.5",
             label="the exact orbit's own N-term series")
    bad = hb[~hb["success"]]
    if len(bad):
        floor = float(np.nanmin(hb["rms_truncation_delta2_rel"])) * 0.5
        c.loglog(bad["harmonics"], np.full(len(bad), floor), "x", color="tab:red", ms=7,
                 label="no convergence")
    c.axvline(study.settings["contact_harmonic"], color="0.6", lw=0.8)
    c.annotate("contact mode", (study.settings["contact_harmonic"], c.get_ylim()[1]), fontsize=7,
               rotation=90, va="top", ha="right", color="0.4")
    c.set_xlabel("harmonics N")
    c.set_ylabel(r"RMS of $\delta_2(t) - \delta_2^{exact}(t)$ / (b/2)")
    c.set_title(f"(c) HBM, no smoothing, $\\bar\\omega$ = {study.settings['hbm_omega_bar']:g}", fontsize=10)
    c.legend(fontsize=7)
    fig.tight_layout()
    return fig


def effect(study: Study, timing: pd.DataFrame | None = None, limit: float = 0.01) -> Figure:
    """(a) Accuracy against cost: the largest error of the delta2 and F_gu peaks of every setting and
    method against its sweep's time (``timing``, this run's), the cheapest within ``limit`` of the
    peaks and the band edges ringed; (b) the error along omega_bar for Model III at the paper's eps2."""
    use_book_style()
    acc, prof = study.frames["accuracy"], study.frames["profiles"]
    tim = timing if timing is not None else study.frames.get("timing")
    fig, (a, bx) = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [1.15, 1]})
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
        a.annotate(f"cheapest within {limit:.0%}: {g['method']}, Model {g['model']} "
                   f"({g['setting']} {g['value']:g})", (g["seconds"], g["err_peaks"]),
                   textcoords="offset points", xytext=(-10, -22), fontsize=7, ha="center", color="tab:green")
    a.set_xlabel("time of the sweep [s] (this machine, this run)")
    a.set_ylabel(r"largest error of the $\delta_2$, $F_{gu}$ peaks (relative)")
    a.set_title("(a) accuracy against cost, against the exact solution", fontsize=10)
    a.legend(fontsize=7, ncol=2, loc="lower left")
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
    bx.legend(fontsize=7, ncol=1, loc="center right")
    fig.tight_layout()
    return fig


REGIME_COLORS = {"no-impact": "#dfe7ee", "single-sided": "#f4a259", "double-sided": "#c0392b"}


def rattle_map(frame: pd.DataFrame, x: str = "omega_bar", y: str | None = None,
               points: list[tuple[float, float, str]] | None = None, title: str = "") -> Figure:
    """A rattle map: the impact regime of every grid point (colours) and the rattle index (contours, W);
    one panel per value of the third axis when the map varies both the amplitude and the mean torque.
    A point without a steady state (regime ``"failed"``) is drawn as a hatched cell.

    ``points``: (x, y, label) markers such as the paper's operating points.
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
    fig, axes = plt.subplots(1, len(panels), figsize=(6.2 * len(panels), 4.6), squeeze=False)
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
            for k, r in enumerate(bad.itertuples()):
                i, j = np.searchsorted(ys, getattr(r, y)), np.searchsorted(xs, getattr(r, x))
                ax.add_patch(mpatches.Rectangle((ex[j], ey[i]), ex[j + 1] - ex[j], ey[i + 1] - ey[i], fill=False,
                                                hatch="////", edgecolor="0.35", lw=0.0,
                                                label="failed (no steady state)" if k == 0 else None))
        pos = RI[np.isfinite(RI) & (RI > 0)]
        if pos.size and len(xs) > 1 and len(ys) > 1:
            # three decades below the largest: lower levels only trace the edge of the impact region
            top = np.floor(np.log10(pos.max()))
            levels = 10.0 ** np.arange(max(top - 2, np.floor(np.log10(pos.min()))), top + 1)
            cs = ax.contour(xs, ys, np.where(np.isfinite(RI), RI, 0.0), levels=levels, colors="k", linewidths=0.7)
            ax.clabel(cs, fmt=lambda v: f"{v:g} W", fontsize=7)
        for px, py, lab in points or []:
            ax.plot(px, py, "o", mfc="white", mec="k", ms=7)
            ax.annotate(lab, (px, py), textcoords="offset points", xytext=(6, 6), fontsize=8)
        for k, c in REGIME_COLORS.items():
            ax.plot([], [], "s", color=c, ms=9, label=k)
        ax.set_xlabel({"omega_bar": r"$\bar\omega$", "speed_rpm": "engine speed [rpm]",
                       "frequency_Hz": "excitation frequency [Hz]"}.get(x, x))
        what, unit = y.split("_", 1)
        ax.set_ylabel({"amplitude": "torque amplitude", "mean": "mean torque"}.get(what, what)
                      + f" [{unit.replace('_', ' ')}]")
        ax.set_title(title + (f" ({other.split('_')[0]} {val:g})" if len(panels) > 1 else ""), fontsize=10)
        ax.grid(False)
        ax.legend(fontsize=7, loc="lower right", framealpha=0.85, frameon=True)
    fig.tight_layout()
    return fig


# every public drawing function gives a figure fitted to the page
for _name in __all__:
    _fn = globals()[_name]
    if inspect.signature(_fn).return_annotation in (Figure, "Figure"):
        globals()[_name] = _for_the_page(_fn)
del _name, _fn
