"""Beyond the paper: the backlash solved exactly, and what each smoothing costs against it.

Three studies:

* :func:`exact_reference`: the unsmoothed backlash (Eq. 4) swept by the
  event-driven exact solver, cross-checked at three frequencies against
  ``solve_ivp`` (DOP853, rtol 1e-13) with its contact events located;
* :func:`smoothing_convergence`: the smoothed models' numerical simulation
  converging to the exact solution as eps2 -> 0 (Model III) and sigma_g ->
  infinity (Models I and II), with the observed order (the harmonic balance
  of the exact law is :mod:`driveline.studies.unsmoothed`);
* :func:`smoothing_effect`: for every smoothing model and parameter, and for
  the HBM at N = 6-12 and the NS, the error of the extremes of delta1,
  delta2 and F_gu against the exact solution over omega_bar in [0.5, 1.5],
  the error of the impact-band edges, and the computing time.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pandas as pd

from .. import exact, hbm, ns, parallel
from ..cache import cached
from ..claims import claims_frame, load_claims, verdict
from ..paper import Driveline
from ..params import DrivelineParams
from ..smoothing import ExactBacklash, ModelI, ModelII, ModelIII
from ..tables import bound
from ._base import Study, branch_gap, branch_values, crossings, impact_bands, paper_params, require, sweep_frame
from .unsmoothed import default_sweep

__all__ = ["exact_reference", "smoothing_convergence", "smoothing_effect", "SETTINGS", "observed_order", "display_table",
           "findings", "machine_cost", "METHODS", "band_table", "paper_ns_sweep", "uniqueness", "uniqueness_holds",
           "uniqueness_findings", "orbit_classes", "max_scaled_distance", "state_scale", "UNIQUENESS_GRID",
           "UNIQUENESS_HBM", "UNIQUENESS_COLUMNS"]

#: the smallest agreement of two solutions the prose states as a number (relative, or scaled): below it the
#: digits are round-off and change with the CPU (:func:`driveline.tables.bound`)
ROUND_OFF = 1e-10

#: the frequencies of every comparison: the NS grid of the paper's Fig. 8
GRID = np.round(np.linspace(0.5, 1.5, 101), 12)

#: the extremes compared, and what each error is relative to
EXTREMES = {"delta1_max": "delta1 range", "delta1_min": "delta1 range", "delta2_max": "b/2",
            "delta2_min": "b/2", "force_max": "largest |F|", "force_min": "largest |F|"}


@cached
def exact_reference(params: DrivelineParams | None = None, check_at: tuple[float, ...] = (0.825, 1.0, 1.1),
                    workers: int | None = None) -> Study:
    """The exact backlash swept up and down over the 101 frequencies, its cross-check, and the search for other
    orbits (:func:`uniqueness`: many starts at each of 15 frequencies, period-2 and period-3 searches).

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    check_at : tuple[float, ...], optional
        The omega_bar values where the exact solution is checked against an independent reference; default
        ``(0.825, 1.0, 1.1)``.
    workers : int or None, optional
        Processes for the uniqueness search's frequencies; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`; ``uniqueness`` without its seconds, which the timing table
        sums), its claims and its settings.
    """
    p = paper_params(params)
    sys_ = Driveline(p, ExactBacklash)
    # one solve first, so that the sweeps' times (the effect chapter divides its costs by the first) are
    # the computation's, not the compilation's of a cold numba cache
    exact.steady_state(sys_, float(GRID[0]))
    frames, sweeps = [], {}
    for d in ("up", "down"):
        sw = exact.sweep(sys_, GRID, direction=d)
        sweeps[d] = sw
        frames.append(sweep_frame(sw, f"exact {d}", method="exact", direction=d))
    rows, times = [], []
    for w in check_at:
        r = require(exact.steady_state(sys_, w), f"the exact steady state at omega_bar = {w}")
        ref = ns.reference_period(sys_, r.y0, w)
        scale = np.concatenate([sys_.x_scale, sys_.x_scale * w * sys_.omega_ref])
        same = len(ref["events"]) == len(r.events)
        if not same:
            t_err = np.nan             # different event counts: the event times cannot be paired
        elif len(r.events):
            t_err = float(np.max(np.abs(np.sort(r.events["t"].to_numpy()) - ref["events"]))) / ref["T"]
        else:
            t_err = 0.0
        rows.append({"omega_bar": w, "events_exact": len(r.events), "events_ivp": len(ref["events"]),
                     "event_time_error_per_period": t_err,
                     "state_error_scaled": float(np.max(np.abs(ref["y"] - r.y0) / scale)),
                     "multiplier_max": float(np.max(np.abs(r.multipliers)))})
        times.append({"what": f"one steady state at omega_bar = {w:g}: exact (shooting)", "seconds": r.elapsed})
        times.append({"what": f"one period at omega_bar = {w:g}: solve_ivp with events", "seconds": ref["seconds"]})
    check = pd.DataFrame(rows)
    df = pd.concat(frames, ignore_index=True)
    bands = impact_bands(frames[0], 0.5 * p.b)
    claims = load_claims()
    worst_t = float(np.nanmax(check["event_time_error_per_period"]))
    worst_y = float(check["state_error_scaled"].max())
    hyst = branch_gap(branch_values(sweeps["up"], GRID, ["delta2_max"])["delta2_max"],
                      branch_values(sweeps["down"], GRID, ["delta2_max"])["delta2_max"], GRID)
    out = [
        verdict("exact_vs_reference",
                f"event times within {bound(worst_t, ROUND_OFF)} of the period, periodic states within "
                f"{bound(worst_y, ROUND_OFF)} (scaled) at omega_bar = " + ", ".join(f"{w:g}" for w in check_at),
                holds=bool(worst_t <= claims["exact_vs_reference"].threshold
                           and worst_y <= claims["exact_vs_reference"].threshold
                           and (check["events_exact"] == check["events_ivp"]).all()),
                note="solve_ivp DOP853, rtol 1e-13, events located by it; "
                     f"{int(check['events_exact'].sum())} events compared",
                claims=claims),
        verdict("exact_band_low", bands["impact"][0], note="the exact sweep up: delta2_min crosses b/2",
                claims=claims),
        verdict("exact_band_high", bands["impact"][1], note="the exact sweep up: delta2_min crosses back above b/2",
                claims=claims),
        verdict("exact_double_low", bands["double_sided"][0],
                note=f"the exact sweep up: delta2_min crosses -b/2; up and down differ by at most "
                     f"{bound(hyst.gap * 1e6, ROUND_OFF * 1e6)} um in delta2_max", claims=claims),
        verdict("exact_double_high", bands["double_sided"][1],
                note="the exact sweep up: delta2_min crosses back above -b/2", claims=claims),
    ]
    uniq = uniqueness(p, workers=workers)
    out.append(_uniqueness_verdict(uniq, claims))
    times.append({"what": f"uniqueness search, {len(uniq)} frequencies: every start and the period-2 and -3 "
                          "searches (summed over the frequencies)", "seconds": float(uniq["seconds"].sum())})
    timing = pd.DataFrame([{"what": f"exact sweep {d}, {len(GRID)} points", "seconds": s.elapsed}
                           for d, s in sweeps.items()] + times)
    return Study("exact", {"sweep": df, "check": check, "timing": timing,
                           "uniqueness": uniq.drop(columns=["seconds"])}, claims_frame(out),
                 {"b_m": p.b, "check_at": list(check_at), "impact_band": bands["impact"],
                  "double_sided_band": bands["double_sided"],
                  "uniqueness": _uniqueness_settings()},
                 objects={"sweeps": sweeps, "uniqueness": uniq})


# --------------------------------------------------------------------------
# one orbit at every frequency? many starts, and the period-2 and period-3 searches
# --------------------------------------------------------------------------
#: the frequencies of the uniqueness search: 15 over the claim's 0.75-1.2 (the impact band and its edges)
UNIQUENESS_GRID: tuple[float, ...] = tuple(float(w) for w in np.round(np.linspace(0.75, 1.2, 15), 12))

#: the harmonic balance sweeps whose sheets start the shooting: (law, N) of
#: :func:`driveline.studies.unsmoothed.default_sweep` (shared with the chapters that use them)
UNIQUENESS_HBM: tuple[tuple[str, int], ...] = (("unsmoothed", 6), ("Model III", 6))


def state_scale(system: Any, omega_bar: float) -> np.ndarray:
    """The scale of a state (x, v) at omega_bar: ``x_scale`` for the positions, ``x_scale`` times the
    excitation's angular frequency for the velocities (the exact solver's own scaling).

    Parameters
    ----------
    system : MechanicalSystem
        The system.
    omega_bar : float
        The excitation frequency over f_N.

    Returns
    -------
    ndarray, shape (2 ndof,)
        The scale of each state component.
    """
    xs = np.asarray(system.x_scale, dtype=float)
    return np.concatenate([xs, xs * omega_bar * system.omega_ref])


def orbit_classes(states: list[np.ndarray] | np.ndarray, scale: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """Group periodic states into distinct orbits: two states are one orbit when every component differs by at
    most ``tol`` of its scale (the largest scaled difference, the exact solver's norm).

    Each state joins the first orbit found so far within ``tol`` of that orbit's first state, or starts a new
    one; the states are compared at the same phase (t = 0 of the forcing), so one orbit of the forcing period
    gives one state.

    Parameters
    ----------
    states : list of ndarray or ndarray, shape (m, 2 ndof)
        The periodic states at t = 0.
    scale : ndarray, shape (2 ndof,)
        The scale of each component (:func:`state_scale`).
    tol : float, optional
        The largest scaled difference within one orbit; default ``1e-6``.

    Returns
    -------
    ndarray of int, shape (m,)
        The orbit of each state, numbered from 0 in the order first met (the count is ``max + 1``).
    """
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol!r}")
    if not len(states):
        return np.array([], dtype=int)
    ys = np.asarray(states, dtype=float).reshape(len(states), -1)
    scale = np.asarray(scale, dtype=float)
    reps: list[np.ndarray] = []
    labels = np.empty(len(ys), dtype=int)
    for i, y in enumerate(ys):
        d = [float(np.max(np.abs(y - r) / scale)) for r in reps]
        j = int(np.argmin(d)) if d else -1
        if j < 0 or d[j] > tol:
            reps.append(y)
            j = len(reps) - 1
        labels[i] = j
    return labels


def max_scaled_distance(states: list[np.ndarray] | np.ndarray, scale: np.ndarray) -> float:
    """The largest scaled difference between any two states (0 for one state, NaN for none).

    Parameters
    ----------
    states : list of ndarray or ndarray, shape (m, 2 ndof)
        The states.
    scale : ndarray, shape (2 ndof,)
        The scale of each component.

    Returns
    -------
    float
        ``max_ij max_c |y_i,c - y_j,c| / scale_c``.
    """
    if not len(states):
        return float("nan")
    ys = np.asarray(states, dtype=float).reshape(len(states), -1) / np.asarray(scale, dtype=float)
    return float(np.max(np.abs(ys[:, None, :] - ys[None, :, :]))) if len(ys) > 1 else 0.0


def _shoot_periods(system: Any, omega_bar: float, y: np.ndarray, periods: int, rtol: float = 1e-11,
                   max_iter: int = 40) -> tuple[np.ndarray, bool]:
    """A fixed point of the exact map over ``periods`` forcing periods (:func:`driveline.exact.period_map`,
    with its monodromy matrix) by Newton's method from ``y``, as :func:`driveline.exact.steady_state` shoots
    over one: the step halved while it does not reduce the scaled residual, failing that one plain map.
    Returns the state and whether the scaled residual reached ``rtol``."""
    scale = state_scale(system, omega_bar)
    eye = np.eye(y.size)

    def evaluate(y_: np.ndarray) -> tuple[dict[str, Any], float]:
        o = exact.period_map(system, y_, omega_bar, periods=periods)
        if not o["finite"] or o["chattering"]:
            return o, math.inf
        return o, float(np.max(np.abs(o["y"] - y_) / scale))

    out, res = evaluate(y)
    for _ in range(max_iter):
        if not math.isfinite(res) or res <= rtol:
            break
        try:
            dy = np.linalg.solve(out["monodromy"] - eye, y - out["y"])
        except np.linalg.LinAlgError:
            dy = out["y"] - y
        for lam in (1.0, 0.5, 0.25, 0.125):
            o, r_ = evaluate(y + lam * dy)
            if r_ < res:
                y, out, res = y + lam * dy, o, r_
                break
        else:
            y = out["y"]
            out, res = evaluate(y)
    return y, bool(res <= rtol)


def _random_states(system: Any, omega_bar: float, rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """``count`` random states about the system's reference ``(x_ref, 0)``: normal components of
    ``a`` times the state's scale, ``a`` log-uniform in [0.1, 10] (from well inside the clearance to ten
    times it, and as far in the shafts' twists and the rates)."""
    centre = np.concatenate([np.asarray(system.x_ref, dtype=float), np.zeros(system.ndof)])
    scale = state_scale(system, omega_bar)
    return [centre + 10.0 ** rng.uniform(-1.0, 1.0) * scale * rng.standard_normal(centre.size)
            for _ in range(count)]


def _uniqueness_task(params: DrivelineParams, omega_bar: float, starts: int, seed: int, index: int,
                     hbm_states: list[np.ndarray], ns_tails: int, tail_periods: int, sub_starts: int,
                     tol: float) -> dict[str, Any]:
    """One frequency of :func:`uniqueness`: every start shot, its orbits counted, the period-2 and -3
    searches; a row of the table."""
    t0 = time.perf_counter()
    sys_ = Driveline(params, ExactBacklash)
    w = omega_bar
    scale = state_scale(sys_, w)
    rng = np.random.default_rng([seed, index])
    # the starts: the continuation's own (the linear guess), the HBM sheets, the NS tails, random states
    y0s: list[np.ndarray | None] = [None]
    kinds = ["linear"]
    y0s += list(hbm_states)
    kinds += ["hbm"] * len(hbm_states)
    nr = ns.steady_state(sys_, w)      # the NS's own steady state (shooting, from the linear guess)
    T = 2 * math.pi / (w * sys_.omega_ref)
    tails = [nr.start_state if nr.y.size else np.full(2 * sys_.ndof, np.nan)]
    steps = ns.default_steps(sys_, w)
    for y in _random_states(sys_, w, rng, ns_tails):   # and a few NS tails from random states
        _, Y = ns.integrate(sys_, y, (0.0, tail_periods * T), w, tail_periods * steps)
        tails.append(Y[:, -1])
    for y in tails:
        y0s.append(y if np.all(np.isfinite(y)) else None)
        kinds.append("ns")
    n_random = max(starts - len(y0s), 0)
    y0s += _random_states(sys_, w, rng, n_random)
    kinds += ["random"] * n_random
    conv, failures = [], []
    for y0 in y0s:
        r = exact.steady_state(sys_, w, y0=y0)
        why = exact.verify(r) if r.success else r.message
        if r.success and not why:
            conv.append(r.y0)
        else:
            failures.append(f"{int(r.status)}" if not r.success else "verify")
    labels = orbit_classes(conv, scale, tol) if conv else np.array([], dtype=int)
    orbits = [conv[int(np.flatnonzero(labels == j)[0])] for j in range(labels.max() + 1)] if conv else []
    row: dict[str, Any] = {
        "omega_bar": w, "starts": len(y0s), "starts_hbm": kinds.count("hbm"), "starts_ns": kinds.count("ns"),
        "starts_random": n_random, "converged": len(conv), "failed": len(failures),
        "failure_statuses": " ".join(sorted(failures)), "max_distance_scaled": max_scaled_distance(conv, scale)}
    # the subharmonic searches: Newton on the map over k periods, from random states and from the period-1
    # orbit perturbed; a fixed point is a period-k orbit when one period moves it (beyond tol)
    for k in (2, 3):
        seeds = _random_states(sys_, w, rng, sub_starts)
        for base in orbits[:1]:
            seeds += [base + a * scale * rng.standard_normal(base.size) for a in (1e-2, 1e-1)]
        found: list[list[np.ndarray]] = []      # each orbit of period k as its k states at t = 0
        n_conv = 0
        for y0 in seeds:
            y, ok = _shoot_periods(sys_, w, y0, k)
            if not ok:
                continue
            n_conv += 1
            o = exact.period_map(sys_, y, w, monodromy=False)
            if not (o["finite"] and not o["chattering"]):
                continue
            if float(np.max(np.abs(o["y"] - y) / scale)) <= tol:   # of period 1: a new orbit, or a known one
                if all(float(np.max(np.abs(y - q) / scale)) > tol for q in orbits):
                    r = exact.steady_state(sys_, w, y0=y)    # shot and verified as every period-1 orbit
                    if r.success and not exact.verify(r) and all(
                            float(np.max(np.abs(r.y0 - q) / scale)) > tol for q in orbits):
                        orbits.append(r.y0)
                continue
            if any(float(np.max(np.abs(y - q) / scale)) <= tol for f in found for q in f):
                continue
            phases = [y]
            for _ in range(k - 1):
                phases.append(exact.period_map(sys_, phases[-1], w, monodromy=False)["y"])
            found.append(phases)
        row[f"period{k}_starts"] = len(seeds)
        row[f"period{k}_converged"] = n_conv
        row[f"period{k}_found"] = len(found)
    row["distinct_orbits"] = len(orbits)
    row["seconds"] = time.perf_counter() - t0
    return row


#: the columns of :func:`uniqueness`'s table, in order
UNIQUENESS_COLUMNS = ("omega_bar", "starts", "starts_hbm", "starts_ns", "starts_random", "converged", "failed",
                      "failure_statuses", "distinct_orbits", "max_distance_scaled", "period2_starts",
                      "period2_converged", "period2_found", "period3_starts", "period3_converged", "period3_found",
                      "seconds")


def uniqueness(params: DrivelineParams | None = None, grid: tuple[float, ...] = UNIQUENESS_GRID, starts: int = 20,
               seed: int = 2024, hbm: tuple[tuple[str, int], ...] = UNIQUENESS_HBM, ns_tails: int = 2,
               tail_periods: int = 20, sub_starts: int = 4, tol: float = 1e-6,
               workers: int | None = None) -> pd.DataFrame:
    """Is the exact orbit the only one? Many starts of the exact shooting at each frequency, and searches for
    orbits of period 2 and 3, on the paper's driveline with the unsmoothed backlash.

    At each frequency :func:`driveline.exact.steady_state` shoots from ``starts`` states (at least): the linear
    guess (the continuation's own start), the state at t = 0 of every sheet of the harmonic balance sweeps
    ``hbm`` there (:meth:`~driveline.hbm.sweeps.HBMSweep.at`), the NS's steady state (shooting) and ``ns_tails`` ends of
    ``tail_periods`` periods of plain NS (:func:`driveline.ns.integrate`) from random states, and random states
    for the rest (seeded; about ``(x_ref, 0)``, each component normal with ``a`` times its scale, ``a``
    log-uniform in [0.1, 10]). A start converges when its result succeeds and :func:`driveline.exact.verify`
    finds nothing; the others are counted as failed (with their statuses), never dropped. The converged
    periodic states are grouped into orbits (:func:`orbit_classes`: one orbit within ``tol`` of the scaled
    state). The period-2 and period-3 searches apply Newton's method to the exact map over k = 2, 3 periods
    (:func:`driveline.exact.period_map` with its monodromy matrix) from ``sub_starts`` random states and from
    the period-1 orbit perturbed by 1e-2 and 1e-1 of its scale; a converged fixed point that one period moves
    by more than ``tol`` is an orbit of period k (its k phases are one orbit), one that it does not and that is
    no orbit found already is shot once more by :func:`driveline.exact.steady_state` and, verified, is one more
    period-1 orbit (counted in ``distinct_orbits``). A period-k fixed point is not passed to
    :func:`driveline.exact.verify`, which checks one period: a subharmonic reported here is a candidate to examine.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's.
    grid : tuple[float, ...], optional
        The omega_bar values; default 15 over 0.75-1.2 (:data:`UNIQUENESS_GRID`).
    starts : int, optional
        The starts of the period-1 shooting per frequency (at least; more when the HBM sheets and the NS
        tails are more); default ``20``.
    seed : int, optional
        The seed of the random states (each frequency its own stream); default ``2024``.
    hbm : tuple of (str, int), optional
        The harmonic balance sweeps whose sheets are starts: (law, N) of
        :func:`driveline.studies.unsmoothed.default_sweep`; default :data:`UNIQUENESS_HBM`.
    ns_tails : int, optional
        NS runs from random states whose end states are starts; default ``2``.
    tail_periods : int, optional
        The periods of each of those runs; default ``20``.
    sub_starts : int, optional
        Random starts of each subharmonic search (the two perturbed orbits besides); default ``4``.
    tol : float, optional
        The scaled distance within which two periodic states are one orbit (the claim's 1e-6); default ``1e-6``.
    workers : int or None, optional
        Processes for the frequencies; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    DataFrame
        One row per frequency, the columns :data:`UNIQUENESS_COLUMNS`: ``starts`` (of them from the HBM, the
        NS, random), ``converged``, ``failed`` and the failures' statuses (``verify`` for a converged orbit
        that failed its verification), ``distinct_orbits`` (of period 1), ``max_distance_scaled`` (the largest
        scaled distance between two converged period-1 results; NaN where none converged), per k = 2, 3 the
        searches' starts, converged and the orbits of period k found, and ``seconds`` (wall time of the
        frequency).
    """
    p = paper_params(params)
    starts = int(starts)
    if starts < 1:
        raise ValueError(f"starts must be a positive integer, got {starts!r}")
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol!r}")
    sweeps = [default_sweep(p, N, law)["sweep"] for law, N in hbm]
    tasks = []
    for i, w in enumerate(grid):
        w = float(w)
        sheets = [r for sw in sweeps for r in sw.at(w)]
        states = [np.concatenate([r(np.array([0.0]))[:, 0], r.velocity(np.array([0.0]))[:, 0]]) for r in sheets]
        tasks.append((p, w, starts, int(seed), i, states, int(ns_tails), int(tail_periods), int(sub_starts),
                      float(tol)))
    with parallel.local_executor(workers) as ex:
        rows = parallel.run(_uniqueness_task, tasks, ex)
    return pd.DataFrame(rows, columns=list(UNIQUENESS_COLUMNS))


def _uniqueness_settings() -> dict[str, Any]:
    """The settings of :func:`uniqueness` as :func:`exact_reference` calls it (its defaults)."""
    import inspect

    sig = inspect.signature(uniqueness).parameters
    return {k: sig[k].default for k in ("grid", "starts", "seed", "hbm", "ns_tails", "tail_periods", "sub_starts",
                                        "tol")}


def uniqueness_holds(table: pd.DataFrame, min_starts: float) -> dict[str, bool]:
    """Whether one orbit holds at each frequency of :func:`uniqueness`'s table: at least ``min_starts``
    starts, at least one converged, one period-1 orbit and no orbit of period 2 or 3 found (a frequency where
    no start converged does not hold).

    Parameters
    ----------
    table : DataFrame
        :func:`uniqueness`'s table.
    min_starts : float
        The claim's threshold (starts per frequency).

    Returns
    -------
    dict of str to bool
        ``f"{omega_bar:g}"`` -> holds.
    """
    return {f"{r.omega_bar:g}": bool(r.starts >= min_starts and r.converged > 0 and r.distinct_orbits == 1
                                     and r.period2_found == 0 and r.period3_found == 0)
            for r in table.itertuples()}


def _uniqueness_verdict(table: pd.DataFrame, claims: dict) -> dict[str, str]:
    """The row of ``exact_orbit_unique`` from :func:`uniqueness`'s table."""
    c = claims["exact_orbit_unique"]
    held = uniqueness_holds(table, c.threshold)
    ours = (f"{int(table['converged'].sum())} of {int(table['starts'].sum())} starts converged "
            f"({int(table['failed'].sum())} failed) at {len(table)} frequencies; at most "
            f"{int(table['distinct_orbits'].max())} period-1 orbit(s) at a frequency, largest distance "
            f"{np.nanmax(table['max_distance_scaled'].to_numpy(dtype=float), initial=0.0):.1e} (scaled); "
            f"period-2 orbits {int(table['period2_found'].sum())}, period-3 {int(table['period3_found'].sum())} "
            f"from {int(table['period2_starts'].sum() + table['period3_starts'].sum())} starts")
    note = (f"exact shooting from at least {int(c.threshold)} starts per frequency (linear guess, HBM sheets, NS "
            "tails, random states); converged means success and exact.verify clean, the failures are counted; "
            "a frequency holds when some start converged, every converged state is one orbit and Newton on the "
            "2- and 3-period maps finds no other; a frequency where no start converged does not hold")
    return verdict("exact_orbit_unique", ours, settings=held, note=note, claims=claims)


def uniqueness_findings(study: Study) -> str:
    """The uniqueness search's conclusion as Markdown, every number formatted from the study's table.

    Parameters
    ----------
    study : Study
        :func:`exact_reference`'s study (or one read back from its results).

    Returns
    -------
    str
        Markdown bullet points.
    """
    t = study.frames["uniqueness"]
    one = t[(t["converged"] > 0) & (t["distinct_orbits"] == 1) & (t["period2_found"] == 0)
            & (t["period3_found"] == 0)]
    worst = np.nanmax(t["max_distance_scaled"].to_numpy(dtype=float), initial=0.0)
    lines = [
        f"- **One orbit at {len(one)} of {len(t)} frequencies.** Of {int(t['starts'].sum())} starts of the exact "
        f"shooting, {int(t['converged'].sum())} converged and {int(t['failed'].sum())} failed; the converged ones "
        f"give at most {int(t['distinct_orbits'].max())} distinct period-1 orbit(s) at a frequency, and those "
        f"of one orbit lie within {worst:.1e} of each other (scaled).",
        f"- **No subharmonic found.** Newton on the 2- and 3-period maps from "
        f"{int(t['period2_starts'].sum() + t['period3_starts'].sum())} starts converged "
        f"{int(t['period2_converged'].sum() + t['period3_converged'].sum())} times and found "
        f"{int(t['period2_found'].sum())} period-2 and {int(t['period3_found'].sum())} period-3 orbits."
        if not (t["period2_found"].sum() or t["period3_found"].sum()) else
        f"- **Subharmonics found.** Newton on the 2- and 3-period maps found {int(t['period2_found'].sum())} "
        f"period-2 and {int(t['period3_found'].sum())} period-3 orbits, at omega_bar = "
        + ", ".join(f"{w:g}" for w in t.loc[(t["period2_found"] > 0) | (t["period3_found"] > 0), "omega_bar"])
        + ".",
    ]
    bad = t[~t.index.isin(one.index)]
    if len(bad):
        lines.append("- **Not one orbit at** omega_bar = " + ", ".join(
            f"{r.omega_bar:g} ({r.converged} converged, {r.distinct_orbits} orbits)" for r in bad.itertuples()) + ".")
    return "\n".join(lines)


def observed_order(x: np.ndarray, err: np.ndarray) -> float:
    """The slope of log(err) against log(x) by least squares (the observed order of convergence).

    Parameters
    ----------
    x : ndarray
        The smoothing parameter (eps2, or 1/sigma_g).
    err : ndarray
        The error at each value.

    Returns
    -------
    float
        The slope of log(err) against log(x) by least squares (the observed order of convergence).
    """
    x, err = np.asarray(x, dtype=float), np.asarray(err, dtype=float)
    ok = np.isfinite(err) & (err > 0)
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[ok]), np.log(err[ok]), 1)[0])


def _ns_task(params: DrivelineParams, key: str, value: float, omega_bar: float, ppm: int) -> dict[str, Any]:
    q = params.replace(eps2=value) if key == "III" else params.replace(sigma_g=value)
    cls = {"I": ModelI, "II": ModelII, "III": ModelIII}[key]
    r = ns.steady_state(Driveline(q, cls), omega_bar, points_per_mode=ppm, rtol=1e-10)
    st = r.stats() if r.success else {}
    return {"model": key, "parameter": "eps2_m" if key == "III" else "sigma_per_m", "value": value,
            "omega_bar": omega_bar, "success": r.success, **{k: st.get(k, np.nan) for k in EXTREMES},
            "seconds": r.elapsed}


@cached
def smoothing_convergence(params: DrivelineParams | None = None, omega_bars: tuple[float, ...] = (0.825, 1.0),
                          eps2_values: tuple[float, ...] = (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9),
                          sigmas: tuple[float, ...] = (1e6, 3e6, 1e7, 3e7, 1e8, 3e8, 1e9),
                          ppm: int = 192, workers: int | None = None) -> Study:
    """The smoothed NS against the exact solution as the smoothing vanishes (the harmonic balance of the
    unsmoothed law against N is the chapter "Harmonic balance without smoothing",
    :func:`driveline.studies.hbm_without_smoothing`).

    NS at ``ppm`` steps per contact-mode period (fine enough that the step's
    error is below the smoothing's over most of the range); the errors of the
    extremes are against the exact steady state at the same frequency; the
    observed order is the least-squares slope in log-log of each error
    against eps2 (Model III) or 1/sigma_g (Models I and II).

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    omega_bars : tuple[float, ...], optional
        The operating points (omega_bar) of the NS convergence; default ``(0.825, 1.0)``.
    eps2_values : tuple[float, ...], optional
        The values of eps2 [m] compared.
    sigmas : tuple[float, ...], optional
        The values of sigma_g [1/m] compared.
    ppm : int, optional
        RK4 steps per period of the contact mode; default ``192``.
    harmonics : tuple[int, ...], optional
        The numbers of harmonics N of the HBM of the exact law.
    hbm_omega_bar : float, optional
        The omega_bar of the HBM convergence; default ``1.0``.
    n_time : int, optional
        AFT samples per period of that HBM; default ``8192``.
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    sys_ex = Driveline(p, ExactBacklash)
    exact_st = {w: require(exact.steady_state(sys_ex, w), f"the exact steady state at {w}").stats()
                for w in omega_bars}
    tasks = [(p, "III", e, w, ppm) for e in eps2_values for w in omega_bars]
    tasks += [(p, key, s, w, ppm) for key in ("I", "II") for s in sigmas for w in omega_bars]
    with parallel.local_executor(workers) as ex:
        rows = parallel.run(_ns_task, tasks, ex)
    conv = pd.DataFrame(rows)
    h = 0.5 * p.b
    for k, rel in EXTREMES.items():
        ref = conv["omega_bar"].map(lambda w, k=k: exact_st[w][k])
        scale = {"b/2": h, "delta1 range": conv["omega_bar"].map(
                     lambda w: exact_st[w]["delta1_max"] - exact_st[w]["delta1_min"]),
                 "largest |F|": conv["omega_bar"].map(
                     lambda w: max(abs(exact_st[w]["force_max"]), abs(exact_st[w]["force_min"])))}[rel]
        conv[f"err_{k}"] = (conv[k] - ref).abs() / scale
    orders = []
    for (m, w), g in conv.groupby(["model", "omega_bar"]):
        x = g["value"].to_numpy() if m == "III" else 1.0 / g["value"].to_numpy()
        orders.append({"model": m, "omega_bar": w, "smoothing": "eps2" if m == "III" else "1/sigma_g",
                       **{f"order_{k}": observed_order(x, g[f"err_{k}"].to_numpy())
                          for k in ("delta2_max", "delta2_min", "force_max")}})
    orders = pd.DataFrame(orders)
    claims = load_claims()
    o = orders[["order_delta2_max", "order_delta2_min"]].to_numpy()
    rows_v = [verdict(
        "smoothing_order",
        "observed order of the delta2 extremes' error: " + "; ".join(
            f"Model {r.model} at {r.omega_bar:g}: {r.order_delta2_max:.2f}, {r.order_delta2_min:.2f}"
            for r in orders.itertuples()),
        holds=bool(np.nanmin(o) >= claims["smoothing_order"].threshold),
        note=f"NS at {ppm} steps per contact-mode period against the exact solution; Model III over eps2 "
             f"{min(eps2_values):g}-{max(eps2_values):g} m, Models I, II over sigma_g {min(sigmas):g}-{max(sigmas):g} 1/m",
        claims=claims)]
    return Study("convergence", {"ns": conv.drop(columns=["seconds"]), "orders": orders},
                 claims_frame(rows_v), {"omega_bars": list(omega_bars), "ppm": ppm, "b_m": p.b,
                                        "exact": {w: {k: exact_st[w][k] for k in EXTREMES} for w in omega_bars}})


def machine_cost(timing: pd.DataFrame) -> pd.DataFrame:
    """A timing table with the machine it was measured on (host, processor, cores): committed, so that
    accuracy against cost can be read from the repository; the regression check compares its seconds
    loosely (a factor, :func:`driveline.regression.compare_cost`), the rest exactly.

    Parameters
    ----------
    timing : DataFrame
        A timing table with a ``seconds`` column.

    Returns
    -------
    DataFrame
        The same rows with ``machine`` (host, processor, cores) added.
    """
    import os
    import platform

    return timing.assign(machine=f"{platform.machine()} {platform.processor() or 'cpu'}, "
                                 f"{os.cpu_count()} cores, Python {platform.python_version()}")


#: the smoothing settings of the effect study: (model key, parameter name, value)
SETTINGS: tuple[tuple[str, str, float], ...] = (
    *(("III", "eps2", e) for e in (1e-9, 1e-8, 1e-7, 1e-6)),
    ("III", "n=4, eps2", 1e-8),
    *(("I", "sigma_g", s) for s in (1e7, 1e8, 1e10)),
    *(("II", "sigma_g", s) for s in (1e7, 1e8, 1e10)),
)


def _setting_system(params: DrivelineParams, key: str, name: str, value: float) -> Driveline:
    if key == "exact":
        return Driveline(params, ExactBacklash)
    if key == "III":
        return Driveline(params.replace(eps2=value, n=4 if name.startswith("n=4") else params.n))
    return Driveline(params.replace(sigma_g=value), ModelI if key == "I" else ModelII)


def _effect_task(params: DrivelineParams, key: str, name: str, value: float, method: str,
                 harmonics: int | None, exact_frame: pd.DataFrame,
                 unsmoothed: dict[str, list] | None = None) -> tuple[dict[str, Any], pd.DataFrame]:
    """One (setting, method) cell: its errors against the exact sweep (largest over omega_bar,
    and at each frequency), its impact-band edges' errors, its time; for the HBM, also its errors against
    the HBM of the unsmoothed law at the same N (``unsmoothed``: its branch values at the grid), the
    smoothing's own error, apart from the truncation's."""
    system = _setting_system(params, key, name, value)
    t0 = time.perf_counter()
    if method == "HBM":
        sw = hbm.sweep(system, (0.5, 1.5), harmonics=harmonics, stability=False, restart=True)
        ok = sw.status in (0, 1)
    else:
        sw = ns.sweep(system, GRID, direction="up")
        ok = sw.success
    seconds = time.perf_counter() - t0
    cols = list(EXTREMES)
    vals = branch_values(sw, GRID, cols)
    h = 0.5 * params.b
    scale = {"b/2": h,
             "delta1 range": float(exact_frame["delta1_max"].max() - exact_frame["delta1_min"].min()),
             "largest |F|": float(max(exact_frame["force_max"].abs().max(), exact_frame["force_min"].abs().max()))}
    ref = branch_values(exact_frame, GRID, cols)
    label = method if method == "NS" else f"HBM N={harmonics}"
    cell = {"model": key, "setting": name, "value": value, "method": label}
    row = {**cell, "harmonics": harmonics if harmonics else np.nan, "sweep_ok": bool(ok), "seconds": seconds}
    profile = pd.DataFrame({**cell, "omega_bar": GRID})
    for c in cols:
        g = branch_gap(vals[c], ref[c], GRID)
        row[f"err_{c}"] = g.gap / scale[EXTREMES[c]]
        row[f"at_{c}"] = g.at
        profile[f"err_{c}"] = g.profile / scale[EXTREMES[c]]
    row["points_compared"] = g.points
    for c in cols:
        # the smoothing's own error under the harmonic balance: against the unsmoothed HBM at the same N
        row[f"own_{c}"] = (branch_gap(vals[c], unsmoothed[c], GRID).gap / scale[EXTREMES[c]]
                           if unsmoothed is not None else np.nan)
    # the band edges: compared only where the sweep crosses each level as often as the exact one
    # does (a crossing lost in a restart's gap would otherwise pass for a narrower band)
    frame = sw.to_frame()
    found = {lv: (len(crossings(frame, "delta2_min", lv)), len(crossings(exact_frame, "delta2_min", lv)))
             for lv in (h, -h)}
    row["band_crossings"] = " ".join(f"{a}/{b}" for a, b in found.values())
    bands, ex_bands = impact_bands(frame, h), impact_bands(exact_frame, h)
    edges = [abs(a - b) / b for k in ("impact", "double_sided") for a, b in zip(bands[k], ex_bands[k])]
    complete = all(a == b for a, b in found.values())
    row["err_band_edges"] = float(max(edges)) if complete and np.all(np.isfinite(edges)) else np.nan
    peaks = ("force_max", "force_min", "delta2_max", "delta2_min")
    row["err_peaks"] = max(row[f"err_{c}"] for c in peaks)
    row["own_peaks"] = max(row[f"own_{c}"] for c in peaks) if unsmoothed is not None else np.nan
    return row, profile


@cached
def smoothing_effect(params: DrivelineParams | None = None, settings: tuple = SETTINGS,
                     harmonics: tuple[int, ...] = (6, 8, 10, 12), workers: int | None = None) -> Study:
    """Every smoothing setting by every method against the exact solution: accuracy and cost.

    Errors: the largest difference over omega_bar (each branch solved at the
    101 frequencies, sheet by sheet) of the extremes of delta1 (relative to
    delta1's range), delta2 (to b/2) and F_gu (to the largest exact ``|F|``),
    ``err_peaks`` the largest of the delta2 and F ones, and the largest
    relative error of the four impact-band edges (NaN where the sweep does
    not cross each level as often as the exact one: an edge lost in a
    restart's gap; ``band_crossings`` gives the counts, ours/exact, for +b/2
    and -b/2). ``profiles`` holds each error at every frequency. Times: the wall time of
    each sweep (the HBM by pseudo-arclength with restarts over [0.5, 1.5],
    the NS up the 101 frequencies), against the exact sweep's.

    Parameters
    ----------
    params : DrivelineParams or None, optional
        The driveline's parameters; default (None) the paper's
        (:meth:`~driveline.params.DrivelineParams.paper`).
    settings : tuple, optional
        The smoothing settings compared: (model key, parameter name, value).
    harmonics : tuple[int, ...], optional
        The numbers of harmonics N of the HBM sweeps; default ``(6, 8, 10, 12)``.
    workers : int or None, optional
        Processes for the independent sweeps; default ``$DRIVELINE_WORKERS``, else every core.

    Returns
    -------
    Study
        The study: its frames (the numbers behind the figure, written by
        :meth:`~driveline.studies.Study.write`), its claims and its settings.
    """
    p = paper_params(params)
    ref = exact_reference(p)
    ex_frame = ref.frames["sweep"]
    ex_frame = ex_frame[ex_frame["direction"] == "up"].reset_index(drop=True)
    cols = list(EXTREMES)
    # the unsmoothed HBM at each N (the analytical one, shared with its chapter), at the grid, sheet by sheet
    un = {N: branch_values(default_sweep(p, N)["sweep"], GRID, cols) for N in harmonics}
    h = 0.5 * p.b
    scale = {"b/2": h, "delta1 range": float(ex_frame["delta1_max"].max() - ex_frame["delta1_min"].min()),
             "largest |F|": float(max(ex_frame["force_max"].abs().max(), ex_frame["force_min"].abs().max()))}
    ref_vals = branch_values(ex_frame, GRID, cols)
    trunc = pd.DataFrame([{"harmonics": N, **{f"err_{c}": branch_gap(un[N][c], ref_vals[c], GRID).gap
                                             / scale[EXTREMES[c]] for c in cols}} for N in harmonics])
    trunc["err_peaks"] = trunc[[f"err_{c}" for c in ("force_max", "force_min", "delta2_max", "delta2_min")]].max(
        axis=1)
    tasks = [(p, k, n, v, "HBM", N, ex_frame, un[N]) for (k, n, v) in settings for N in harmonics]
    tasks += [(p, k, n, v, "NS", None, ex_frame) for (k, n, v) in settings]
    # the integrator's floor: the NS of the unsmoothed law at the book's step
    tasks.append((p, "exact", "none", 0.0, "NS", None, ex_frame))
    cost = [(t[5] or 4) * (3 if t[1] in ("I", "II") else 1) for t in tasks]   # kinked laws are slower
    with parallel.local_executor(workers) as ex:
        rows = parallel.run(_effect_task, tasks, ex, cost=cost)
    tab = pd.DataFrame([r[0] for r in rows])
    profiles = pd.concat([r[1] for r in rows], ignore_index=True)
    t_exact = float(ref.frames["timing"]["seconds"].iloc[0])
    tab["seconds_vs_exact"] = tab["seconds"] / t_exact
    floor = tab[tab["model"] == "exact"].iloc[0]
    smooth = tab[tab["model"] != "exact"]
    claims = load_claims()
    lim = claims["smoothing_reaches_1pct"].threshold
    good = smooth[(smooth["err_peaks"] <= lim) & (smooth["err_band_edges"] <= lim)]
    rows_v = [verdict(
        "smoothing_reaches_1pct",
        f"{len(good)} of {len(smooth)}: " + (", ".join(f"{r.method} with Model {r.model} ({r.setting} {r.value:g})"
                                                      for r in good.itertuples()) or "none"),
        holds=bool(len(good)), claims=claims,
        note=f"the NS's own floor (the unsmoothed law at the book's step, 48 per contact-mode period): "
             f"{floor.err_peaks * 100:.2g} % of the peaks; which cell is cheapest depends on the machine (the "
             "cost table is this build's)")]
    hb = smooth[smooth["method"].str.startswith("HBM") & smooth["sweep_ok"]]
    t_by_n = trunc.set_index("harmonics")["err_peaks"]
    per_setting = {}
    for (m, n_, v), g in hb.groupby(["model", "setting", "value"], sort=False):
        per_setting[f"Model {m} {n_} {v:g}"] = bool((g["own_peaks"].to_numpy()
                                                     < t_by_n.loc[g["harmonics"]].to_numpy()).all())
    rows_v.append(verdict(
        "smoothing_hbm_truncation",
        "the smoothing's own error under the HBM (against the unsmoothed HBM at the same N) "
        + ", ".join(f"N={int(N)}: {g['own_peaks'].min() * 100:.2g}-{g['own_peaks'].max() * 100:.2g} %"
                    for N, g in hb.groupby("harmonics"))
        + "; the truncation's (the unsmoothed HBM against the exact): "
        + ", ".join(f"N={int(r.harmonics)}: {r.err_peaks * 100:.2g} %" for r in trunc.itertuples()),
        settings=per_setting,
        note="largest error of the delta2 and F_gu peaks over omega_bar, each branch solved at the 101 frequencies "
             "sheet by sheet; a setting counts when its own error is below the truncation's at every N",
        claims=claims))
    paper_ns = tab[(tab["model"] == "III") & (tab["setting"] == "eps2") & (tab["value"] == 1e-8) & (tab["method"] == "NS")]
    r = paper_ns.iloc[0]
    rows_v.append(verdict(
        "smoothing_paper_setting_ns", f"peaks {r.err_peaks * 100:.2f} %, band edges {r.err_band_edges * 100:.2f} %",
        holds=bool(r.err_peaks <= claims["smoothing_paper_setting_ns"].threshold
                   and r.err_band_edges <= claims["smoothing_paper_setting_ns"].threshold),
        note="the NS of the book (48 steps per contact-mode period) with Model III at the paper's eps2, "
             "against the exact backlash", claims=claims))
    timing = tab[["model", "setting", "value", "method", "seconds", "seconds_vs_exact"]]
    cost = machine_cost(timing)
    return Study("effect", {"accuracy": tab.drop(columns=["seconds", "seconds_vs_exact"]), "profiles": profiles,
                            "truncation": trunc, "timing": timing, "cost": cost},
                 claims_frame(rows_v), {"settings": [list(s) for s in settings], "harmonics": list(harmonics)})


#: the columns of the effect chapter's display tables, in order
METHODS = ("HBM N=6", "HBM N=8", "HBM N=10", "HBM N=12", "NS")


def display_table(study: Study, column: str) -> pd.DataFrame:
    """One quantity of the effect study as the chapter shows it: a row per smoothing setting (``Model III,
    eps2 = 1e-05 mm``, ``Model I, sigma_g = 1e+04 1/mm``; the unsmoothed law's NS last, as the floor), a
    column per method; ``column`` is a column of the accuracy table (``err_peaks``, ``own_peaks``,
    ``err_band_edges``) or ``seconds`` (the timing table).

    Parameters
    ----------
    study : Study
        The effect study.
    column : str
        The quantity shown.

    Returns
    -------
    DataFrame
        Settings by methods.
    """
    acc = study.frames["accuracy"]
    if column == "seconds":
        acc = acc.merge(study.frames["timing"], on=["model", "setting", "value", "method"])
    if column not in acc:
        raise ValueError(f"column must be one of the accuracy table's or 'seconds', got {column!r}")

    def label(r) -> str:
        if r.model == "exact":
            return "unsmoothed (Eq. 4): the NS's own floor"
        return f"Model {r.model}, {r.setting} = " + (f"{r.value * 1e3:g} mm" if r.model == "III"
                                                       else f"{r.value * 1e-3:g} 1/mm")

    acc = acc.assign(smoothing=[label(r) for r in acc.itertuples()])
    methods = [m for m in METHODS if m in set(acc["method"])]
    t = acc.pivot_table(index="smoothing", columns="method", values=column, sort=False, dropna=False)
    return t.reindex(columns=methods).reset_index()


def findings(study: Study) -> str:
    """The effect chapter's conclusions as Markdown, every number formatted from the study's tables.

    Parameters
    ----------
    study : Study
        The effect study (or one read back from its results).

    Returns
    -------
    str
        Markdown bullet points.
    """
    acc, tr = study.frames["accuracy"], study.frames["truncation"]
    floor = acc[acc["model"] == "exact"].iloc[0]
    sm = acc[acc["model"] != "exact"]
    hb, nsr = sm[sm["method"].str.startswith("HBM") & sm["sweep_ok"]], sm[sm["method"] == "NS"]
    paper = nsr[(nsr["model"] == "III") & (nsr["setting"] == "eps2") & (nsr["value"] == 1e-8)]
    tight = nsr[nsr["err_peaks"] <= 2 * floor.err_peaks]
    lines = [
        "- **Under the harmonic balance the truncation decides.** Against the exact solution the HBM misses the "
        "peaks by " + ", ".join(f"{r.err_peaks * 100:.0f} % (N = {int(r.harmonics)})" for r in tr.itertuples())
        + " without any smoothing; each smoothing adds its own error (against the unsmoothed HBM at the same N) of "
        f"{hb['own_peaks'].min() * 100:.2g} to {hb['own_peaks'].max() * 100:.2g} %.",
        f"- **Under the numerical simulation the smoothing decides, down to the integrator's floor.** The NS of the "
        f"unsmoothed law at the book's step misses the exact peaks by {floor.err_peaks * 100:.2g} %: the floor. "
        + (f"The paper's setting (Model III, eps2 = 1e-5 mm) gives {paper['err_peaks'].iloc[0] * 100:.2g} %; "
           if len(paper) else "")
        + f"{len(tight)} of {len(nsr)} smoothed settings are within twice the floor.",
    ]
    return "\n".join(lines)


def band_table(study: Study, others: pd.DataFrame | None = None) -> pd.DataFrame:
    """The impact and double-sided bands of the exact sweep up, and of every case of ``others``.

    Parameters
    ----------
    study : Study
        :func:`exact_reference`'s study.
    others : DataFrame, optional
        Sweep tables with a ``case`` column (e.g. the sweeps of Fig. 8), each case's bands added.

    Returns
    -------
    DataFrame
        ``sweep``, ``impact from``, ``impact to``, ``double-sided from``, ``double-sided to``
        (omega_bar; NaN where the level is never crossed).
    """
    h = 0.5 * study.settings["b_m"]
    sw = study.frames["sweep"]
    bands = {"exact (up)": impact_bands(sw[sw["direction"] == "up"], h)}
    if others is not None:
        for case, g in others.groupby("case", sort=False):
            bands[case] = impact_bands(g, h)
    return pd.DataFrame([{"sweep": k, "impact from": v["impact"][0], "impact to": v["impact"][1],
                          "double-sided from": v["double_sided"][0], "double-sided to": v["double_sided"][1]}
                         for k, v in bands.items()])


def paper_ns_sweep(fig08: Study) -> pd.DataFrame:
    """The NS of the paper's working model swept up, from Fig. 8's study, labelled for a figure's legend.

    Parameters
    ----------
    fig08 : Study
        :func:`~driveline.studies.fig08_hbm_vs_ns`'s study.

    Returns
    -------
    DataFrame
        Its ``NS up`` rows, ``case`` "NS, Model III (eps2 = 1e-5 mm)".
    """
    sw = fig08.frames["sweep"]
    return sw[sw["case"] == "NS up"].assign(case="NS, Model III (eps2 = 1e-5 mm)")
