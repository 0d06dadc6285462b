"""What every study shares: the :class:`~driveline.studies.Study` result, and branches compared as curves.

A study returns tables (the numbers behind a figure), its "paper vs this book"
verdicts and the settings it used. Studies compare branches, which fold and
restart, only in the ways of this module:

* :func:`~driveline.studies.branch_values` gives, at each frequency of a grid, the value of a
  column on *every* sheet of a branch: an HBM branch is solved there
  (:meth:`driveline.hbm.HBMSweep.at`), never interpolated, and a sweep on a
  fixed grid gives its converged point;
* :func:`branch_gap` compares two branches at the frequencies where both
  exist, sheet by sheet, and says on which omega_bar range that is;
* :func:`crossings` and :func:`impact_bands` find where a column crosses a
  level, along the path and within its segments, never across a restart.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
import pandas as pd

from ..hbm import HBMSweep
from ..params import DrivelineParams
from ..paths import results_path

__all__ = ["Study", "read_study", "paper_params", "sweep_frame", "require", "crossings", "impact_bands",
           "branch_values", "BranchGap", "branch_gap"]


@dataclass
class Study:
    """Result of one study: the numbers behind a figure or table.

    Attributes
    ----------
    name : str
        Short name (``"fig03"``); results go to ``data/results/<name>_<key>.csv``.
    frames : dict of str to DataFrame
        The numbers behind the figure (written by :meth:`write`).
    claims : DataFrame
        The "paper vs this book" table (see :func:`driveline.claims.verdict`).
    settings : dict
        Every setting the study used (SI units).
    objects : dict
        Solver results the figure or a later study needs (sweeps, solutions);
        kept in memory, never written.
    """

    name: str
    frames: dict[str, pd.DataFrame]
    claims: pd.DataFrame
    settings: dict[str, Any] = field(default_factory=dict)
    objects: dict[str, Any] = field(default_factory=dict, repr=False)

    def files(self) -> dict[str, str]:
        """Results file names by frame key (``"claims"`` included)."""
        out = {k: f"{self.name}_{k}.csv" for k in self.frames}
        out["claims"] = f"{self.name}_claims.csv"
        return out

    def write(self) -> list[str]:
        """Write every frame and the claims to ``data/results/``, and the settings to
        ``<name>_settings.json`` (so that a figure can be redrawn from the files alone:
        :func:`read_study`); return the paths.

        Returns
        -------
        list of str
            The files written.
        """
        paths = []
        for key, fname in self.files().items():
            frame = self.claims if key == "claims" else self.frames[key]
            path = results_path(fname)
            tmp = path.with_suffix(".csv.tmp")
            frame.to_csv(tmp, index=False, float_format="%.10g")
            tmp.replace(path)
            paths.append(str(path))
        path = results_path(f"{self.name}_settings.json")
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(_plain(self.settings), indent=1, sort_keys=True) + "\n")
        tmp.replace(path)
        paths.append(str(path))
        return paths


def _plain(value: Any) -> Any:
    """``value`` as JSON's types (numpy scalars and arrays, tuples and paths converted; anything else as text)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else str(float(value))
    if value is None or isinstance(value, str):
        return value
    return str(value)


def read_study(name: str, results: tuple[str, ...], folder: str | Path | None = None) -> Study:
    """A study as :meth:`Study.write` left it: its frames, claims and settings read back from ``folder``.

    Parameters
    ----------
    name : str
        The study's name (the files' prefix).
    results : tuple of str
        The frame keys to read (a frame whose file is missing is left out).
    folder : path, optional
        Default ``data/results/``.

    Returns
    -------
    Study
        Without ``objects`` (solver results are never written).
    """
    folder = Path(folder) if folder is not None else results_path("x").parent
    frames = {k: pd.read_csv(folder / f"{name}_{k}.csv") for k in results if (folder / f"{name}_{k}.csv").exists()}
    claims = pd.read_csv(folder / f"{name}_claims.csv", keep_default_na=False)
    sfile = folder / f"{name}_settings.json"
    settings = json.loads(sfile.read_text()) if sfile.exists() else {}
    return Study(name, frames, claims, settings)


def paper_params(params: DrivelineParams | None) -> DrivelineParams:
    """``params``, or the paper's set when None."""
    return params if params is not None else DrivelineParams.paper()


def sweep_frame(sw: Any, case: str, **ids: Any) -> pd.DataFrame:
    """A sweep's table with a ``case`` label (the curve's name in figures and
    regression) and identifying columns (``model``, ``harmonics``, ...) that
    code selects on."""
    df = sw.to_frame()
    df.insert(0, "case", case)
    for i, (k, v) in enumerate(ids.items()):
        df.insert(1 + i, k, v)
    return df


def require(result: Any, what: str) -> Any:
    """``result`` if it succeeded; else ``RuntimeError`` naming what failed and why."""
    if not getattr(result, "success", False):
        raise RuntimeError(f"{what} did not succeed: {getattr(result, 'message', result)}")
    return result


def _segments(frame: pd.DataFrame) -> np.ndarray:
    # a table of several cases has no segment for the fixed-grid ones (NaN): one segment each
    if "segment" not in frame:
        return np.zeros(len(frame), dtype=int)
    return frame["segment"].fillna(-1).to_numpy()


def crossings(frame: pd.DataFrame, col: str, level: float) -> list[float]:
    """omega_bar where ``col`` crosses ``level`` between consecutive points of one segment.

    Linear interpolation between the two points around each sign change, in
    the order of the path (a branch that folds can cross several times);
    never across a restart (a change of ``segment``).

    Parameters
    ----------
    frame : DataFrame
        A sweep table (one row per point, ``omega_bar`` first).
    col : str
        The column.
    level : float
        The level it crosses.

    Returns
    -------
    list[float]
        omega_bar where ``col`` crosses ``level`` between consecutive points of one segment.
    """
    w, y, seg = frame["omega_bar"].to_numpy(), frame[col].to_numpy() - level, _segments(frame)
    above = y > 0  # a point exactly on the level counts as below, so it is crossed once
    out = []
    for i in np.nonzero((above[:-1] != above[1:]) & (seg[:-1] == seg[1:]))[0]:
        out.append(float(w[i] - y[i] * (w[i + 1] - w[i]) / (y[i + 1] - y[i])))
    return out


def impact_bands(frame: pd.DataFrame, half_gap: float) -> dict[str, tuple[float, float]]:
    """Impact band (``delta2_min`` crosses +b/2) and double-sided band (crosses -b/2).

    Returns the first and last crossing of each level as ``(low, high)``
    omega_bar; NaN when the level is never crossed.

    Parameters
    ----------
    frame : DataFrame
        A sweep table (one row per point, ``omega_bar`` first).
    half_gap : float
        Half the backlash, b/2 [m].

    Returns
    -------
    dict[str, tuple[float, float]]
        Impact band (``delta2_min`` crosses +b/2) and double-sided band (crosses -b/2).
    """
    out = {}
    for key, level in (("impact", half_gap), ("double_sided", -half_gap)):
        c = crossings(frame, "delta2_min", level)
        out[key] = (min(c), max(c)) if c else (np.nan, np.nan)
    return out


def branch_values(source: Any, grid: Sequence[float], cols: Iterable[str]) -> dict[str, list[np.ndarray]]:
    """The values of ``cols`` on every sheet of a branch at each frequency of ``grid``.

    Parameters
    ----------
    source : HBMSweep or NSSweep or DataFrame
        An HBM branch (solved at each frequency, :meth:`~driveline.hbm.sweeps.HBMSweep.at`), or a
        sweep on a fixed grid (its converged points at exactly those
        frequencies; a sweep table works too).
    grid : sequence of float
    cols : columns of the sweep table

    Returns
    -------
    dict
        column -> list (one entry per grid frequency) of arrays of values (one
        per sheet; empty where the branch does not exist or did not converge).
    """
    cols = list(cols)
    out: dict[str, list[np.ndarray]] = {c: [] for c in cols}
    if isinstance(source, HBMSweep):
        for w in grid:
            st = [q.stats() for q in source.at(float(w))]
            for c in cols:
                out[c].append(np.array([s[c] for s in st]))
        return out
    df = source if isinstance(source, pd.DataFrame) else source.to_frame()
    # the columns as arrays once (a frame's column access copies its attrs each time)
    w_all = df["omega_bar"].to_numpy()
    values = {c: df[c].to_numpy(dtype=float) for c in cols}
    for w in grid:
        at = w_all == w
        for c in cols:
            out[c].append(values[c][at])
    return out


@dataclass(frozen=True)
class BranchGap:
    """The largest difference between two branches, sheet by sheet.

    Attributes
    ----------
    gap : float
        Largest distance of a value of one branch to the nearest value of the
        other at the same omega_bar (both directions) [the column's unit];
        NaN if the branches share no frequency.
    omega_range : (float, float)
        The frequencies where both exist and were compared.
    points : int
        How many frequencies were compared.
    at : float
        omega_bar of the largest difference.
    profile : ndarray
        The difference at each frequency of the grid (NaN where not compared).
    """

    gap: float
    omega_range: tuple[float, float]
    points: int
    at: float
    profile: np.ndarray = field(default_factory=lambda: np.zeros(0), compare=False)


def branch_gap(a: list[np.ndarray], b: list[np.ndarray], grid: Sequence[float]) -> BranchGap:
    """Compare two branches given by :func:`~driveline.studies.branch_values` (one column) on the same grid.

    Parameters
    ----------
    a : list[ndarray]
        The values of one branch (:func:`~driveline.studies.branch_values`, one column).
    b : list[ndarray]
        The values of the other, on the same grid.
    grid : Sequence[float]
        The omega_bar grid of both.

    Returns
    -------
    BranchGap
        The largest difference, where, and over which range both branches exist.
    """
    worst, where, used = -np.inf, np.nan, []
    profile = np.full(len(grid), np.nan)
    for i, (w, va, vb) in enumerate(zip(grid, a, b)):
        if va.size == 0 or vb.size == 0:
            continue
        used.append(float(w))
        d = max(np.abs(va[:, None] - vb[None, :]).min(axis=1).max(),
                np.abs(vb[:, None] - va[None, :]).min(axis=1).max())
        profile[i] = d
        if d > worst:
            worst, where = float(d), float(w)
    if not used:
        return BranchGap(np.nan, (np.nan, np.nan), 0, np.nan, profile)
    return BranchGap(worst, (min(used), max(used)), len(used), where, profile)
