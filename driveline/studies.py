"""The paper's figures and tables as functions that return tables.

Each study returns a :class:`Study`: named DataFrames (the numbers behind the
figure), a "paper vs this book" claims table, and the settings it used. The
notebooks call one study, :meth:`Study.write` its numbers to
``data/results/``, and hand it to :mod:`driveline.plotting`. The tests call the
same functions, so what the book shows is what is tested.

Units in every frame: rho, delta, eps in metres, forces in newtons (column
names carry the unit: ``rho_m``, ``F_N``, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from ._paths import results_path
from .cache import cached
from .claims import claims_frame, verdict
from .params import DrivelineParams
from .smoothing import (
    ExactBacklash,
    ModelI,
    ModelII,
    ModelIII,
    step_arctan,
    step_arctan_prime,
    step_tanh,
    step_tanh_prime,
)
from .system import Driveline

__all__ = [
    "Study",
    "model_summary",
    "fig02_mesh_force",
    "fig03_unit_steps",
    "fig04_model3_order",
    "fig05_model3_eps2",
    "fig06_model_comparison",
    "REGISTRY",
]


@dataclass
class Study:
    """Result of one study: the numbers behind a figure or table.

    Attributes
    ----------
    name : str
        Short name (``"fig03"``); results go to ``data/results/<name>_<key>.csv``.
    frames : dict of str to DataFrame
        The numbers behind the figure.
    claims : DataFrame
        The "paper vs this book" table (see :func:`driveline.claims.verdict`).
    settings : dict
        Every setting the study used (SI units).
    """

    name: str
    frames: dict[str, pd.DataFrame]
    claims: pd.DataFrame
    settings: dict[str, Any] = field(default_factory=dict)

    def files(self) -> dict[str, str]:
        """Results file names by frame key (``"claims"`` included)."""
        out = {k: f"{self.name}_{k}.csv" for k in self.frames}
        out["claims"] = f"{self.name}_claims.csv"
        return out

    def write(self) -> list[str]:
        """Write every frame and the claims to ``data/results/``; return the paths."""
        paths = []
        for key, fname in self.files().items():
            frame = self.claims if key == "claims" else self.frames[key]
            path = results_path(fname)
            tmp = path.with_suffix(".csv.tmp")
            frame.to_csv(tmp, index=False, float_format="%.10g")
            tmp.replace(path)
            paths.append(str(path))
        return paths


def _params(params: DrivelineParams | None) -> DrivelineParams:
    return params if params is not None else DrivelineParams.paper()


# --------------------------------------------------------------------------
# the model chapter
# --------------------------------------------------------------------------
def model_summary(params: DrivelineParams | None = None) -> Study:
    """Natural frequencies, modal damping, the Eq. (3) residual, and the damping readings."""
    p = _params(params)
    sys = Driveline(p, ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    f_eng = sys.natural_frequencies(engaged=True)
    f_free = sys.natural_frequencies(engaged=False)
    z_eng = sys.modal_damping_ratios(engaged=True)
    z_free = sys.modal_damping_ratios(engaged=False)
    modes = pd.DataFrame(
        {
            "mode": [1, 2, 3],
            "f_engaged_Hz": f_eng,
            "zeta_engaged": z_eng,
            "f_free_Hz": f_free,
            "zeta_free": z_free,
        }
    )
    literal = [
        {"modes": "engaged", **sys.modal_damping_for(p.zeta, engaged=True)},
        {"modes": "free", **sys.modal_damping_for(p.zeta, engaged=False)},
    ]
    damping = pd.DataFrame(literal)
    f_N = float(f_eng[np.argmin(np.abs(f_eng - p.f_N))])
    rows = [
        verdict(
            "eq3_balance",
            p.eq3_residual(),
            note="residual T_m - (T_Di + T_Dve + T_Du R_iu/R_ou); it only accelerates the rigid body",
        ),
        verdict("omega_N", f_N, note="middle mode of the engaged reduced model"),
    ]
    return Study("model", {"modes": modes, "literal_damping": damping}, claims_frame(rows),
                 {"params": p})


# --------------------------------------------------------------------------
# Fig. 2b: the expected mesh force
# --------------------------------------------------------------------------
def fig02_mesh_force(params: DrivelineParams | None = None, num: int = 801) -> Study:
    """The exact backlash force k_g delta(rho) of Eq. (4) over rho in [-2b, 2b]."""
    p = _params(params)
    rho = np.linspace(-2 * p.b, 2 * p.b, num)
    F = p.k_g * ExactBacklash(b=p.b).delta(rho)
    return Study("fig02", {"force": pd.DataFrame({"rho_m": rho, "F_N": F})}, claims_frame([]),
                 {"b_m": p.b, "k_g_N_per_m": p.k_g})


# --------------------------------------------------------------------------
# Fig. 3: the two smoothed unit steps
# --------------------------------------------------------------------------
def _width_10_90(step: Callable[[np.ndarray, float], np.ndarray], sigma: float) -> float:
    """Distance over which a smoothed step rises from 0.1 to 0.9 [m]."""
    x = np.linspace(-1e4 / sigma, 1e4 / sigma, 2_000_001)
    u = step(x, sigma)
    return float(np.interp(0.9, u, x) - np.interp(0.1, u, x))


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
    """
    if sigma is None:
        from .params import load_paper_table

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


# --------------------------------------------------------------------------
# Figs. 4 and 5: Model III against n and eps2
# --------------------------------------------------------------------------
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
    """
    p = _params(params)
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
    """
    p = _params(params)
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


# --------------------------------------------------------------------------
# Fig. 6: the three models side by side
# --------------------------------------------------------------------------
def _extreme_in_gap(model, p: DrivelineParams, side: int) -> float:
    """Most negative (side=+1, just before +b/2) or most positive (side=-1) force in the gap [N].

    Found by a bounded scalar search in [b/2 - 50 w, b/2] (mirrored for -b/2)
    with w the model's switch width, plus a dense scan, so the extremum is
    resolved even when it is 1e-10 m wide.
    """
    h = 0.5 * p.b
    sigma = getattr(model, "sigma", None)
    width = 1.0 / sigma if sigma else model.eps2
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
    """
    p = _params(params)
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
            over.append({"model": model.label, "sigma_per_m": s,
                         "min_F_before_plus_b2_N": _extreme_in_gap(model, p, +1),
                         "max_F_before_minus_b2_N": _extreme_in_gap(model, p, -1),
                         "F_at_08_b2_N": float(p.k_g * model.delta(0.8 * h))})
    over.append({"model": m3.label, "sigma_per_m": np.nan,
                 "min_F_before_plus_b2_N": _extreme_in_gap(m3, p, +1),
                 "max_F_before_minus_b2_N": _extreme_in_gap(m3, p, -1),
                 "F_at_08_b2_N": float(p.k_g * m3.delta(0.8 * h))})
    overshoot = pd.DataFrame(over)
    I_rows = overshoot[overshoot["model"].str.startswith("Model I ")]
    II_rows = overshoot[overshoot["model"].str.startswith("Model II ")]
    III_row = overshoot[overshoot["model"].str.startswith("Model III")]
    # a force below -1e-9 N counts as an overshoot (rounding of the cancelling terms is ~1e-12 N)
    tol = 1e-9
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
        ),
        verdict(
            "fig06_model23_no_overshoot",
            "min F before +b/2: Model II " + ", ".join(
                f"{r.min_F_before_plus_b2_N:.2g} N" for r in II_rows.itertuples())
            + f"; Model III {float(III_row['min_F_before_plus_b2_N'].iloc[0]):.2g} N",
            holds=m23_none,
            note="Model II stays >= 0 (its two arctan tails cancel); Model III is exactly 0 in |rho| < B1",
        ),
        verdict(
            "fig06_model3_definite",
            f"Model III: F = 0 exactly for |rho| < B1 = {m3.B1 * 1e3:.5f} mm; Model II at rho = 0.8 b/2: "
            + ", ".join(f"{r.F_at_08_b2_N:.3g} N" for r in II_rows.itertuples()),
            holds=bool(float(III_row["F_at_08_b2_N"].iloc[0]) == 0.0
                       and (II_rows["F_at_08_b2_N"] > 0).any()),
            note="arctan's algebraic tail spreads Model II's smoothing over the whole gap; at "
            "sigma = 1e10 the tail at 0.8 b/2 (~1e-16 m) is below double precision and prints as 0",
        ),
    ]
    frames["overshoot"] = overshoot
    return Study("fig06", frames, claims_frame(rows),
                 {"sigmas_per_m": list(sigmas), "eps2_m": eps2, "n": n, "b_m": p.b})


#: every study by name, in the order of the book
REGISTRY: dict[str, Callable[[], Study]] = {
    "model": model_summary,
    "fig02": fig02_mesh_force,
    "fig03": fig03_unit_steps,
    "fig04": fig04_model3_order,
    "fig05": fig05_model3_eps2,
    "fig06": fig06_model_comparison,
}


# --------------------------------------------------------------------------
# harmonic balance sweeps: Figs 7 and 13
# --------------------------------------------------------------------------
def _sweep_frame(sw, case: str) -> pd.DataFrame:
    df = sw.to_frame()
    df.insert(0, "case", case)
    return df


def _crossings(w: np.ndarray, y: np.ndarray, level: float) -> list[float]:
    """omega_bar where the sampled curve y(w) crosses ``level`` (linear interpolation)."""
    s = y - level
    out = []
    for i in np.nonzero(np.sign(s[:-1]) != np.sign(s[1:]))[0]:
        out.append(float(w[i] - s[i] * (w[i + 1] - w[i]) / (s[i + 1] - s[i])))
    return out


def impact_bands(frame: pd.DataFrame, b: float) -> dict[str, tuple[float, float]]:
    """Impact band (delta2_min crosses b/2) and double-sided band (crosses -b/2) of a sweep.

    Returns the first and last crossing of each level, as ``(low, high)``
    omega_bar; NaN when the level is never crossed.
    """
    w, dmin = frame["omega_bar"].to_numpy(), frame["delta2_min"].to_numpy()
    out = {}
    for key, level in (("impact", 0.5 * b), ("double_sided", -0.5 * b)):
        c = _crossings(w, dmin, level)
        out[key] = (min(c), max(c)) if c else (np.nan, np.nan)
    return out


def _curve_gap(a: pd.DataFrame, b: pd.DataFrame, col: str) -> float:
    """Largest difference of column ``col`` between two sweeps, on the common omega_bar range.

    Both curves are interpolated on a common grid; they must be single-valued
    in omega_bar there (true for the N = 6 driveline sweeps, which have no folds).
    """
    lo = max(a["omega_bar"].min(), b["omega_bar"].min())
    hi = min(a["omega_bar"].max(), b["omega_bar"].max())
    g = np.linspace(lo, hi, 2001)
    ya = np.interp(g, a["omega_bar"], a[col])
    yb = np.interp(g, b["omega_bar"], b[col])
    return float(np.max(np.abs(ya - yb)))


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
    II the paper's sigma_g.
    """
    from . import hbm

    p = _params(params)
    sigma = p.sigma_g if sigma is None else sigma
    models = {
        "Model I": ModelI(b=p.b, sigma=sigma),
        "Model II": ModelII(b=p.b, sigma=sigma),
        "Model III": ModelIII(b=p.b, eps2=p.eps2, n=p.n),
    }
    frames, fails, sweeps = [], [], {}
    for name, m in models.items():
        sw = hbm.sweep(Driveline(p, m), omega_bar, harmonics=harmonics, restart=True)
        sweeps[name] = sw
        frames.append(_sweep_frame(sw, name))
        for f in sw.failures:
            fails.append({"case": name, **f})
    sweep_df = pd.concat(frames, ignore_index=True)
    fail_df = pd.DataFrame(fails, columns=["case", "omega_bar", "status", "message", "residual"])
    by = {k: sweep_df[sweep_df["case"] == k] for k in models}
    h = 0.5 * p.b
    gaps = {
        (a, c): max(_curve_gap(by[a], by[c], col) for col in ("delta2_max", "delta2_mean", "delta2_min"))
        for a, c in (("Model I", "Model III"), ("Model II", "Model III"), ("Model I", "Model II"))
    }
    worst = max(gaps.values())
    bands = impact_bands(by["Model III"], p.b)
    lo, hi = bands["impact"]
    dlo, dhi = bands["double_sided"]
    n_fail = {k: len(s.failures) for k, s in sweeps.items()}
    rows = [
        verdict(
            "fig07_models_agree",
            f"largest difference of delta2 max/mean/min between models: {worst / h * 100:.2f} % of b/2",
            holds=bool(worst <= 0.02 * h),
            note="compared on the omega_bar range every model covers; failed stretches: "
            + ", ".join(f"{k}: {v}" for k, v in n_fail.items()),
        ),
        verdict("fig07_impact_band_low", lo, note="Model III: delta2_min crosses b/2 (contact lost)"),
        verdict("fig07_impact_band_high", hi, note="Model III: delta2_min crosses back above b/2"),
        verdict("fig08_double_sided_low", dlo, note="Model III HBM: delta2_min crosses -b/2"),
        verdict("fig08_double_sided_high", dhi, note="Model III HBM: delta2_min crosses back above -b/2"),
    ]
    settings = {"harmonics": harmonics, "omega_bar": omega_bar, "sigma_per_m": sigma, "eps2_m": p.eps2,
                "n": p.n, "b_m": p.b, "n_time": sweeps["Model III"].settings["n_time"],
                "tol": sweeps["Model III"].settings["tol"]}
    return Study("fig07", {"sweep": sweep_df, "failures": fail_df}, claims_frame(rows), settings)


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
    of the HBM solution (Model III, order n). Returns one row per omega_bar
    with ``eps2_m`` (NaN if no sign change in ``bracket``), the bracket
    width, and the static estimate ``F / (k_g ((n-1)/n)^n)`` with F the
    largest mesh force of the solution at the lower end.
    """
    from . import hbm

    p = _params(params)
    n = p.n if n is None else n

    def margin(e: float, w: float) -> tuple[float, float]:
        s = Driveline(p, ModelIII(b=p.b, eps2=e, n=n))
        sol = hbm.solve(s, w, harmonics, stability=False)
        st = sol.stats()
        return st["delta2_max"] - 0.5 * p.b, st["force_max"]

    rows = []
    for w in omega_bars:
        a, c = bracket
        ma, Fa = margin(a, w)
        mc, _ = margin(c, w)
        if ma < 0 or mc >= 0:
            rows.append({"omega_bar": w, "eps2_m": np.nan, "bracket_m": np.nan,
                         "static_estimate_m": np.nan, "force_max_N": Fa})
            continue
        while c / a > 1 + rtol:
            mid = float(np.sqrt(a * c))
            if margin(mid, w)[0] >= 0:
                a = mid
            else:
                c = mid
        est = Fa / (p.k_g * ((n - 1) / n) ** n)
        rows.append({"omega_bar": w, "eps2_m": c, "bracket_m": c - a, "static_estimate_m": est,
                     "force_max_N": Fa})
    return pd.DataFrame(rows)


@cached
def fig13_eps2_effect(
    params: DrivelineParams | None = None,
    eps2_values: tuple[float, ...] = (1e-8, 5e-8, 1e-7),
    harmonics: int = 6,
    omega_bar: tuple[float, float] = (0.5, 1.5),
) -> Study:
    """HBM sweeps of Model III for several eps2 (Fig. 13), and where delta2_max < b/2 appears."""
    from . import hbm

    p = _params(params)
    frames, sweeps = [], {}
    for e in eps2_values:
        sw = hbm.sweep(Driveline(p, ModelIII(b=p.b, eps2=e, n=p.n)), omega_bar, harmonics=harmonics,
                       restart=True)
        sweeps[e] = sw
        frames.append(_sweep_frame(sw, f"eps2={e * 1e3:g} mm"))
    sweep_df = pd.concat(frames, ignore_index=True)
    h = 0.5 * p.b
    ref = sweep_df[sweep_df["case"] == f"eps2={eps2_values[0] * 1e3:g} mm"]
    dev = {}
    for e in eps2_values[1:]:
        other = sweep_df[sweep_df["case"] == f"eps2={e * 1e3:g} mm"]
        dev[e] = {col: _curve_gap(ref, other, col) for col in ("delta2_max", "delta2_min", "delta2_rms")}
    band = impact_bands(ref, p.b)["impact"]
    outside = {}
    for e in eps2_values:
        df = sweep_df[sweep_df["case"] == f"eps2={e * 1e3:g} mm"]
        mask = (df["omega_bar"] < band[0]) | (df["omega_bar"] > band[1])
        outside[e] = float(df.loc[mask, "delta2_max"].min() - h)
    loss = contact_loss_eps2(p, harmonics=harmonics)
    worst_dev = max(max(d["delta2_max"], d["delta2_rms"]) for d in dev.values())
    worst_min = max(d["delta2_min"] for d in dev.values())
    big = eps2_values[-1]
    rows = [
        verdict(
            "fig13_departs",
            "largest difference from eps2 = 1e-5 mm: " + "; ".join(
                f"{e * 1e3:g} mm: max {d['delta2_max'] * 1e6:.2f} um, RMS {d['delta2_rms'] * 1e6:.2f} um, "
                f"min {d['delta2_min'] * 1e6:.2f} um" for e, d in dev.items()),
            holds=bool(worst_dev > 0.01 * h),
            note=f"'departs' judged as a difference in delta2 max or RMS above 1 % of b/2 "
            f"({0.01 * h * 1e6:.2f} um). Outside the impact band the gear rests on its flank and eps2 "
            f"only moves the contact point by about eps2; the visible effect is on delta2_min inside "
            f"the band ({worst_min / h * 100:.1f} % of b/2)",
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
        ),
    ]
    settings = {"harmonics": harmonics, "omega_bar": omega_bar, "eps2_values_m": list(eps2_values),
                "n": p.n, "b_m": p.b, "impact_band": band,
                "n_time": sweeps[eps2_values[0]].settings["n_time"]}
    return Study("fig13", {"sweep": sweep_df, "contact_loss": loss}, claims_frame(rows), settings)


REGISTRY.update({"fig07": fig07_model_sweeps, "fig13": fig13_eps2_effect})


# --------------------------------------------------------------------------
# numerical simulation against harmonic balance: Figs 8-12
# --------------------------------------------------------------------------
def fig08_hbm_vs_ns(
    params: DrivelineParams | None = None,
    harmonics: int = 6,
    omega_bar: tuple[float, float] = (0.5, 1.5),
    ns_points: int = 101,
) -> Study:
    """HBM (Model III, N harmonics) against NS swept up and down (Fig. 8), with timings.

    The timings go to a frame of their own (``timing``), which the regression
    check does not compare: they depend on the machine and its load.
    """
    import time as _time

    from . import hbm, ns

    p = _params(params)
    sys_ = Driveline(p, ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    t0 = _time.perf_counter()
    hsw = hbm.sweep(sys_, omega_bar, harmonics=harmonics, stability=False)
    t_hbm = _time.perf_counter() - t0
    w = np.linspace(omega_bar[0], omega_bar[1], ns_points)
    up = ns.sweep(sys_, w, direction="up")
    down = ns.sweep(sys_, w, direction="down")
    frames = [_sweep_frame(hsw, f"HBM N={harmonics}")]
    for name, s in (("NS up", up), ("NS down", down)):
        df = s.to_frame()
        df.insert(0, "case", name)
        frames.append(df)
    sweep_df = pd.concat(frames, ignore_index=True)
    timing = pd.DataFrame([
        {"what": f"HBM sweep, N = {harmonics}, {len(hsw.points)} points", "seconds": t_hbm,
         "paper_seconds": 1200.0},
        {"what": f"NS sweep up, {ns_points} points", "seconds": up.elapsed, "paper_seconds": 7200.0},
        {"what": f"NS sweep down, {ns_points} points", "seconds": down.elapsed, "paper_seconds": 7200.0},
    ])
    h = 0.5 * p.b
    hb_df = frames[0]
    ns_df = frames[1]
    band_ns = impact_bands(ns_df, p.b)
    dlo, dhi = band_ns["double_sided"]
    in_band = ns_df[(ns_df["omega_bar"] >= dlo) & (ns_df["omega_bar"] <= dhi)]
    hb_at = np.interp(in_band["omega_bar"], hb_df["omega_bar"], hb_df["delta2_max"])
    diff = in_band["delta2_max"].to_numpy() - hb_at
    hyst = _curve_gap(frames[1], frames[2], "delta2_max")
    rows = [
        verdict(
            "fig08_hbm_underpredicts",
            f"NS - HBM of delta2_max over the NS double-sided band: mean {diff.mean() * 1e6:.2f} um, "
            f"largest {diff.max() * 1e6:.2f} um ({diff.max() / h * 100:.1f} % of b/2); "
            f"positive at {np.mean(diff > 0) * 100:.0f} % of the points",
            holds=bool(np.mean(diff > 0) >= 0.9),
            note=f"NS double-sided band {dlo:.3f}-{dhi:.3f} (101-point grid); up and down NS sweeps "
            f"differ by at most {hyst * 1e6:.2g} um in delta2_max (no hysteresis)",
        ),
        verdict("timing_ns", "see the timing table", status="not reproducible",
                note="hardware of 2016 against this machine; our times are in fig08_timing.csv"),
        verdict("timing_hbm", "see the timing table", status="not reproducible",
                note="hardware of 2016 against this machine; our times are in fig08_timing.csv"),
    ]
    settings = {"harmonics": harmonics, "omega_bar": omega_bar, "ns_points": ns_points, "b_m": p.b,
                "ns_rtol": up.settings.get("rtol", 1e-7)}
    return Study("fig08", {"sweep": sweep_df, "timing": timing}, claims_frame(rows), settings)


def _pair(p: DrivelineParams, omega_bar: float, harmonics: int):
    """NS steady state and HBM solution at one frequency, on the NS time grid."""
    from . import hbm, ns

    sys_ = Driveline(p, ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    r = ns.steady_state(sys_, omega_bar)
    h = hbm.solve(sys_, omega_bar, harmonics)
    if not (r.success and h.success):
        raise RuntimeError(f"omega_bar = {omega_bar}: NS {r.message}; HBM {h.message}")
    return sys_, r, h


def _time_histories(p, omega_bars, harmonics) -> pd.DataFrame:
    rows = []
    for w in omega_bars:
        sys_, r, h = _pair(p, w, harmonics)
        th_ns = r.time_history()
        th_h = h.time_history(r.steps_per_period)
        rows.append(pd.DataFrame({
            "omega_bar": w, "t_s": th_ns["t"],
            "delta1_ns_rad": th_ns["delta1"], "delta1_hbm_rad": th_h["delta1"],
            "delta2_ns_m": th_ns["delta2"], "delta2_hbm_m": th_h["delta2"],
            "F_ns_N": th_ns["F_gu"], "F_hbm_N": th_h["F_gu"],
        }))
    return pd.concat(rows, ignore_index=True)


def _spectra(p, omega_bars, harmonics, column) -> pd.DataFrame:
    from . import spectra

    rows = []
    for w in omega_bars:
        sys_, r, h = _pair(p, w, harmonics)
        th_h = h.time_history(r.steps_per_period)
        a_ns, ph_ns = r.harmonics(column, harmonics)
        a_h, ph_h = spectra.harmonics_of_samples(th_h[column].to_numpy(), harmonics)
        for k in range(harmonics + 1):
            rows.append({"omega_bar": w, "harmonic": k, "amp_ns": a_ns[k], "amp_hbm": a_h[k],
                         "phase_ns_rad": ph_ns[k], "phase_hbm_rad": ph_h[k],
                         "phase_diff_rad": float(np.angle(np.exp(1j * (ph_h[k] - ph_ns[k]))))})
    return pd.DataFrame(rows)


def _peaks(frame: pd.DataFrame, w: float, col: str) -> tuple[float, float]:
    d = frame[frame["omega_bar"] == w][col]
    return float(d.max()), float(d.min())


def fig09_time_histories(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """delta1(t) and delta2(t), HBM against NS, at single- and double-sided impacts (Fig. 9)."""
    p = _params(params)
    th = _time_histories(p, omega_bars, harmonics)
    rows = []
    gaps = {}
    for w in omega_bars:
        d = th[th["omega_bar"] == w]
        gaps[w] = (float(np.max(np.abs(d["delta1_ns_rad"] - d["delta1_hbm_rad"])) / np.ptp(d["delta1_ns_rad"])),
                   float(np.max(np.abs(d["delta2_ns_m"] - d["delta2_hbm_m"])) / (0.5 * p.b)))
    rows.append(verdict(
        "fig09_delta1_agrees",
        f"largest |NS - HBM| of delta1 at {omega_bars[0]}: {gaps[omega_bars[0]][0] * 100:.2f} % of its "
        f"peak-to-peak; of delta2: {gaps[omega_bars[0]][1] * 100:.1f} % of b/2",
        holds=bool(gaps[omega_bars[0]][0] < 0.05),
        note="'agree' judged as within 5 % of the peak-to-peak of delta1",
    ))
    rows.append(verdict(
        "fig09_double_sided_worse",
        f"largest |NS - HBM| of delta2: {gaps[omega_bars[0]][1] * 100:.1f} % of b/2 at {omega_bars[0]}, "
        f"{gaps[omega_bars[1]][1] * 100:.1f} % at {omega_bars[1]}",
        holds=bool(gaps[omega_bars[1]][1] > gaps[omega_bars[0]][1]),
    ))
    return Study("fig09", {"time": th}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics, "b_m": p.b})


def fig10_mesh_force(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """F_gu(t), HBM against NS (Fig. 10), with the peaks the paper quotes."""
    p = _params(params)
    th = _time_histories(p, omega_bars, harmonics)
    w1, w2 = omega_bars
    ns1, _ = _peaks(th, w1, "F_ns_N")
    hb1, _ = _peaks(th, w1, "F_hbm_N")
    ns2max, ns2min = _peaks(th, w2, "F_ns_N")
    hb2max, hb2min = _peaks(th, w2, "F_hbm_N")
    peaks = pd.DataFrame([
        {"omega_bar": w1, "method": "NS", "F_max_N": ns1, "F_min_N": _peaks(th, w1, "F_ns_N")[1]},
        {"omega_bar": w1, "method": f"HBM N={harmonics}", "F_max_N": hb1, "F_min_N": _peaks(th, w1, "F_hbm_N")[1]},
        {"omega_bar": w2, "method": "NS", "F_max_N": ns2max, "F_min_N": ns2min},
        {"omega_bar": w2, "method": f"HBM N={harmonics}", "F_max_N": hb2max, "F_min_N": hb2min},
    ])
    rows = [
        verdict("fig10_single_sided_peak", ns1, note=f"NS peak on the sampled period; HBM gives {hb1:.0f} N"),
        verdict("fig10_double_sided_max", ns2max, note=f"NS; HBM gives {hb2max:.0f} N"),
        verdict("fig10_double_sided_min", ns2min, note=f"NS; HBM gives {hb2min:.0f} N"),
    ]
    return Study("fig10", {"time": th, "peaks": peaks}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics})


PHASE_AGREE_RAD = 0.1


def _phase_verdicts(spec: pd.DataFrame, w_single: float, w_double: float, ids: tuple[str, str],
                    double_rule: str) -> list[dict]:
    s = spec[(spec["omega_bar"] == w_single) & (spec["harmonic"] >= 1)]
    d = spec[(spec["omega_bar"] == w_double) & (spec["harmonic"] >= 1)]
    ds, dd = np.abs(s["phase_diff_rad"].to_numpy()), np.abs(d["phase_diff_rad"].to_numpy())
    single_holds = bool(np.all(ds[:3] <= PHASE_AGREE_RAD) and np.all(ds[3:] > PHASE_AGREE_RAD))
    if double_rule == "all":
        double_holds = bool(np.all(dd > PHASE_AGREE_RAD))
    else:  # all but the first
        double_holds = bool(dd[0] <= PHASE_AGREE_RAD and np.all(dd[1:] > PHASE_AGREE_RAD))
    fmt = lambda a: ", ".join(f"{x:.2f}" for x in a)  # noqa: E731
    note = f"'agree' means |phase difference| <= {PHASE_AGREE_RAD} rad"
    return [
        verdict(ids[0], f"|HBM - NS| phase, harmonics 1-6: {fmt(ds)} rad", holds=single_holds, note=note),
        verdict(ids[1], f"|HBM - NS| phase, harmonics 1-6: {fmt(dd)} rad", holds=double_holds, note=note),
    ]


def fig11_spectra_delta2(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """Harmonic amplitudes and phases of delta2, HBM against NS (Fig. 11)."""
    p = _params(params)
    spec = _spectra(p, omega_bars, harmonics, "delta2")
    rows = _phase_verdicts(spec, *omega_bars, ("fig11_phase_single", "fig11_phase_double"), "all")
    return Study("fig11", {"spectrum": spec}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics, "unit": "m"})


def fig12_spectra_force(params=None, omega_bars=(0.825, 1.0), harmonics: int = 6) -> Study:
    """Harmonic amplitudes and phases of F_gu, HBM against NS (Fig. 12)."""
    p = _params(params)
    spec = _spectra(p, omega_bars, harmonics, "F_gu")
    rows = _phase_verdicts(spec, *omega_bars, ("fig12_phase_single", "fig12_phase_double"), "but_first")
    return Study("fig12", {"spectrum": spec}, claims_frame(rows),
                 {"omega_bars": list(omega_bars), "harmonics": harmonics, "unit": "N"})


REGISTRY.update({"fig08": fig08_hbm_vs_ns, "fig09": fig09_time_histories, "fig10": fig10_mesh_force,
                 "fig11": fig11_spectra_delta2, "fig12": fig12_spectra_force})


@cached
def ns_accuracy(
    params: DrivelineParams | None = None,
    omega_bars: tuple[float, ...] = (0.825, 1.0),
    points_per_mode: tuple[int, ...] = (12, 24, 48, 96),
    ref_rtol: float = 1e-11,
) -> Study:
    """Step refinement of the NS against a tight solve_ivp reference over one steady period.

    The reference (DOP853, ``ref_rtol``) starts from the NS steady state at
    the finest step and is sampled at 200001 points; the errors are relative
    to its extremes of F_gu and delta2.
    """
    from scipy.integrate import solve_ivp

    from . import ns

    p = _params(params)
    sys_ = Driveline(p, ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    Minv = np.linalg.inv(sys_.M)

    def f(t, y, w):
        x, v = y[:3], y[3:]
        a = Minv @ (sys_.excitation(t, w) - sys_.C @ v - sys_.K @ x
                    - sys_.nonlinear_force(x[:, None])[:, 0])
        return np.concatenate([v, a])

    rows = []
    for wb in omega_bars:
        fine = ns.steady_state(sys_, wb, points_per_mode=max(points_per_mode), rtol=1e-10)
        w = wb * sys_.omega_ref
        T = 2 * np.pi / w
        ref = solve_ivp(f, (0, T), fine.y[:, 0], method="DOP853", args=(w,), rtol=ref_rtol,
                        atol=1e-15, dense_output=True)
        Y = ref.sol(np.linspace(0, T, 200001))
        F = sys_.mesh_force(Y[1])
        for ppm in points_per_mode:
            r = ns.steady_state(sys_, wb, points_per_mode=ppm, rtol=1e-10)
            st = r.stats()
            rows.append({
                "omega_bar": wb, "points_per_mode": ppm, "steps_per_period": r.steps_per_period,
                "err_F_max": st["force_max"] / F.max() - 1,
                "err_F_min": (st["force_min"] / F.min() - 1) if F.min() < 0 else 0.0,
                "err_delta2_max": (st["delta2_max"] - Y[1].max()) / abs(Y[1].max()),
                "err_delta2_min": (st["delta2_min"] - Y[1].min()) / abs(Y[1].min()),
            })
    tab = pd.DataFrame(rows)
    default = tab[tab["points_per_mode"] == 48]
    worst = float(default[["err_F_max", "err_F_min", "err_delta2_max", "err_delta2_min"]].abs().to_numpy().max())
    return Study("ns_accuracy", {"refinement": tab}, claims_frame([]),
                 {"omega_bars": list(omega_bars), "ref_rtol": ref_rtol, "worst_default": worst})


REGISTRY.update({"ns_accuracy": ns_accuracy})


# --------------------------------------------------------------------------
# the feasibility study: Tables 3 and 4, Fig. 14
# --------------------------------------------------------------------------
#: the protocol's settings (recorded with every verdict)
PROTOCOL = {
    "omega_bar": (0.5, 1.5),
    "residual_max": 1e-8,      # every accepted point: ||R|| / ||F|| below this
    "h_min": 1e-6,             # arclength: the step may not fall below this
    "natural_step": 0.005,     # natural stepping: omega_bar step
    "natural_max_iter": 40,    # natural stepping: Newton iterations per point
    "arclength_max_iter": 8,   # arclength: corrector iterations per step
}


def feasibility(system: Driveline, harmonics: int, method: str = "arclength",
                n_time: int | None = None) -> dict[str, Any]:
    """The protocol's verdict: did the HBM sweep "accomplish" the response?

    Accomplished means: the sweep over ``PROTOCOL["omega_bar"]`` reaches its
    end without a restart; every accepted point has a relative residual below
    ``PROTOCOL["residual_max"]``; for ``"arclength"`` no step had to fall
    below ``h_min`` (``max_iter`` corrector iterations per step), for
    ``"natural"`` every point of the fixed grid converged from the previous
    one within ``natural_max_iter`` Newton iterations.

    Returns
    -------
    dict
        ``accomplished`` (bool), ``reason``, ``omega_bar_reached`` (the end of
        the converged path, or the first failed grid point), ``points``,
        ``max_residual``, and the settings used.
    """
    from . import hbm

    P = PROTOCOL
    if method == "natural":
        sw = hbm.sweep(system, P["omega_bar"], harmonics=harmonics, n_time=n_time, method="natural",
                       step=P["natural_step"], max_iter=P["natural_max_iter"], stability=False,
                       tol=1e-10, stop_on_failure=True)
    else:
        sw = hbm.sweep(system, P["omega_bar"], harmonics=harmonics, n_time=n_time,
                       max_iter=P["arclength_max_iter"], h_min=P["h_min"], stability=False, tol=1e-10)
    res = max((q.residual for q in sw.points), default=math.nan)
    if method == "natural" and sw.failures:
        reached = sw.failures[0]["omega_bar"]
    else:
        reached = max((q.omega_bar for q in sw.points), default=math.nan)
    ok = bool(sw.success and res < P["residual_max"])
    reason = "accomplished" if ok else sw.message
    return {"accomplished": ok, "reason": reason, "omega_bar_reached": float(reached),
            "points": len(sw.points), "max_residual": float(res), "method": method,
            "harmonics": harmonics, "n_time": sw.settings["n_time"], "sweep": sw}


def _model_of(p: DrivelineParams, name: str, sigma: float | None = None, eps2: float | None = None,
              n: int | None = None):
    if name == "Model I":
        return ModelI(b=p.b, sigma=sigma or p.sigma_g)
    if name == "Model II":
        return ModelII(b=p.b, sigma=sigma or p.sigma_g)
    return ModelIII(b=p.b, eps2=eps2 or p.eps2, n=n or p.n)


def failure_diagnosis(p: DrivelineParams, table: pd.DataFrame) -> pd.DataFrame:
    """Evidence at the last accepted point of every failed arclength sweep.

    Columns: the omega_bar reached; delta2 min/max there relative to +-b/2
    (in um: a value near 0 means an extreme of delta2(t) grazes a contact
    point); the smallest distance of any AFT sample of delta2 from +-b/2 in
    units of the switch width of the model (1/sigma or eps1), and in units of
    the sample spacing of delta2; the condition number of the Jacobian; Hill
    stability; the NS steady state's regime and delta2_min at that omega_bar.
    """
    from . import ns

    out = []
    for _, r in table[(table["method"] == "arclength") & ~table["accomplished"]].iterrows():
        sw = r["_sweep"]
        last = sw.points[-1]
        hb = last.hb
        z = last.coefficients.ravel()
        _, J, _, _ = hb.residual(z, last.omega_bar)
        Js = J * hb.scale[None, :]
        st = last.stats()
        X = hb.time_samples(z)[1]
        h = 0.5 * p.b
        width = (1.0 / r["sigma_per_m"]) if np.isfinite(r["sigma_per_m"]) else (p.n - 1) * p.eps2
        dist = float(np.min(np.abs(np.abs(X) - h)))
        spacing = float(np.max(np.abs(np.diff(np.append(X, X[0])))))
        s = hb.hill_exponents(z, last.omega_bar)
        nsr = ns.steady_state(hb.system, last.omega_bar)
        nst = nsr.stats() if nsr.success else {}
        out.append({
            "model": r["model"], "harmonics": r["harmonics"], "omega_bar": last.omega_bar,
            "d2min_minus_neg_b2_um": (st["delta2_min"] + h) * 1e6,
            "d2max_minus_b2_um": (st["delta2_max"] - h) * 1e6,
            "nearest_sample_in_switch_widths": dist / width,
            "switch_width_in_sample_spacings": width / spacing,
            "cond_jacobian": float(np.linalg.cond(Js)),
            "hill_stable": bool(np.all(s.real < 1e-6 * hb.Omega(last.omega_bar))),
            "ns_regime": nst.get("regime", "failed"),
            "ns_d2min_mm": nst.get("delta2_min", np.nan) * 1e3,
            "hbm_d2min_mm": st["delta2_min"] * 1e3,
        })
    return pd.DataFrame(out)


@cached
def table3_feasibility(
    params: DrivelineParams | None = None,
    harmonics: tuple[int, ...] = (6, 8, 10, 12),
    sigmas: tuple[float, ...] = (1e6, 1e8, 1e10),
) -> Study:
    """Table 3 under the protocol: models x N x procedure, plus sigma_g and time samples."""

    p = _params(params)
    rows = []
    for name in ("Model I", "Model II", "Model III"):
        sys_ = Driveline(p, _model_of(p, name))
        for N in harmonics:
            for method in ("natural", "arclength"):
                v = feasibility(sys_, N, method)
                rows.append({"study": "paper settings", "model": name,
                             "sigma_per_m": p.sigma_g if name != "Model III" else np.nan,
                             **{k: v[k] for k in ("harmonics", "method", "n_time", "accomplished",
                                                  "omega_bar_reached", "points", "max_residual", "reason")},
                             "_sweep": v["sweep"]})
    for name in ("Model I", "Model II"):
        for s in sigmas:
            if s == p.sigma_g:
                continue
            sys_ = Driveline(p, _model_of(p, name, sigma=s))
            for N in harmonics:
                v = feasibility(sys_, N, "arclength")
                rows.append({"study": "sigma_g", "model": name, "sigma_per_m": s,
                             **{k: v[k] for k in ("harmonics", "method", "n_time", "accomplished",
                                                  "omega_bar_reached", "points", "max_residual", "reason")}})
    # more time samples per period (aliasing of the sharp force grows with N)
    from .hbm import default_n_time

    for name in ("Model I", "Model III"):
        sys_ = Driveline(p, _model_of(p, name))
        for N in harmonics:
            v = feasibility(sys_, N, "arclength", n_time=4 * default_n_time(N))
            rows.append({"study": "4x time samples", "model": name,
                         "sigma_per_m": p.sigma_g if name != "Model III" else np.nan,
                         **{k: v[k] for k in ("harmonics", "method", "n_time", "accomplished",
                                              "omega_bar_reached", "points", "max_residual", "reason")}})
    tab = pd.DataFrame(rows)
    base = tab[tab["study"] == "paper settings"]
    diag = failure_diagnosis(p, base)

    def pattern(method):
        out = {}
        for (m, N), g in base[base["method"] == method].groupby(["model", "harmonics"]):
            out[(m, N)] = bool(g["accomplished"].iloc[0])
        return out

    paper = {(m, N): (N == 6 or m == "Model III") for m in ("Model I", "Model II", "Model III")
             for N in harmonics}
    verdicts = []
    for method in ("natural", "arclength"):
        pat = pattern(method)
        agree = sum(pat[k] == paper[k] for k in paper)
        txt = "; ".join(
            f"{m.split()[1]}: " + "".join("O" if pat[(m, N)] else "x" for N in harmonics)
            for m in ("Model I", "Model II", "Model III"))
        verdicts.append(verdict(
            f"table3_pattern_{method}",
            f"{txt} (N = {', '.join(map(str, harmonics))}); {agree} of {len(paper)} cells as in the paper",
            holds=agree == len(paper),
            note="O: the sweep accomplished under the protocol; x: not. See the chapter "
                 "'Why harmonic balance fails' for where and why",
        ))
    return Study("table3", {"feasibility": tab.drop(columns=["_sweep"], errors="ignore"),
                            "diagnosis": diag}, claims_frame(verdicts),
                 {"protocol": dict(PROTOCOL), "harmonics": list(harmonics), "sigmas": list(sigmas)})


#: Table 4 of the paper, eps2 [mm] against N
PAPER_TABLE4_MM = {6: 1e-7, 8: 1e-3, 10: 2e-3, 12: 3e-3}


@cached
def table4_min_eps2(
    params: DrivelineParams | None = None,
    harmonics: tuple[int, ...] = (6, 8, 10, 12),
    grid: tuple[float, ...] = (1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 2e-6, 2.6e-6),
) -> Study:
    """The smallest feasible eps2 [m] for each N on a log grid (Table 4, Fig. 14b).

    For each N the grid is scanned upwards with the protocol (arclength) and
    stops at the first feasible eps2. The grid ends below Model III's limit
    b/(2(n-1)) = 2.63e-6 m for n = 20.
    """
    p = _params(params)
    rows = []
    for N in harmonics:
        for e in grid:
            v = feasibility(Driveline(p, ModelIII(b=p.b, eps2=e, n=p.n)), N, "arclength")
            rows.append({"harmonics": N, "eps2_m": e, "accomplished": v["accomplished"],
                         "omega_bar_reached": v["omega_bar_reached"], "reason": v["reason"]})
            if v["accomplished"]:
                break
    scan = pd.DataFrame(rows)
    best = []
    for N in harmonics:
        ok = scan[(scan["harmonics"] == N) & scan["accomplished"]]
        best.append({"harmonics": N, "eps2_min_m": float(ok["eps2_m"].min()) if len(ok) else np.nan,
                     "paper_eps2_mm": PAPER_TABLE4_MM.get(N, np.nan),
                     "paper_valid_for_n20": PAPER_TABLE4_MM.get(N, np.nan) * 1e-3 * (p.n - 1) < 0.5 * p.b})
    tab = pd.DataFrame(best)
    rows_v = []
    for r in tab.itertuples():
        ours = r.eps2_min_m * 1e3
        rows_v.append(verdict(
            f"table4_N{r.harmonics}", float(ours) if np.isfinite(ours) else float("nan"),
            note=("smallest feasible value on our grid (mm); "
                  + ("" if r.paper_valid_for_n20 else "the paper's value is outside Model III's range for n = 20; ")
                  + "grid " + ", ".join(f"{g * 1e3:g}" for g in grid) + " mm"),
        ))
    return Study("table4", {"scan": scan, "min_eps2": tab}, claims_frame(rows_v),
                 {"harmonics": list(harmonics), "grid_m": list(grid), "n": p.n})


@cached
def fig14_eps2_accuracy(
    params: DrivelineParams | None = None,
    harmonics: tuple[int, ...] = (6, 8, 10, 12),
    ns_points: int = 101,
) -> Study:
    """delta1 max/mean/min for each N at its smallest feasible eps2 and at the paper's
    Table 4 value (Fig. 14a), and the accuracy of each against the NS."""
    from . import hbm, ns

    p = _params(params)
    t4 = table4_min_eps2(p, harmonics)
    mins = dict(zip(t4.frames["min_eps2"]["harmonics"], t4.frames["min_eps2"]["eps2_min_m"]))
    sys_ns = Driveline(p, ModelIII(b=p.b, eps2=p.eps2, n=p.n))
    ref = ns.sweep(sys_ns, np.linspace(0.5, 1.5, ns_points), direction="up").to_frame()
    cases = []
    for N in harmonics:
        cases.append((N, mins[N], p.n, "smallest feasible"))
        e_paper = PAPER_TABLE4_MM[N] * 1e-3
        n_paper = p.n if (p.n - 1) * e_paper < 0.5 * p.b else 16  # 3e-3 mm needs n <= 16
        cases.append((N, e_paper, n_paper, "paper's Table 4" + ("" if n_paper == p.n else ", n = 16")))
    frames, acc = [], []
    h = 0.5 * p.b
    for N, e, n, label in cases:
        if not np.isfinite(e):
            continue
        sw = hbm.sweep(Driveline(p, ModelIII(b=p.b, eps2=e, n=n)), (0.5, 1.5), harmonics=N,
                       stability=False)
        df = _sweep_frame(sw, f"N={N}, eps2={e * 1e3:g} mm ({label})")
        frames.append(df)
        row = {"harmonics": N, "eps2_m": e, "n": n, "which": label, "sweep_complete": sw.success}
        for col in ("delta1_max", "delta1_min", "delta2_max", "delta2_min"):
            g = np.interp(ref["omega_bar"], df["omega_bar"], df[col])
            row[f"err_{col}"] = float(np.max(np.abs(g - ref[col])))
        acc.append(row)
    sweep_df = pd.concat(frames, ignore_index=True)
    acc_df = pd.DataFrame(acc)
    small = acc_df[acc_df["which"] == "smallest feasible"].set_index("harmonics")
    paper = acc_df[acc_df["which"].str.startswith("paper")].set_index("harmonics")
    grow = paper["err_delta1_max"].to_numpy()
    rows = [verdict(
        "fig14_discrepancy_grows",
        "largest |HBM - NS| of delta1_max at the paper's eps2: "
        + ", ".join(f"N={N}: {v * 1e3:.2f} mrad" for N, v in paper["err_delta1_max"].items())
        + "; at our smallest feasible eps2: "
        + ", ".join(f"N={N}: {v * 1e3:.2f} mrad" for N, v in small["err_delta1_max"].items()),
        holds=bool(grow[-1] > grow[0]),
        note="the HBM's error against the NS, where the paper compares with N = 6; "
             "delta2 errors are in the accuracy table (b/2 = 0.05 mm)",
    )]
    return Study("fig14", {"sweep": sweep_df, "accuracy": acc_df, "min_eps2": t4.frames["min_eps2"]},
                 claims_frame(rows), {"harmonics": list(harmonics), "b_m": p.b, "h_m": h})


REGISTRY.update({"table3": table3_feasibility, "table4": table4_min_eps2, "fig14": fig14_eps2_accuracy})
