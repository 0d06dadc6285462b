"""Compare regenerated results with the committed reference in ``data/results/``.

The check asks whether the science is the same, not the bits: a result
regenerated on another CPU (another vector width, another BLAS kernel) differs
in its last digits, and in how a failing solver failed. Every column of a
table has a kind, decided by its name (:data:`COLUMN_KINDS`, the first rule
that matches), and each kind its own criterion (:data:`TOLERANCES`):

* a *quantity* (the default) within ``rtol`` of the reference, plus ``atol``
  times the column's largest magnitude;
* an *error* (a difference of two results, a distance, a bracket) near a floor:
  within a looser ``rtol``, plus a fraction of the column's largest magnitude,
  and never closer than :data:`ERROR_FLOOR` in absolute terms (round-off of
  1e-14 compared as zero);
* a *residual*: both at most :data:`RESIDUAL_OK` (converged), or within a factor
  of each other;
* a *count* of the work done (points of a path, Newton iterations,
  evaluations): within :data:`COUNT_BAND` of the reference, plus 2;
* a *bracket* (the width to which a bisection located a point: a fold, a
  grazing, a change of stability): within :data:`BRACKET_FACTOR` of the
  reference either way, or both at most :data:`ERROR_FLOOR` (a bisection that
  stopped at its tolerance leaves a width between half of it and all of it,
  wherever the halvings fell; one whose corrector failed leaves a far wider
  one);
* a *diagnostic* (how a failing solver failed, the index of a point on a path):
  by presence only, a value where the reference has one.

Text columns: a claim's ``status`` (its verdict) exactly; a solver's message
(:data:`MESSAGE_COLUMNS`) by the numbers in it, as displayed; other text word
for word, with every number in it compared as displayed (equal, or one unit
apart in its last displayed digit: a rounding that flipped). Sweep tables
(they have ``omega_bar`` and ``case`` columns), whose points move when a
continuation step changes, are compared as curves: every new point
(omega_bar, column) must lie within ``curve_tol`` of the reference polyline,
and every reference point within 5 ``curve_tol`` of the new one, distances
measured after scaling both axes by the reference's range. Each chapter's
settings (``*_settings.json``) are compared value for value, numbers by the
kind of their key.
"""

from __future__ import annotations

import fnmatch
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["compare_frames", "compare_curves", "compare_cost", "compare_settings", "compare_dirs", "curve_distance",
           "compare_text", "column_kind", "COST_FACTOR", "DIAGNOSTIC_COLUMNS", "COLUMN_KINDS", "TOLERANCES",
           "ERROR_FLOOR", "RESIDUAL_OK", "COUNT_BAND", "BRACKET_FACTOR", "MESSAGE_COLUMNS"]

#: how far a measured time may be from the committed one (either way) in a ``*_cost.csv`` table
COST_FACTOR = 10.0

#: columns that say how a solver got to its answer or why it found none, not what it found: the path of a
#: Newton iteration that fails (where it stops, its Jacobian's condition there, how many iterations it took)
#: changes with the last bits of the arithmetic (the number of BLAS threads, another CPU), so these are
#: compared by presence only (a value, or a text, where the reference has one)
DIAGNOSTIC_COLUMNS = frozenset({"iterations", "stop_residual", "stop_cond", "full_step_growth", "why_not"})

#: the kinds of a result column by its name (fnmatch patterns; the first rule that matches decides, a
#: column no rule matches is a quantity)
COLUMN_KINDS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("diagnostic", (*sorted(DIAGNOSTIC_COLUMNS), "newton_*", "index", "segment", "cond_*", "*_cond", "median_step")),
    ("count", ("points", "*_points", "iterations_needed*", "evaluations", "renewals", "steps")),
    ("residual", ("residual", "*residual*")),
    ("bracket", ("bracket", "bracket_m")),
    ("error", ("err_*", "*_err_*", "*error*", "gap_*", "*_diff", "*_diff_*", "*distance*", "*departure*",
               "*bracket*", "offset_rel", "retrace_*")),
)

#: each kind's tolerances: ``rtol`` relative to the reference value, ``atol`` relative to the column's
#: largest magnitude in the reference (a quantity's last digits move by ~1e-9 between CPUs; an error, the
#: difference of two such results, by as much as the results, so relative to it by far more)
TOLERANCES: dict[str, dict[str, float]] = {"quantity": {"rtol": 1e-6, "atol": 1e-9},
                                           "error": {"rtol": 1e-3, "atol": 1e-4}}

#: an error below this, in its column's unit (SI), is round-off: compared as zero
ERROR_FLOOR = 1e-10

#: a residual at most this is a converged one (the solvers' tolerances are below it)
RESIDUAL_OK = 1e-6

#: a count of work done may move by this fraction (plus 2) between CPUs
COUNT_BAND = 0.25

#: a bisection's final bracket may differ by this factor either way between CPUs
BRACKET_FACTOR = 4.0

#: text columns that are a solver's message: which failure mode a failing Newton ended in (the line search,
#: the iteration limit) moves with the last bits; the numbers in them are compared, as displayed
MESSAGE_COLUMNS = frozenset({"reason", "failure_message", "newton_outcome", "message", "failure", "exact_stopped"})

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def column_kind(name: str) -> str:
    """The kind of a result column (see the module docstring): "diagnostic", "count", "residual", "bracket", "error"
    or "quantity".

    Parameters
    ----------
    name : str
        The column's name (or a settings key).

    Returns
    -------
    str
        Its kind, by the first rule of :data:`COLUMN_KINDS` that matches.
    """
    for kind, patterns in COLUMN_KINDS:
        if any(fnmatch.fnmatchcase(name, pat) for pat in patterns):
            return kind
    return "quantity"


def _displayed_equal(a: str, b: str) -> bool:
    """Two numbers as displayed agree: the same text, or one unit apart in the reference's last digit."""
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    mant = b.lower().split("e")[0]
    exp = int(b.lower().split("e")[1]) if "e" in b.lower() else 0
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    unit = 10.0 ** (exp - decimals)
    return abs(x - y) <= 1.000001 * unit


def compare_text(new: str, ref: str, numbers_only: bool = False) -> bool:
    """Whether two texts say the same: word for word, each number as displayed (equal, or one unit apart in the
    reference's last displayed digit).

    Parameters
    ----------
    new, ref : str
        The regenerated text and the reference's.
    numbers_only : bool, optional
        Compare the numbers only (a solver's message, :data:`MESSAGE_COLUMNS`).

    Returns
    -------
    bool
        True when they agree.
    """
    na, nb = _NUMBER.findall(new), _NUMBER.findall(ref)
    if len(na) != len(nb) or not all(_displayed_equal(x, y) for x, y in zip(na, nb)):
        return False
    return numbers_only or _NUMBER.sub("#", new) == _NUMBER.sub("#", ref)


def _numbers_agree(kind: str, x: np.ndarray, y: np.ndarray, rtol: float | None, atol: float | None) -> np.ndarray:
    """Element-wise agreement of regenerated values ``x`` with the reference ``y`` by their kind."""
    finite = np.isfinite(y)
    scale = np.max(np.abs(y[finite])) if finite.any() else 0.0
    same_nan = np.isnan(x) == np.isnan(y)
    with np.errstate(invalid="ignore", over="ignore"):   # an infinity matches only the same infinity
        eq = same_nan & (np.isnan(y) | (x == y))
        if kind == "count":
            return eq | (finite & (np.abs(x - y) <= COUNT_BAND * np.abs(y) + 2))
        if kind == "bracket":
            both_ok = (np.abs(x) <= ERROR_FLOOR) & (np.abs(y) <= ERROR_FLOOR)
            near = (np.abs(x) <= BRACKET_FACTOR * np.abs(y)) & (np.abs(y) <= BRACKET_FACTOR * np.abs(x))
            return eq | (finite & (both_ok | near))
        if kind == "residual":
            both_ok = (np.abs(x) <= RESIDUAL_OK) & (np.abs(y) <= RESIDUAL_OK)
            near = (np.abs(x) <= 10 * np.abs(y)) & (np.abs(y) <= 10 * np.abs(x))
            return eq | (finite & (both_ok | near))
        t = TOLERANCES["error" if kind == "error" else "quantity"]
        r = t["rtol"] if rtol is None or kind == "error" else rtol
        a = (t["atol"] if atol is None or kind == "error" else atol) * scale
        if kind == "error":
            a = max(a, ERROR_FLOOR)
        return eq | (finite & (np.abs(x - y) <= r * np.abs(y) + a))


#: the curves of a sweep table: the statistics of the outputs (counters, flags and the
#: identifying columns such as ``model`` or ``eps2_m`` are not curves)
_CURVE_SUFFIXES = ("_max", "_mean", "_min", "_rms")


def curve_distance(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of each point (rows of ``pts``, shape (m, 2)) to the polyline ``poly`` (k, 2).

    Exact, and near-linear in m + k: a segment of length L whose midpoint lies
    farther than ``d + L/2`` from a point is no nearer than the polyline's
    nearest vertex ``d``. The segments are grouped by length (within a factor
    of 4), and each group's midpoints in a k-d tree give, for every point, the
    few segments that can be nearer.

    Parameters
    ----------
    pts : ndarray
        Points, one per row (m, 2).
    poly : ndarray
        The polyline's vertices (k, 2).

    Returns
    -------
    ndarray, shape (m,)
        The distance of each point to the nearest segment.
    """
    from scipy.spatial import cKDTree

    pts, poly = np.asarray(pts, float), np.asarray(poly, float)
    out = cKDTree(poly).query(pts)[0]
    a, ab = poly[:-1], np.diff(poly, axis=0)
    L = np.sqrt(np.einsum("ij,ij->i", ab, ab))
    seg = np.flatnonzero(L > 0)
    # a point on a vertex is at distance 0: only the others need the segments (a regenerated table
    # equal to the reference needs none)
    off = np.flatnonzero(out > 0)
    if seg.size == 0 or off.size == 0:
        return out
    q, r = pts[off], out[off]
    group = np.floor(np.log(L[seg] / L[seg].min()) / np.log(4.0)).astype(int)
    for g in np.unique(group):
        members = seg[group == g]
        near = cKDTree(a[members] + 0.5 * ab[members]).query_ball_point(q, r + 0.5 * L[members].max())
        counts = np.fromiter(map(len, near), int, len(q))
        i = np.repeat(np.arange(len(q)), counts)
        k = members[np.fromiter((j for idx in near for j in idx), int, int(counts.sum()))]
        ap = q[i] - a[k]
        t = np.clip(np.einsum("ij,ij->i", ap, ab[k]) / (L[k] * L[k]), 0.0, 1.0)
        np.minimum.at(out, off[i], np.sqrt(((ap - t[:, None] * ab[k]) ** 2).sum(-1)))
    return out


def compare_curves(new: pd.DataFrame, ref: pd.DataFrame, curve_tol: float = 1e-2) -> list[str]:
    """Differences between two sweep tables compared as curves (see the module docstring).

    Parameters
    ----------
    new : DataFrame
        The regenerated sweep table.
    ref : DataFrame
        The committed one.
    curve_tol : float, optional
        The largest distance of a point to the other curve, relative to the curve's range; default ``0.01``.

    Returns
    -------
    list[str]
        Differences between two sweep tables compared as curves (see the module docstring).
    """
    problems: list[str] = []
    if set(new["case"]) != set(ref["case"]):
        return [f"cases differ: {sorted(set(new['case']))} vs reference {sorted(set(ref['case']))}"]
    cols = [c for c in ref.columns if c.endswith(_CURVE_SUFFIXES) and pd.api.types.is_numeric_dtype(ref[c])]
    for case in ref["case"].unique():
        a, b = new[new["case"] == case], ref[ref["case"] == case]
        for col in cols:
            rx = np.ptp(b["omega_bar"]) or 1.0
            ry = np.ptp(b[col]) or (abs(b[col]).max() or 1.0)
            pa = np.column_stack([a["omega_bar"] / rx, a[col] / ry])
            pb = np.column_stack([b["omega_bar"] / rx, b[col] / ry])
            # new points must lie on the reference polyline; the reference must
            # be covered by the new curve, more loosely (a coarser polyline
            # cuts the corners of sharp features)
            d = curve_distance(pa, pb).max()
            cover = curve_distance(pb, pa).max()
            if not d <= curve_tol:
                problems.append(f"{case}, {col}: a point lies {d:.3g} (scaled) off the reference curve, "
                                f"tolerance {curve_tol:g}")
            elif not cover <= 5 * curve_tol:
                problems.append(f"{case}, {col}: part of the reference curve is {cover:.3g} (scaled) "
                                f"from the new one, tolerance {5 * curve_tol:g}")
    return problems


def compare_frames(
    new: pd.DataFrame, ref: pd.DataFrame, rtol: float | None = None, atol: float | None = None
) -> list[str]:
    """Differences between two result tables, as readable lines (empty: equal), each column by its kind
    (see the module docstring).

    Parameters
    ----------
    new, ref : DataFrame
        Regenerated and reference tables.
    rtol : float, optional
        Relative tolerance for the quantities; default :data:`TOLERANCES`.
    atol : float, optional
        Absolute tolerance for the quantities, relative to the column's largest magnitude in ``ref``;
        default :data:`TOLERANCES`.

    Returns
    -------
    list[str]
        Differences between two result tables, as readable lines (empty: equal).
    """
    problems: list[str] = []
    if list(new.columns) != list(ref.columns):
        return [f"columns differ: {list(new.columns)} vs reference {list(ref.columns)}"]
    if len(new) != len(ref):
        return [f"{len(new)} rows vs {len(ref)} in the reference"]
    for col in ref.columns:
        a, b = new[col], ref[col]
        kind = column_kind(str(col))
        if kind == "diagnostic":
            present_a = a.notna() & (a.astype(str).str.len() > 0)
            present_b = b.notna() & (b.astype(str).str.len() > 0)
            bad = np.nonzero((present_a != present_b).to_numpy())[0]
            if bad.size:
                i = int(bad[0])
                problems.append(f"diagnostic column {col!r}, row {i}: {a.iloc[i]!r} where the reference has "
                                f"{b.iloc[i]!r} (compared by presence only)")
            continue
        if pd.api.types.is_numeric_dtype(b) and pd.api.types.is_numeric_dtype(a):
            x, y = a.to_numpy(float), b.to_numpy(float)
            ok = _numbers_agree(kind, x, y, rtol, atol)
            if not ok.all():
                i = int(np.argmin(ok))
                problems.append(
                    f"column {col!r} ({kind}): {int((~ok).sum())} of {len(ok)} values differ; "
                    f"first at row {i}: {x[i]!r} vs reference {y[i]!r}"
                )
        else:
            sa = a.astype(object).where(a.notna(), "").astype(str).to_numpy()
            sb = b.astype(object).where(b.notna(), "").astype(str).to_numpy()
            if col == "status":
                bad = np.nonzero(sa != sb)[0]
            else:
                only = col in MESSAGE_COLUMNS
                bad = np.array([i for i in range(len(sa)) if not compare_text(sa[i], sb[i], only)], dtype=int)
            if bad.size:
                i = int(bad[0])
                problems.append(f"column {col!r}, row {i}: {sa[i]!r} vs reference {sb[i]!r}")
    return problems


def compare_cost(new: pd.DataFrame, ref: pd.DataFrame, factor: float = COST_FACTOR) -> list[str]:
    """A cost table (``*_cost.csv``): its ``seconds*`` columns within ``factor`` of the reference either way
    (a machine and its load change them), the ``machine`` column not compared, the rest exactly.

    Parameters
    ----------
    new, ref : DataFrame
        The regenerated and the committed table.
    factor : float
        How far apart (either way) two timings may be.

    Returns
    -------
    list of str
        The differences found (empty when they agree).
    """
    timed = [c for c in ref.columns if c.startswith("seconds")]
    rest = [c for c in ref.columns if c not in timed and c != "machine"]
    if set(new.columns) != set(ref.columns):
        return [f"columns differ: {list(new.columns)} vs reference {list(ref.columns)}"]
    problems = compare_frames(new[rest], ref[rest])
    for c in timed:
        a, b = new[c].to_numpy(float), ref[c].to_numpy(float)
        ok = (a > 0) & (b > 0) & (a <= b * factor) & (a >= b / factor)
        if not ok.all():
            i = int(np.argmin(ok))
            problems.append(f"column {c!r}: {int((~ok).sum())} of {len(ok)} times beyond a factor {factor:g} of the "
                            f"reference; first at row {i}: {a[i]!r} vs {b[i]!r}")
    return problems


def compare_settings(new: object, ref: object, rtol: float = TOLERANCES["quantity"]["rtol"],
                     where: str = "") -> list[str]:
    """Differences between two chapters' settings (parsed JSON), as readable lines (empty: equal).

    Parameters
    ----------
    new, ref : object
        Regenerated and reference settings: dicts, lists, numbers, strings, booleans, None.
    rtol : float
        Relative tolerance for the numbers that are quantities (NaN equals NaN); the others by the kind of
        their key (:func:`column_kind`), text as :func:`compare_text` reads it, the rest equal.
    where : str
        The path of ``new`` in the settings, for the messages.

    Returns
    -------
    list[str]
        One line per difference: the key path, the new value and the reference's.
    """
    at = where or "the settings"
    if isinstance(ref, dict) and isinstance(new, dict):
        out = [f"{at}: key {k!r} missing" for k in ref if k not in new]
        out += [f"{at}: key {k!r} not in the reference" for k in new if k not in ref]
        for k in ref:
            if k in new:
                out += compare_settings(new[k], ref[k], rtol, f"{where}.{k}" if where else str(k))
        return out
    if isinstance(ref, list) and isinstance(new, list):
        if len(new) != len(ref):
            return [f"{at}: {len(new)} entries vs {len(ref)} in the reference"]
        return [d for i, (a, b) in enumerate(zip(new, ref)) for d in compare_settings(a, b, rtol, f"{where}[{i}]")]
    key = re.sub(r"\[\d+\]$", "", where.rsplit(".", 1)[-1]) if where else ""   # the value's key, as a column
    numbers = (int, float)
    if (isinstance(ref, numbers) and isinstance(new, numbers) and not isinstance(ref, bool)
            and not isinstance(new, bool)):
        kind = column_kind(key)
        if kind == "diagnostic" or bool(_numbers_agree(kind, np.array([float(new)]), np.array([float(ref)]),
                                                       rtol, 0.0)[0]):
            return []
    elif isinstance(ref, str) and isinstance(new, str):
        if compare_text(new, ref, key in MESSAGE_COLUMNS):
            return []
    elif type(new) is type(ref) and new == ref:
        return []
    return [f"{at}: {new!r} vs {ref!r} in the reference"]


def compare_dirs(new_dir: str | Path, ref_dir: str | Path, **tol: float) -> dict[str, list[str]]:
    """Compare every CSV and every ``*_settings.json`` of ``ref_dir`` with its namesake in ``new_dir``.

    Parameters
    ----------
    new_dir : str or Path
        The folder of regenerated results.
    ref_dir : str or Path
        The folder of the committed reference.
    **tol : float
        Tolerances passed on to :func:`~driveline.regression.compare_frames`.

    Returns
    -------
    dict
        File name -> differences, for every file that is missing on either side
        or differs; empty when everything regenerated to the reference.
    """
    new_dir, ref_dir = Path(new_dir), Path(ref_dir)

    def names(d: Path) -> set[str]:
        # timings depend on the machine and its load: reported, never compared
        return ({p.name for p in d.glob("*.csv") if not p.name.endswith("_timing.csv")}
                | {p.name for p in d.glob("*_settings.json")})

    new_files, ref_files = names(new_dir), names(ref_dir)
    out: dict[str, list[str]] = {}
    for name in sorted(ref_files - new_files):
        out[name] = ["not regenerated (missing from the new results)"]
    for name in sorted(new_files - ref_files):
        out[name] = ["regenerated but not in the committed reference"]
    for name in sorted(new_files & ref_files):
        if name.endswith(".json"):
            diff = compare_settings(json.loads((new_dir / name).read_text()),
                                    json.loads((ref_dir / name).read_text()),
                                    tol.get("rtol", TOLERANCES["quantity"]["rtol"]))
        else:
            a, b = pd.read_csv(new_dir / name), pd.read_csv(ref_dir / name)
            if name.endswith("_cost.csv"):
                diff = compare_cost(a, b)
            elif {"omega_bar", "case"} <= set(b.columns):
                diff = compare_curves(a, b, tol.get("curve_tol", 1e-2))
            else:
                diff = compare_frames(a, b, **{k: v for k, v in tol.items() if k != "curve_tol"})
        if diff:
            out[name] = diff
    return out
