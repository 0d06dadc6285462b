"""The smoothing functions: Figs 3-6 (the unit steps, Model III against n and eps2, the three models)."""

from __future__ import annotations

from typing import Callable

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..params import DrivelineParams, load_paper_table
from ..smoothing import (
    ExactBacklash,
    ModelI,
    ModelII,
    ModelIII,
    step_arctan,
    step_arctan_prime,
    step_tanh,
    step_tanh_prime,
)
from ._base import Study, paper_params

__all__ = ["fig03_unit_steps", "fig04_model3_order", "fig05_model3_eps2", "fig06_model_comparison"]


def _width_10_90(step: Callable[[np.ndarray, float], np.ndarray], sigma: float) -> float:
    """Distance over which a smoothed step rises from 0.1 to 0.9 [m]."""
    x = np.linspace(-1e4 / sigma, 1e4 / sigma, 2_000_001)
    u = step(x, sigma)
    return float(np.interp(0.9, u, x) - np.interp(0.1, u, x))


@cached
def fig03_unit_steps(
    sigma: float | None = None, half_width: float = 5e-3, num: int = 1001
) -> Study:
    """U1 (tanh) and U2 (arctan) against theta_r1, Fig. 3.

    Parameters
    ----------
    sigma : float, optional
        Steepness [1/m]; default the paper's 1e3 (``sigma_fig3`` in parameters.toml).
    half_width : float
        The curves span theta_r1 in [-half_width, half_width] [m].
    num : int
        Number of points.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    if sigma is None:
        sigma = float(load_paper_table().loc["sigma_fig3", "si_value"])
    x = np.linspace(-half_width, half_width, num)
    curves = pd.DataFrame({"theta_r1_m": x, "U1": step_tanh(x, sigma), "U2": step_arctan(x, sigma)})
    slope1 = float(step_tanh_prime(0.0, sigma))
    slope2 = float(step_arctan_prime(0.0, sigma))
    w1, w2 = _width_10_90(step_tanh, sigma), _width_10_90(step_arctan, sigma)
    steep = pd.DataFrame(
        {
            "step": ["U1 (tanh)", "U2 (arctan)"],
            "slope_at_0_per_m": [slope1, slope2],
            "width_10_90_m": [w1, w2],
        }
    )
    rows = [
        verdict(
            "fig03_steeper",
            f"slope at 0: U1/U2 = {slope1 / slope2:.3f}; 10-90 % rise: {w1 * 1e3:.2f} mm vs {w2 * 1e3:.2f} mm",
            holds=bool(slope1 > slope2 and w1 < w2),
            note="the ratio of slopes is pi/2 for any sigma; arctan's algebraic tails widen its rise",
        )
    ]
    return Study("fig03", {"curves": curves, "steepness": steep}, claims_frame(rows),
                 {"sigma_per_m": sigma})


def _model3_window(p: DrivelineParams, models: list[ModelIII], num: int) -> np.ndarray:
    lo = min(m.B1 for m in models)
    hi = max(m.B2 for m in models)
    span = hi - lo
    return np.linspace(lo - 0.3 * span, hi + 0.5 * span, num)


def _model3_curves(p: DrivelineParams, models: list[ModelIII], labels: list[str], num: int) -> pd.DataFrame:
    rho = _model3_window(p, models, num)
    data = {"rho_m": rho, "F_exact_N": p.k_g * ExactBacklash(b=p.b).delta(rho)}
    for m, lab in zip(models, labels):
        data[f"F_{lab}_N"] = p.k_g * m.delta(rho)
    return pd.DataFrame(data)


def _onset_distance(m: ModelIII) -> float:
    """Distance before b/2 at which Model III's force leaves zero: eps1 [m]."""
    return 0.5 * m.b - m.B1


@cached
def fig04_model3_order(
    params: DrivelineParams | None = None,
    n_values: tuple[int, ...] = (2, 4, 6),
    eps2: float = 1e-6,
    n_range: tuple[int, int] = (2, 20),
    num: int = 1201,
) -> Study:
    """Model III for several orders n at fixed eps2 (Fig. 4a) and eps1 against n (Fig. 4b).

    Parameters
    ----------
    params : DrivelineParams, optional
        Default the paper's.
    n_values : tuple of int
        The orders drawn in Fig. 4a (the paper: 2, 4, 6).
    eps2 : float
        Smoothing distance [m]. The paper does not state it for Fig. 4; the
        default 1e-6 m (1e-3 mm, the largest value of Fig. 5) is our choice.
    n_range : (int, int)
        Even orders from n_range[0] to n_range[1] for Fig. 4b.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    models = [ModelIII(b=p.b, eps2=eps2, n=n) for n in n_values]
    curves = _model3_curves(p, models, [f"n{n}" for n in n_values], num)
    ns = np.arange(n_range[0], n_range[1] + 1, 2)
    table_models = [ModelIII(b=p.b, eps2=eps2, n=int(n)) for n in ns]
    eps1 = pd.DataFrame(
        {
            "n": ns,
            "eps1_m": [m.eps1 for m in table_models],
            "B1_m": [m.B1 for m in table_models],
            "B2_m": [m.B2 for m in table_models],
            "alpha": [m.alpha for m in table_models],
        }
    )
    e = eps1["eps1_m"].to_numpy()
    # "more gradual": the force at b/2 - eps2 (inside every model's smoothing zone)
    probe = 0.5 * p.b
    F_probe = [float(p.k_g * m.delta(probe)) for m in models]
    rows = [
        verdict(
            "fig04_eps1_grows_with_n",
            f"eps1 = (n-1) eps2: {e[0] * 1e3:.4g} mm at n = {ns[0]} to {e[-1] * 1e3:.4g} mm at n = {ns[-1]}",
            holds=bool(np.all(np.diff(e) > 0)),
            note=f"eps2 = {eps2 * 1e3:g} mm (our choice: the paper does not state it for Fig. 4)",
        ),
        verdict(
            "fig04_gradual_with_n",
            "contact onset before b/2: "
            + ", ".join(f"n={n}: {_onset_distance(m) * 1e3:.4g} mm" for n, m in zip(n_values, models))
            + "; F(b/2) = " + ", ".join(f"{f:.1f} N" for f in F_probe),
            holds=bool(np.all(np.diff([_onset_distance(m) for m in models]) > 0)),
            note="the force leaves zero further from b/2 as n grows; the end point B2 stays at b/2 + eps2",
        ),
    ]
    return Study("fig04", {"curves": curves, "eps1": eps1}, claims_frame(rows),
                 {"eps2_m": eps2, "n_values": list(n_values)})


@cached
def fig05_model3_eps2(
    params: DrivelineParams | None = None,
    eps2_values: tuple[float, ...] = (5e-7, 8e-7, 1e-6),
    n: int | None = None,
    eps2_range: tuple[float, float] = (1e-8, 2.5e-6),
    num: int = 1201,
) -> Study:
    """Model III for several eps2 (Fig. 5a) and eps1 against eps2 (Fig. 5b).

    Parameters
    ----------
    eps2_values : tuple of float
        [m]; the paper's 5e-4, 8e-4, 1e-3 read in mm.
    n : int, optional
        Order; default the paper's working value 20 (the paper does not state
        n for Fig. 5).
    eps2_range : (float, float)
        Range of eps2 [m] for Fig. 5b (log-spaced, inside Model III's validity).

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    n = p.n if n is None else n
    models = [ModelIII(b=p.b, eps2=e, n=n) for e in eps2_values]
    curves = _model3_curves(p, models, [f"eps2_{e:.0e}" for e in eps2_values], num)
    e2 = np.geomspace(*eps2_range, 25)
    tab_models = [ModelIII(b=p.b, eps2=float(e), n=n) for e in e2]
    eps1 = pd.DataFrame(
        {"eps2_m": e2, "eps1_m": [m.eps1 for m in tab_models], "B1_m": [m.B1 for m in tab_models],
         "B2_m": [m.B2 for m in tab_models]}
    )
    # stiffness of contact: the largest distance between Model III and the exact force
    exact = ExactBacklash(b=p.b)
    max_dev = []
    for m in models:
        rho = np.linspace(m.B1, m.B2, 4001)
        max_dev.append(float(np.max(np.abs(p.k_g * (m.delta(rho) - exact.delta(rho))))))
    rows = [
        verdict(
            "fig05_eps1_grows_with_eps2",
            f"eps1 = (n-1) eps2 with n = {n}: slope {eps1['eps1_m'].iloc[-1] / e2[-1]:.4g}",
            holds=bool(np.all(np.diff(eps1["eps1_m"]) > 0)),
            note=f"n = {n} (the paper's working order; it does not state n for Fig. 5)",
        ),
        verdict(
            "fig05_stiffer_with_small_eps2",
            "largest force deviation from the exact backlash: "
            + ", ".join(f"{e * 1e3:g} mm: {d:.0f} N" for e, d in zip(eps2_values, max_dev)),
            holds=bool(np.all(np.diff(max_dev) > 0)),
            note="the largest deviation is k_g eps2 ((n-1)/n)^n, at rho = b/2: proportional to eps2",
        ),
    ]
    return Study("fig05", {"curves": curves, "eps1": eps1}, claims_frame(rows),
                 {"eps2_values_m": list(eps2_values), "n": n})


def _extreme_in_gap(model, p: DrivelineParams, side: int) -> float:
    """Most negative (side=+1, just before +b/2) or most positive (side=-1) force in the gap [N].

    Found by a bounded scalar search in [b/2 - 50 w, b/2] (mirrored for -b/2)
    with w the model's switch width (1/sigma, or eps1), plus a dense scan, so the extremum is
    resolved even when it is 1e-10 m wide.
    """
    h = 0.5 * p.b
    width = model.switch_width
    lo = max(0.0, h - 50 * width)
    f = lambda r: side * float(p.k_g * model.delta(side * r))  # noqa: E731
    grid = np.linspace(lo, h, 20001)
    vals = side * p.k_g * model.delta(side * grid)
    i = int(np.argmin(vals))
    a, c = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = min(float(vals.min()), float(minimize_scalar(f, bounds=(a, c), method="bounded",
                                                         options={"xatol": 1e-3 * width}).fun))
    # the whole gap, coarsely, for models with long tails
    coarse = side * p.k_g * model.delta(side * np.linspace(0.0, h, 20001))
    return side * min(best, float(coarse.min()))


@cached
def fig06_model_comparison(
    params: DrivelineParams | None = None,
    sigmas: tuple[float, ...] | None = None,
    eps2: float | None = None,
    n: int | None = None,
    num: int = 1601,
) -> Study:
    """Models I, II, III side by side (Fig. 6), near -b/2 and +b/2.

    Parameters
    ----------
    sigmas : tuple of float, optional
        Switch steepness values [1/m] for Models I and II; default
        ``(sigma_g, 1e7)``: the paper's 1e10, whose switches are 1e-10 m wide
        and invisible beside Model III's smoothing, and 1e7, at which the three
        smoothing zones are of comparable width so the differences can be seen.
    eps2, n : optional
        Model III settings; default the paper's (1e-8 m, 20).

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sigmas = sigmas if sigmas is not None else (p.sigma_g, 1e7)
    eps2 = p.eps2 if eps2 is None else eps2
    n = p.n if n is None else n
    m3 = ModelIII(b=p.b, eps2=eps2, n=n)
    h = 0.5 * p.b
    frames: dict[str, pd.DataFrame] = {}
    windows = {
        "full": np.linspace(-1.5 * p.b, 1.5 * p.b, num),
        "left": np.linspace(-h - 2 * m3.eps1, -h + 3 * m3.eps1, num),
        "right": np.linspace(h - 3 * m3.eps1, h + 2 * m3.eps1, num),
    }
    for key, rho in windows.items():
        data = {"rho_m": rho, "F_exact_N": p.k_g * ExactBacklash(b=p.b).delta(rho),
                "F_III_N": p.k_g * m3.delta(rho)}
        for s in sigmas:
            data[f"F_I_s{s:.0e}_N"] = p.k_g * ModelI(b=p.b, sigma=s).delta(rho)
            data[f"F_II_s{s:.0e}_N"] = p.k_g * ModelII(b=p.b, sigma=s).delta(rho)
        frames[key] = pd.DataFrame(data)
    over = []
    for s in sigmas:
        for model in (ModelI(b=p.b, sigma=s), ModelII(b=p.b, sigma=s)):
            over.append({"model": model.label, "key": model.key, "sigma_per_m": s,
                         "min_F_before_plus_b2_N": _extreme_in_gap(model, p, +1),
                         "max_F_before_minus_b2_N": _extreme_in_gap(model, p, -1),
                         "F_at_08_b2_N": float(p.k_g * model.delta(0.8 * h))})
    over.append({"model": m3.label, "key": m3.key, "sigma_per_m": np.nan,
                 "min_F_before_plus_b2_N": _extreme_in_gap(m3, p, +1),
                 "max_F_before_minus_b2_N": _extreme_in_gap(m3, p, -1),
                 "F_at_08_b2_N": float(p.k_g * m3.delta(0.8 * h))})
    overshoot = pd.DataFrame(over)
    I_rows = overshoot[overshoot["key"] == ModelI.key]
    II_rows = overshoot[overshoot["key"] == ModelII.key]
    III_row = overshoot[overshoot["key"] == ModelIII.key]
    claims = load_claims()
    tol = claims["fig06_model1_overshoot"].threshold
    m1_over = bool((I_rows["min_F_before_plus_b2_N"] < -tol).all()
                   and (I_rows["max_F_before_minus_b2_N"] > tol).all())
    m23_none = bool((II_rows["min_F_before_plus_b2_N"] >= -tol).all()
                    and (II_rows["max_F_before_minus_b2_N"] <= tol).all()
                    and (III_row["min_F_before_plus_b2_N"] >= -tol).all())
    rows = [
        verdict(
            "fig06_model1_overshoot",
            "min F before +b/2: " + ", ".join(
                f"{r.min_F_before_plus_b2_N:.3g} N (sigma {r.sigma_per_m:.0e})" for r in I_rows.itertuples()),
            holds=m1_over,
            note="the overshoot is -0.139 k_g / sigma (min of y(1 + tanh y)/2): real but tiny at sigma = 1e10",
            claims=claims,
        ),
        verdict(
            "fig06_model23_no_overshoot",
            "min F before +b/2: Model II " + ", ".join(
                f"{r.min_F_before_plus_b2_N:.2g} N" for r in II_rows.itertuples())
            + f"; Model III {float(III_row['min_F_before_plus_b2_N'].iloc[0]):.2g} N",
            holds=m23_none,
            note="Model II stays >= 0 (its two arctan tails cancel); Model III is exactly 0 in |rho| < B1",
            claims=claims,
        ),
        verdict(
            "fig06_model3_definite",
            f"Model III: F = 0 exactly for |rho| < B1 = {m3.B1 * 1e3:.5f} mm; Model II at rho = 0.8 b/2: "
            + ", ".join(f"{r.F_at_08_b2_N:.3g} N" for r in II_rows.itertuples()),
            holds=bool(float(III_row["F_at_08_b2_N"].iloc[0]) == 0.0
                       and (II_rows["F_at_08_b2_N"] > 0).any()),
            note="arctan's algebraic tail spreads Model II's smoothing over the whole gap; at "
            "sigma = 1e10 the tail at 0.8 b/2 (~1e-16 m) is below double precision and prints as 0",
            claims=claims,
        ),
    ]
    frames["overshoot"] = overshoot
    return Study("fig06", frames, claims_frame(rows),
                 {"sigmas_per_m": list(sigmas), "eps2_m": eps2, "n": n, "b_m": p.b})
