"""A results cache for the heavy studies, keyed so that it never serves a stale result.

The key hashes the study's name, its arguments, the source of every module of
the ``driveline`` package, the parameter and claims files, and the versions of
numpy, scipy, numba and pandas: a change to any of them is a different key,
so it recomputes. An entry is written to a temporary file and moved into
place (atomic on POSIX: an interrupted write leaves no half-written entry
under the key), and stores a checksum of its payload: an entry that does not
unpickle or whose checksum does not match is discarded and recomputed.

**One key per value.** The key binds the arguments with their defaults
applied, and reads ``params=None`` as the paper's parameters (what every
study makes of None): ``study()``, ``study(harmonics=6)`` and
``study(DrivelineParams.paper())`` are one entry.

**Computed once, by one process.** Processes that share the cache (the
compute step beside the book's notebooks, two notebooks at once) take
a lock per key (``<entry>.lock``, an advisory ``flock``) while they compute
it: the second process to ask for a result being computed waits for the
first and then reads its entry, instead of computing it again. The studies
call one another only downwards (a chapter's study uses the procedure map,
the exact branch; never the reverse), so no two processes wait on each
other. Each computation is logged in the folder's ``computed.log`` (entry,
process, seconds), so that a build can show that it computed nothing twice.

The cache lives in ``.cache/studies/`` of the repository, or in
``$DRIVELINE_CACHE_DIR``. Set ``DRIVELINE_CACHE=0`` to bypass it. The test
suite's book build and ``python -m driveline check`` point it to a new, empty
folder: every result is then computed from scratch, and only once, however
many chapters use it.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import inspect
import os
import pickle
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Iterator

from .paths import DATA_DIR, REPO_ROOT

__all__ = ["cached", "cache_dir", "key_for", "source_hash", "enabled"]

PACKAGE = Path(__file__).resolve().parent


def enabled() -> bool:
    """False when ``DRIVELINE_CACHE`` is set to 0 (or "no", "off", "false").

    Returns
    -------
    bool
        False when ``DRIVELINE_CACHE`` is set to 0 (or "no", "off", "false").
    """
    return os.environ.get("DRIVELINE_CACHE", "1").lower() not in ("0", "no", "off", "false")


def cache_dir() -> Path:
    """The cache's folder: ``.cache/studies/`` of the repository, or ``$DRIVELINE_CACHE_DIR``.

    Returns
    -------
    Path
        The folder (not created here).
    """
    return Path(os.environ.get("DRIVELINE_CACHE_DIR", REPO_ROOT / ".cache" / "studies"))


def source_hash() -> str:
    """Hash of the library's source (every module, subpackages included) and of the paper's data files.

    Returns
    -------
    str
        Hash of the library's source (every module, subpackages included) and of the paper's data files.
    """
    h = hashlib.sha256()
    files = sorted(PACKAGE.rglob("*.py")) + sorted((DATA_DIR / "paper").glob("*.toml"))
    for f in files:
        h.update(f"{f.parent.name}/{f.name}".encode())
        h.update(f.read_bytes())
    import numba
    import numpy
    import pandas
    import scipy

    for mod in (numpy, scipy, numba, pandas):
        h.update(f"{mod.__name__}={mod.__version__}".encode())
    return h.hexdigest()


def key_for(name: str, args: tuple, kwargs: dict) -> str:
    """The key of a study's result: its name, arguments, the library's source and the versions.

    Parameters
    ----------
    name : str
        The study's name.
    args : tuple
        Its positional arguments.
    kwargs : dict
        Its keyword arguments (defaults applied).

    Returns
    -------
    str
        32 hexadecimal digits of a SHA-256.
    """
    h = hashlib.sha256()
    h.update(name.encode())
    h.update(repr(args).encode())
    h.update(repr(sorted(kwargs.items())).encode())
    h.update(source_hash().encode())
    return h.hexdigest()[:32]


def _load(path: Path, key: str) -> tuple[bool, Any]:
    try:
        with open(path, "rb") as fh:
            stored_key, digest, payload = pickle.load(fh)
        if stored_key != key or hashlib.sha256(payload).hexdigest() != digest:
            return False, None
        return True, pickle.loads(payload)
    except Exception:  # corrupt, truncated, or written by another version: recompute
        return False, None


def _store(path: Path, key: str, value: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            pickle.dump((key, hashlib.sha256(payload).hexdigest(), payload), fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


#: the cache folder's log of computations: one line per entry computed (``name pid seconds``)
JOURNAL = "computed.log"


def _journal(path: Path, seconds: float) -> None:
    """Append the computation of the entry ``path`` to the folder's :data:`JOURNAL` (one short
    line, written at once: lines of several processes do not interleave)."""
    with open(path.parent / JOURNAL, "a") as fh:
        fh.write(f"{path.name} {os.getpid()} {seconds:.3f}\n")


def _canonical(arguments: dict[str, Any]) -> dict[str, Any]:
    """The arguments as the key sees them: ``params=None`` is the paper's parameters, which every study
    makes of it (``studies.paper_params``), so that ``study()`` and ``study(DrivelineParams.paper())``,
    a notebook's call and another study's, are one entry and one computation."""
    if "params" in arguments and arguments["params"] is None:
        from .params import DrivelineParams

        arguments["params"] = DrivelineParams.paper()
    return arguments


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """Hold the lock of the entry ``path`` (``path`` + ``.lock``, an exclusive ``flock``) for the block;
    without ``fcntl`` (not POSIX) the block runs unlocked."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def cached(fn: Callable) -> Callable:
    """Decorator: serve ``fn(*args, **kwargs)`` from the cache when the key matches.

    Parameters
    ----------
    fn : Callable
        A study function (its arguments must have a stable ``repr``).

    Returns
    -------
    Callable
        The function, served from the cache when its key matches.
    """

    sig = inspect.signature(fn)

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if not enabled():
            return fn(*args, **kwargs)
        # keyed on every argument's value, defaults included: f() and f(harmonics=6) are one entry
        bound = sig.bind(*args, **kwargs)
        bound.apply_defaults()
        key = key_for(f"{fn.__module__}.{fn.__qualname__}", (), _canonical(dict(bound.arguments)))
        path = cache_dir() / f"{fn.__name__}-{key}.pkl"
        ok, value = _load(path, key)
        if ok:
            return value
        with _locked(path):
            ok, value = _load(path, key)   # computed by another process while this one waited
            if ok:
                return value
            t0 = time.perf_counter()
            value = fn(*args, **kwargs)
            _store(path, key, value)
            _journal(path, time.perf_counter() - t0)
        return value

    wrapper.uncached = fn  # type: ignore[attr-defined]
    return wrapper
