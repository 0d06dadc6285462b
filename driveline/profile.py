"""Where the book's time goes: each chapter's study timed, with its solver calls counted.

:func:`profile` computes the studies of the chapters asked for, one after the
other in this process (no pool: ``$DRIVELINE_WORKERS`` is 1 for the run, so
that every solver call is seen and the times add up), with a new, empty
results cache shared by the run, as a build from clean shares it: a
computation two chapters need (the procedure map, the exact branch) is paid
by the first. Each call of a solver's entry point (:data:`ENTRY_POINTS`) is
counted once, at the outermost level (a sweep's own solves are not counted
again), and a call whose arguments equal an earlier call's in the run (the
same function of the same values: the same work, the solvers being
deterministic) counts as *repeated*, with its seconds: work a build does
twice, which sharing a result through the cache would save.
``python -m driveline profile [CHAPTER ...]`` prints the table.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib
import os
import pickle
import tempfile
import time
from collections import Counter
from typing import Any, Callable, Iterator, Sequence

import pandas as pd

__all__ = ["ENTRY_POINTS", "counting", "profile"]

#: the solver functions whose calls are counted, as ``module.function``
ENTRY_POINTS: tuple[str, ...] = (
    "hbm.solve", "hbm.sweep", "ns.steady_state", "ns.sweep", "ns.periodic_orbit",
    "exact.steady_state", "exact.sweep", "exact.branch",
)


def _call_key(name: str, args: tuple, kwargs: dict) -> str | None:
    """A digest of a call's function and argument values (None when an argument does not pickle:
    a callback, which cannot be compared)."""
    try:
        blob = pickle.dumps((name, args, sorted(kwargs.items())), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        return None
    return hashlib.sha256(blob).hexdigest()


@contextlib.contextmanager
def counting(seen: set[str] | None = None) -> Iterator[Counter]:
    """Count the outermost calls of every :data:`ENTRY_POINTS` function while the block runs.

    Parameters
    ----------
    seen : set of str, optional
        The digests of the calls made before (filled here): pass one set to several blocks to count
        the repeats across them.

    Yields
    ------
    collections.Counter
        ``{"hbm.sweep": n, ...}``, filled as the block runs (in this process only); ``"repeated"``
        the outermost calls whose function and argument values equal an earlier call's (in this
        block or, with ``seen``, before it), ``"repeated_s"`` their wall time [s].
    """
    calls: Counter = Counter()
    seen = set() if seen is None else seen
    depth = [0]
    patched: list[tuple[Any, str, Callable]] = []

    def wrap(name: str, fn: Callable) -> Callable:
        @functools.wraps(fn)
        def counted(*args: Any, **kwargs: Any) -> Any:
            again = False
            if depth[0] == 0:   # an outermost call: counted, and keyed to find a repeat
                calls[name] += 1
                key = _call_key(name, args, kwargs)
                again = key is not None and key in seen
                if key is not None:
                    seen.add(key)
            depth[0] += 1
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                depth[0] -= 1
                if again:
                    calls["repeated"] += 1
                    calls["repeated_s"] += time.perf_counter() - t0
        return counted

    try:
        for entry in ENTRY_POINTS:
            mod_name, fn_name = entry.split(".")
            mod = importlib.import_module(f"driveline.{mod_name}")
            fn = getattr(mod, fn_name)
            patched.append((mod, fn_name, fn))
            setattr(mod, fn_name, wrap(entry, fn))
        yield calls
    finally:
        for mod, fn_name, fn in reversed(patched):
            setattr(mod, fn_name, fn)


def profile(chapters: Sequence[str] | None = None, progress: Callable[[str], None] | None = None
            ) -> pd.DataFrame:
    """Each chapter's study timed from an empty cache, with its solver calls (see the module docstring).

    Parameters
    ----------
    chapters : sequence of str, optional
        Chapter names (:data:`driveline.studies.REGISTRY`); default every chapter, in the book's order.
    progress : callable, optional
        Called with each chapter's name before its study runs.

    Returns
    -------
    DataFrame
        One row per chapter: ``chapter``, ``study``, ``seconds`` (wall time, this machine), one
        column per entry point called (the number of its outermost calls), ``repeated`` (of them, the
        calls that repeat an earlier call of the run, this chapter's or an earlier one's) and
        ``repeated_s`` [s] (their time); a last row ``total``.

    Raises
    ------
    ValueError
        For a name that is not a chapter (the message lists them).
    """
    from .studies.registry import chapters as chapters_of

    todo = chapters_of(chapters)
    rows = []
    seen: set[str] = set()
    saved = {k: os.environ.get(k) for k in ("DRIVELINE_WORKERS", "DRIVELINE_CACHE", "DRIVELINE_CACHE_DIR")}
    with tempfile.TemporaryDirectory() as cache:
        os.environ.update({"DRIVELINE_WORKERS": "1", "DRIVELINE_CACHE": "1", "DRIVELINE_CACHE_DIR": cache})
        try:
            for c in todo:
                n = c.name
                if progress is not None:
                    progress(n)
                with counting(seen) as calls:
                    t0 = time.perf_counter()
                    c.study()
                    seconds = time.perf_counter() - t0
                rows.append({"chapter": n, "study": c.study.__name__, "seconds": seconds, **calls})
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    df = pd.DataFrame(rows)
    for c in ("repeated", "repeated_s"):
        if c not in df.columns:
            df[c] = 0
    cols = [e for e in ENTRY_POINTS if e in df.columns] + ["repeated"]
    df[cols] = df[cols].fillna(0).astype(int)
    df["repeated_s"] = df["repeated_s"].fillna(0.0).astype(float)
    total = {"chapter": "total", "study": "", "seconds": df["seconds"].sum(), **{e: int(df[e].sum()) for e in cols},
             "repeated_s": float(df["repeated_s"].sum())}
    return pd.concat([df, pd.DataFrame([total])], ignore_index=True)[["chapter", "study", "seconds", *cols,
                                                                      "repeated_s"]]
