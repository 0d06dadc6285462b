"""Beyond the paper: harmonic balance without smoothing, against the exact branch continued.

The paper closes (Sect. 5) by calling for "analytical formulations for
clearance-type nonlinearities for HBM". :func:`hbm_without_smoothing` is that
study for the paper's driveline with the unsmoothed backlash of Eq. (4):

* the exact branch over [0.5, 1.5] (:func:`driveline.exact.branch`: the
  event-driven orbit continued by pseudo-arclength, every fold, change of
  stability and grazing located);
* the analytical harmonic balance (the exact projection of the piecewise-
  linear law, ``driveline._pwfourier``; no samples, no smoothing) swept by
  the library's default continuation at ``sweep_harmonics``, with its folds;
* the same harmonic balance solved at ``grid`` frequencies for every N of
  ``harmonics`` from the truncated Fourier series of the exact orbit (the
  harmonic-balance solution nearest the exact one; failing that, from the
  solution with the next smaller N; failing that, where the default sweep at
  that N crossed the frequency, the sweep's solution nearest the exact
  orbit), its error in the peaks of delta2 and F_gu against the exact orbit,
  and, where none converged, what Newton met (the residual where it stopped,
  the Jacobian's condition there, the full step's growth of the residual);
* the folds of the paper's working HBM (Model III at eps2 = 1e-5 mm, sampled
  AFT) at ``fold_harmonics``, each set against the exact branch and against
  the analytical HBM of the unsmoothed law at the same N: physical (the exact
  branch folds there), a truncation artefact (no exact fold; the unsmoothed
  HBM folds there too) or the smoothing's (no exact fold; the unsmoothed HBM
  does not fold there);
* the cost of a sweep, analytical against the sampled AFT with the paper's
  smoothing at the same N.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pandas as pd

from .. import exact, hbm, parallel
from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..paper import Driveline
from ..params import DrivelineParams
from ..smoothing import ExactBacklash
from ._base import Study, paper_params, require, sweep_frame

__all__ = ["hbm_without_smoothing", "default_sweep", "exact_branch", "fold_origins", "observed_rate", "findings", "RANGE"]

#: the range of every sweep
RANGE = (0.5, 1.5)

#: the peaks compared, and what each error is relative to
PEAKS = {"delta2_max": "b/2", "delta2_min": "b/2", "force_max": "largest |F|", "force_min": "largest |F|"}


#: the least ratio of the largest N to the smallest over which a rate in N is fitted (a decade)
RATE_SPAN = 10.0


def observed_rate(N: np.ndarray, err: np.ndarray) -> float:
    """The least-squares slope of log(err) against log(N): NaN with fewer than two positive errors, or when
    they span less than ``RATE_SPAN`` (a decade) in N, where a slope is not a rate (four points within a
    factor 2 in N had local slopes 2.4, 4.1 and 6.8).

    Parameters
    ----------
    N : array_like
        Numbers of harmonics.
    err : array_like
        The errors at those N (non-finite and non-positive ones are left out).

    Returns
    -------
    float
        The observed rate p of ``err ~ N^p``.
    """
    N, err = np.asarray(N, dtype=float), np.asarray(err, dtype=float)
    ok = np.isfinite(err) & (err > 0)
    if ok.sum() < 2 or N[ok].max() < RATE_SPAN * N[ok].min():
        return float("nan")
    return float(np.polyfit(np.log(N[ok]), np.log(err[ok]), 1)[0])


def _reached(br: exact.ExactBranch) -> float:
    """The largest omega_bar an exact branch reached (the end of its range when it completed)."""
    return max((float(q.omega_bar) for q in br.points), default=float("nan"))


def _fall_text(beyond: pd.DataFrame, rate: float) -> str:
    """How the peak-force error beyond the contact mode falls, in words, from the accuracy table's rows."""
    if len(beyond) < 2:
        return "too few N converged everywhere to say how the error falls."
    e = beyond["err_force_max"].to_numpy() * 100
    Ns = beyond["harmonics"].astype(int).to_numpy()
    path = ", ".join(f"{x:.2g} % at N = {N}" for x, N in zip(e, Ns))
    if np.isfinite(rate):
        return f"the error goes {path}: N^{rate:.2f} over a decade of N."
    return (f"the error goes {path}; over a factor {Ns[-1] / Ns[0]:.2g} in N, no rate is fitted (a rate needs "
            "a decade of N).")


@cached
def exact_branch(params: DrivelineParams) -> exact.ExactBranch:
    """The driveline's exact branch over :data:`RANGE` (:func:`driveline.exact.branch` of the
    unsmoothed backlash; about 100 s), cached so that every chapter that needs its folds, grazings
    or stability shares one computation.

    Parameters
    ----------
    params : DrivelineParams
        The driveline's parameters.

    Returns
    -------
    ExactBranch
        Its points, folds, stability changes and grazings.
    """
    return exact.branch(Driveline(params, ExactBacklash), RANGE)


def _exact_task(params: DrivelineParams) -> dict[str, Any]:
    br = exact_branch(params)
    return {"branch": br, "seconds": br.elapsed}


@cached
def default_sweep(params: DrivelineParams, harmonics: int, model: str = "unsmoothed") -> dict[str, Any]:
    """The library's default sweep over [0.5, 1.5] of the analytical HBM of the unsmoothed law (``model``
    "unsmoothed") or of the paper's Model III (sampled AFT), its located folds and its wall time [s];
    cached, so that every chapter that compares with it shares one computation.

    Parameters
    ----------
    params : DrivelineParams
        The driveline's parameters.
    harmonics : int
        N.
    model : {"unsmoothed", "Model III"}
        The law: the exact backlash (analytical projection) or the paper's Model III (sampled AFT).

    Returns
    -------
    dict
        ``N``, ``model``, ``sweep`` (the HBMSweep), ``folds`` (:func:`driveline.hbm.locate_folds`),
        ``seconds``.
    """
    if model not in ("unsmoothed", "Model III"):
        raise ValueError(f"model must be 'unsmoothed' or 'Model III', got {model!r}")
    sys_ = Driveline(params, ExactBacklash) if model == "unsmoothed" else Driveline(params)
    t0 = time.perf_counter()
    sw = hbm.sweep(sys_, RANGE, harmonics=harmonics, stability=False)
    seconds = time.perf_counter() - t0
    folds = hbm.locate_folds(sw) if sw.points else pd.DataFrame(columns=["omega_bar", "kind"])
    return {"N": harmonics, "model": model, "sweep": sw, "folds": folds, "seconds": seconds}


def _sweep_task(params: DrivelineParams, N: int, model: str) -> dict[str, Any]:
    """One default sweep (:func:`default_sweep`)."""
    return default_sweep(params, N, model)


def _exact_references(params: DrivelineParams, grid: tuple[float, ...], harmonics: int) -> list[dict[str, Any]]:
    """The exact orbit at each frequency of the grid, as the pointwise comparison needs it: its truncated
    Fourier series up to ``harmonics`` (from 8192 samples; the series at a smaller N is its first 2N + 1
    coefficients) and its peaks. Each orbit is found from the exact steady state's start and solved
    once more from its own state, the reference of every N."""
    sys_ = Driveline(params, ExactBacklash)
    out = []
    for w in grid:
        y0 = require(exact.steady_state(sys_, w), f"the exact orbit at {w}").y0
        ex_pt = require(exact.steady_state(sys_, w, y0=y0), f"the exact orbit at {w}")
        _, X, _ = ex_pt.samples(8192)
        out.append({"series": hbm.coefficients_of_samples(X, harmonics), "stats": ex_pt.stats()})
    return out


def _pointwise_task(params: DrivelineParams, omega_bar: float, harmonics: tuple[int, ...],
                    reference: dict[str, Any]) -> list[dict[str, Any]]:
    """The analytical HBM at one frequency of the grid for every N of ``harmonics`` (ascending), from the
    exact orbit's series (:func:`_exact_references`); failing that, from the solution with the next
    smaller N (itself from the exact series: the one solved just before), padded."""
    sys_ = Driveline(params, ExactBacklash)
    h = 0.5 * params.b
    w = omega_bar
    series, st_e = reference["series"], reference["stats"]
    f_scale = max(abs(st_e["force_max"]), abs(st_e["force_min"]))
    rows = []
    prev = None   # the solution with the next smaller N from the exact series
    for N in harmonics:
        t0 = time.perf_counter()
        sol = first = hbm.solve(sys_, w, N, guess=series[:, :2 * N + 1], homotopy=False, stability=False,
                                max_iter=60)
        route = "exact series"
        if not sol.success and prev is not None and prev.success:
            sol = hbm.solve(sys_, w, N, guess=hbm.resize(prev.coefficients, N), homotopy=False, stability=False,
                            max_iter=60)
            route = "smaller N"
        prev = first
        row = {"omega_bar": w, "harmonics": N, "success": bool(sol.success), "route": route if sol.success else "",
               "iterations": sol.iterations, "grazing": sol.grazing, "seconds": time.perf_counter() - t0}
        row.update(_newton_diagnosis(first, series[:, :2 * N + 1]))
        if sol.success:
            row.update(_errors(sol, st_e, h, f_scale), series_distance=_series_distance(sol, series))
        rows.append(row)
    return rows


def _errors(sol: hbm.HBMResult, st_e: dict[str, float], h: float, f_scale: float) -> dict[str, float]:
    """The peak errors of a solution against the exact orbit's peaks ``st_e`` (relative, :data:`PEAKS`)."""
    st = sol.stats()
    scale = {"b/2": h, "largest |F|": f_scale}
    return {f"err_{k}": abs(st[k] - st_e[k]) / scale[rel] for k, rel in PEAKS.items()}


def _series_distance(sol: hbm.HBMResult, series: np.ndarray) -> float:
    """How far a solution lies from the exact orbit's truncated series at its N: the norm of the difference
    over the series' norm, in the harmonic balance's scaled unknowns."""
    z = series[:, :sol.coefficients.shape[1]].ravel() / sol.hb.scale
    return float(np.linalg.norm(sol.coefficients.ravel() / sol.hb.scale - z) / np.linalg.norm(z))


def _newton_diagnosis(first: hbm.HBMResult, start: np.ndarray) -> dict[str, float]:
    """What Newton met from the exact orbit's truncated series: the scaled residual of the series itself
    (``start_residual``; Newton's tolerance is on this norm), and, where it did not converge, the residual
    where it stopped (``stop_residual``), the condition number of the Jacobian there (``stop_cond``) and
    how much the full Newton step from there multiplies the residual (``full_step_growth``; a line search
    along a direction the Jacobian gets right shortens a step that grows it)."""
    fun = first.hb.scaled(omega_bar=first.omega_bar)
    out = {"start_residual": float(np.linalg.norm(fun(start.ravel() / first.hb.scale, 1.0, False)[0]))}
    if first.success:
        return {**out, "stop_residual": np.nan, "stop_cond": np.nan, "full_step_growth": np.nan}
    u = first.coefficients.ravel() / first.hb.scale
    r, J, _ = fun(u, 1.0, True)
    with np.errstate(all="ignore"):
        try:
            dx = np.linalg.solve(J, -r)
            grow = float(np.linalg.norm(fun(u + dx, 1.0, False)[0]) / np.linalg.norm(r))
        except np.linalg.LinAlgError:
            grow = np.inf
        cond = float(np.linalg.cond(J))
    return {**out, "stop_residual": float(np.linalg.norm(r)), "stop_cond": cond, "full_step_growth": grow}


def _span(values: pd.Series, fmt: str) -> str:
    """'a-b' of the finite values of a column, in a format ('' when there are none)."""
    v = values.to_numpy(float)
    v = v[np.isfinite(v)]
    if not v.size:
        return ""
    lo, hi = format(v.min(), fmt), format(v.max(), fmt)
    return lo if lo == hi else f"{lo}-{hi}"


def _why_not(g: pd.DataFrame, swept: bool) -> str:
    """Why some frequencies of one N have no solution, from the pointwise rows' Newton diagnosis ('' when
    every one converged)."""
    bad = g[~g["success"].astype(bool)]
    if not len(bad):
        return ""
    return (f"{len(bad)} of {len(g)} frequencies: Newton from the exact orbit's series (scaled residual "
            f"{_span(bad['start_residual'], '.2g')}) stops at {_span(bad['stop_residual'], '.2g')}, the Jacobian's "
            f"condition there {_span(bad['stop_cond'], '.1e')}, the full Newton step multiplying the residual by "
            f"{_span(bad['full_step_growth'], '.2g')}; the next smaller N's solution, where there is one, fails "
            "too, and " + ("the default sweep at this N has no converged solution there" if swept else
                           "no default sweep is run at this N"))


def _from_sweeps(points: list[dict[str, Any]], sweeps: list[dict[str, Any]], references: list[dict[str, Any]],
                 grid: tuple[float, ...], h: float) -> None:
    """Fill each pointwise row that no start converged from where the default sweep at that N crossed its
    frequency (route "default sweep"): of the sweep's solutions there, the one nearest the exact orbit's
    series; the row records how many the sweep had (``sheets``) and how far the nearest lies."""
    by_N = {r["N"]: r["sweep"] for r in sweeps if r["model"] == "unsmoothed"}
    for row in points:
        if row["success"] or row["harmonics"] not in by_N:
            continue
        ref = references[list(grid).index(row["omega_bar"])]
        sols = [q for q in by_N[row["harmonics"]].at(row["omega_bar"]) if q.success]
        if not sols:
            continue
        d = [_series_distance(q, ref["series"]) for q in sols]
        q = sols[int(np.argmin(d))]
        st_e = ref["stats"]
        f_scale = max(abs(st_e["force_max"]), abs(st_e["force_min"]))
        row.update(success=True, route="default sweep", sheets=len(sols), series_distance=float(min(d)),
                   **_errors(q, st_e, h, f_scale))


def _task(kind: str, *args: Any) -> Any:
    """One of the study's independent computations (module level, so that workers can run it)."""
    return {"exact": _exact_task, "sweep": _sweep_task, "points": _pointwise_task, "window": _window_task}[kind](*args)


def _window_task(params: DrivelineParams, N: int, window: tuple[float, float]) -> dict[str, Any]:
    """The analytical HBM at a large N swept over a window, started from the exact orbit's series."""
    sys_ = Driveline(params, ExactBacklash)
    ex = require(exact.steady_state(sys_, window[0]), f"the exact orbit at {window[0]}")
    _, X, _ = ex.samples(8192)
    t0 = time.perf_counter()
    sw = hbm.sweep(sys_, window, harmonics=N, stability=False, guess=hbm.coefficients_of_samples(X, N))
    return {"N": N, "window": window, "sweep": sw, "folds": hbm.locate_folds(sw) if sw.points else pd.DataFrame(),
            "seconds": time.perf_counter() - t0}


def fold_origins(smoothed: pd.DataFrame, unsmoothed: pd.DataFrame, exact_folds: pd.DataFrame,
                 tol: float, covered: tuple[float, float] | None = None) -> pd.DataFrame:
    """Each fold of a smoothed HBM branch set against the exact branch's folds and the unsmoothed HBM's.

    Parameters
    ----------
    smoothed, unsmoothed : DataFrame
        Located folds (``omega_bar``, ``harmonics``) of the HBM with the
        paper's smoothing and of the analytical HBM of the unsmoothed law.
    exact_folds : DataFrame
        The exact branch's folds (``omega_bar``).
    tol : float
        How near (in omega_bar) a fold of another branch must be to count as the same.
    covered : (float, float), optional
        The stretch of omega_bar the exact branch covers (default: all); a fold outside it (further
        than tol) cannot be told physical or not: origin "beyond the exact branch".

    Returns
    -------
    DataFrame
        One row per smoothed fold: ``harmonics``, ``omega_bar``, ``kind``, the
        distance to the nearest exact fold and to the nearest unsmoothed-HBM
        fold at the same N (inf where there is none), and ``origin``:
        "physical" (an exact fold within tol), "truncation" (none, but the
        unsmoothed HBM folds within tol) or "smoothing" (neither).
    """
    ex_w = exact_folds["omega_bar"].to_numpy(dtype=float)
    rows = []
    for r in smoothed.itertuples():
        un = unsmoothed[unsmoothed["harmonics"] == r.harmonics]["omega_bar"].to_numpy(dtype=float)
        d_ex = float(np.min(np.abs(ex_w - r.omega_bar))) if ex_w.size else np.inf
        d_un = float(np.min(np.abs(un - r.omega_bar))) if un.size else np.inf
        origin = "physical" if d_ex <= tol else ("truncation" if d_un <= tol else "smoothing")
        if covered is not None and d_ex > tol and not covered[0] - tol <= r.omega_bar <= covered[1] + tol:
            origin = "beyond the exact branch"
        rows.append({"harmonics": int(r.harmonics), "omega_bar": float(r.omega_bar), "kind": r.kind,
                     "nearest_exact_fold": d_ex, "nearest_unsmoothed_fold": d_un, "origin": origin})
    return pd.DataFrame(rows, columns=["harmonics", "omega_bar", "kind", "nearest_exact_fold",
                                       "nearest_unsmoothed_fold", "origin"])


@cached
def hbm_without_smoothing(params: DrivelineParams | None = None,
                          sweep_harmonics: tuple[int, ...] = (6, 8, 10, 12, 16, 24),
                          harmonics: tuple[int, ...] = (6, 8, 12, 16, 24, 32, 48, 64, 96, 128, 160, 192, 256),
                          grid: tuple[float, ...] = (0.8, 0.825, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15),
                          fold_harmonics: tuple[int, ...] = (8, 10, 12), window_harmonics: int = 96,
                          window: tuple[float, float] = (1.07, 1.09), fold_tol: float = 0.005,
                          workers: int | None = None) -> Study:
    """The analytical harmonic balance of the unsmoothed driveline against the exact branch (module docstring).

    Parameters
    ----------
    params : DrivelineParams, optional
    sweep_harmonics : tuple of int
        N of the default analytical sweeps over [0.5, 1.5].
    harmonics : tuple of int
        N of the pointwise solutions at ``grid``.
    grid : tuple of float
        The frequencies of the pointwise comparison.
    fold_harmonics : tuple of int
        N of the Model III sweeps whose folds are classified.
    window_harmonics, window
        A large N swept over a window of the impact band.
    fold_tol : float
        Distance in omega_bar within which two folds count as one.
    workers : int, optional
        Local processes (default every core).

    Returns
    -------
    Study
        ``"unsmoothed"``: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    hs = sorted(harmonics)
    # the exact orbits at the grid, found once for every N
    references = _exact_references(p, tuple(grid), hs[-1])
    tasks = [("exact", p), ("window", p, window_harmonics, window)]
    tasks += [("sweep", p, N, "unsmoothed") for N in sweep_harmonics]
    tasks += [("sweep", p, N, "Model III") for N in fold_harmonics]
    tasks += [("points", p, w, tuple(hs), ref) for w, ref in zip(grid, references)]
    # the dearest first (the exact branch, the large-N window, the large-N sweeps), so the pool stays busy
    cost = [90.0, 40.0] + [0.1 * N ** 1.6 for N in sweep_harmonics] + [0.3 * N for N in fold_harmonics]
    cost += [0.01 * sum(hs)] * len(grid)
    with parallel.local_executor(workers) as ex:
        out = parallel.run(_task, tasks, ex, cost=cost)
    ex_out, win = out[0], out[1]
    sweeps = out[2:2 + len(sweep_harmonics) + len(fold_harmonics)]
    # the pointwise rows N by N, each over the grid (the tasks are frequency by frequency)
    per_w = out[2 + len(sweep_harmonics) + len(fold_harmonics):]
    points = [rows[i] for i in range(len(hs)) for rows in per_w]
    br = ex_out["branch"]
    h = 0.5 * p.b
    # where no start converged, the default sweep's own solution at that frequency (it exists: the
    # continuation reached it), the one nearest the exact orbit where the branch passes several times
    _from_sweeps(points, sweeps, references, tuple(grid), h)
    # the exact branch
    exact_df = sweep_frame(br, "exact branch", method="exact")
    # the analytical sweeps and their summary
    frames, summary, un_folds, m3_folds = [exact_df], [], [], []
    for r in sweeps:
        sw = r["sweep"]
        if r["model"] == "unsmoothed":
            frames.append(sweep_frame(sw, f"analytical HBM N={r['N']}", method="HBM", harmonics=r["N"]))
            un_folds.append(r["folds"].assign(harmonics=r["N"]))
        else:
            m3_folds.append(r["folds"].assign(harmonics=r["N"]))
        summary.append({"model": r["model"], "harmonics": r["N"], "aft": sw.settings.get("aft", ""),
                        "status": int(sw.status), "reached_end": sw.status in (0, 1),
                        "points": len(sw.points), "all_converged": bool(all(q.success for q in sw.points)),
                        "max_residual": max((q.residual for q in sw.points), default=np.nan),
                        "folds": len(r["folds"]), "seconds": r["seconds"]})
    summary_df = pd.DataFrame(summary)
    un_df = pd.concat(un_folds, ignore_index=True) if un_folds else pd.DataFrame(columns=["omega_bar", "harmonics"])
    m3_df = pd.concat(m3_folds, ignore_index=True) if m3_folds else pd.DataFrame(columns=["omega_bar", "harmonics"])
    origins = fold_origins(m3_df, un_df, br.folds, fold_tol, (RANGE[0], _reached(br)))
    # the pointwise accuracy, and its rate in N
    pts = pd.DataFrame(points)
    acc = []
    for N, g in pts.groupby("harmonics"):
        ok = g[g["success"]]
        row = {"harmonics": int(N), "frequencies": len(g), "converged": int(g["success"].sum()),
               "from_exact_series": int((g["route"] == "exact series").sum()),
               "from_sweep": int((g["route"] == "default sweep").sum()), "why_not": _why_not(g, int(N) in sweep_harmonics)}
        # the largest error over the grid, where every grid frequency converged (else n/a)
        for k in PEAKS:
            row[f"err_{k}"] = float(ok[f"err_{k}"].max()) if len(ok) == len(g) else np.nan
        acc.append(row)
    acc_df = pd.DataFrame(acc)
    contact_harmonic = float(Driveline(p).natural_frequencies(True)[-1] / p.f_N)  # at omega_bar = 1
    beyond = acc_df[(acc_df["harmonics"] > contact_harmonic) & np.isfinite(acc_df["err_force_max"])]
    rate = observed_rate(beyond["harmonics"].to_numpy(), beyond["err_force_max"].to_numpy())
    falls = bool(len(beyond) >= 2 and np.all(np.diff(beyond["err_force_max"].to_numpy()) < 0))
    span_N = float(beyond["harmonics"].max() / beyond["harmonics"].min()) if len(beyond) else float("nan")
    windows = pd.DataFrame([{"harmonics": win["N"], "omega_bar_low": win["window"][0],
                             "omega_bar_high": win["window"][1], "status": int(win["sweep"].status),
                             "points": len(win["sweep"].points), "folds": len(win["folds"]),
                             "seconds": win["seconds"]}])
    timing = summary_df[["model", "harmonics", "points", "seconds"]].assign(what="default sweep over [0.5, 1.5]")
    timing = pd.concat([timing, pd.DataFrame([{"model": "exact", "harmonics": np.nan, "points": len(br.points),
                                               "seconds": ex_out["seconds"], "what": "exact branch continued"}])],
                       ignore_index=True)
    # verdicts
    claims = load_claims()
    un_sum = summary_df[summary_df["model"] == "unsmoothed"]
    complete = un_sum[un_sum["reached_end"] & un_sum["all_converged"]]
    full = acc_df[np.isfinite(acc_df["err_force_max"])]
    rows = [
        verdict("unsmoothed_sweep_completes",
                "the default sweep reaches the end with every point converged at N = "
                + ", ".join(str(int(N)) for N in complete["harmonics"]) + " of "
                + ", ".join(str(int(N)) for N in un_sum["harmonics"]),
                holds=len(complete) == len(un_sum),
                note="folds of the N-harmonic branch: " + ", ".join(
                    f"N={int(r.harmonics)}: {int(r.folds)}" for r in un_sum.itertuples()),
                claims=claims),
        verdict("exact_branch_single_valued",
                f"{len(br.folds)} folds and {len(br.stability_changes)} changes of stability on the exact branch "
                f"over [{RANGE[0]:g}, {_reached(br):.6g}]"
                + ("" if br.success else f" (of [{RANGE[0]:g}, {RANGE[1]:g}]: the branch stopped there)")
                + f"; {len(br.grazing)} grazings (contacts born or vanishing)",
                holds=bool(br.folds.empty),
                # a branch that stopped short is a bound over the stretch it covers, not a refutation
                censored=bool(br.folds.empty and not br.success),
                note="pseudo-arclength continuation of the event-driven orbit (its points, a count of work that "
                     "moves with the CPU, are in the chapter's table)"
                     + ("" if br.success else f"; it stopped: {br.message}"),
                claims=claims),
        verdict("hbm_folds_are_truncation",
                ", ".join(f"N={int(N)}: " + ", ".join(f"{k} {v}" for k, v in g["origin"].value_counts().items())
                          for N, g in origins.groupby("harmonics")) or "no folds",
                holds=bool(len(origins) and (origins["origin"] != "physical").all()),
                # a fold beyond the stretch the exact branch covers is unchecked: a bound, not a confirmation
                censored=bool(len(origins) and (origins["origin"] != "physical").all()
                              and (origins["origin"] == "beyond the exact branch").any()),
                note=f"folds of Model III at eps2 = 1e-5 mm (sampled AFT, default sweep) within {fold_tol:g} of "
                     "an exact fold (physical) or of a fold of the unsmoothed analytical HBM at the same N "
                     "(truncation)", claims=claims),
        verdict("unsmoothed_peaks_converge",
                "largest error of the peak force over the grid: " + ", ".join(
                    f"N={int(r.harmonics)}: {r.err_force_max * 100:.2g} %" for r in full.itertuples())
                + f"; beyond the contact mode (harmonic {contact_harmonic:.0f}) it "
                + ("falls at every step in N" if falls else "does not fall at every step in N")
                + f" (N = {', '.join(str(int(N)) for N in beyond['harmonics'])}"
                + (f"; a rate N^{rate:.2f} over a decade)" if np.isfinite(rate) else
                   f"; no rate: the N span a factor {span_N:.2g}, less than a decade)"),
                holds=bool(len(beyond) >= claims["unsmoothed_peaks_converge"].threshold and falls),
                note="the analytical HBM at each grid frequency from the exact orbit's truncated series (failing "
                     "that, the next smaller N's solution or the default sweep's solution there); errors "
                     "relative to the largest exact |F_gu| at that frequency; N whose solution was not found at "
                     "every grid frequency: " + (", ".join(str(int(N)) for N in acc_df.loc[
                         ~np.isfinite(acc_df["err_force_max"]), "harmonics"]) or "none"), claims=claims),
    ]
    return Study("unsmoothed", {"sweep": pd.concat(frames, ignore_index=True), "summary": summary_df.drop(
                     columns=["seconds"]), "exact_events": br.grazing, "exact_folds": br.folds,
                     "folds": pd.concat([un_df.assign(model="unsmoothed"), m3_df.assign(model="Model III")],
                                        ignore_index=True)[["model", "harmonics", "omega_bar", "kind"]],
                     "origins": origins, "points": pts.drop(columns=["seconds"]), "accuracy": acc_df,
                     "window": windows.drop(columns=["seconds"]), "timing": timing},
                 claims_frame(rows), {"b_m": p.b, "h_m": h, "contact_harmonic": contact_harmonic, "rate": rate,
                                      "exact_reached": _reached(br),
                                      "exact_stopped": "" if br.success else br.message,
                                      "grid": list(grid), "fold_tol": fold_tol})


def findings(study: Study) -> str:
    """The chapter's findings as Markdown, every number formatted from the study's tables.

    Parameters
    ----------
    study : Study
        :func:`hbm_without_smoothing`'s study (or one read back from its results).

    Returns
    -------
    str
        Markdown bullet points.
    """
    s = study.frames["summary"]
    un, m3 = s[s["model"] == "unsmoothed"], s[s["model"] == "Model III"]
    acc, org, ev = study.frames["accuracy"], study.frames["origins"], study.frames["exact_events"]
    nex = len(study.frames["exact_folds"])
    done = un[un["reached_end"] & un["all_converged"]]
    reached = float(study.settings.get("exact_reached", RANGE[1]))
    stopped = study.settings.get("exact_stopped", "")
    span = (f"continued through [{RANGE[0]:g}, {RANGE[1]:g}]" if not stopped else
            f"continued from {RANGE[0]:g} to {reached:.4f}, where it stopped ({stopped}; a bound over that stretch, "
            "not the range)")
    lines = [
        f"- **The exact branch has {'no' if nex == 0 else nex} fold{'s' if nex != 1 else ''}.** It was {span}; its "
        f"contacts are born or vanish at {len(ev)} grazings, between {ev['omega_bar'].min():.3f} and "
        f"{ev['omega_bar'].max():.3f}."
        if len(ev) else "- The exact branch has no grazing in the range.",
        "- **The harmonic balance needs no smoothing to run.** Its default sweep of the unsmoothed law completes, "
        "every point converged, at N = " + ", ".join(str(int(N)) for N in done["harmonics"]) + " (of "
        + ", ".join(str(int(N)) for N in un["harmonics"]) + "). The branch folds "
        + ", ".join(f"{int(r.folds)} times at N = {int(r.harmonics)}" for r in un.itertuples()) + ".",
    ]
    if len(org):
        counts = org["origin"].value_counts()
        lines.append(
            f"- **Its folds are the truncation's.** Of the {len(org)} folds of the paper's working HBM (Model III, "
            "N = " + ", ".join(str(int(N)) for N in m3["harmonics"]) + "), "
            + ", ".join(f"{n} {k}" for k, n in counts.items())
            + ("; the exact branch has no fold at all" if not np.isfinite(org["nearest_exact_fold"].min())
               else f"; the nearest exact fold is at least {org['nearest_exact_fold'].min():.3f} away")
            + "; the nearest fold of the unsmoothed HBM at the same N is at most "
            + f"{org['nearest_unsmoothed_fold'].max():.1e} away.")
    ok = acc[np.isfinite(acc["err_force_max"])]
    if len(ok):
        last = ok.iloc[-1]
        bad = acc[~np.isfinite(acc["err_force_max"])]
        ten = ok[ok["err_force_max"] <= 0.1]
        need = (f"the smallest N that converged at every grid frequency and kept it within 10 % there is "
                f"{int(ten['harmonics'].iloc[0])}" if len(ten)
                else f"no N up to {int(acc['harmonics'].max())} keeps it within 10 % (censored)")
        lines.append(
            f"- **Accuracy needs N beyond the contact mode.** At N = {int(last.harmonics)} the peak mesh force is within "
            f"{last.err_force_max * 100:.1f} % of the exact one at every grid frequency (at N = "
            f"{int(ok.iloc[0].harmonics)}: {ok.iloc[0].err_force_max * 100:.0f} %); {need}. Beyond the contact mode "
            f"(harmonic {study.settings['contact_harmonic']:.0f} at omega_bar = 1) "
            + _fall_text(ok[ok["harmonics"] > study.settings["contact_harmonic"]], study.settings["rate"])
            + (" The HBM solution nearest the exact orbit was not found at every grid frequency for N = "
               + ", ".join(str(int(N)) for N in bad["harmonics"]) + " (column `why_not` of table `accuracy`: the "
               "residual where Newton stops, the Jacobian's condition there and how much the full step multiplies "
               "the residual)." if len(bad) else "")
            + _sweep_route_text(study.frames.get("points", pd.DataFrame())))
    return "\n".join(lines)


def _sweep_route_text(pts: pd.DataFrame) -> str:
    """What the default sweeps' solutions added to the pointwise table, from its rows."""
    if "route" not in pts or not (pts["route"] == "default sweep").any():
        return ""
    sw = pts[pts["route"] == "default sweep"]
    Ns = sorted(set(int(N) for N in sw["harmonics"]))
    one = int((sw["sheets"] == 1).sum()) if "sheets" in sw else 0
    return (f" Where Newton from the exact series failed, the default sweep's own solution at that frequency fills "
            f"{len(sw)} rows (N = {', '.join(map(str, Ns))}; the sweep crosses the frequency once at {one} of them), "
            f"{_span(sw['series_distance'] * 100, '.2g')} % from the exact orbit's series in the scaled unknowns: a "
            "solution exists there; Newton's start was outside its reach.")
