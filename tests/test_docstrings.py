"""Every public function and class has a numpydoc docstring: Parameters when it takes arguments,
Returns when it returns something.

"Public" is what the API reference documents: every name of every public
module's ``__all__`` (or, without one, the names it defines without an
underscore), each object once, at its home (``book/_ext/driveline_book.py``).
Rules:

* a function or method taking arguments other than ``self`` / ``cls`` needs
  a Parameters section; one returning something (a return annotation other
  than None, or, without one, a ``return <value>`` in its source) needs a
  Returns section (Yields for a generator);
* a class whose constructor takes arguments needs a Parameters section, or,
  for a dataclass, whose fields are its parameters and its attributes at
  once, an Attributes section; enumerations, protocols and exceptions
  without a constructor of their own are documented by their docstring alone.

Methods are documented in the reference with their classes but not checked
here (the issue asks it of the public functions and classes).
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import inspect
import sys
import textwrap

import pytest
from numpydoc.docscrape import NumpyDocString

from driveline import REPO_ROOT

sys.path.insert(0, str(REPO_ROOT / "book" / "_ext"))
from driveline_book import api_objects  # noqa: E402

OBJECTS = api_objects()


def _arguments(fn) -> list[str]:
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return []
    return [p for p in params if p not in ("self", "cls")]


def _returns_something(fn) -> bool:
    fn = inspect.unwrap(fn)
    try:
        ann = inspect.signature(fn).return_annotation
    except (TypeError, ValueError):
        return False
    if ann is not inspect.Signature.empty:
        return ann not in (None, type(None), "None", "NoReturn", "Never")
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    except (OSError, TypeError, SyntaxError):
        return False
    body = tree.body[0]
    inner = {id(n) for d in ast.walk(body) if d is not body and isinstance(d, (ast.FunctionDef, ast.Lambda,
                                                                                  ast.AsyncFunctionDef))
             for n in ast.walk(d)}
    return any(isinstance(n, ast.Return) and n.value is not None and id(n) not in inner
               and not (isinstance(n.value, ast.Constant) and n.value.value is None) for n in ast.walk(body))


def _generator(fn) -> bool:
    return inspect.isgeneratorfunction(inspect.unwrap(fn))


def _doc(obj) -> NumpyDocString | None:
    doc = inspect.getdoc(obj)
    return NumpyDocString(doc) if doc else None


def function_problems(fn, what: str) -> list[str]:
    """What the docstring of a function lacks."""
    d = _doc(fn)
    if d is None:
        return [f"{what}: no docstring"]
    out = []
    if _arguments(fn) and not d["Parameters"]:
        out.append(f"{what}: no Parameters section (takes {', '.join(_arguments(fn))})")
    if _generator(fn):
        if not d["Yields"]:
            out.append(f"{what}: no Yields section")
    elif _returns_something(fn) and not d["Returns"]:
        out.append(f"{what}: no Returns section")
    return out


def class_problems(cls, what: str) -> list[str]:
    """What the docstring of a class lacks."""
    d = _doc(cls)
    if d is None:
        return [f"{what}: no docstring"]
    out = []
    plain = (issubclass(cls, enum.Enum) or getattr(cls, "_is_protocol", False)
             or (issubclass(cls, BaseException) and "__init__" not in vars(cls)))
    if not plain and _arguments(cls) and not d["Parameters"] and not (dataclasses.is_dataclass(cls)
                                                                       and d["Attributes"]):
        out.append(f"{what}: no Parameters section (its constructor takes {', '.join(_arguments(cls))})")
    return out


CASES = sorted((f"{m}.{n}", obj) for (m, n), obj in OBJECTS.items() if inspect.isclass(obj) or callable(obj))


def test_the_reference_covers_every_public_module():
    """Each public module is documented by one driveline-module directive of the API pages."""
    import re

    from driveline_book import public_modules

    named = []
    for page in sorted((REPO_ROOT / "book").glob("api_*.md")):
        named += re.findall(r"^```\{driveline-module\}\s+(\S+)", page.read_text(), flags=re.M)
    assert sorted(named) == sorted(set(named)), "a module documented twice"
    assert set(named) == set(public_modules())


@pytest.mark.parametrize(("what", "obj"), CASES, ids=[w for w, _ in CASES])
def test_every_public_function_and_class_has_parameters_and_returns(what, obj):
    problems = class_problems(obj, what) if inspect.isclass(obj) else function_problems(obj, what)
    assert not problems, "\n".join(problems)
