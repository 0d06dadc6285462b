"""Why the harmonic balance fails: every statement of the chapter put to a separating test.

The evidence behind the chapter "Why harmonic balance fails":

* **the stops of natural stepping**, each rerun and attributed by the tests
  of :mod:`driveline.studies.stops` (:func:`~driveline.studies.stops.stop_mechanisms`): a
  fold in the failing step, or the remedy (a smaller step, more Newton
  iterations, more samples) that passes it; whether a grazing of the exact
  branch (or of the HBM branch's own contacts) lies inside the failing step,
  and whether a remedy steps across it;
* **the grazings of the exact solver** (:func:`~driveline.studies.unsmoothed.exact_branch`):
  every contact born or vanishing in the period, not only the global extremes
  of delta2 reaching a contact point;
* **the pseudo-arclength branch of Model III** at each N: its folds
  (:func:`~driveline.hbm.locate_folds`), the coexisting sheets, every change
  of the number of unstable Hill multipliers (bisected on the branch,
  :func:`~driveline.hbm.stability_changes`), classified by the multiplier that
  crosses and located against the folds (:func:`classify_changes`);
* **Hill against the monodromy**: at a grid of frequencies, on every sheet of
  the branch, the periodic orbit of the time integration nearest the HBM
  orbit (:func:`driveline.ns.periodic_orbit`, stable or not) with its
  monodromy's multipliers, set against Hill's (:func:`hill_check`).

:func:`findings` writes the chapter's prose from these tables.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.optimize import linear_sum_assignment

from .. import hbm, ns, parallel, response
from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..hbm import locate_folds
from ..paper import Driveline
from ..params import DrivelineParams
from ..response import crossing_kind
from ._base import Study, crossings, paper_params
from .feasibility_study import RANGE
from .stops import NATURAL, stop_mechanisms, summary
from .unsmoothed import exact_branch

__all__ = ["sheet_counts", "stability_changes", "grazing_events", "failure_diagnosis", "reversal",
           "crossing_kind", "classify_changes", "hill_check", "stop_events", "EVENT_COLUMNS", "crossing_changes",
           "fold_grazing", "CROSSING_SAMPLES", "GRAZING_BORN", "between_folds", "stops_table", "why_claims", "findings",
           "why_hbm_fails", "hbm_orbit_monodromy", "spectrum_distance", "contact_harmonic", "hill_refinement",
           "refine_disagreements", "HILL_REFINE", "HILL_REFINE_SAMPLES", "HILL_GRID", "HILL_MATCH", "MONODROMY_RTOL",
           "FOLD_MATCH", "SAME_ORBIT", "DISTINCT_ORBIT", "MOST_BETWEEN", "RESOLVED"]

#: the frequencies of the Hill-monodromy check
HILL_GRID: tuple[float, ...] = tuple(float(w) for w in np.round(np.linspace(0.75, 1.2, 10), 6))

#: a change of stability within this distance in omega_bar of a located fold is at that fold
FOLD_MATCH = 1e-4

#: an orbit of the time integration within this relative distance of the HBM orbit is the same orbit
SAME_ORBIT = 0.05

#: a crossing multiplier within this distance of the unit circle (in the multiplier's modulus) is resolved
RESOLVED = 1e-2

#: two orbits of the shooting within this relative distance of each other are one orbit
DISTINCT_ORBIT = 1e-6

#: the most frequencies between folds (where sheets coexist) added to the Hill-monodromy check per branch
MOST_BETWEEN = 6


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
    """Every change of Hill stability along the branch: :func:`driveline.hbm.stability_changes` (bisected on
    the branch, classified by the multiplier that crosses), with the direction of each change.

    Parameters
    ----------
    sw : hbm.HBMSweep
        An HBM sweep (a branch).

    Returns
    -------
    DataFrame
        The columns of :func:`driveline.hbm.stability_changes` and ``to``:
        "unstable" where the count of unstable multipliers grows, "stable"
        where it falls to zero, "less unstable" where it falls to another
        nonzero count.
    """
    ch = hbm.stability_changes(sw)
    to = ["unstable" if a > b else ("stable" if a == 0 else "less unstable")
          for b, a in zip(ch["unstable_before"], ch["unstable_after"])]
    return ch.assign(to=to)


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


def classify_changes(changes: pd.DataFrame, folds: pd.DataFrame, tol: float = FOLD_MATCH) -> pd.DataFrame:
    """Each change of stability classified by its crossing multiplier and located against the folds.

    Parameters
    ----------
    changes : DataFrame
        :func:`driveline.hbm.stability_changes` of a branch (``omega_bar``,
        ``multiplier_abs``, ``multiplier_arg_rad``, ...).
    folds : DataFrame
        :func:`driveline.hbm.locate_folds` of the same branch.
    tol : float, optional
        A change within this distance in omega_bar of a fold is at the fold;
        default :data:`FOLD_MATCH`.

    Returns
    -------
    DataFrame
        ``changes`` with ``kind`` set by :func:`crossing_kind`,
        ``nearest_fold_omega_bar``, ``fold_distance`` (NaN without folds) and
        ``at_fold`` (``fold_distance <= tol``) and ``crossing_resolved``
        (the multiplier that crossed at the located change,
        :func:`~driveline.response.crossed_multiplier`, lies within
        :data:`RESOLVED` of the unit circle: else the count jumps there without a
        multiplier on the circle, and the kind is not that of a crossing).
    """
    out = changes.copy()
    mu = out["multiplier_abs"].to_numpy(float) * np.exp(1j * out["multiplier_arg_rad"].to_numpy(float))
    out["kind"] = [crossing_kind(m) for m in mu]
    wf = folds["omega_bar"].to_numpy(float) if len(folds) else np.empty(0)
    near, dist = [], []
    for w in out["omega_bar"].to_numpy(float):
        j = int(np.argmin(np.abs(wf - w))) if len(wf) else None
        near.append(np.nan if j is None else float(wf[j]))
        dist.append(np.nan if j is None else abs(float(wf[j]) - w))
    out["nearest_fold_omega_bar"] = near
    out["fold_distance"] = dist
    out["at_fold"] = np.asarray(dist, float) <= tol
    out["crossing_resolved"] = np.abs(out["multiplier_abs"].to_numpy(float) - 1.0) <= RESOLVED
    return out


def _state0(q: Any) -> np.ndarray:
    """(displacements, velocities) of an HBM solution at t = 0."""
    t0 = np.array([0.0])
    return np.concatenate([q(t0)[:, 0], q.velocity(t0)[:, 0]])


#: relative tolerance of the variational equation's integration along the HBM orbit (DOP853)
MONODROMY_RTOL = 1e-10

#: Hill's multipliers and the monodromy's along the HBM orbit agree when the sorted moduli differ by at most
#: this much (and the counts of unstable multipliers are equal): the truncation of the perturbation to N
#: harmonics and the sampling of the Jacobian, measured on the paper's driveline (N = 8 at omega_bar 0.95:
#: 0.0125, at N = 12: 0.0035; see tests/test_hill.py)
HILL_MATCH = 0.05


def _variational_matrix(system: Any, q: hbm.HBMResult) -> Any:
    """``A(t)`` of the variational equation ``y' = A(t) y`` along the truncated HBM orbit of ``q``, in the
    scaled coordinates (displacements over ``x_scale``, velocities over ``x_scale`` Omega)."""
    M, C, K = (np.asarray(a, dtype=float) for a in (system.M, system.C, system.K))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    W = 2 * np.pi / q.period
    s = np.concatenate([np.asarray(system.x_scale, dtype=float), np.asarray(system.x_scale, dtype=float) * W])
    Z = q.coefficients.reshape(n, -1)
    k = np.arange(1, (Z.shape[1] - 1) // 2 + 1)

    def A(t: float) -> np.ndarray:
        x = Z[:, 0] + Z[:, 1::2] @ np.cos(k * W * t) + Z[:, 2::2] @ np.sin(k * W * t)
        out = np.zeros((2 * n, 2 * n))
        out[:n, n:] = np.eye(n)
        out[n:, :n] = -Minv @ (K + system.nonlinear_jacobian(x))
        out[n:, n:] = -Minv @ C
        return out * (s[None, :] / s[:, None])   # S^-1 A S

    return A


def hbm_orbit_monodromy(system: Any, q: hbm.HBMResult, rtol: float = MONODROMY_RTOL) -> np.ndarray:
    """The Floquet multipliers of the variational equation along the HBM orbit itself.

    The truncated periodic ``x(t)`` of the solution (its Fourier series) is the
    orbit Hill's method linearises; the perturbation obeys
    ``M y'' + C y' + (K + J(x(t))) y = 0`` with ``J`` the Jacobian of the
    system's nonlinear force (:meth:`~driveline.system.System.nonlinear_jacobian`).
    Its fundamental matrix (2 ndof x 2 ndof, in coordinates divided by
    ``x_scale`` and velocities by ``x_scale`` Omega) is integrated over one
    period by ``scipy.integrate.solve_ivp`` (DOP853); the multipliers are
    the eigenvalues of the monodromy matrix. They differ from Hill's by the
    truncation of the perturbation to N harmonics and the sampling of the
    Jacobian only.

    Parameters
    ----------
    system : MechanicalSystem
        The system of the solution.
    q : hbm.HBMResult
        A converged HBM solution.
    rtol : float, optional
        Relative tolerance of the integration; default :data:`MONODROMY_RTOL`
        (the absolute one is ``rtol / 100`` in the scaled coordinates).

    Returns
    -------
    ndarray of complex, shape (2 ndof,)
        The multipliers, by decreasing modulus.
    """
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol must be a number in (0, 1), got {rtol!r}")
    A = _variational_matrix(system, q)
    n = q.coefficients.shape[0]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        return (A(t) @ y.reshape(2 * n, 2 * n)).ravel()

    r = solve_ivp(rhs, (0.0, q.period), np.eye(2 * n).ravel(), method="DOP853", rtol=rtol, atol=rtol * 1e-2)
    if not r.success:
        raise RuntimeError(f"the variational equation along the HBM orbit at omega_bar = {q.omega_bar:g} did not "
                           f"integrate: {r.message}")
    mu = np.linalg.eigvals(r.y[:, -1].reshape(2 * n, 2 * n))
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def spectrum_distance(a: Any, b: Any) -> tuple[float, float]:
    """How far apart two sets of Floquet multipliers are.

    Parameters
    ----------
    a, b : array_like of complex
        The multipliers (as many in each).

    Returns
    -------
    abs_diff : float
        The largest difference of the moduli, both sorted.
    diff : float
        The largest distance in the complex plane of the multipliers paired
        one to one (the pairing that minimises the sum of the distances,
        ``scipy.optimize.linear_sum_assignment``).
    """
    a, b = np.asarray(a, dtype=complex).ravel(), np.asarray(b, dtype=complex).ravel()
    if a.size != b.size:
        raise ValueError(f"the two sets of multipliers must be as many, got {a.size} and {b.size}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return np.inf, np.inf
    d = np.abs(a[:, None] - b[None, :])
    i, j = linear_sum_assignment(d)
    return float(np.max(np.abs(np.sort(np.abs(a)) - np.sort(np.abs(b))))), float(np.max(d[i, j]))


#: the perturbation's harmonics of Hill's refinement, in multiples of the contact harmonic
#: (:func:`contact_harmonic`): the largest is where Hill's spectrum must hold the monodromy's multipliers
HILL_REFINE = (1.0, 2.5)

#: the samples per period of Hill's refinement at the orbit's own N, in multiples of its own: a sampling of the
#: Jacobian that is not the cause leaves the distance where it was
HILL_REFINE_SAMPLES = 16


def contact_harmonic(system: Any, q: hbm.HBMResult, samples: int = 512) -> float:
    """The harmonic of the fastest motion of the perturbation along the HBM orbit of ``q``.

    The largest imaginary part of the eigenvalues of the variational
    equation's frozen matrix ``A(t)`` over ``samples`` instants of the
    period, over the excitation's angular frequency Omega: for the driveline
    in contact, the mesh mode's frequency (about 79 Omega at omega_bar 1.12).
    A perturbation truncated below this harmonic cannot hold that motion.

    Parameters
    ----------
    system : MechanicalSystem
        The system of the solution.
    q : hbm.HBMResult
        A converged HBM solution.
    samples : int, optional
        Instants of the period; default ``512``.

    Returns
    -------
    float
        The harmonic (a multiple of Omega, not rounded).
    """
    A = _variational_matrix(system, q)
    W = 2 * np.pi / q.period
    return float(max(np.max(np.abs(np.linalg.eigvals(A(t)).imag))
                     for t in np.arange(samples) * q.period / samples) / W)


def hill_refinement(system: Any, q: hbm.HBMResult, harmonics: tuple[int, ...],
                    monodromy: np.ndarray | None = None, n_time: tuple[int | None, ...] | None = None,
                    ) -> pd.DataFrame:
    """Hill's spectrum on the orbit of ``q`` with the perturbation truncated to other N, against the
    monodromy along that orbit: a test that separates the truncation of the perturbation as the cause of a
    disagreement.

    The orbit stays the solution's (its coefficients padded with zero
    harmonics, :func:`driveline.hbm.resize`); only the perturbation's
    harmonics (and the Jacobian's samples) change. Each of the monodromy's
    multipliers is looked for among *all* of Hill's eigenvalues (every family
    member gives the same multiplier), so the test does not rest on the
    selection; the selected multipliers are compared beside it.

    Parameters
    ----------
    system : MechanicalSystem
        The system of the solution.
    q : hbm.HBMResult
        A converged HBM solution.
    harmonics : tuple of int
        The perturbation's harmonics, one row each.
    monodromy : ndarray of complex, optional
        The multipliers of :func:`hbm_orbit_monodromy` (computed when omitted).
    n_time : tuple of int or None, optional
        The samples per period of each row (None: the default for its N).

    Returns
    -------
    DataFrame
        One row per N: ``perturbation_harmonics``, ``n_time``,
        ``spectrum_distance`` (the largest over the monodromy's multipliers of
        the distance to the nearest of Hill's, over ``max(1, |mu|)``),
        ``contains`` (within :data:`HILL_MATCH`), ``selected_abs_diff`` (the
        sorted moduli of the selected multipliers against the monodromy's,
        :func:`spectrum_distance`).
    """
    mu_o = hbm_orbit_monodromy(system, q) if monodromy is None else np.asarray(monodromy, dtype=complex)
    n_time = (None,) * len(harmonics) if n_time is None else tuple(n_time)
    if len(n_time) != len(harmonics):
        raise ValueError(f"n_time must give one value per harmonics ({len(harmonics)}), got {len(n_time)}")
    rows = []
    for N, nt in zip(harmonics, n_time):
        hb = hbm.HarmonicBalance(system, int(N), n_time=nt)
        z = hbm.resize(q.coefficients, int(N)).ravel()
        s, V = hb.hill_spectrum(z, q.omega_bar)
        sel = hb.select_exponents(s, V, q.omega_bar)
        with np.errstate(over="ignore", invalid="ignore"):
            mu = np.exp(s * q.period)
            mu_sel = np.exp(sel * q.period)
        near = np.array([np.min(np.abs(mu - m)) for m in mu_o]) / np.maximum(1.0, np.abs(mu_o))
        dist = float(np.max(near))
        rows.append({"perturbation_harmonics": int(N), "n_time": hb.n_time, "spectrum_distance": dist,
                     "contains": bool(dist <= HILL_MATCH), "selected_abs_diff": spectrum_distance(mu_sel, mu_o)[0]})
    return pd.DataFrame(rows, columns=["perturbation_harmonics", "n_time", "spectrum_distance", "contains",
                                       "selected_abs_diff"])


def refine_disagreements(system: Any, sw: hbm.HBMSweep, hc: pd.DataFrame,
                         factors: tuple[float, ...] = HILL_REFINE,
                         samples: int = HILL_REFINE_SAMPLES) -> pd.DataFrame:
    """Hill's refinement (:func:`hill_refinement`) at the worst disagreement of Hill with the monodromy
    among the outer sheets of a branch and among its middle ones (rows of :func:`hill_check`).

    At each, the perturbation at the orbit's own N (its samples, and
    ``samples`` times as many), and at each of ``factors`` times its
    :func:`contact_harmonic` (rounded up).

    Parameters
    ----------
    system : MechanicalSystem
        The system of the branch.
    sw : hbm.HBMSweep
        The branch the rows were taken on.
    hc : DataFrame
        Its rows of :func:`hill_check`.
    factors : tuple of float, optional
        The perturbation's harmonics in multiples of the contact harmonic;
        default :data:`HILL_REFINE`.
    samples : int, optional
        The multiple of the orbit's own samples of the second row; default
        :data:`HILL_REFINE_SAMPLES`.

    Returns
    -------
    DataFrame
        The rows of :func:`hill_refinement` with ``omega_bar``, ``sheet``,
        ``sheets``, ``sheet_kind`` ("outer" or "middle"), ``orbit_abs_diff``
        (the disagreement at the orbit's own N) and ``contact_harmonic``.
    """
    bad = hc[~hc["hill_agrees_orbit"].astype(bool)].copy()
    if not len(bad):
        return pd.DataFrame()
    bad["sheet_kind"] = np.where((bad["sheet"] == 0) | (bad["sheet"] == bad["sheets"] - 1), "outer", "middle")
    bad = bad.assign(_d=bad["orbit_abs_diff"].fillna(np.inf))
    out = []
    for kind, g in bad.groupby("sheet_kind", sort=True):
        row = g.sort_values("_d", ascending=False, kind="stable").iloc[0]
        q = sw.at(float(row["omega_bar"]))[int(row["sheet"])]
        N = q.hb.N
        nc = contact_harmonic(system, q)
        Ns = (N, N, *(max(N, math.ceil(f * nc)) for f in factors))
        nts = (q.hb.n_time, samples * q.hb.n_time, *(None for _ in factors))
        r = hill_refinement(system, q, Ns, hbm_orbit_monodromy(system, q), nts)
        out.append(r.assign(omega_bar=float(row["omega_bar"]), sheet=int(row["sheet"]), sheets=int(row["sheets"]),
                            sheet_kind=kind, orbit_abs_diff=float(row["orbit_abs_diff"]), contact_harmonic=nc))
    cols = ["omega_bar", "sheet", "sheets", "sheet_kind", "orbit_abs_diff", "contact_harmonic",
            "perturbation_harmonics", "n_time", "spectrum_distance", "contains", "selected_abs_diff"]
    return pd.concat(out, ignore_index=True)[cols]


def _coordinate_distances(system: Any, x: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The largest distance over the period of each coordinate of ``x`` from ``ref`` (shape (ndof, t)),
    each divided by its own scale (``system.x_scale``: for the driveline delta2 over b/2)."""
    return np.max(np.abs(x - ref), axis=1) / np.asarray(system.x_scale, dtype=float)


def hill_check(system: Any, sw: hbm.HBMSweep, grid: tuple[float, ...] = HILL_GRID,
               steps_per_period: int | None = None, points_per_mode: int = 48,
               rtol: float = MONODROMY_RTOL) -> pd.DataFrame:
    """Hill's stability of every sheet of a branch set against the monodromy along the HBM orbit itself,
    and against the orbit of the time integration nearest it.

    At each omega_bar of ``grid``, every solution of the branch there
    (:meth:`~driveline.hbm.sweeps.HBMSweep.at`) gets Hill's multipliers
    (:func:`driveline.hbm.stability`) and the multipliers of the variational
    equation integrated along its own truncated orbit
    (:func:`hbm_orbit_monodromy`): the orbit Hill's method linearises, so the
    two spectra differ by Hill's truncation only, and they are compared in
    full (the sorted moduli, and the complex multipliers paired). Besides,
    :func:`driveline.ns.periodic_orbit` (shooting, stable or not) starts from
    its state at t = 0: the orbit it converges to (another orbit in general,
    that of the time integration) carries the multipliers of its monodromy,
    and its distance from the HBM orbit is measured per coordinate, each over
    its own scale.

    Parameters
    ----------
    system : MechanicalSystem
        The system of the branch (the time integration's).
    sw : hbm.HBMSweep
        The branch (an arclength sweep).
    grid : tuple of float, optional
        The frequencies; default :data:`HILL_GRID`.
    steps_per_period : int or None, optional
        RK4 steps per period of the shooting; default (None)
        :func:`driveline.ns.default_steps`.
    points_per_mode : int, optional
        As in :func:`driveline.ns.periodic_orbit`; default ``48``.
    rtol : float, optional
        Relative tolerance of the variational equation along the HBM orbit;
        default :data:`MONODROMY_RTOL`.

    Returns
    -------
    DataFrame
        One row per solution: ``omega_bar``, ``sheet`` (its order along the
        path), ``sheets`` (how many at that omega_bar), ``hbm_delta2_min_m``
        (NaN for a system without one), ``hill_unstable``,
        ``hill_max_abs`` (the largest multiplier's modulus);
        along the HBM orbit: ``orbit_unstable``, ``orbit_max_abs``,
        ``orbit_abs_diff`` (the largest difference of the sorted moduli of
        Hill's multipliers and these), ``orbit_mult_diff`` (the largest distance
        of the multipliers paired one to one), ``hill_agrees_orbit`` (equal
        counts of unstable multipliers and ``orbit_abs_diff`` within
        :data:`HILL_MATCH`), ``hill_duplicates`` (how many of Hill's multipliers
        repeat another within 1e-9 relative, a check of the selection);
        the shooting: ``ns_converged``, ``ns_unstable``, ``ns_max_abs``,
        ``orbit_distance_rel`` (the largest distance of the shooting's
        displacements from the HBM's over the period, relative to the HBM's
        largest peak-to-peak displacement), ``orbit_distance_<dof>`` for every
        coordinate (its largest distance over its ``x_scale``: delta2 over
        b/2 for the driveline), ``orbit_distance_scaled`` (the largest of
        these), ``same_orbit`` (``orbit_distance_scaled`` within
        :data:`SAME_ORBIT`), ``ns_orbit`` (which of the distinct orbits the
        shooting found at that omega_bar, -1 if it did not converge: two
        orbits within :data:`DISTINCT_ORBIT` of each other in every scaled
        coordinate are one), ``ns_orbits`` (how many distinct ones), ``agree``
        (converged, with the same count of unstable multipliers as Hill's) and
        ``ns_seconds``.
    """
    names = [str(nm) for nm in system.dof_names]
    rows = []
    for w in grid:
        sols = sw.at(float(w))
        orbits: list[np.ndarray] = []   # the distinct orbits the shooting found at this frequency
        first = len(rows)
        for k, q in enumerate(sols):
            hbm.stability(q)
            mu_h = np.asarray(q.multipliers)
            mu_o = hbm_orbit_monodromy(system, q, rtol)
            abs_diff, mult_diff = spectrum_distance(mu_h, mu_o)
            orbit_unstable = response.unstable_count(mu_o)
            a = np.abs(mu_h)
            close = np.abs(mu_h[:, None] - mu_h[None, :]) <= 1e-9 * np.maximum(a[:, None], a[None, :])
            dup = int(np.sum(np.any(np.triu(close, 1), axis=0)))
            r = ns.periodic_orbit(system, float(w), _state0(q), steps_per_period, points_per_mode)
            n = q.coefficients.shape[0]
            dist, orbit = np.nan, -1
            per = np.full(n, np.nan)
            if r.success and r.y.shape[1]:
                x = q(r.t)
                ptp = float(np.max(np.ptp(x, axis=1))) or 1.0
                dist = float(np.max(np.abs(r.y[:n] - x))) / ptp
                per = _coordinate_distances(system, r.y[:n], x)
                same = [j for j, o in enumerate(orbits) if o.shape == r.y[:n].shape
                        and float(np.max(_coordinate_distances(system, r.y[:n], o))) <= DISTINCT_ORBIT]
                if same:
                    orbit = same[0]
                else:
                    orbits.append(r.y[:n].copy())
                    orbit = len(orbits) - 1
            scaled = float(np.max(per))
            try:
                d2 = float(q.stats()["delta2_min"])
            except KeyError:
                d2 = np.nan
            mu_n = np.abs(r.multipliers) if r.multipliers is not None else np.array([np.nan])
            rows.append({"omega_bar": float(w), "sheet": k, "sheets": len(sols), "hbm_delta2_min_m": d2,
                         "hill_unstable": int(q.unstable_multipliers),
                         "hill_max_abs": float(np.max(np.abs(mu_h))),
                         "orbit_unstable": orbit_unstable, "orbit_max_abs": float(np.abs(mu_o[0])),
                         "orbit_abs_diff": abs_diff, "orbit_mult_diff": mult_diff,
                         "hill_agrees_orbit": bool(orbit_unstable == q.unstable_multipliers
                                                   and abs_diff <= HILL_MATCH),
                         "hill_duplicates": dup,
                         "ns_converged": bool(r.success),
                         "ns_unstable": int(r.unstable_multipliers) if r.success else -1,
                         "ns_max_abs": float(np.max(mu_n)), "orbit_distance_rel": dist,
                         **{f"orbit_distance_{nm}": float(v) for nm, v in zip(names, per)},
                         "orbit_distance_scaled": scaled,
                         "same_orbit": bool(np.isfinite(scaled) and scaled <= SAME_ORBIT), "ns_orbit": orbit,
                         "agree": bool(r.success and q.unstable_multipliers == r.unstable_multipliers),
                         "ns_seconds": float(r.elapsed)})
        for row in rows[first:]:
            row["ns_orbits"] = len(orbits)
    cols = ["omega_bar", "sheet", "sheets", "hbm_delta2_min_m", "hill_unstable", "hill_max_abs", "orbit_unstable",
            "orbit_max_abs", "orbit_abs_diff", "orbit_mult_diff", "hill_agrees_orbit", "hill_duplicates",
            "ns_converged", "ns_unstable", "ns_max_abs", "orbit_distance_rel",
            *[f"orbit_distance_{nm}" for nm in names], "orbit_distance_scaled", "same_orbit", "ns_orbit", "ns_orbits",
            "agree", "ns_seconds"]
    return pd.DataFrame(rows, columns=cols)


def between_folds(sw: hbm.HBMSweep, folds: pd.DataFrame, most: int = MOST_BETWEEN) -> tuple[float, ...]:
    """Frequencies where the branch has coexisting sheets: the midpoints of consecutive folds with three
    sheets or more there, at most ``most`` of them (evenly chosen).

    Parameters
    ----------
    sw : hbm.HBMSweep
        The branch.
    folds : DataFrame
        Its folds (:func:`driveline.hbm.locate_folds`).
    most : int, optional
        The most frequencies returned; default :data:`MOST_BETWEEN`.

    Returns
    -------
    tuple of float
        The frequencies, increasing (rounded to 6 decimals).
    """
    w = np.sort(folds["omega_bar"].to_numpy(float)) if len(folds) else np.empty(0)
    mids = np.round(0.5 * (w[:-1] + w[1:]), 6)
    mids = mids[sheet_counts(sw, mids) >= 3] if len(mids) else mids
    if len(mids) > most:
        mids = mids[np.unique(np.round(np.linspace(0, len(mids) - 1, most)).astype(int))]
    return tuple(float(m) for m in mids)


def stops_table(stops: pd.DataFrame) -> pd.DataFrame:
    """The stops of :func:`~driveline.studies.stops.stop_mechanisms` as a table that writes to CSV.

    Parameters
    ----------
    stops : DataFrame
        One row per stop.

    Returns
    -------
    DataFrame
        The same rows; every list-valued column (the Newton histories) as
        text (values separated by spaces, 4 significant digits), and
        ``grazing_in_step`` (a grazing of the exact branch, or a change of the
        HBM branch's own crossings of +-b/2, inside the failing step).
    """
    out = stops.copy()
    for col in out.columns:
        if out[col].map(lambda v: isinstance(v, (list, tuple, np.ndarray))).any():
            out[col] = out[col].map(lambda v: " ".join(f"{float(x):.4g}" for x in v)
                                    if isinstance(v, (list, tuple, np.ndarray)) else v)
    if len(out):
        out["grazing_in_step"] = out["exact_grazing_between"].astype(bool) | out["hbm_grazing_between"].astype(bool)
    else:
        out["grazing_in_step"] = pd.Series(dtype=bool)
    return out


#: the columns of the compact table of the stops (the ``failures`` frame)
FAILURE_COLUMNS = ["family", "procedure", "model", "harmonics", "omega_bar_last", "omega_bar_failed", "mechanism",
                   "passing", "fold_between", "first_fold_omega_bar", "exact_grazing_omega_bar",
                   "exact_grazing_distance", "exact_grazing_between", "hbm_grazing_between", "grazing_in_step",
                   "grazing_crossed", "newton_outcome", "switch_samples_last", "law_departure_last_m"]


#: the samples of a period at which the truncated orbit's crossings of +-b/2 are counted
CROSSING_SAMPLES = 4096

#: a fold is born of a grazing of the truncated orbit when a change of its crossing count lies within this
#: fraction of the median spacing of such changes (the claim's threshold; a fold placed at random between two
#: changes lies a quarter of the spacing from the nearer one on average)
GRAZING_BORN = 0.1


def crossing_changes(sw: hbm.HBMSweep, half_gap: float, n_time: int = CROSSING_SAMPLES) -> pd.DataFrame:
    """Where along a branch the truncated orbit's count of crossings of +-b/2 changes: a grazing of the
    N-harmonic delta2(t) (a ripple touching a flank), located between two consecutive points of the path.

    Parameters
    ----------
    sw : HBMSweep
        The branch.
    half_gap : float
        b/2 [m].
    n_time : int, optional
        Samples of a period at which delta2(t) is evaluated; default :data:`CROSSING_SAMPLES`.

    Returns
    -------
    DataFrame
        ``index`` (the point before the change), ``omega_bar`` (the midpoint of the two points'),
        ``segment``, ``count_before``, ``count_after``.
    """
    counts, ws = [], []
    for q in sw.points:
        d = q.time_history(n_time)["delta2"].to_numpy()
        counts.append(sum(int(np.count_nonzero(np.diff(np.signbit(d - s * half_gap)))) for s in (1.0, -1.0)))
        ws.append(float(q.omega_bar))
    table = sw.to_frame()
    segs = table["segment"].to_numpy() if "segment" in table and len(table) == len(ws) else np.zeros(len(ws), int)
    rows = [{"index": i, "omega_bar": 0.5 * (ws[i] + ws[i + 1]), "segment": int(segs[i]),
             "count_before": counts[i], "count_after": counts[i + 1]}
            for i in range(len(ws) - 1) if counts[i] != counts[i + 1] and segs[i] == segs[i + 1]]
    return pd.DataFrame(rows, columns=["index", "omega_bar", "segment", "count_before", "count_after"])


def fold_grazing(folds: pd.DataFrame, changes: pd.DataFrame) -> tuple[pd.DataFrame, float]:
    """Each fold's distance in omega_bar to the nearest change of the truncated orbit's crossing count on
    its segment, and the median spacing of such changes along the path (the scale the distance is judged
    against: :data:`GRAZING_BORN`).

    Parameters
    ----------
    folds : DataFrame
        :func:`driveline.hbm.locate_folds` of the branch (``omega_bar``, ``segment``).
    changes : DataFrame
        :func:`crossing_changes` of the same branch.

    Returns
    -------
    folds : DataFrame
        With ``crossing_change_distance`` (inf without a change on the segment).
    spacing : float
        The median ``|d omega_bar|`` between consecutive changes along the path (NaN with fewer than two).
    """
    out = folds.copy()
    dist = []
    for r in out.itertuples():
        on = changes[changes["segment"] == getattr(r, "segment", 0)] if "segment" in out else changes
        dist.append(float(np.min(np.abs(on["omega_bar"].to_numpy() - r.omega_bar))) if len(on) else np.inf)
    out["crossing_change_distance"] = np.asarray(dist, dtype=float)
    gaps = np.abs(np.diff(changes["omega_bar"].to_numpy())) if len(changes) > 1 else np.array([])
    return out, float(np.median(gaps)) if len(gaps) else float("nan")


def _branch_task(params: DrivelineParams, harmonics: int, grid: np.ndarray, with_figure: bool,
                 hill_grid: tuple[float, ...] | None) -> dict[str, Any]:
    """The branch evidence of one N (module level, so that workers can run it)."""
    full = hbm.sweep(Driveline(params), RANGE, harmonics=harmonics, n_time=hbm.default_n_time(harmonics))
    rev = reversal(full)
    sw = _outgoing(full)   # a path that turned back is analysed up to where it turned
    df = sw.to_frame()
    folds = locate_folds(sw)
    changes = classify_changes(stability_changes(sw), folds)
    crossings = crossing_changes(sw, 0.5 * params.b)
    folds, spacing = fold_grazing(folds, crossings)
    out = {"folds": folds.assign(harmonics=harmonics, crossing_change_spacing=spacing),
           "bifurcations": changes.assign(harmonics=harmonics),
           "crossing_changes": crossings.assign(harmonics=harmonics),
           "sheets": pd.DataFrame({"harmonics": harmonics, "omega_bar": grid, "sheets": sheet_counts(sw, grid)}),
           "reversal": {"harmonics": harmonics, "status": int(full.status), "n_time": full.settings["n_time"],
                        "points": len(full.points), **rev}}
    if hill_grid:
        mids = between_folds(sw, folds)
        hc = hill_check(Driveline(params), sw, tuple(hill_grid) + mids)
        out["hill_check"] = hc.assign(harmonics=harmonics,
                                      where=np.where(np.isin(hc["omega_bar"], mids), "between folds", "grid"))
        ref = refine_disagreements(Driveline(params), sw, hc)
        if len(ref):
            out["hill_refinement"] = ref.assign(harmonics=harmonics)
    if with_figure:
        out["sweep"] = df.assign(case=f"N={harmonics}", harmonics=harmonics)
        if len(folds):
            q = sw.at(float(folds["omega_bar"].iloc[0]))
            q = q[0] if q else sw.points[int(folds["index"].iloc[0])]
            th = q.time_history(2048)
            out["at_fold"] = pd.DataFrame({"harmonics": harmonics, "omega_bar": q.omega_bar, "t_s": th["t"],
                                           "delta2_m": th["delta2"], "F_N": th["F_gu"]})
    return out


#: the columns of the distinct stop events (the ``events`` frame)
EVENT_COLUMNS = ["harmonics", "omega_bar_failed", "models", "procedures", "rows", "mechanisms", "attributed",
                 "not_grazing", "fold_between", "grazing_in_step", "switch_samples", "law_departure_m"]


def stop_events(stops: pd.DataFrame) -> pd.DataFrame:
    """The stops as distinct events: one row per (N, failing omega_bar), the models and procedures that
    stop there named.

    The three models at the paper's sigma_g and eps2 (whose sampled laws depart from one another by at most
    a few nm along the orbit) and the procedures that differ only beyond the failing point stop at the same
    omega_bar, a point of the step grid: one event counted
    many times (139 stops were 21 events). An event is ``attributed`` when every one of its stops has a
    separating test's mechanism, and ``not_grazing`` when at every one either no grazing lies inside
    the failing step or a remedy passes it. Why the models share an event is measured at each stop's
    last converged point: ``switch_samples`` is the most AFT samples of delta2(t) that lie within a
    model's switch width of +-b/2 at any of the event's stops, and ``law_departure_m`` the largest
    departure of a sampled law from the unsmoothed clearance [m]; with no sample in a switch the models'
    discretised equations coincide along the orbit (on the committed stops: 3 of the 17 shared events; at
    the others Model III departs by up to 3.6e-9 m, 7e-5 of b/2).

    Parameters
    ----------
    stops : DataFrame
        The ``failures`` frame (``FAILURE_COLUMNS``; ``switch_samples_last`` and
        ``law_departure_last_m`` when :func:`driveline.studies.stops.stop_tests` measured them).

    Returns
    -------
    DataFrame
        :data:`EVENT_COLUMNS`, by N then omega_bar.
    """
    if not len(stops):
        return pd.DataFrame(columns=EVENT_COLUMNS)
    st = stops.assign(_w=stops["omega_bar_failed"].astype(float).round(9),
                      _ok=stops["mechanism"] != "unattributed",
                      _ng=~stops["grazing_in_step"].astype(bool) | stops["grazing_crossed"].astype(bool))
    rows = []
    for (N, w), g in st.groupby(["harmonics", "_w"], sort=True):
        rows.append({"harmonics": int(N), "omega_bar_failed": float(w),
                     "models": ", ".join(sorted(set(g["model"].astype(str)))),
                     "procedures": int(g["procedure"].nunique()), "rows": len(g),
                     "mechanisms": "; ".join(sorted(set(g["mechanism"].astype(str)))),
                     "attributed": bool(g["_ok"].all()), "not_grazing": bool(g["_ng"].all()),
                     "fold_between": bool(g["fold_between"].astype(bool).any()) if "fold_between" in g else False,
                     "grazing_in_step": bool(g["grazing_in_step"].astype(bool).any()),
                     "switch_samples": _largest(g, "switch_samples_last"),
                     "law_departure_m": _largest(g, "law_departure_last_m")})
    return pd.DataFrame(rows, columns=EVENT_COLUMNS)


def _shared_text(ev: pd.DataFrame, st: pd.DataFrame, half_gap: float) -> str:
    """Why several models share a stop event, from the events' ``switch_samples`` and ``law_departure_m`` and
    the stops' step grids."""
    if "switch_samples" not in ev or not ev["switch_samples"].notna().any():
        return ""
    shared = ev[ev["models"].str.count(",") >= 1]
    if not len(shared):
        return ""
    clear = shared["switch_samples"].astype(float) == 0
    dep = float(shared.loc[~clear, "law_departure_m"].astype(float).max()) if (~clear).any() else 0.0
    rel = f" ({dep / half_gap:.1e} of b/2)" if math.isfinite(half_gap) and half_gap > 0 else ""
    out = (f"Why several models share an event, measured at the last converged point of each stop (columns "
           f"`switch_samples`, `law_departure_m`): at {int(clear.sum())} of the {len(shared)} shared events no AFT "
           "sample of delta2(t) lies within any model's switch width of ±b/2, so the sampled laws, and the "
           "equations Newton solves, are the same there")
    if (~clear).any():
        out += (f"; at the other {int((~clear).sum())} samples do lie in a switch (Model III's polynomial zone, "
                f"up to {int(shared['switch_samples'].max())} samples a period at one event) and the laws depart "
                f"from the unsmoothed one by up to {dep:.1e} m{rel}: the equations differ, but so little that the "
                "same Newton step fails")
    if {"step", "omega_bar_failed"} <= set(st.columns):
        k = (st["omega_bar_failed"].astype(float) - RANGE[0]) / st["step"].astype(float)
        on = int((np.abs(k - np.round(k)) < 1e-6).sum())
        out += (f"; and a stop can only be a point of its procedure's step grid ({on} of {len(st)} stops are), "
                "so orbits that differ slightly fail at the same grid frequency")
    return out + ". "


def _largest(frame: pd.DataFrame, column: str) -> float:
    """The largest value of a column over a group (NaN when the column is absent or empty)."""
    if column not in frame or not frame[column].notna().any():
        return math.nan
    return float(frame[column].astype(float).max())


def _counts(values: pd.Series) -> str:
    """'3 fold, 2 iterations' from a column of labels (most frequent first)."""
    return ", ".join(f"{n} {k}" for k, n in values.value_counts().items()) or "none"


def _refinement_cases(hr: pd.DataFrame) -> list[dict[str, Any]]:
    """The solutions of a ``hill_refinement`` table, each with its rows at the orbit's own N (``own``), its
    row at the largest N (``top``), whether Hill agrees with the monodromy there (``agrees``: the spectrum
    holds every multiplier and the selected ones are within :data:`HILL_MATCH`) and whether the truncation
    is separated as the cause (``holds``: they disagree at the own N, at both samplings, and agree at the
    top)."""
    out = []
    for (N, w, sh), g in hr.groupby(["harmonics", "omega_bar", "sheet"], sort=True):
        own = g[g["perturbation_harmonics"] == N]
        top = g[g["perturbation_harmonics"] == g["perturbation_harmonics"].max()].iloc[-1]
        agrees = bool(top["contains"]) and float(top["selected_abs_diff"]) <= HILL_MATCH
        out.append({"harmonics": int(N), "omega_bar": float(w), "sheet": int(sh), "kind": g["sheet_kind"].iloc[0],
                    "contact": float(g["contact_harmonic"].iloc[0]), "own": own, "top": top, "agrees": agrees,
                    "holds": bool(len(own) and (own["selected_abs_diff"] > HILL_MATCH).all() and agrees)})
    return out


def why_claims(frames: dict[str, pd.DataFrame], harmonics: tuple[int, ...]) -> pd.DataFrame:
    """The chapter's verdicts (extensions, scope "beyond"), each from the table that tests it.

    Parameters
    ----------
    frames : dict of str to DataFrame
        The study's frames: ``failures`` (the stops), ``bifurcations``,
        ``folds``, ``hill_check``.
    harmonics : tuple of int
        The N of the branches.

    Returns
    -------
    DataFrame
        :func:`~driveline.claims.claims_frame` of the verdicts
        ``natural_stops_mechanisms``, ``natural_stops_not_grazing``,
        ``stability_changes_are_folds``, ``hill_matches_monodromy``,
        ``folds_grow_with_N``.
    """
    claims = load_claims()
    st, ch, fo, hc = (frames[k] for k in ("failures", "bifurcations", "folds", "hill_check"))
    rows = []
    if len(st):
        # scored on distinct events (N, failing omega_bar), the stops that share one counted once
        ev = frames.get("events")
        ev = stop_events(st) if ev is None or not len(ev) else ev
        un = int((st["mechanism"] == "unattributed").sum())
        un_ev = int((~ev["attributed"].astype(bool)).sum())
        rows.append(verdict(
            "natural_stops_mechanisms",
            f"{len(ev)} distinct stop events (N, omega_bar; {len(st)} stops over models and procedures): "
            f"{len(ev) - un_ev} attributed at every one of their stops; stops: {_counts(st['mechanism'])}",
            holds=un_ev == 0,
            note=f"{un_ev} of {len(ev)} events with a stop no test separates ({un} of {len(st)} stops); procedures: "
                 + ", ".join(dict.fromkeys(st["procedure"])), claims=claims))
        graz = st["grazing_in_step"].astype(bool)
        crossed = st["grazing_crossed"].astype(bool)
        ok = int((~graz | crossed).sum())
        ok_ev = int(ev["not_grazing"].astype(bool).sum())
        rows.append(verdict(
            "natural_stops_not_grazing",
            f"{ok_ev} of {len(ev)} distinct stop events ({ok} of {len(st)} stops: {int((~graz).sum())} with no "
            f"grazing inside the failing step, {int((graz & crossed).sum())} where a remedy passes the grazing "
            "inside it)",
            holds=ok_ev == len(ev),
            note=f"{int((graz & ~crossed).sum())} stops with a grazing inside the failing step that no remedy "
                 "passes (grazing not refuted there; no test attributes a stop to grazing, and none separates a "
                 "fold born of a grazing of the truncated orbit from one that is not)", claims=claims))
    if len(ch) or len(fo):
        folds_ch = int((ch["kind"] == "fold").sum()) if len(ch) else 0
        at = int(ch["at_fold"].astype(bool).sum()) if len(ch) else 0
        rows.append(verdict(
            "stability_changes_are_folds",
            f"{len(ch)} changes of the unstable count on the Model III branches (N = "
            f"{', '.join(str(int(n)) for n in harmonics)}): {_counts(ch['kind']) if len(ch) else 'none'}; "
            f"{at} within {FOLD_MATCH:g} of a located fold",
            holds=bool(len(ch) and folds_ch == len(ch) == at),
            note=(f"largest distance of a change from its nearest fold: {ch['fold_distance'].max():.2g}; "
                  f"{int((~ch['crossing_resolved'].astype(bool)).sum())} changes with no multiplier within "
                  f"{RESOLVED:g} of the unit circle") if len(ch) and np.isfinite(ch["fold_distance"]).any() else "",
            claims=claims))
    if len(hc):
        ag = int(hc["agree"].astype(bool).sum())
        multi = hc[hc["sheets"] > 1].drop_duplicates(["harmonics", "omega_bar"])
        fair = "hill_agrees_orbit" in hc
        ok = int(hc["hill_agrees_orbit"].astype(bool).sum()) if fair else 0
        worst = float(hc["orbit_abs_diff"].max()) if fair else np.nan
        rows.append(verdict(
            "hill_matches_monodromy",
            (f"Hill's multipliers agree with the monodromy along the HBM orbit itself at {ok} of {len(hc)} "
             f"solutions (largest difference of the sorted moduli: {worst:.3g}); " if fair else
             "the monodromy along the HBM orbit was not computed; ")
            + f"Hill's count of unstable multipliers equals the monodromy's of the shooting orbit at {ag} of "
            f"{len(hc)}; at the {len(multi)} frequencies with coexisting HBM sheets "
            f"({int(multi['sheets'].sum())} sheets) the shooting found {int(multi['ns_orbits'].sum())} distinct "
            "orbits", holds=fair and ok == len(hc),
            note=f"N = {_ns(dict.fromkeys(hc['harmonics']))}; scored on the variational equation integrated along "
                 f"each sheet's truncated HBM orbit (DOP853, rtol {MONODROMY_RTOL:g}), the orbit Hill's method "
                 "linearises: holds when at every solution the counts of unstable multipliers are equal and the "
                 f"sorted moduli differ by at most {HILL_MATCH:g}. Shooting (ns.periodic_orbit) from each HBM "
                 f"sheet's state at t = 0, a different orbit in general: converged at "
                 f"{int(hc['ns_converged'].astype(bool).sum())} of {len(hc)}, within {SAME_ORBIT:g} of the HBM orbit "
                 f"in every coordinate over its scale at {int(hc['same_orbit'].astype(bool).sum())}",
            claims=claims))
    hr = frames.get("hill_refinement")
    if hr is not None and len(hr):
        per, parts = {}, []
        for c in _refinement_cases(hr):
            own, top = c["own"], c["top"]
            label = f"N = {c['harmonics']}, omega_bar {c['omega_bar']:.5g}, sheet {c['sheet']} ({c['kind']})"
            per[label] = c["holds"]
            parts.append(f"{label}: selected {float(own['selected_abs_diff'].min()):.2g} and spectrum "
                         f"{float(own['spectrum_distance'].min()):.2g} at its own N (samples x1, "
                         f"x{HILL_REFINE_SAMPLES}); {float(top['selected_abs_diff']):.2g} and "
                         f"{float(top['spectrum_distance']):.2g} with the perturbation at N = "
                         f"{int(top['perturbation_harmonics'])} (contact harmonic {c['contact']:.3g})")
        rows.append(verdict(
            "hill_mismatch_is_truncation", "; ".join(parts), settings=per,
            note=f"the worst disagreement among the outer and among the middle sheets of each N, the orbit kept and "
                 f"the perturbation's N raised to {' and '.join(f'{f:g}' for f in HILL_REFINE)} times the contact "
                 f"harmonic (the fastest motion of the variational equation over Omega); 'selected': the sorted "
                 f"moduli of Hill's selected multipliers against the monodromy's; 'spectrum': each monodromy "
                 f"multiplier's distance to the nearest of all Hill's eigenvalues, over max(1, |mu|)",
            claims=claims))
    if len(fo) and "crossing_change_distance" in fo:
        per, parts = {}, []
        for N, g in fo.groupby("harmonics"):
            sp = float(g["crossing_change_spacing"].iloc[0])
            near = g["crossing_change_distance"].to_numpy(float) <= GRAZING_BORN * sp
            per[f"N = {int(N)}"] = bool(np.isfinite(sp) and near.all())
            parts.append(f"N={int(N)}: {int(near.sum())} of {len(g)} folds, median distance "
                         f"{np.median(g['crossing_change_distance']):.2g} against a spacing of {sp:.2g}")
        rows.append(verdict(
            "folds_born_of_grazing", "; ".join(parts), settings=per,
            note=f"a fold is grazing-born when a change of the truncated orbit's count of crossings of +-b/2 "
                 f"({CROSSING_SAMPLES} samples a period) lies within {GRAZING_BORN:g} of the median spacing of such "
                 "changes along the path (a fold unrelated to them would lie a quarter of it away on average)",
            claims=claims))
    n_f = fo.groupby("harmonics").size().reindex(sorted(harmonics), fill_value=0) if len(fo) else \
        pd.Series(0, index=sorted(harmonics))
    grows = bool(np.all(np.diff(n_f.to_numpy()) >= 0) and n_f.iloc[-1] > n_f.iloc[0])
    rows.append(verdict(
        "folds_grow_with_N", ", ".join(f"N={int(k)}: {int(v)} folds" for k, v in n_f.items()), holds=grows,
        note="", claims=claims))
    return claims_frame(rows)


@cached
def why_hbm_fails(params: DrivelineParams | None = None, harmonics: tuple[int, ...] = (6, 8, 10, 12),
                  figure_harmonics: tuple[int, ...] = (8, 12), hill_harmonics: tuple[int, ...] = (8, 10, 12),
                  stop_procedures: tuple[str, ...] | None = None, workers: int | None = None) -> Study:
    """The evidence on why the sweeps fail (see the module docstring).

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    harmonics : tuple[int, ...], optional
        The numbers of harmonics N studied; default ``(6, 8, 10, 12)``.
    figure_harmonics : tuple[int, ...], optional
        The N whose branches the figure draws; default ``(8, 12)``.
    hill_harmonics : tuple[int, ...], optional
        The N whose branches are checked against the monodromy (at :data:`HILL_GRID` and between the
        folds, :func:`between_folds`); default ``(8, 10, 12)``.
    stop_procedures : tuple[str, ...] or None, optional
        The labels of the natural-stepping procedures whose stops are tested;
        default None: every one of :data:`~driveline.studies.stops.NATURAL`
        (the map's natural-stepping procedures; each adds some seconds on two
        cores).
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (``stops``: every stop, tested; ``stop_summary``:
        the attributions counted; ``failures``: the stops in short;
        ``grazing``: the exact branch's grazings; ``exact_folds``; ``folds``,
        ``bifurcations``, ``sheets``, ``reversal`` of the Model III branches;
        ``hill_check``; ``sweep`` and ``at_fold`` for the figure), its
        claims and its settings.
    """
    p = paper_params(params)
    hill_grid, stop_variants = HILL_GRID, ("I", "II", "III")
    procs = NATURAL if stop_procedures is None else tuple(q for q in NATURAL if q.label in stop_procedures)
    if stop_procedures is not None and len(procs) != len(stop_procedures):
        raise ValueError(f"stop_procedures must be labels of {[q.label for q in NATURAL]}, got {stop_procedures!r}")
    grid = np.round(np.linspace(RANGE[0], RANGE[1], 1001), 10)
    tasks = [(p, N, grid, N in figure_harmonics, tuple(hill_grid) if N in hill_harmonics else None)
             for N in sorted(harmonics, reverse=True)]
    with parallel.local_executor(workers) as ex:
        parts = parallel.run(_branch_task, tasks, ex, cost=[N ** 2 * (1 + 4 * (N in hill_harmonics))
                                                            for N in sorted(harmonics, reverse=True)])
    parts = sorted(parts, key=lambda d: d["reversal"]["harmonics"])
    cat = {k: pd.concat([d[k] for d in parts if k in d], ignore_index=True)
           for k in ("folds", "bifurcations", "sheets", "sweep", "at_fold", "hill_check", "crossing_changes",
                     "hill_refinement")
           if any(k in d for d in parts)}
    br = exact_branch(p)
    stops = stops_table(stop_mechanisms(p, procs, tuple(stop_variants), tuple(harmonics), workers))
    failures = stops[[c for c in FAILURE_COLUMNS if c in stops.columns]]
    at_fold = cat.get("at_fold", pd.DataFrame())
    if len(at_fold):
        at_fold = at_fold[at_fold["harmonics"] == figure_harmonics[0]]
    hill = cat.get("hill_check", pd.DataFrame(columns=["omega_bar", "sheet", "sheets", "hill_unstable", "ns_unstable",
                                                      "agree", "same_orbit", "ns_converged", "harmonics"]))
    # wall times depend on the machine and its load: a timing table of their own (never compared)
    ids = [c for c in ("family", "procedure", "model", "harmonics") if c in stops]
    timing = pd.concat([stops[ids + ["seconds"]].assign(what="the separating tests of a stop")
                        if "seconds" in stops else pd.DataFrame(),
                        hill[["harmonics", "omega_bar", "sheet", "ns_seconds"]].rename(
                            columns={"ns_seconds": "seconds"}).assign(what="shooting of a Hill check")
                        if "ns_seconds" in hill else pd.DataFrame()], ignore_index=True)
    frames = {"stops": stops.drop(columns=["seconds"], errors="ignore"), "stop_summary": summary(stops),
              "failures": failures, "events": stop_events(failures), "grazing": br.grazing,
              "exact_folds": br.folds,
              "folds": cat["folds"], "crossing_changes": cat.get("crossing_changes", pd.DataFrame()),
              "bifurcations": cat["bifurcations"], "sheets": cat["sheets"],
              "reversal": pd.DataFrame([d["reversal"] for d in parts]),
              "hill_check": hill.drop(columns=["ns_seconds"], errors="ignore"),
              "hill_refinement": cat.get("hill_refinement", pd.DataFrame()),
              "sweep": cat.get("sweep", pd.DataFrame()), "at_fold": at_fold, "timing": timing}
    m3 = Driveline(p).backlash
    return Study("why", frames, why_claims(frames, tuple(harmonics)),
                 {"harmonics": list(harmonics), "figure_harmonics": list(figure_harmonics),
                  "hill_harmonics": list(hill_harmonics), "hill_grid": list(hill_grid),
                  "stop_variants": list(stop_variants), "stop_procedures": [q.label for q in procs],
                  "fold_match": FOLD_MATCH, "same_orbit": SAME_ORBIT, "exact_grazings": len(br.grazing),
                  "b_m": p.b, "B1_m": m3.B1, "B2_m": m3.B2, "eps2_m": p.eps2})


def _ns(values: Any) -> str:
    return ", ".join(str(int(v)) for v in values)


def findings(study: Study) -> str:
    """The chapter's findings as Markdown, every number formatted from the study's tables.

    Parameters
    ----------
    study : Study
        :func:`why_hbm_fails`'s study (or one read back from its results files).

    Returns
    -------
    str
        Markdown: one paragraph per finding, each naming the table it rests on.
    """
    fr, se = study.frames, study.settings
    st, graz, ch, fo, hc = (fr.get(k, pd.DataFrame()) for k in ("failures", "grazing", "bifurcations", "folds",
                                                                 "hill_check"))
    out = []
    if len(st):
        procs = list(dict.fromkeys(st["procedure"]))
        models = list(dict.fromkeys(st["model"]))
        ev = fr.get("events")
        ev = stop_events(st) if ev is None or not len(ev) else ev
        n_fold = int((st["mechanism"] == "fold").sum())
        remedy = st[~st["mechanism"].isin(["fold", "unattributed"])]
        un = int((st["mechanism"] == "unattributed").sum())
        out.append(
            f"**Every stop, tested.** The natural-stepping procedure{'s' if len(procs) > 1 else ''} "
            + "; ".join(f"'{q}'" for q in procs) + f" stop{'s' if len(procs) == 1 else ''} {len(st)} times over "
            f"Models {', '.join(models)} and N = {_ns(sorted(set(st['harmonics'])))}"
            + (f": {len(ev)} distinct events (N, omega_bar), the stops of several models and procedures at one "
               f"frequency counted once ({int((ev['models'].str.count(',') == len(models) - 1).sum())} of them "
               "every model's; table `events`). " if len(ev) else ". ")
            + _shared_text(ev, st, 0.5 * float(se.get("b_m", math.nan)))
            + f"At {n_fold} of the stops the first fold of the sheet being followed lies inside the failing step "
            f"(mechanism *fold*: that sheet does not exist at the failing frequency); at {len(remedy)} a remedy "
            f"passes the failing step on the same sheet ({_counts(remedy['mechanism']) if len(remedy) else 'none'}); "
            f"{un} stop{'s are' if un != 1 else ' is'} left unattributed (no test separates a mechanism). "
            "Table `stop_summary` counts them per procedure family and model.")
        g = st["grazing_in_step"].astype(bool)
        c = st["grazing_crossed"].astype(bool)
        near = st["exact_grazing_distance"].to_numpy(float)
        out.append(
            ("**No grazing bars natural stepping.**" if bool((~g | c).all()) else
             f"**A grazing is no barrier at {int((~g | c).sum())} of {len(st)} stops.**")
            + f" The exact branch has {len(graz)} grazings (contacts born "
            f"or vanishing in the period) in [{RANGE[0]:g}, {RANGE[1]:g}]. Of the {len(st)} stops, {int((~g).sum())} "
            f"have no grazing inside the failing step, neither of the exact branch nor of the HBM branch's own "
            f"crossings of ±b/2; at {int((g & c).sum())} a grazing lies inside it and a remedy steps across "
            f"it on the same sheet, so it is no barrier there (a test of a barrier, not of whether a grazing "
            f"made the fold); {int((g & ~c).sum())} have a grazing "
            "inside the failing step that no remedy passes"
            + (" (all of them *fold* stops)" if (g & ~c).any() and (st.loc[g & ~c, "mechanism"] == "fold").all()
               else "")
            + f". The nearest exact grazing lies between {np.nanmin(near):.3g} and {np.nanmax(near):.3g} "
            "in omega_bar from the failing frequency.")
    if len(fo):
        n_f = fo.groupby("harmonics").size().reindex(se["harmonics"], fill_value=0)
        sh = fr.get("sheets", pd.DataFrame())
        most = sh.groupby("harmonics")["sheets"].max().reindex(se["harmonics"], fill_value=0) if len(sh) else n_f * 0
        out.append(
            ("**The branch folds more the more harmonics.**" if bool(np.all(np.diff(n_f.to_numpy()) >= 0)
                                                                     and n_f.iloc[-1] > n_f.iloc[0])
             else "**The number of folds does not grow with N throughout.**")
            + " The pseudo-arclength branch of Model III folds "
            + ", ".join(f"{int(v)} times at N = {int(k)}" for k, v in n_f.items())
            + "; the most coexisting solutions at one frequency are "
            + ", ".join(f"{int(v)} (N = {int(k)})" for k, v in most.items()) + " (table `folds`, `sheets`).")
    if len(ch):
        kinds = ch["kind"].value_counts()
        at = int(ch["at_fold"].astype(bool).sum())
        out.append(
            f"**Stability changes, by their crossing multiplier.** Along these branches the count of unstable Hill "
            f"multipliers changes {len(ch)} times (bisected on the branch): "
            + ", ".join(f"{n} {k}" for k, n in kinds.items())
            + (f" ({int((~ch['crossing_resolved'].astype(bool)).sum())} of them with no multiplier within "
               f"{RESOLVED:g} of the unit circle at the located change: the count jumps there, and the kind is not "
               "a crossing's)" if "crossing_resolved" in ch and (~ch["crossing_resolved"].astype(bool)).any() else "")
            + f". {at} of the {len(ch)} lie within {se['fold_match']:g} in omega_bar of a located fold "
            f"(the largest distance: {ch['fold_distance'].max():.2g}); "
            + ("every stability change is a fold." if at == len(ch) and kinds.get("fold", 0) == len(ch) else
               "so not every stability change is a fold.") + " Table `bifurcations`.")
    if len(hc):
        ag = int(hc["agree"].astype(bool).sum())
        conv = int(hc["ns_converged"].astype(bool).sum())
        same = int(hc["same_orbit"].astype(bool).sum())
        uns = hc[hc["hill_unstable"] > 0]
        bad = hc[~hc["agree"].astype(bool)]
        multi = hc[hc["sheets"] > 1].drop_duplicates(["harmonics", "omega_bar"])
        out.append(
            f"**Hill against the monodromy.** At {hc['omega_bar'].nunique()} frequencies in "
            f"[{hc['omega_bar'].min():.3g}, {hc['omega_bar'].max():.3g}] (a grid, and midpoints between folds where "
            f"the branch has coexisting sheets), on every sheet of the branch at N = "
            f"{_ns(dict.fromkeys(hc['harmonics']))} ({len(hc)} solutions, {len(uns)} of them unstable by Hill), "
            + (f"Hill's multipliers agree with the monodromy of the variational equation along the HBM orbit "
               f"itself (the orbit Hill's method linearises; equal unstable counts and sorted moduli within "
               f"{HILL_MATCH:g}) at {int(hc['hill_agrees_orbit'].astype(bool).sum())} of {len(hc)} solutions "
               f"(largest difference of the moduli {float(hc['orbit_abs_diff'].max()):.2g}). "
               if "hill_agrees_orbit" in hc else "")
            + f"Shooting from the HBM orbit converges at {conv}, to an orbit within {se['same_orbit']:g} of the HBM "
            f"orbit in every coordinate over its scale at {same}; Hill's count of unstable multipliers equals the "
            f"shooting orbit's monodromy's at {ag} of {len(hc)}."
            + (f" Where the HBM has coexisting sheets ({len(multi)} frequencies, {int(multi['sheets'].sum())} "
               f"sheets), the shooting finds {int(multi['ns_orbits'].sum())} distinct orbits"
               + (f", and every disagreement ({len(bad)}) is a sheet Hill calls unstable whose shooting converges to "
                  "a stable orbit" if len(bad) and (bad["hill_unstable"] > 0).all()
                  and (bad["ns_unstable"] == 0).all() else "")
               + ": the time integration has fewer orbits there than the harmonic balance has sheets, so Hill's "
               "unstable middle sheets have no counterpart to check against." if len(multi) else "")
            + " Table `hill_check`.")
    hr = study.frames.get("hill_refinement")
    if hr is not None and len(hr):
        found = _refinement_cases(hr)
        cases = [f"N = {c['harmonics']} at {c['omega_bar']:.5g} (sheet {c['sheet']}, {c['kind']}; contact harmonic "
                 f"{c['contact']:.3g}): {float(c['own']['spectrum_distance'].max()):.2g} at its own N, "
                 f"{float(c['top']['spectrum_distance']):.2g} at N = {int(c['top']['perturbation_harmonics'])}, "
                 f"where the selected multipliers differ from the monodromy's by "
                 f"{float(c['top']['selected_abs_diff']):.2g}" for c in found]
        held = sum(bool(c["top"]["contains"]) for c in found)
        agree = sum(c["agrees"] for c in found)
        n = len(found)
        out.append(
            "**Why Hill and the monodromy disagree.** In contact the gear pair's perturbation oscillates at the mesh "
            "mode's frequency, a harmonic of the excitation far above the orbit's N (the contact harmonic: the "
            "largest imaginary part of the frozen variational matrix's eigenvalues over Omega). At the worst "
            "disagreement among the outer and among the middle sheets of each N, the orbit is kept and the "
            "perturbation's harmonics are raised; each of the monodromy's multipliers is looked for among all of "
            "Hill's eigenvalues (the largest distance, over max(1, |mu|)): "
            + "; ".join(cases)
            + f". With the perturbation at {HILL_REFINE[-1]:g} times the contact harmonic, Hill's spectrum holds "
            f"every monodromy multiplier within {HILL_MATCH:g} at {held} of {n}, and the selected multipliers "
            f"agree with the monodromy's at {agree} of {n}. {HILL_REFINE_SAMPLES} times the samples at the orbit's "
            "own N do not bring them together (the `n_time` rows), so the Jacobian's sampling is not the cause. "
            "Table `hill_refinement`.")
    return "\n\n".join(out)
