"""Input checks shared by the whole library: one helper per kind, one message style.

Every message reads ``"<name> must be <what is valid>, got <value>"``, followed by
``"; <hint>"`` when there is something useful to pass instead, and every check
raises ``ValueError``. Parameters, models, systems and solvers all call these,
so a bad value reads the same wherever it is caught.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["fail", "real", "positive_float", "integer", "choice", "finite_array", "state"]


def fail(name: str, requirement: str, value: Any, hint: str = "") -> None:
    """Raise the library's ``ValueError`` for a bad value."""
    msg = f"{name} must be {requirement}, got {value!r}"
    raise ValueError(msg + (f"; {hint}" if hint else ""))


def real(
    name: str,
    value: Any,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    hint: str = "",
) -> float:
    """A finite real number (optionally > 0 or >= 0), returned as float."""
    what = "a positive number" if positive else ("a number >= 0" if nonnegative else "a finite number")
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        fail(name, what, value, hint)
    v = float(value)
    if not math.isfinite(v):
        fail(name, what, value, hint)
    if positive and not v > 0:
        fail(name, what, value, hint)
    if nonnegative and v < 0:
        fail(name, what, value, hint)
    return v


def positive_float(name: str, value: Any, hint: str = "") -> float:
    """A positive finite number given as anything ``float()`` accepts (a numpy scalar, a 0-d array)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        fail(name, "a positive number", value, hint)
    return real(name, v, positive=True, hint=hint)


def integer(
    name: str, value: Any, minimum: int | None = None, *, even: bool = False, hint: str = ""
) -> int:
    """An integer (numpy integers and integral floats are not accepted: pass an int)."""
    what = "an integer" if minimum is None else f"an integer >= {minimum}"
    if even:
        what = what.replace("an integer", "an even integer")
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        fail(name, what, value, hint)
    v = int(value)
    if minimum is not None and v < minimum:
        fail(name, what, value, hint)
    if even and v % 2:
        fail(name, what, value, hint)
    return v


def choice(name: str, value: Any, choices: Iterable[Any]) -> Any:
    """One of a fixed set of values."""
    options = tuple(choices)
    if value not in options:
        fail(name, "one of " + ", ".join(repr(c) for c in options), value)
    return value


def finite_array(name: str, value: ArrayLike, shape: tuple[int, ...] | None = None) -> NDArray[np.float64]:
    """A float array with finite entries (and the given shape, if any)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        fail(name, "an array of finite numbers", value)
    if shape is not None and arr.shape != shape:
        fail(name, f"an array of shape {shape}", f"an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        fail(name, "finite (no nan or inf)", "non-finite values")
    return arr


def state(name: str, value: ArrayLike, ndof: int, finite: bool = False) -> NDArray[np.float64]:
    """A state (displacements then velocities) of a system of ``ndof`` degrees of freedom: a new float
    array of shape (2 ndof,), with finite entries when ``finite``."""
    arr = np.array(value, dtype=float)
    if arr.shape != (2 * ndof,):
        fail(name, f"{2 * ndof} entries (displacements then velocities)", f"shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        fail(name, "finite (no nan or inf)", "non-finite values")
    return arr
