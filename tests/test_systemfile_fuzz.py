"""System files mutated at random: the loader raises the library's SystemFileError, naming the file, or
loads; never another exception.

Every valid system file of ``data/`` is parsed, mutated (a key or table dropped, renamed, retyped to
a string, an integer, a float, a bool, an array or a table, negated, made NaN or infinite, or
duplicated) one to three times, written back with the minimal TOML writer below, and loaded.
Derandomized: the same 500 examples on every run.
"""

from __future__ import annotations

import copy
import math
import random
import re
import tempfile
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

import driveline as dl
from driveline.systemfile import SystemFileError, SystemFileWarning, load_system

# hypothesis keeps what it learns in a folder: a temporary one, not the working tree
_TMP = Path(tempfile.mkdtemp(prefix="driveline-fuzz-"))
set_hypothesis_home_dir(str(_TMP / ".hypothesis"))

FILES = [dl.REPO_ROOT / "data" / "paper" / "driveline.toml",
         *sorted((dl.REPO_ROOT / "data" / "examples").glob("*.toml"))]
DOCS = {f.name: tomllib.loads(f.read_text()) for f in FILES}


# -- a minimal TOML writer -------------------------------------------------------------------------
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else _string(k)


def _string(s: str) -> str:
    out = []
    for c in s:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def dumps(doc: dict, prefix: tuple[str, ...] = ()) -> str:
    """TOML text of a dict: plain keys first, then sub-tables ``[a.b]``, then arrays of tables ``[[a.b]]``."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in doc.items() if not isinstance(v, dict) and not _is_table_array(v)]
    for k, v in doc.items():
        if isinstance(v, dict):
            path = ".".join(_key(p) for p in (*prefix, k))
            lines += ["", f"[{path}]", dumps(v, (*prefix, k))]
    for k, v in doc.items():
        if _is_table_array(v):
            path = ".".join(_key(p) for p in (*prefix, k))
            for item in v:
                lines += ["", f"[[{path}]]", dumps(item, (*prefix, k))]
    return "\n".join(lines)


def test_the_writer_gives_back_every_file():
    for name, doc in DOCS.items():
        assert tomllib.loads(dumps(doc)) == doc, name


# -- mutations ---------------------------------------------------------------------------------------
def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key of every table and every element of every array, as paths from the top."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


def _parent(doc: Any, path: tuple) -> Any:
    for p in path[:-1]:
        doc = doc[p]
    return doc


_text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=6)
_scalar = st.one_of(_text, st.integers(-2**63, 2**63 - 1), st.floats(), st.booleans())
RETYPED = {
    "string": st.one_of(_text, st.sampled_from(["", "ground", "exact", "III", "flywheel", "1e-4", "nan"])),
    "int": st.one_of(st.integers(-2**63, 2**63 - 1), st.sampled_from([0, 1, -1, 2, 20, 7])),
    "float": st.one_of(st.floats(), st.sampled_from([0.0, -0.0, 1e-300, 1e300, 5e-324, 1.7976931348623157e308])),
    "bool": st.booleans(),
    "array": st.lists(_scalar, max_size=3),
    "table": st.dictionaries(st.sampled_from(["name", "at", "x", "order", "amplitude_N_m"]), _scalar, max_size=2),
}
NAMES = sorted({k for doc in DOCS.values() for p in _paths(doc) for k in p if isinstance(k, str)}
               | {"spring", "inertias", "Name", ""})


@st.composite
def mutated(draw) -> tuple[str, dict, list[str]]:
    name = draw(st.sampled_from(sorted(DOCS)))
    doc = copy.deepcopy(DOCS[name])
    log, dup_line = [], False
    # the key to mutate, uniformly among all (hypothesis' own choices prefer the first one)
    rnd = random.Random(draw(st.integers(0, 2**32 - 1)))
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        if not paths:
            break
        path = rnd.choice(paths)
        parent, last = _parent(doc, path), path[-1]
        op = draw(st.sampled_from(["drop", "rename", "retype", "negate", "nonfinite", "duplicate"]))
        log.append(f"{op} {path}")
        if op == "drop":
            del parent[last]
        elif op == "rename":
            if isinstance(parent, dict):
                new = draw(st.one_of(st.sampled_from(NAMES), _text.filter(bool)))
                parent[new] = parent.pop(last)
            else:                                     # an element of an array: move it
                parent.insert(0, parent.pop(last))
        elif op == "retype":
            parent[last] = draw(RETYPED[draw(st.sampled_from(sorted(RETYPED)))])
        elif op == "negate":
            v = parent[last]
            if isinstance(v, bool):
                parent[last] = not v
            elif isinstance(v, (int, float)):
                parent[last] = -v
            elif isinstance(v, str):
                parent[last] = "-" + v
            elif isinstance(v, list):
                parent[last] = [-x if isinstance(x, (int, float)) and not isinstance(x, bool) else x for x in v]
        elif op == "nonfinite":
            parent[last] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        elif isinstance(parent, list):                # duplicate a table of an array of tables (or a value)
            parent.insert(last, copy.deepcopy(parent[last]))
        else:                                         # a key twice in one table: not TOML
            dup_line = True
    text = dumps(doc)
    if dup_line:
        lines = text.splitlines()
        keyed = [i for i, line in enumerate(lines) if " = " in line and not line.startswith("[")]
        if keyed:
            i = rnd.choice(keyed)
            lines.insert(i + 1, lines[i])
            text = "\n".join(lines)
            log.append(f"line {i + 1} twice")
    return name, text, log



@pytest.mark.slow
@settings(max_examples=500, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated())
def test_a_mutated_system_file_gives_a_system_file_error_or_loads(case):
    name, text, log = case
    f = _TMP / name
    f.write_text(text, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SystemFileWarning)
        warnings.simplefilter("error")                # a numerical warning would reach the user's terminal
        try:
            load_system(f)
        except SystemFileError as exc:
            assert str(exc).startswith(f"{f}: "), (log, str(exc))
            assert "\n" not in str(exc).rstrip("\n") or "not valid TOML" in str(exc), (log, str(exc))
        except Exception as exc:                      # noqa: BLE001 - what the test is about
            pytest.fail(f"{type(exc).__name__}: {exc} after {log} of {name}")


# -- values scaled by any power of ten ----------------------------------------------------------------
def _numbers(doc: dict) -> list[tuple]:
    return [p for p in _paths(doc) if isinstance(_parent(doc, p)[p[-1]], float)]


@settings(max_examples=200, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.sampled_from(sorted(DOCS)),
       st.lists(st.tuples(st.integers(0, 10**6), st.floats(-300.0, 300.0)), min_size=1, max_size=3))
def test_a_value_scaled_by_any_power_of_ten_is_refused_at_its_key_or_builds_a_finite_system(name, scalings):
    """A number of a valid file times 10^e (e in -300..300, one to three of them): either a one-line
    SystemFileError that names a key (or a physical check of the whole), raised without a numerical
    warning, or a system whose scales, frequencies and linear response are finite."""
    doc = copy.deepcopy(DOCS[name])
    numbers = _numbers(doc)
    log = []
    for i, e in scalings:
        path = numbers[i % len(numbers)]
        parent = _parent(doc, path)
        parent[path[-1]] = parent[path[-1]] * 10.0 ** e
        log.append(f"{path} * 1e{e:+.1f}")
    f = _TMP / f"scaled_{name}"
    f.write_text(dumps(doc), encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SystemFileWarning)
        warnings.simplefilter("error")
        try:
            s = load_system(f)
        except SystemFileError as exc:
            msg = str(exc)
            assert msg.startswith(f"{f}: ") and "\n" not in msg, (log, msg)
            assert ", key '" in msg or msg.startswith(f"{f}: the mean load must be"), (log, msg)
            return
        for v in (s.x_scale, s.natural_frequencies(), s.linear_amplitude(), s.x_ref, s.M, s.C, s.K):
            assert np.all(np.isfinite(v)), log
