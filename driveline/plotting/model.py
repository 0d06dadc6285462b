"""The figure of the model chapter: the expected mesh force (Fig. 2b)."""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from ..studies import Study
from ._style import (
    MM,
    for_the_page,
    use_book_style,
)

__all__ = ['fig02_mesh_force']


@for_the_page
def fig02_mesh_force(study: Study) -> Figure:
    """Fig. 2b: the expected (exact) mesh force against rho.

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
