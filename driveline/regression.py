"""Compare regenerated results with the committed reference in ``data/results/``.

Tables written by the studies are compared column by column: numeric columns
within ``rtol``/``atol`` (scaled by the column's magnitude), text columns
exactly. Curves from continuation sweeps, whose points move when a step size
changes, will be compared by arc-length nearest distance (see the harmonic
balance issue); the studies here are evaluated on fixed grids.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["compare_frames", "compare_dirs"]


def compare_frames(
    new: pd.DataFrame, ref: pd.DataFrame, rtol: float = 1e-9, atol: float = 1e-12
) -> list[str]:
    """Differences between two result tables, as readable lines (empty: equal).

    Parameters
    ----------
    new, ref : DataFrame
        Regenerated and reference tables.
    rtol : float
        Relative tolerance for numeric columns.
    atol : float
        Absolute tolerance, relative to the column's largest magnitude in ``ref``.
    """
    problems: list[str] = []
    if list(new.columns) != list(ref.columns):
        return [f"columns differ: {list(new.columns)} vs reference {list(ref.columns)}"]
    if len(new) != len(ref):
        return [f"{len(new)} rows vs {len(ref)} in the reference"]
    for col in ref.columns:
        a, b = new[col], ref[col]
        if pd.api.types.is_numeric_dtype(b) and pd.api.types.is_numeric_dtype(a):
            x, y = a.to_numpy(float), b.to_numpy(float)
            scale = np.nanmax(np.abs(y)) if np.any(np.isfinite(y)) else 0.0
            same_nan = np.isnan(x) == np.isnan(y)
            ok = same_nan & (np.isnan(y) | (np.abs(x - y) <= rtol * np.abs(y) + atol * scale))
            if not ok.all():
                i = int(np.argmin(ok))
                problems.append(
                    f"column {col!r}: {int((~ok).sum())} of {len(ok)} values differ; "
                    f"first at row {i}: {x[i]!r} vs reference {y[i]!r}"
                )
        else:
            sa, sb = a.astype(str).to_numpy(), b.astype(str).to_numpy()
            bad = np.nonzero(sa != sb)[0]
            if bad.size:
                i = int(bad[0])
                problems.append(f"column {col!r}, row {i}: {sa[i]!r} vs reference {sb[i]!r}")
    return problems


def compare_dirs(new_dir: str | Path, ref_dir: str | Path, **tol: float) -> dict[str, list[str]]:
    """Compare every CSV of ``ref_dir`` with its namesake in ``new_dir``.

    Returns
    -------
    dict
        File name -> differences, for every file that is missing on either side
        or differs; empty when everything regenerated to the reference.
    """
    new_dir, ref_dir = Path(new_dir), Path(ref_dir)
    new_files = {p.name for p in new_dir.glob("*.csv")}
    ref_files = {p.name for p in ref_dir.glob("*.csv")}
    out: dict[str, list[str]] = {}
    for name in sorted(ref_files - new_files):
        out[name] = ["not regenerated (missing from the new results)"]
    for name in sorted(new_files - ref_files):
        out[name] = ["regenerated but not in the committed reference"]
    for name in sorted(new_files & ref_files):
        diff = compare_frames(pd.read_csv(new_dir / name), pd.read_csv(ref_dir / name), **tol)
        if diff:
            out[name] = diff
    return out
