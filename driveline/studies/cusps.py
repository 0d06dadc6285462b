"""Beyond the paper: the cusps of Model III's fold curves in (omega_bar, eps2), beside Table 4's thresholds.

Table 4 lists, per number of harmonics N, the smallest smoothing eps2 at
which Model III's harmonic balance "converges"; the book's bisection finds
such thresholds per sweep procedure (:func:`~driveline.studies.feasibility_study.eps2_bisection`),
and just below them natural stepping fails where the N-harmonic branch
folds. The conjecture: the threshold is the eps2 at which the branch loses
its last fold, a cusp in the (omega_bar, eps2) plane where a pair of folds
is born. :func:`fold_curves` computes those cusps: for each N, the branch
is swept (pseudo-arclength, the default samples) at ``start_fraction`` of
the base procedure's threshold, its folds are located, and each is
continued in mu = log10(eps2) (:func:`driveline.folds.fold_curve`) until it
meets its partner at a cusp (the curve then comes back on the partner, which
identifies it), or stops at Model III's domain or the maximum number of
steps (censored). :func:`fold_cusps` sets the largest cusp per N beside the
bisection thresholds and the paper's values; the Table 4 study
(:func:`~driveline.studies.table4_min_eps2`) computes both from its own bisection.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from .. import hbm, parallel
from ..cache import cached
from ..continuation import TURNED_BACK, locate_fold
from ..folds import fold_curve
from ..hbm import HarmonicBalance, default_n_time
from ..paper import Driveline
from ..params import DrivelineParams
from ..smoothing import ModelIII
from ._base import paper_params
from .feasibility_study import RANGE, paper_table4

__all__ = ["LOG_STEP", "ModelIIIFolds", "fold_curves", "fold_cusps", "cusp_table"]

#: the step in log10(eps2) of the central difference of the residual in eps2
LOG_STEP = 1e-4


class ModelIIIFolds:
    """The N-harmonic balance of the paper's driveline with Model III as ``F(u, omega_bar, mu)``,
    mu = log10(eps2 [m]), for :func:`driveline.folds.fold_curve`.

    ``F`` and its derivatives in u and omega_bar are those of
    :meth:`~driveline.hbm.discretisation.HarmonicBalance.scaled` (scaled unknowns and residual; neither
    scale depends on eps2) at ``eps2 = 10**mu``. eps2 enters the residual
    only through the law's kernel, and the library has no derivative in it:
    ``dF/dmu`` is the central difference ``(F(mu + d) - F(mu - d)) / (2 d)``
    of the residual at fixed u and omega_bar, with ``d = log_step`` (a
    truncation error O(d^2), a rounding error O(1e-16 / d): about 1e-8
    relative for the default). The discretisations are built per mu and the
    last few kept.

    Parameters
    ----------
    params : DrivelineParams
        The driveline; its eps2 is replaced by ``10**mu``.
    harmonics : int
    n_time : int, optional
        AFT samples (default :func:`~driveline.hbm.default_n_time`).
    log_step : float
        d above.
    """

    def __init__(self, params: DrivelineParams, harmonics: int, n_time: int | None = None,
                 log_step: float = LOG_STEP) -> None:
        self.params, self.harmonics = params, harmonics
        self.n_time = default_n_time(harmonics) if n_time is None else n_time
        self.log_step = log_step
        self._hbs: dict[float, HarmonicBalance] = {}

    def hb(self, mu: float) -> HarmonicBalance:
        """The discretisation at ``eps2 = 10**mu``."""
        h = self._hbs.get(mu)
        if h is None:
            if len(self._hbs) >= 12:
                self._hbs.clear()
            h = self._hbs[mu] = HarmonicBalance(Driveline(self.params.replace(eps2=10.0**mu)), self.harmonics,
                                                n_time=self.n_time)
        return h

    def __call__(self, u: NDArray, omega_bar: float, mu: float, jacobian: bool = True):
        r, Ju, Jw = self.hb(mu).scaled()(u, omega_bar, jacobian)
        if not jacobian:
            return r, None, None, None
        d = self.log_step
        rp = self.hb(mu + d).scaled()(u, omega_bar, False)[0]
        rm = self.hb(mu - d).scaled()(u, omega_bar, False)[0]
        return r, Ju, Jw, (rp - rm) / (2 * d)


def _folds_of(sw: hbm.HBMSweep) -> pd.DataFrame:
    fd = hbm.locate_folds(sw)
    return fd if len(fd) else pd.DataFrame(columns=["omega_bar", "index", "kind"])


def _partner(curve, mu0: float, starts: list[float]) -> tuple[int, float]:
    """The fold of the start sweep the curve came back on (where it left through mu0), and its gap in omega_bar."""
    if curve.status != TURNED_BACK or len(curve.mu) < 2:
        return -1, math.nan
    m1, m2, l1, l2 = curve.mu[-2], curve.mu[-1], curve.lam[-2], curve.lam[-1]
    w = l1 + (mu0 - m1) * (l2 - l1) / (m2 - m1) if m2 != m1 else l2
    gaps = [abs(w - s) for s in starts]
    j = int(np.argmin(gaps))
    return j, float(gaps[j])


#: the columns of :func:`fold_curves` that only a fold's row has values in (NaN in an N's row without a fold)
_FOLD_ONLY = ("omega_bar_start", "kind", "cusps", "eps2_cusp_m", "omega_bar_cusp", "cusp_bracket_log10",
              "cusp_located", "eps2_reached_m", "partner", "partner_gap", "points", "renewals", "nfev")


def _cusps_task(params: DrivelineParams, harmonics: int, eps2_start: float, eps2_threshold: float,
                max_steps: int) -> list[dict[str, Any]]:
    """Every fold of the N-harmonic branch at ``eps2_start`` continued in log10(eps2): one row per fold
    (a row with ``fold = -1`` when there is none), with the N's sweeps in the columns."""
    t0 = time.perf_counter()
    N = harmonics
    nt = default_n_time(N)
    limit = 0.99 * ModelIII.eps2_limit(params.b, params.n)
    sw = hbm.sweep(Driveline(params.replace(eps2=eps2_start)), RANGE, harmonics=N, n_time=nt, stability=False)
    fd = _folds_of(sw)
    at_thr = _folds_of(hbm.sweep(Driveline(params.replace(eps2=eps2_threshold)), RANGE, harmonics=N, n_time=nt,
                                 stability=False))
    common = {"harmonics": N, "eps2_start_m": eps2_start, "eps2_threshold_m": eps2_threshold, "eps2_max_m": limit,
              "n_time": nt, "sweep_status": int(sw.status), "folds_at_start": len(fd),
              "folds_at_threshold": len(at_thr), "sweep_seconds": time.perf_counter() - t0}
    if not len(fd):
        # every column of a fold's row (NaN: there is no fold curve), so that the table has the same columns
        # whether or not some N has a fold
        return [{**common, "fold": -1, "status": -1, "message": "no fold at the start", "seconds": 0.0,
                 **dict.fromkeys(_FOLD_ONLY, math.nan)}]
    T = hbm.tangents(sw)
    fun1 = sw.points[0].hb.scaled()
    prob = ModelIIIFolds(params, N, nt)
    mu0, mu1 = math.log10(eps2_start), math.log10(limit)
    starts = [float(w) for w in fd["omega_bar"]]
    rows = []
    for k, f in enumerate(fd.itertuples()):
        t1 = time.perf_counter()
        i = int(f.index)
        pt, _, _ = locate_fold(fun1, hbm.path_point(sw.points[i]), T[i], hbm.path_point(sw.points[i + 1]))
        cur = fold_curve(prob, pt[:-1], float(pt[-1]), mu0, (mu0, mu1), max_steps=max_steps)
        top = max((c for c in cur.cusps if c.kind == "max"), key=lambda c: c.mu, default=None)
        partner, gap = _partner(cur, mu0, starts)
        rows.append({**common, "fold": k, "omega_bar_start": float(pt[-1]), "kind": f.kind,
                     "status": int(cur.status), "message": cur.message, "cusps": len(cur.cusps),
                     "eps2_cusp_m": 10.0**top.mu if top is not None else math.nan,
                     "omega_bar_cusp": top.lam if top is not None else math.nan,
                     "cusp_bracket_log10": top.bracket if top is not None else math.nan,
                     "cusp_located": bool(top.complete) if top is not None else False,
                     "eps2_reached_m": 10.0 ** float(np.max(cur.mu)) if len(cur.mu) else math.nan,
                     "partner": partner, "partner_gap": gap, "points": len(cur.mu),
                     "renewals": max(cur.segments, default=0), "nfev": cur.nfev,
                     "seconds": time.perf_counter() - t1})
    return rows


@cached
def fold_curves(params: DrivelineParams | None = None, thresholds: dict[int, float] | None = None,
                start_fraction: float = 0.7, max_steps: int = 400, workers: int | None = None) -> pd.DataFrame:
    """Every fold of Model III's N-harmonic branch just below the Table 4 threshold, continued in eps2.

    For each N: the branch over omega_bar in [0.5, 1.5] swept by
    pseudo-arclength (the default samples, fixed) at ``start_fraction`` times
    the threshold, its folds located (:func:`driveline.hbm.locate_folds`),
    and each continued in mu = log10(eps2) (:func:`driveline.folds.fold_curve`,
    the derivative in eps2 of :class:`ModelIIIFolds`) up to 0.99 of Model
    III's limit ``b / (2 (n - 1))`` or ``max_steps`` steps. The branch is also
    swept at the threshold itself (``folds_at_threshold``: the folds a
    default sweep finds there).

    Parameters
    ----------
    params : DrivelineParams, optional
        Default the paper's.
    thresholds : dict of int to float
        ``{N: eps2 [m]}``, the Table 4 threshold of each N studied (the
        smallest eps2 the base procedure accomplished, from the same run's
        bisection: :func:`driveline.studies.table4_min_eps2` passes it).
    start_fraction : float
        The start eps2 over the threshold (0 < start_fraction < 1).
    max_steps : int
        Continuation steps per fold.
    workers : int, optional
        Local processes, one N each (see :mod:`driveline.parallel`).

    Returns
    -------
    DataFrame
        One row per fold (``fold = -1`` and NaN cusp for an N without one):
        ``harmonics``, ``fold``, ``omega_bar_start``, ``kind`` (as
        :func:`~driveline.hbm.locate_folds`), ``status`` and ``message`` of
        the fold curve (:data:`driveline.folds.FOLD_MESSAGES`; 3 means it came
        back through the start), ``cusps`` (turns of the curve in eps2),
        ``eps2_cusp_m`` and ``omega_bar_cusp`` (the curve's largest eps2
        maximum, NaN if none: censored), ``cusp_bracket_log10``,
        ``cusp_located``, ``eps2_reached_m``, ``partner`` (the start fold the
        curve came back on, -1 if it did not) and ``partner_gap`` (in
        omega_bar), ``points``, ``renewals`` (of the null vector's
        normalisation), ``nfev``, ``seconds``; and per N ``eps2_start_m``,
        ``eps2_threshold_m``, ``eps2_max_m``, ``n_time``, ``sweep_status``,
        ``folds_at_start``, ``folds_at_threshold``, ``sweep_seconds`` (both
        sweeps and the fold location).
    """
    p = paper_params(params)
    if not 0.0 < start_fraction < 1.0:
        raise ValueError(f"start_fraction must be between 0 and 1 (exclusive), got {start_fraction!r}")
    if not isinstance(thresholds, dict) or not thresholds:
        raise ValueError("thresholds must be a non-empty dict {N: eps2 [m]} (the Table 4 thresholds), "
                         f"got {thresholds!r}")
    thr = {}
    for N, e in thresholds.items():
        if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
            raise ValueError(f"thresholds: every key must be a number of harmonics >= 1, got {N!r}")
        if not (isinstance(e, (int, float, np.floating)) and math.isfinite(e) and e > 0):
            raise ValueError(f"thresholds[{N}] must be a positive eps2 [m], got {e!r}")
        thr[int(N)] = float(e)
    harmonics = sorted(thr)
    tasks = [(p, N, start_fraction * thr[N], thr[N], max_steps) for N in harmonics]
    with parallel.local_executor(workers) as ex:
        out = parallel.run(_cusps_task, tasks, ex, cost=[float(N) for N in harmonics])
    return pd.DataFrame([r for rows in out for r in rows])


@cached
def fold_cusps(params: DrivelineParams | None = None, thresholds: dict[int, float] | None = None,
               infeasible_below: dict[int, float] | None = None, start_fraction: float = 0.7,
               max_steps: int = 400, workers: int | None = None) -> pd.DataFrame:
    """The eps2 above which Model III's N-harmonic branch has no fold, beside Table 4.

    From :func:`fold_curves` (same arguments but ``infeasible_below``): per N, the largest cusp eps2
    over the fold curves of the folds present at ``start_fraction`` of the
    threshold. ``censored`` when some curve ended without a cusp (at Model
    III's limit, at ``max_steps``, or by a failed step): the value is then a
    lower bound. A fold pair born above the start eps2 (a cusp of kind
    "min") is not seen, nor one the start sweep steps over.

    Parameters
    ----------
    params : DrivelineParams, optional
        Default the paper's.
    thresholds : dict of int to float
        ``{N: eps2 [m]}``, the Table 4 thresholds (see :func:`fold_curves`).
    infeasible_below : dict of int to float, optional
        ``{N: eps2 [m]}``, the largest eps2 the bisection found infeasible.
    start_fraction, max_steps, workers
        As :func:`fold_curves`.

    Returns
    -------
    DataFrame
        One row per N: ``harmonics``, ``eps2_cusp_m``, ``eps2_cusp_mm``,
        ``omega_bar_cusp``, ``censored``, ``fold_pairs`` (distinct cusps),
        ``folds_at_start``, ``eps2_start_m``, ``eps2_bisection_m`` (the
        threshold: the smallest eps2 the base procedure accomplished),
        ``eps2_infeasible_below_m`` (the largest it failed at, NaN unless given), ``eps2_paper_m`` (Table 4),
        ``cusp_over_bisection``, ``folds_at_threshold``, ``seconds`` (the N's
        sweeps and fold curves), ``note``.
    """
    curves = fold_curves(params, thresholds, start_fraction, max_steps, workers)
    return cusp_table(curves, infeasible_below)


def cusp_table(curves: pd.DataFrame, infeasible_below: dict[int, float] | None = None) -> pd.DataFrame:
    """The table of :func:`fold_cusps` from a table of :func:`fold_curves`.

    Parameters
    ----------
    curves : DataFrame
        :func:`fold_curves`' table.
    infeasible_below : dict of int to float, optional
        ``eps2_infeasible_below_m`` per N (the bisection's largest infeasible
        eps2 [m]); default NaN.

    Returns
    -------
    DataFrame
        As :func:`fold_cusps`.
    """
    below = infeasible_below or {}
    paper = paper_table4()
    rows = []
    for N, g in curves.groupby("harmonics", sort=False):
        f = g[g["fold"] >= 0]
        # a table in which no N had a fold at its start has no cusp columns at all
        found = f["eps2_cusp_m"].dropna() if len(f) else pd.Series(dtype=float)
        censored = bool(len(f) and (f["eps2_cusp_m"].isna().any() or not f["cusp_located"].all()))
        j = found.idxmax() if len(found) else None
        thr = float(g["eps2_threshold_m"].iloc[0])
        e = float(found.max()) if len(found) else math.nan
        if not len(f):
            note = "no fold at the start: any cusp lies below eps2_start_m"
        elif censored:
            note = "censored: a fold curve ended without a cusp (" + "; ".join(
                sorted(set(f.loc[f["eps2_cusp_m"].isna(), "message"]))) + "); eps2_cusp_m is a lower bound"
        else:
            note = "every fold curve met its partner at a cusp"
        rows.append({"harmonics": int(N), "eps2_cusp_m": e, "eps2_cusp_mm": e * 1e3,
                     "omega_bar_cusp": float(f.loc[j, "omega_bar_cusp"]) if j is not None else math.nan,
                     "censored": censored,
                     "fold_pairs": int(np.unique(np.round(np.log10(found.to_numpy()), 6)).size),
                     "folds_at_start": int(g["folds_at_start"].iloc[0]),
                     "eps2_start_m": float(g["eps2_start_m"].iloc[0]), "eps2_bisection_m": thr,
                     "eps2_infeasible_below_m": below.get(int(N), math.nan),
                     "eps2_paper_m": paper.get(int(N), math.nan), "cusp_over_bisection": e / thr,
                     "folds_at_threshold": int(g["folds_at_threshold"].iloc[0]),
                     "seconds": float(g["sweep_seconds"].iloc[0] + g["seconds"].sum()), "note": note})
    return pd.DataFrame(rows)
