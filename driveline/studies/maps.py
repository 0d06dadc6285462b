"""Beyond the paper: where the paper's driveline rattles, and a driveline of the book's own.

Two rattle maps (:mod:`driveline.rattle`), each read from a system file:

* the paper's driveline (``data/paper/driveline.toml``, Model III at the
  paper's eps2, by the numerical simulation) over omega_bar in [0.5, 1.5] and
  the first engine-torque harmonic T_p1 from 0 to 400 N m, with the paper's
  two operating points (omega_bar = 0.825 and 1.0 at T_p1 = 251.53 N m) on
  the grid;
* ``data/examples/two_gear_pairs.toml`` (one loaded and one idle gear pair,
  both unsmoothed, by the exact solver) over the engine speed and the
  firing-order amplitude, following the idle pair.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..paths import DATA_DIR
from ..rattle import RATTLE_INDEX, amplitude_order, rattle_map
from ..systemfile import load_assembly
from ._base import Study

__all__ = ["rattle_maps", "PAPER_FILE", "SECOND_FILE", "OPERATING_POINTS", "at_operating_points", "onset",
           "second_driveline", "findings"]

PAPER_FILE = DATA_DIR / "paper" / "driveline.toml"
SECOND_FILE = DATA_DIR / "examples" / "two_gear_pairs.toml"

#: the paper's operating points of Figs 9-12: (omega_bar, T_p1 [N m], the regime the paper shows)
OPERATING_POINTS = ((0.825, 251.53, "single-sided"), (1.0, 251.53, "double-sided"))


@cached
def rattle_maps(omega_bar: tuple[float, float, int] = (0.5, 1.5, 41),
                amplitude: tuple[float, float, int] = (0.0, 400.0, 17),
                speed_rpm: tuple[float, float, int] = (600.0, 1800.0, 25),
                second_amplitude: tuple[float, float, int] = (0.0, 200.0, 11),
                workers: int | None = None) -> Study:
    """The two maps, their grids, and our checks on them.

    Parameters
    ----------
    omega_bar : tuple[float, float, int], optional
        The frequency axis of the paper's map, ``(lo, hi, n)``; default ``(0.5, 1.5, 41)``.
    amplitude : tuple[float, float, int], optional
        Its torque amplitude axis [N m], ``(lo, hi, n)``; default ``(0.0, 400.0, 17)``.
    speed_rpm : tuple[float, float, int], optional
        The engine speed axis [rpm] of the second map, ``(lo, hi, n)``; default ``(600.0, 1800.0, 25)``.
    second_amplitude : tuple[float, float, int], optional
        Its torque amplitude axis [N m], ``(lo, hi, n)``; default ``(0.0, 200.0, 11)``.
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    paper = load_assembly(PAPER_FILE)
    w = np.round(np.linspace(*omega_bar[:2], int(omega_bar[2])), 12)
    amps = np.unique(np.r_[np.linspace(*amplitude[:2], int(amplitude[2])), [p[1] for p in OPERATING_POINTS]])
    m1 = rattle_map(paper, omega_bar=w, amplitude=amps, method="ns", workers=workers)
    second = load_assembly(SECOND_FILE)
    m2 = rattle_map(second, speed_rpm=np.linspace(*speed_rpm[:2], int(speed_rpm[2])),
                    amplitude=np.linspace(*second_amplitude[:2], int(second_amplitude[2])),
                    element="idle", method="exact", workers=workers)
    claims = load_claims()
    f1 = m1.frame
    at = []
    for wb, tp, want in OPERATING_POINTS:
        r = f1[np.isclose(f1["omega_bar"], wb) & np.isclose(f1["amplitude_N_m"], tp)].iloc[0]
        at.append((wb, want, r["regime"], r["rattle_index_W"]))
    rows = [verdict(
        "rattle_paper_points",
        "; ".join(f"omega_bar = {wb:g}: {got} (RI {ri:.3g} W)" for wb, _, got, ri in at),
        holds=bool(all(got == want for _, want, got, _ in at) and m1.success),
        note=f"NS of Model III at eps2 = 1e-5 mm; {len(f1)} points, {int((~f1['success']).sum())} without a steady state",
        claims=claims)]
    by_amp = f1.groupby("amplitude_N_m")["impacts_per_period"].max()
    quiet, loud = by_amp[by_amp == 0], by_amp[by_amp > 0]
    lo = float(quiet.index.max()) if len(quiet) else np.nan
    hi = float(loud.index.min()) if len(loud) else np.nan
    rows.append(verdict(
        "rattle_onset",
        f"no impacts at any omega_bar up to T_p1 = {lo:g} N m; impacts from {hi:g} N m",
        # a point without a steady state has no impact count: the threshold needs every point
        holds=bool(m1.success and np.isfinite(lo) and np.isfinite(hi) and lo < hi
                   and (by_amp.index[by_amp > 0] >= hi).all()),
        note="largest amplitude of the grid without an impact, smallest with one", claims=claims))
    f2 = m2.frame
    # the loaded pair at the largest fluctuation of the map: does it stay on its drive flank?
    top = float(f2["amplitude_N_m"].max())
    m3 = rattle_map(second, speed_rpm=np.linspace(*speed_rpm[:2], int(speed_rpm[2])), amplitude=[top],
                    element="loaded", method="exact", workers=workers)
    loaded_impacts = int(m3.frame["impacts_per_period"].sum())
    rows.append(verdict(
        "rattle_second_driveline",
        f"idle pair: {len(f2)} points, {int(f2['success'].sum())} converged; regimes: "
        + ", ".join(f"{k} {v}" for k, v in f2["regime"].value_counts().items())
        + f"; loaded pair at {top:g} N m: {loaded_impacts} impacts at {len(m3.frame)} speeds",
        holds=bool(m2.success and m3.success and (f2["impacts_per_period"] > 0).any() and loaded_impacts == 0),
        note="two gear pairs, both unsmoothed, by the exact solver (two nonlinear elements)", claims=claims))
    timing = pd.DataFrame([{"what": "paper's driveline map (NS)", "points": len(f1), "seconds": m1.elapsed},
                           {"what": "two gear pairs map (exact)", "points": len(f2), "seconds": m2.elapsed},
                           {"what": "two gear pairs, the loaded pair (exact)", "points": len(m3.frame),
                            "seconds": m3.elapsed}])
    drop = ["message"]
    return Study("rattle", {"paper_map": f1.drop(columns=drop), "second_map": f2.drop(columns=drop), "timing": timing},
                 claims_frame(rows), {"operating_points": [list(p) for p in OPERATING_POINTS],
                                      "rattle_index": RATTLE_INDEX, "paper_file": str(PAPER_FILE.relative_to(DATA_DIR.parent)),
                                      "second_file": str(SECOND_FILE.relative_to(DATA_DIR.parent)),
                                      "second_name": second.name, "paper_name": paper.name,
                                      "paper_map_load": m1.settings["at"],
                                      "paper_map_order": amplitude_order(paper, m1.settings["at"], m1.settings["order"]),
                                      "second_map_load": m2.settings["at"],
                                      "second_map_order": amplitude_order(second, m2.settings["at"],
                                                                          m2.settings["order"])})



def at_operating_points(study: Study) -> pd.DataFrame:
    """The paper's map at its two operating points (Figs 9-12), as the chapter shows them.

    Parameters
    ----------
    study : Study
        :func:`rattle_maps`' study (or one read back from its results).

    Returns
    -------
    DataFrame
        One row per operating point: ``omega_bar``, ``amplitude_N_m``, ``regime``,
        ``impacts_per_period``, ``peak_force_N``, ``rattle_index_W``, ``max_impact_velocity_m_per_s``.
    """
    m = study.frames["paper_map"]
    cols = ["omega_bar", "amplitude_N_m", "regime", "impacts_per_period", "peak_force_N", "rattle_index_W",
            "max_impact_velocity_m_per_s"]
    rows = [m[np.isclose(m["omega_bar"], w) & np.isclose(m["amplitude_N_m"], tp)] for w, tp, _ in OPERATING_POINTS]
    return pd.concat(rows, ignore_index=True)[cols]


def onset(study: Study) -> pd.DataFrame:
    """Per torque amplitude of the paper's map: the points with impacts, the double-sided ones, and the
    largest rattle index [W] and peak mesh force [N] over omega_bar.

    Parameters
    ----------
    study : Study
        :func:`rattle_maps`' study.

    Returns
    -------
    DataFrame
        ``amplitude_N_m``, ``points_with_impacts``, ``double_sided``, ``largest_rattle_index_W``,
        ``largest_peak_force_N``.
    """
    m = study.frames["paper_map"]
    g = m.groupby("amplitude_N_m")
    return pd.DataFrame({"points_with_impacts": g["impacts_per_period"].apply(lambda s: int((s > 0).sum())),
                         "double_sided": g["regime"].apply(lambda s: int((s == "double-sided").sum())),
                         "largest_rattle_index_W": g["rattle_index_W"].max(),
                         "largest_peak_force_N": g["peak_force_N"].max()}).reset_index()


def second_driveline() -> tuple[pd.DataFrame, pd.DataFrame]:
    """The book's own driveline (:data:`SECOND_FILE`): its nonlinear elements, and its natural
    frequencies [Hz] with both meshes in contact and with both apart, with the engine speed [rpm] at
    which the firing order meets each.

    Returns
    -------
    elements, modes : DataFrame
        ``nonlinear element``, ``law``; ``mode``, ``engaged_Hz``, ``engine_speed_engaged_rpm``,
        ``gears_apart_Hz``, ``engine_speed_apart_rpm``.
    """
    second = load_assembly(SECOND_FILE)
    system = second.build()
    elements = pd.DataFrame({"nonlinear element": [e.name for e in system.elements],
                             "law": [type(e.law).__name__ for e in system.elements]})
    f_on, f_off = system.natural_frequencies(engaged=True), system.natural_frequencies(engaged=False)
    per_rev = second.firing_per_rev
    modes = pd.DataFrame({"mode": np.arange(1, len(f_on) + 1), "engaged_Hz": f_on,
                          "engine_speed_engaged_rpm": 60 * f_on / per_rev, "gears_apart_Hz": f_off,
                          "engine_speed_apart_rpm": 60 * f_off / per_rev})
    return elements, modes


def _span(values: pd.Series) -> str:
    return f"{values.min():g} to {values.max():g}" if len(values) else "none"


def findings(study: Study, modes: pd.DataFrame | None = None) -> str:
    """The rattle chapter's findings as Markdown, every number formatted from the maps (and ``modes``).

    Parameters
    ----------
    study : Study
        :func:`rattle_maps`' study.
    modes : DataFrame, optional
        :func:`second_driveline`'s modes (default computed).

    Returns
    -------
    str
        Markdown bullet points.
    """
    m, m2 = study.frames["paper_map"], study.frames["second_map"]
    tp = OPERATING_POINTS[0][1]
    row = m[np.isclose(m["amplitude_N_m"], tp)]
    dbl, imp = row[row["regime"] == "double-sided"], row[row["impacts_per_period"] > 0]
    step = float(np.diff(np.unique(m["omega_bar"])).min())
    lines = [f"- **The paper's driveline at its T_p1 = {tp:g} N m** is double-sided at omega_bar = "
             f"{_span(dbl['omega_bar'])} and has impacts at {_span(imp['omega_bar'])} (grid step {step:g}; "
             "the exact solution's bands are in the chapter on the exact reference)."]
    if modes is None:
        modes = second_driveline()[1]
    top = m2[np.isclose(m2["amplitude_N_m"], m2["amplitude_N_m"].max())]
    loud = top[top["impacts_per_period"] > 0]
    if len(loud):
        mid = 0.5 * (loud["speed_rpm"].min() + loud["speed_rpm"].max())
        k = int(np.argmin(np.abs(modes["engine_speed_engaged_rpm"].to_numpy() - mid)))
        r = modes.iloc[k]
        lines.append(
            f"- **The idle pair of the book's driveline** rattles, at the largest fluctuation of the map "
            f"({top['amplitude_N_m'].iloc[0]:g} N m), at engine speeds {_span(loud['speed_rpm'])} rpm; the firing "
            f"order meets mode {int(r['mode'])} of the engaged system ({r['engaged_Hz']:.1f} Hz) at "
            f"{r['engine_speed_engaged_rpm']:.0f} rpm, the nearest mode to that band.")
    else:
        lines.append("- The idle pair of the book's driveline does not rattle anywhere on the map.")
    return "\n".join(lines)
