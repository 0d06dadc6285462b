"""Rattle maps: where a driveline rattles, over the excitation frequency and the torque.

A map solves the periodic steady state on a grid of the excitation frequency
(``omega_bar``, or the engine speed through the assembly's ``firing_per_rev``)
and of the torque: the amplitude of one order of a load and/or its mean. At
each point it records the impact regime of the system's first backlash
(no-impact, single-sided, double-sided; :func:`driveline.response.classify_regime`),
the number of impacts per period, the peak force of that element and a
rattle index.

**The rattle index** (this book's definition; there is no standard one, and
the paper defines none):

    RI = (1 / T) sum over the impacts of one period of  1/2 m_e v_i^2     [W]

the mean power of the relative motion brought into the contacts: ``v_i`` is
the element's approach velocity at impact i (its deflection reaching a
contact level, +b/2 from below or -b/2 from above), ``m_e = 1 / (d^T M^-1 d)``
the equivalent mass (or inertia) of that relative motion, and T the period.
It is the kinetic energy the contacts must absorb per second, the quantity
behind the impact-velocity view of rattle noise; it ranks operating points
of one driveline and is not a sound level. The exact solver gives the
approach velocities at its located events; for the numerical simulation
they are interpolated between the integration steps.

Each row of the grid (one torque, every frequency) is one sweep, started
point by point from the previous frequency; rows are independent and run
through any ``concurrent.futures.Executor`` (:mod:`driveline.parallel`). A
map written to a CSV file is extended row by row, so an interrupted map
resumes from what it has written.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd

from . import _validate as _v
from . import exact, ns, parallel
from .assembly import AssembledSystem, Assembly
from .response import classify_regime

__all__ = ["METHODS", "RATTLE_INDEX", "impacts", "rattle_index", "point_row", "rattle_map", "MapResult",
           "grid_axis", "omega_bar_of_speed"]

#: the solvers a map may use ("auto": exact when every law is piecewise linear, else ns)
METHODS = ("auto", "exact", "ns")

RATTLE_INDEX = ("RI = (1/T) sum_impacts 1/2 m_e v_i^2 [W]: the mean power of the relative motion "
                "brought into the contacts of the map's clearance (this book's definition)")


def impacts(solution: Any, element: int | None = None) -> pd.DataFrame:
    """The impacts of one period on a clearance element: time [s], flank (+1, -1), approach velocity.

    An impact is the element's deflection reaching a contact level from inside
    the clearance (+h from below, -h from above). An exact solution's located
    events are used as they are; otherwise the samples of the period are
    interpolated linearly at each crossing (the period wraps around).
    """
    system = solution.system
    i = system.regime_element if element is None else element
    if i is None:
        _v.fail("system", "a system with a clearance element", type(system).__name__)
    h = system.elements[i].law.half_gap
    ev = getattr(solution, "events", None)
    if isinstance(ev, pd.DataFrame) and {"element", "boundary", "direction", "velocity"} <= set(ev.columns):
        e = ev[(ev["element"] == i) & (np.sign(ev["boundary"]) == ev["direction"])]
        return pd.DataFrame({"t": e["t"].to_numpy(), "flank": e["direction"].to_numpy(dtype=int),
                             "velocity": e["velocity"].to_numpy()})
    t, X, V = solution.samples()
    d = system.elements[i].direction
    w, wd = d @ X, d @ V
    T = solution.period
    tt = np.concatenate([t, [t[0] + T]])
    ww, vv = np.concatenate([w, w[:1]]), np.concatenate([wd, wd[:1]])
    rows = []
    for level, flank in ((h, 1), (-h, -1)):
        g = flank * (ww - level)          # < 0 inside the clearance, >= 0 in contact
        k = np.nonzero((g[:-1] < 0) & (g[1:] >= 0))[0]
        s = -g[k] / (g[k + 1] - g[k])
        for kk, ss in zip(k, s):
            rows.append((tt[kk] + ss * (tt[kk + 1] - tt[kk]), flank, vv[kk] + ss * (vv[kk + 1] - vv[kk])))
    rows.sort()
    return pd.DataFrame(rows, columns=["t", "flank", "velocity"])


def rattle_index(solution: Any, element: int | None = None) -> float:
    """The rattle index of a periodic solution [W] (see the module docstring)."""
    i = solution.system.regime_element if element is None else element
    imp = impacts(solution, i)
    m = solution.system.equivalent_mass(i)
    return float(0.5 * m * np.sum(imp["velocity"].to_numpy() ** 2) / solution.period)


def point_row(solution: Any, element: int | None = None) -> dict[str, Any]:
    """One map point on a clearance element (default the system's first backlash): the regime,
    impacts per period, the peak |force|, the rattle index, the largest approach velocity."""
    system = solution.system
    i = system.regime_element if element is None else element
    out: dict[str, Any] = {}
    if solution.success:
        e = system.elements[i]
        lo, hi = solution.extremes(e.direction)
        F = e.stiffness * e.law.delta(np.array([lo, hi]))
        imp = impacts(solution, i)
        v = np.abs(imp["velocity"].to_numpy())
        out = {"regime": classify_regime(lo, hi, e.law.half_gap), "impacts_per_period": int(len(imp)),
               "peak_force": float(np.abs(F).max()), "rattle_index_W": rattle_index(solution, i),
               "max_impact_velocity": float(v.max()) if v.size else 0.0}
    else:
        out = {"regime": "", "impacts_per_period": np.nan, "peak_force": np.nan, "rattle_index_W": np.nan,
               "max_impact_velocity": np.nan}
    return {**out, "success": bool(solution.success), "message": str(solution.message)}


def omega_bar_of_speed(assembly: Assembly, speed_rpm: np.ndarray) -> np.ndarray:
    """omega_bar of engine speeds [rpm]: ``firing_per_rev * rpm / 60 / f_ref``."""
    if assembly.firing_per_rev is None:
        _v.fail("firing_per_rev", "set in the system file's [system] table for an engine-speed axis",
                None, "or give the frequency axis as omega_bar")
    return assembly.firing_per_rev * np.asarray(speed_rpm, dtype=float) / 60.0 / assembly.reference_frequency


def grid_axis(name: str, spec: str | Sequence[float] | None) -> np.ndarray | None:
    """An axis from ``"lo:hi:n"`` (n equally spaced values, both ends included) or a sequence."""
    if spec is None:
        return None
    if isinstance(spec, str):
        parts = spec.split(":")
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except (ValueError, IndexError):
            _v.fail(name, "'lo:hi:n' (n values from lo to hi) or a list of values", spec)
        if len(parts) != 3 or n < 1 or not hi >= lo:
            _v.fail(name, "'lo:hi:n' with hi >= lo and n >= 1", spec)
        return np.linspace(lo, hi, n) if n > 1 else np.array([lo])
    arr = np.asarray(spec, dtype=float).ravel()
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        _v.fail(name, "a non-empty list of finite values", spec)
    return arr


def _method_for(system: AssembledSystem, method: str) -> str:
    method = _v.choice("method", method, METHODS)
    if method != "auto":
        return method
    try:
        for e in system.elements:
            e.law.pieces()
        return "exact"
    except ValueError:
        return "ns"


def _row_task(assembly: Assembly, mean: float | None, amplitude: float | None, order: int | None,
              at: str | None, omega_bars: np.ndarray, method: str, element: int) -> list[dict[str, Any]]:
    """One row of the map: a sweep up the frequencies at one torque."""
    a = assembly.with_load(mean=mean, amplitude=amplitude, order=order, at=at)
    system = a.build()
    if method == "exact":
        sw = exact.sweep(system, omega_bars, direction="up")
    else:
        sw = ns.sweep(system, omega_bars, direction="up")
    ld = a.loads[0] if at is None else next(x for x in a.loads if x.at == at)
    k = order if order is not None else min(ld.orders, default=1)
    rows = []
    for p in sorted(sw.points, key=lambda q: q.omega_bar):
        rows.append({"omega_bar": float(p.omega_bar), "mean": ld.mean,
                     "amplitude": float(abs(ld.orders.get(k, 0.0))), **point_row(p, element)})
    return rows


@dataclasses.dataclass
class MapResult:
    """A rattle map.

    Attributes
    ----------
    frame : DataFrame
        One row per grid point: ``omega_bar``, ``frequency_Hz``, (``speed_rpm``),
        ``amplitude_<unit>``, ``mean_<unit>``, ``regime``, ``impacts_per_period``,
        ``peak_force_<unit>``, ``rattle_index_W``, ``max_impact_velocity_<unit>_per_s``,
        ``success``, ``message``.
    settings : dict
        The grid, the method, the system, the rattle index's definition.
    elapsed : float
        Wall time [s] of the rows computed in this call.
    computed, resumed : int
        Rows computed now and rows read back from the CSV file.
    """

    frame: pd.DataFrame
    settings: dict[str, Any]
    elapsed: float
    computed: int
    resumed: int

    @property
    def success(self) -> bool:
        return bool(self.frame["success"].all())

    @property
    def message(self) -> str:
        bad = int((~self.frame["success"].astype(bool)).sum())
        return "every point reached a steady state" if not bad else f"{bad} points did not reach a steady state"


def _spec_hash(settings: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:16]


def rattle_map(assembly: Assembly, omega_bar: Sequence[float] | None = None,
               speed_rpm: Sequence[float] | None = None, amplitude: Sequence[float] | None = None,
               mean: Sequence[float] | None = None, order: int | None = None, at: str | None = None,
               element: str | None = None, method: str = "auto", executor: Any = None, workers: int | None = None,
               csv: str | Path | None = None, progress: Callable[[int, int], None] | None = None) -> MapResult:
    """The rattle map of an assembly over frequency and torque.

    Parameters
    ----------
    assembly : Assembly
        The system (:func:`driveline.systemfile.load_assembly` reads one from a file).
    omega_bar, speed_rpm : sequence of float
        The frequency axis: omega_bar, or engine speeds [rpm] (needs the
        assembly's ``firing_per_rev``); exactly one.
    amplitude, mean : sequence of float, optional
        The torque axes [N m, or N on a mass]: the amplitude of ``order`` and
        the mean of the load ``at`` (default its first load and lowest order);
        at least one. With both, the grid is their product.
    element : str, optional
        The clearance (a mesh or clearance by name) whose regime, force and
        impacts the map records; default the system's first backlash.
    method : {"auto", "exact", "ns"}
        The solver; "auto" takes the exact one when every law of the system is
        piecewise linear.
    executor : concurrent.futures.Executor, optional
        Where the rows run (a Dask client's ``get_executor()``); default a
        local pool of ``workers`` processes.
    csv : path, optional
        Write the map there when it is complete, its grid and settings in
        ``<stem>.json``; while it runs, each finished row is appended to
        ``<stem>.partial.csv``, and a map interrupted is resumed from that file
        (its rows are read, not recomputed). A partial file of another grid or
        system is an error.
    progress : callable, optional
        Called with (points done, points in all) after each row.

    Returns
    -------
    MapResult
    """
    if not isinstance(assembly, Assembly):
        _v.fail("assembly", "a dl.Assembly (dl.systemfile.load_assembly(file))", type(assembly).__name__)
    if (omega_bar is None) == (speed_rpm is None):
        _v.fail("omega_bar and speed_rpm", "exactly one of them (the frequency axis)", (omega_bar, speed_rpm))
    if amplitude is None and mean is None:
        _v.fail("amplitude and mean", "at least one of them (the torque axis)", None)
    speeds = None if speed_rpm is None else grid_axis("speed_rpm", speed_rpm)
    w = grid_axis("omega_bar", omega_bar) if speeds is None else omega_bar_of_speed(assembly, speeds)
    if np.any(w <= 0):
        _v.fail("omega_bar", "positive frequencies", w)
    amps = grid_axis("amplitude", amplitude)
    means = grid_axis("mean", mean)
    if amps is not None and np.any(amps < 0):
        _v.fail("amplitude", "amplitudes >= 0", amps)
    system = assembly.build()
    gaps = [j for j, el in enumerate(system.elements) if el.law.half_gap is not None]
    if not gaps:
        _v.fail("assembly", "a system with a backlash (a mesh or a clearance) to rattle", assembly.name)
    if element is None:
        ie = gaps[0]
    else:
        ie = next((j for j in gaps if system.elements[j].name == element), None)
        if ie is None:
            _v.fail("element", "the name of a mesh or clearance (" + ", ".join(system.elements[j].name
                    for j in gaps) + ")", element)
    meth = _method_for(system, method)
    ld = assembly.loads[0] if at is None else next((x for x in assembly.loads if x.at == at), None)
    if ld is None:
        _v.fail("at", "a coordinate with a load", at)
    unit = assembly.inertia(ld.at).force_unit.replace(" ", "_")
    e = system.elements[ie]
    grid = [(None if means is None else float(m_), None if amps is None else float(a_))
            for m_ in (means if means is not None else [None]) for a_ in (amps if amps is not None else [None])]
    settings = {"system": assembly.name, "source": assembly.source, "assembly": repr(assembly),
                "omega_bar": w.tolist(), "speed_rpm": None if speeds is None else speeds.tolist(),
                "amplitude": None if amps is None else amps.tolist(), "mean": None if means is None else means.tolist(),
                "order": order, "at": ld.at, "method": meth, "element": e.name, "rattle_index": RATTLE_INDEX}
    key = _spec_hash(settings)

    def row_id(g: tuple) -> str:
        return f"mean={g[0]!r}|amplitude={g[1]!r}"

    done: dict[str, list[dict]] = {}
    path = Path(csv) if csv is not None else None
    if path is not None:
        journal, meta = _journal(path), path.with_suffix(".json")
        if journal.exists():
            old = json.loads(meta.read_text()).get("key") if meta.exists() else None
            if old != key:
                _v.fail("csv", "a new map, or the same grid and system as the interrupted one beside it "
                        "(to resume it)", str(path),
                        f"{journal.name} was written for another grid or system: remove it (--fresh) to start anew")
            prev = pd.read_csv(journal)
            done = {rid: g.drop(columns=["row"]).to_dict("records") for rid, g in prev.groupby("row", sort=False)}
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            meta.write_text(json.dumps({"key": key, "settings": settings}, indent=1, default=str))
    todo = [g for g in grid if row_id(g) not in done]
    total = len(grid) * len(w)
    resumed = len(grid) - len(todo)

    def write(i: int, rows: list[dict]) -> None:
        if path is not None:
            j = _journal(path)
            pd.DataFrame(rows).assign(row=row_id(todo[i])).to_csv(
                j, mode="a", header=not j.exists() or j.stat().st_size == 0, index=False, float_format="%.10g")

    def tick(n: int, _: int) -> None:
        if progress is not None:
            progress(len(w) * (resumed + n), total)

    t0 = time.perf_counter()
    results: list[list[dict]] = []
    if todo:
        tasks = [(assembly, g[0], g[1], order, at, w, meth, ie) for g in todo]
        with (parallel.local_executor(workers) if executor is None else nullcontext(executor)) as ex:
            # each row is written as it finishes: an interrupted map keeps every finished row
            results = parallel.run(_row_task, tasks, ex, progress=tick, on_result=write)
    elapsed = time.perf_counter() - t0
    new = {row_id(g): r for g, r in zip(todo, results)}
    rows_all = [r for g in grid for r in (done.get(row_id(g)) or new[row_id(g)])]
    df = pd.DataFrame(rows_all)
    df.insert(1, "frequency_Hz", df["omega_bar"] * assembly.reference_frequency)
    if speeds is not None:
        df.insert(2, "speed_rpm", df["omega_bar"] * assembly.reference_frequency * 60.0 / assembly.firing_per_rev)
    eu = e.force_unit.replace(" ", "_")
    du = e.deflection_unit
    df = df.rename(columns={"mean": f"mean_{unit}", "amplitude": f"amplitude_{unit}",
                            "peak_force": f"peak_force_{eu}",
                            "max_impact_velocity": f"max_impact_velocity_{du}_per_s"})
    df = df[[c for c in df.columns if c not in ("success", "message")] + ["success", "message"]].reset_index(drop=True)
    if path is not None:
        tmp = path.with_suffix(".csv.tmp")
        df.to_csv(tmp, index=False, float_format="%.10g")
        tmp.replace(path)
        _journal(path).unlink(missing_ok=True)
    return MapResult(df, settings, elapsed, len(todo), resumed)


def _journal(path: Path) -> Path:
    """The rows of an unfinished map, as they were written (removed when the map is complete)."""
    return path.with_name(path.stem + ".partial.csv")
