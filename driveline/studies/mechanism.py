"""Why the harmonic balance fails: folds located, grazing events, each failure matched to them.

The evidence behind the chapter "Why harmonic balance fails": along the
pseudo-arclength branch of Model III at each N, every fold (a turning point
in omega_bar) is located by bisection on the sign of the tangent's omega_bar
component, the coexisting solutions are counted, every change of Hill
stability is classified by its crossing multiplier, and the grazing events
(an extreme of delta2(t) reaching a contact point) are found; each failure of
natural stepping is then matched to the nearest fold and the nearest grazing
event.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pandas as pd

from .. import hbm, ns, parallel
from ..cache import cached
from ..claims import claims_frame
from ..hbm import locate_folds
from ..paper import Driveline
from ..params import DrivelineParams
from ._base import Study, crossings, paper_params
from .feasibility_study import BASE, MODELS, RANGE

__all__ = ["sheet_counts", "stability_changes", "grazing_events",
           "failure_diagnosis", "natural_failures", "reversal", "why_hbm_fails"]


def sheet_counts(sw: hbm.HBMSweep, grid: np.ndarray) -> np.ndarray:
    """How many sheets of the branch exist at each omega_bar of ``grid`` (path intervals bracketing it).

    Parameters
    ----------
    sw : hbm.HBMSweep
        An HBM sweep (a branch).
    grid : ndarray
        The omega_bar values.

    Returns
    -------
    ndarray
        How many sheets of the branch exist at each omega_bar of ``grid`` (path intervals bracketing it).
    """
    w = np.array([q.omega_bar for q in sw.points])
    segs = np.array(sw.segments or [0] * len(w))
    same = segs[:-1] == segs[1:]
    lo, hi = np.minimum(w[:-1], w[1:]), np.maximum(w[:-1], w[1:])
    g = np.asarray(grid)[:, None]
    return ((g >= lo[None]) & (g < hi[None]) & same[None]).sum(axis=1)


def stability_changes(sw: hbm.HBMSweep) -> pd.DataFrame:
    """Every change of Hill stability along the branch, classified by the multiplier that crosses.

    At the unstable point of each change, the exponent of largest real part
    gives the multiplier mu = exp(s T): near +1 a fold (saddle-node), near -1 a
    period doubling, else a Neimark-Sacker bifurcation (a complex pair).

    Parameters
    ----------
    sw : hbm.HBMSweep
        An HBM sweep (a branch).

    Returns
    -------
    DataFrame
        Every change of Hill stability along the branch, classified by the multiplier that crosses.
    """
    rows = []
    pts = sw.points
    for i in range(len(pts) - 1):
        a, b = pts[i], pts[i + 1]
        if a.stable is None or b.stable is None or a.stable == b.stable:
            continue
        u = b if not b.stable else a
        if u.exponents is None:
            hbm.stability(u)
        s = u.exponents[int(np.argmax(u.exponents.real))]
        mu = np.exp(s * u.period)
        ang = abs(float(np.angle(mu)))
        kind = "fold" if ang < 0.1 else ("period doubling" if ang > math.pi - 0.1 else "Neimark-Sacker")
        rows.append({"omega_bar": 0.5 * (a.omega_bar + b.omega_bar), "index": i,
                     "to": "unstable" if a.stable else "stable", "multiplier_abs": float(abs(mu)),
                     "multiplier_arg_rad": float(np.angle(mu)), "kind": kind})
    return pd.DataFrame(rows, columns=["omega_bar", "index", "to", "multiplier_abs", "multiplier_arg_rad", "kind"])


def grazing_events(frame: pd.DataFrame, half_gap: float) -> pd.DataFrame:
    """Where an extreme of delta2(t) reaches a contact point along the branch.

    ``delta2_min`` crossing +b/2 (the gear leaves the driving flank: impacts
    begin or end) or -b/2 (it reaches the back flank: double-sided impacts),
    and ``delta2_max`` crossing +b/2 (contact with the driving flank begins or
    ends).

    Parameters
    ----------
    frame : DataFrame
        A sweep table (one row per point, ``omega_bar`` first).
    half_gap : float
        Half the backlash, b/2 [m].

    Returns
    -------
    DataFrame
        Where an extreme of delta2(t) reaches a contact point along the branch.
    """
    rows = []
    for col, level, what in (("delta2_min", half_gap, "delta2_min at +b/2"),
                             ("delta2_min", -half_gap, "delta2_min at -b/2"),
                             ("delta2_max", half_gap, "delta2_max at +b/2")):
        rows += [{"omega_bar": w, "event": what} for w in crossings(frame, col, level)]
    return pd.DataFrame(rows, columns=["omega_bar", "event"]).sort_values("omega_bar", ignore_index=True)


def failure_diagnosis(runs: list[dict[str, Any]]) -> pd.DataFrame:
    """Evidence at the last accepted point of every failed arclength sweep.

    Parameters
    ----------
    runs : list of dict
        :func:`driveline.studies.feasibility` results (with their ``sweep``);
        the accomplished and the natural-stepping ones are skipped.

    Returns
    -------
    DataFrame
        The omega_bar reached; delta2 min/max there relative to +-b/2 (in um:
        a value near 0 means an extreme of delta2(t) grazes a contact point);
        the smallest distance of any AFT sample of delta2 from +-b/2 in units
        of the switch width of the diagnosed model (1/sigma, or eps1), and
        that width in units of the sample spacing of delta2; the condition
        number of the scaled Jacobian; Hill stability; the NS steady state's
        regime and delta2_min at that omega_bar.
    """
    out = []
    for v in runs:
        if v["accomplished"] or v["method"] != "arclength" or not v["sweep"].points:
            continue
        last = v["sweep"].points[-1]
        out.append({"model": last.system.backlash.key, "harmonics": v["harmonics"], **_evidence(last, True)})
    return pd.DataFrame(out)


def _evidence(q: hbm.HBMResult, with_ns: bool = False) -> dict[str, Any]:
    """delta2 extremes, nearest sample to contact, Jacobian condition at one solution."""
    hb, system = q.hb, q.system
    z = q.coefficients.ravel()
    _, J, _, _ = hb.residual(z, q.omega_bar)
    st = q.stats()
    X = hb.time_samples(z)[1]
    h = system.backlash.half_gap
    width = system.backlash.switch_width
    dist = float(np.min(np.abs(np.abs(X) - h)))
    spacing = float(np.max(np.abs(np.diff(np.append(X, X[0])))))
    out = {"omega_bar": q.omega_bar, "d2min_minus_neg_b2_um": (st["delta2_min"] + h) * 1e6,
           "d2min_minus_b2_um": (st["delta2_min"] - h) * 1e6, "d2max_minus_b2_um": (st["delta2_max"] - h) * 1e6,
           "nearest_sample_in_switch_widths": dist / width if width > 0 else np.inf,
           "switch_width_in_sample_spacings": width / spacing,
           "cond_jacobian": float(np.linalg.cond(J * hb.scale[None, :]))}
    if with_ns:
        nsr = ns.steady_state(system, q.omega_bar)
        nst = nsr.stats() if nsr.success else {}
        out.update(hill_stable=hbm.stability(dataclasses.replace(q)).stable,
                   ns_regime=nst.get("regime", "failed"), ns_d2min_mm=nst.get("delta2_min", np.nan) * 1e3,
                   hbm_d2min_mm=st["delta2_min"] * 1e3)
    return out


def natural_failures(params: DrivelineParams, harmonics: tuple[int, ...]) -> pd.DataFrame:
    """Where the base natural-stepping procedure stops, for each model and N, with the evidence there.

    Parameters
    ----------
    params : DrivelineParams
        The driveline's parameters.
    harmonics : tuple[int, ...]
        The numbers of harmonics N.

    Returns
    -------
    DataFrame
        Where the base natural-stepping procedure stops, for each model and N, with the evidence there.
    """
    rows = []
    for key, cls in MODELS.items():
        for N in harmonics:
            sw = BASE.sweep(Driveline(params, cls), N)
            if not sw.failures:
                continue
            last = sw.points[-1]
            rows.append({"model": key, "harmonics": N, "omega_bar_failed": sw.failures[0].omega_bar,
                         "message": sw.failures[0].message, **_evidence(last)})
    return pd.DataFrame(rows)


def _outgoing(sw: hbm.HBMSweep) -> hbm.HBMSweep:
    """The path up to its largest omega_bar, for a sweep that turned back through its start."""
    if sw.status != 4:
        return sw
    i = int(np.argmax([q.omega_bar for q in sw.points]))
    return hbm.HBMSweep(sw.points[:i + 1], False, sw.status, sw.message, settings=sw.settings,
                        segments=(sw.segments or [0] * len(sw.points))[:i + 1], system=sw.system)


def reversal(sw: hbm.HBMSweep, every: int = 5) -> dict[str, Any]:
    """Whether a branch that turned back retraces itself.

    Returns the largest omega_bar reached, the index of that point, the number
    of points after it, and the median, 90th percentile and largest distance
    (scaled unknowns and omega_bar, the continuation's own metric) from every
    ``every``-th returning point to the outgoing path (the polyline through
    its points), beside the median step of the outgoing path: distances far
    below the step mean that the path went back over itself.

    Parameters
    ----------
    sw : hbm.HBMSweep
        An HBM sweep (a branch).
    every : int, optional
        Compare every this many points; default ``5``.

    Returns
    -------
    dict[str, Any]
        Whether a branch that turned back retraces itself.
    """
    U = np.array([hbm.path_point(q) for q in sw.points])
    i = int(np.argmax(U[:, -1]))
    if i == len(U) - 1:
        return {"omega_bar_max": float(U[i, -1]), "index": i, "returning_points": 0,
                "retrace_median": np.nan, "retrace_p90": np.nan, "retrace_max": np.nan, "median_step": np.nan}
    fwd, back = U[:i + 1], U[i + 1::every]
    a, ab = fwd[:-1], np.diff(fwd, axis=0)
    L2 = np.einsum("ij,ij->i", ab, ab)
    L2[L2 == 0] = 1.0
    d = []
    for b in back:
        t = np.clip(np.einsum("ij,ij->i", b - a, ab) / L2, 0.0, 1.0)
        d.append(float(np.sqrt(((b - a - t[:, None] * ab) ** 2).sum(axis=1)).min()))
    return {"omega_bar_max": float(U[i, -1]), "index": i, "returning_points": len(U) - i - 1,
            "retrace_median": float(np.median(d)), "retrace_p90": float(np.percentile(d, 90)),
            "retrace_max": float(max(d)), "median_step": float(np.median(np.sqrt(L2)))}


def _branch_task(params: DrivelineParams, harmonics: int, grid: np.ndarray, with_figure: bool) -> dict[str, Any]:
    """The branch evidence of one N (module level, so that workers can run it)."""
    h = 0.5 * params.b
    full = hbm.sweep(Driveline(params), RANGE, harmonics=harmonics, n_time=hbm.default_n_time(harmonics))
    rev = reversal(full)
    sw = _outgoing(full)   # a path that turned back is analysed up to where it turned
    df = sw.to_frame()
    folds = locate_folds(sw).assign(harmonics=harmonics)
    out = {"folds": folds, "bifurcations": stability_changes(sw).assign(harmonics=harmonics),
           "grazing": grazing_events(df, h).assign(harmonics=harmonics),
           "sheets": pd.DataFrame({"harmonics": harmonics, "omega_bar": grid, "sheets": sheet_counts(sw, grid)}),
           "reversal": {"harmonics": harmonics, "status": full.status, "n_time": full.settings["n_time"],
                        **rev}}
    if with_figure:
        out["sweep"] = df.assign(case=f"N={harmonics}", harmonics=harmonics)
        if len(folds):
            q = sw.at(float(folds["omega_bar"].iloc[0]))
            q = q[0] if q else sw.points[int(folds["index"].iloc[0])]
            th = q.time_history(2048)
            out["at_fold"] = pd.DataFrame({"harmonics": harmonics, "omega_bar": q.omega_bar, "t_s": th["t"],
                                           "delta2_m": th["delta2"], "F_N": th["F_gu"]})
    return out


@cached
def why_hbm_fails(params: DrivelineParams | None = None, harmonics: tuple[int, ...] = (6, 8, 10, 12),
                  figure_harmonics: tuple[int, ...] = (8, 12), workers: int | None = None) -> Study:
    """The evidence on why the sweeps fail (see the module docstring).

    Each N: the pseudo-arclength branch of Model III at the paper's eps2
    (64N samples, stability by Hill), its folds, sheets and stability changes,
    its grazing events; the failures of the base natural procedure (all three
    models) matched to the nearest fold and the nearest grazing event of the
    Model III branch at the same N; for a branch that turns back through the
    start of the range, whether it retraces itself (the folds, sheets and
    events are then those of the path up to where it turned).

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    harmonics : tuple[int, ...], optional
        The numbers of harmonics N studied; default ``(6, 8, 10, 12)``.
    figure_harmonics : tuple[int, ...], optional
        The N whose branches the figure draws; default ``(8, 12)``.
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    grid = np.round(np.linspace(RANGE[0], RANGE[1], 1001), 10)
    tasks = [(p, N, grid, N in figure_harmonics) for N in sorted(harmonics, reverse=True)]
    with parallel.local_executor(workers) as ex:
        parts = parallel.run(_branch_task, tasks, ex)
    parts = sorted(parts, key=lambda d: d["reversal"]["harmonics"])
    cat = {k: pd.concat([d[k] for d in parts if k in d], ignore_index=True)
           for k in ("folds", "bifurcations", "grazing", "sheets", "sweep", "at_fold")
           if any(k in d for d in parts)}
    folds_df, events_df = cat["folds"], cat["grazing"]
    fails = natural_failures(p, harmonics)
    for col, src in (("fold", folds_df), ("grazing", events_df)):
        near, dist, what = [], [], []
        for r in fails.itertuples():
            g = src[src["harmonics"] == r.harmonics]
            if len(g) == 0:
                near.append(np.nan), dist.append(np.nan), what.append("")
                continue
            j = int(np.argmin(np.abs(g["omega_bar"].to_numpy() - r.omega_bar_failed)))
            near.append(float(g["omega_bar"].iloc[j]))
            dist.append(abs(float(g["omega_bar"].iloc[j]) - r.omega_bar_failed))
            what.append(g["kind"].iloc[j] if col == "fold" else g["event"].iloc[j])
        fails[f"nearest_{col}_omega_bar"] = near
        fails[f"nearest_{col}_distance"] = dist
        fails[f"nearest_{col}_kind"] = what
    at_fold = cat.get("at_fold", pd.DataFrame())
    if len(at_fold):
        at_fold = at_fold[at_fold["harmonics"] == figure_harmonics[0]]
    m3 = Driveline(p).backlash
    return Study("why", {"folds": folds_df, "bifurcations": cat["bifurcations"], "grazing": events_df,
                         "sheets": cat["sheets"], "failures": fails,
                         "reversal": pd.DataFrame([d["reversal"] for d in parts]),
                         "sweep": cat.get("sweep", pd.DataFrame()), "at_fold": at_fold},
                 claims_frame([]), {"harmonics": list(harmonics), "figure_harmonics": list(figure_harmonics),
                                    "b_m": p.b, "B1_m": m3.B1, "B2_m": m3.B2, "eps2_m": p.eps2})
