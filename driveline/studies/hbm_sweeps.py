"""Harmonic balance sweeps: Fig. 7 (the three models) and Fig. 13 (the effect of eps2)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .. import hbm
from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..paper import Driveline
from ..params import DrivelineParams
from ..smoothing import ModelI, ModelII, ModelIII
from ._base import Study, branch_gap, branch_values, impact_bands, paper_params, sweep_frame

__all__ = ["fig07_model_sweeps", "fig13_eps2_effect", "contact_loss_eps2", "comparison_grid"]


def comparison_grid(omega_bar: tuple[float, float], step: float = 0.005) -> np.ndarray:
    """The frequencies at which branches are compared (solved there, see :func:`~driveline.studies.branch_values`).

    Parameters
    ----------
    omega_bar : tuple[float, float]
        The omega_bar range (from, to).
    step : float, optional
        The omega_bar step; default ``0.005``.

    Returns
    -------
    ndarray
        The frequencies at which branches are compared (solved there, see
        :func:`~driveline.studies.branch_values`).
    """
    n = int(round((omega_bar[1] - omega_bar[0]) / step))
    return np.round(np.linspace(omega_bar[0], omega_bar[1], n + 1), 12)


@cached
def fig07_model_sweeps(
    params: DrivelineParams | None = None,
    harmonics: int = 6,
    omega_bar: tuple[float, float] = (0.5, 1.5),
    sigma: float | None = None,
) -> Study:
    """HBM sweeps with Models I, II and III at N harmonics (Fig. 7).

    Each model is swept up by pseudo-arclength continuation with restart on
    failure (a failed stretch shows as a gap and is listed in the
    ``failures`` frame). Model III uses the paper's eps2 and n; Models I and
    II the paper's sigma_g (or ``sigma`` [1/m]). The models are compared on a
    grid of omega_bar, each branch solved there on every sheet.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.
    omega_bar : tuple[float, float], optional
        The omega_bar range swept (from, to); default ``(0.5, 1.5)``.
    sigma : float or None, optional
        sigma_g [1/m] of Models I and II (default the parameters').

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    p = p if sigma is None else p.replace(sigma_g=sigma)
    frames, fails, sweeps = [], [], {}
    for cls in (ModelI, ModelII, ModelIII):
        name = f"Model {cls.key}"
        sw = hbm.sweep(Driveline(p, cls), omega_bar, harmonics=harmonics, restart=True)
        sweeps[cls.key] = sw
        frames.append(sweep_frame(sw, name, model=cls.key))
        for f in sw.failures:
            fails.append({"case": name, "model": cls.key, **f.as_dict()})
    sweep_df = pd.concat(frames, ignore_index=True)
    fail_df = pd.DataFrame(fails, columns=["case", "model", "omega_bar", "status", "message", "residual"])
    fail_df = fail_df.astype({"status": int})
    h = 0.5 * p.b
    grid = comparison_grid(omega_bar)
    cols = ("delta2_max", "delta2_mean", "delta2_min")
    values = {k: branch_values(sw, grid, cols) for k, sw in sweeps.items()}
    gaps = {}
    for a, c in (("I", "III"), ("II", "III"), ("I", "II")):
        gaps[(a, c)] = max((branch_gap(values[a][col], values[c][col], grid) for col in cols),
                           key=lambda g: g.gap)
    worst_pair, worst = max(gaps.items(), key=lambda kv: kv[1].gap)
    claims = load_claims()
    lo, hi = impact_bands(sweep_df[sweep_df["model"] == "III"], h)["impact"]
    dlo, dhi = impact_bands(sweep_df[sweep_df["model"] == "III"], h)["double_sided"]
    n_fail = {k: len(s.failures) for k, s in sweeps.items()}
    rows = [
        verdict(
            "fig07_models_agree",
            f"largest difference of delta2 max/mean/min between models: {worst.gap / h * 100:.2f} % of b/2 "
            f"(Models {worst_pair[0]} and {worst_pair[1]}, at omega_bar = {worst.at:.3f})",
            holds=bool(worst.gap <= claims["fig07_models_agree"].threshold * h),
            note=f"branches solved at {worst.points} frequencies of omega_bar "
            f"{worst.omega_range[0]:.3f}-{worst.omega_range[1]:.3f} (step 0.005) where both converge; "
            "failed stretches: " + ", ".join(f"Model {k}: {v}" for k, v in n_fail.items()),
            claims=claims,
        ),
        verdict("fig07_impact_band_low", lo, note="Model III: delta2_min crosses b/2 (contact lost)",
                claims=claims),
        verdict("fig07_impact_band_high", hi, note="Model III: delta2_min crosses back above b/2",
                claims=claims),
        verdict("fig08_double_sided_low", dlo, note="Model III HBM: delta2_min crosses -b/2", claims=claims),
        verdict("fig08_double_sided_high", dhi, note="Model III HBM: delta2_min crosses back above -b/2",
                claims=claims),
    ]
    settings = {"harmonics": harmonics, "omega_bar": omega_bar, "sigma_per_m": p.sigma_g, "eps2_m": p.eps2,
                "n": p.n, "b_m": p.b, "n_time": sweeps["III"].settings["n_time"],
                "tol": sweeps["III"].settings["tol"]}
    return Study("fig07", {"sweep": sweep_df, "failures": fail_df}, claims_frame(rows), settings,
                 objects={"sweeps": sweeps})


def contact_loss_eps2(
    params: DrivelineParams | None = None,
    omega_bars: tuple[float, ...] = (0.6, 1.3),
    harmonics: int = 6,
    n: int | None = None,
    bracket: tuple[float, float] = (1e-8, 2.6e-6),
    rtol: float = 0.01,
) -> pd.DataFrame:
    """Smallest eps2 at which delta2_max < b/2 at frequencies outside the impact band.

    For each omega_bar, bisection in log(eps2) on the sign of delta2_max - b/2
    of the HBM solution (Model III, order n). Every solve is checked: a
    solve that does not converge ends that frequency's bisection with NaN and
    its message in ``failure``. Columns: ``omega_bar``, ``eps2_m`` (NaN if no
    sign change in ``bracket``), ``bracket_m`` (final bracket width),
    ``static_estimate_m`` (``F / (k_g ((n-1)/n)^n)`` with F the largest mesh
    force at the lower end), ``force_max_N``, ``failure``.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : tuple[float, ...], optional
        The frequencies outside the impact band; default ``(0.6, 1.3)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.
    n : int or None, optional
        The order n of Model III (default the parameters').
    bracket : tuple[float, float], optional
        The eps2 range [m] bisected; default ``(1e-08, 2.6e-06)``.
    rtol : float, optional
        The relative tolerance; default ``0.01``.

    Returns
    -------
    DataFrame
        Smallest eps2 at which delta2_max < b/2 at frequencies outside the impact band.
    """
    p = paper_params(params)
    n = p.n if n is None else n

    def margin(e: float, w: float) -> tuple[float, float, str]:
        sol = hbm.solve(Driveline(p.replace(eps2=e, n=n)), w, harmonics, stability=False)
        if not sol.success:
            return np.nan, np.nan, f"eps2 = {e:.4g} m: {sol.message}"
        st = sol.stats()
        return st["delta2_max"] - 0.5 * p.b, st["force_max"], ""

    rows = []
    for w in omega_bars:
        a, c = bracket
        ma, Fa, fail_a = margin(a, w)
        mc, _, fail_c = margin(c, w)
        row = {"omega_bar": w, "eps2_m": np.nan, "bracket_m": np.nan, "static_estimate_m": np.nan,
               "force_max_N": Fa, "failure": fail_a or fail_c}
        if row["failure"] or ma < 0 or mc >= 0:
            if not row["failure"]:
                row["failure"] = "no sign change of delta2_max - b/2 in the bracket"
            rows.append(row)
            continue
        while c / a > 1 + rtol:
            mid = float(np.sqrt(a * c))
            m, _, fail = margin(mid, w)
            if fail:
                row["failure"] = fail
                break
            if m >= 0:
                a = mid
            else:
                c = mid
        if not row["failure"]:
            row.update(eps2_m=c, bracket_m=c - a, static_estimate_m=Fa / (p.k_g * ((n - 1) / n) ** n))
        rows.append(row)
    return pd.DataFrame(rows)


@cached
def fig13_eps2_effect(
    params: DrivelineParams | None = None,
    eps2_values: tuple[float, ...] = (1e-8, 5e-8, 1e-7),
    harmonics: int = 6,
    omega_bar: tuple[float, float] = (0.5, 1.5),
) -> Study:
    """HBM sweeps of Model III for several eps2 [m] (Fig. 13), and where delta2_max < b/2 appears.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    eps2_values : tuple[float, ...], optional
        The values of eps2 [m] compared; default ``(1e-08, 5e-08, 1e-07)``.
    harmonics : int, optional
        The number of harmonics N of the harmonic balance; default ``6``.
    omega_bar : tuple[float, float], optional
        The omega_bar range swept (from, to); default ``(0.5, 1.5)``.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    frames, sweeps = [], {}
    for e in eps2_values:
        sw = hbm.sweep(Driveline(p.replace(eps2=e)), omega_bar, harmonics=harmonics, restart=True)
        sweeps[e] = sw
        frames.append(sweep_frame(sw, f"eps2={e * 1e3:g} mm", eps2_m=e))
    sweep_df = pd.concat(frames, ignore_index=True)
    h = 0.5 * p.b
    grid = comparison_grid(omega_bar)
    cols = ("delta2_max", "delta2_min", "delta2_rms")
    values = {e: branch_values(sw, grid, cols) for e, sw in sweeps.items()}
    e0 = eps2_values[0]
    dev = {e: {col: branch_gap(values[e0][col], values[e][col], grid) for col in cols}
           for e in eps2_values[1:]}
    ref = sweep_df[sweep_df["eps2_m"] == e0]
    band = impact_bands(ref, h)["impact"]
    outside = {}
    for e in eps2_values:
        df = sweep_df[sweep_df["eps2_m"] == e]
        mask = (df["omega_bar"] < band[0]) | (df["omega_bar"] > band[1])
        outside[e] = float(df.loc[mask, "delta2_max"].min() - h)
    loss = contact_loss_eps2(p, harmonics=harmonics)
    worst_dev = max(max(d["delta2_max"].gap, d["delta2_rms"].gap) for d in dev.values())
    worst_min = max(d["delta2_min"].gap for d in dev.values())
    big = eps2_values[-1]
    claims = load_claims()
    g = next(iter(dev.values()))["delta2_max"]
    failures = {e: len(sw.failures) for e, sw in sweeps.items()}
    rows = [
        verdict(
            "fig13_departs",
            f"largest difference from eps2 = {e0 * 1e3:g} mm: " + "; ".join(
                f"{e * 1e3:g} mm: max {d['delta2_max'].gap * 1e6:.2f} um, RMS {d['delta2_rms'].gap * 1e6:.2f} um, "
                f"min {d['delta2_min'].gap * 1e6:.2f} um" for e, d in dev.items()),
            holds=bool(worst_dev > claims["fig13_departs"].threshold * h),
            note=f"branches solved at {g.points} frequencies of omega_bar {g.omega_range[0]:.3f}-"
            f"{g.omega_range[1]:.3f}; failed stretches: "
            + ", ".join(f"{e * 1e3:g} mm: {v}" for e, v in failures.items())
            + ". Outside the impact band the gear rests on its flank and eps2 only moves the contact "
            f"point by about eps2; the visible effect is on delta2_min inside the band "
            f"({worst_min / h * 100:.1f} % of b/2)",
            claims=claims,
        ),
        verdict(
            "fig13_below_b2",
            f"min over omega_bar outside the band of delta2_max - b/2 at {big * 1e3:g} mm: "
            f"{outside[big] * 1e6:+.3f} um",
            holds=bool(outside[big] < 0),
            note="delta2_max < b/2 outside the band first appears at eps2 = "
            + ", ".join(f"{r.eps2_m * 1e3:.3g} mm (omega_bar {r.omega_bar:g})" for r in loss.itertuples())
            + " (bisection, 1 %); the static estimate F_max / (k_g ((n-1)/n)^n) gives "
            + ", ".join(f"{r.static_estimate_m * 1e3:.3g} mm" for r in loss.itertuples()),
            claims=claims,
        ),
    ]
    settings = {"harmonics": harmonics, "omega_bar": omega_bar, "eps2_values_m": list(eps2_values),
                "n": p.n, "b_m": p.b, "impact_band": band,
                "n_time": sweeps[eps2_values[0]].settings["n_time"]}
    return Study("fig13", {"sweep": sweep_df, "contact_loss": loss}, claims_frame(rows), settings,
                 objects={"sweeps": sweeps})
