"""The book's own Sphinx extension: each chapter's results files served and linked; the API reference.

Downloads
    Every chapter of :data:`driveline.studies.REGISTRY` ends with a section
    "The numbers behind this chapter", generated from the registry: a link to
    each of its results files (:attr:`driveline.studies.Chapter.result_files`).
    The report page gets the list of every chapter's claims file. When the
    build is done, the results folder the notebooks wrote
    (:func:`driveline.paths.results_dir`: ``data/results/``, or
    ``$DRIVELINE_RESULTS_DIR`` in the test build) is copied into the site's
    ``results/``; a linked file that is not there is a build warning (an error
    in the book's strict build), so a link never points nowhere.

API reference
    ``.. driveline-module:: driveline.hbm`` documents a module: its
    docstring, then every public name (its ``__all__``) that it is the home
    of (:func:`home`: where a class or function is defined, or the most
    specific public module listing it), then links to the names it
    re-exports. So every public name of every module is documented exactly
    once, and the pages follow the library when names are added.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util import logging

from driveline.paths import results_dir
from driveline.studies import REGISTRY

logger = logging.getLogger(__name__)

#: the site's folder of results files
SITE_FOLDER = "results"

#: the page that links every chapter's claims file
REPORT = "report"


def _links(files: list[tuple[str, str]]) -> nodes.bullet_list:
    """A list of links to results files: (file name, what it holds)."""
    items = nodes.bullet_list(classes=["driveline-downloads"])
    for fname, what in files:
        ref = nodes.reference("", fname, refuri=f"{SITE_FOLDER}/{fname}", classes=["driveline-download"])
        ref["download"] = fname
        para = nodes.paragraph("", "", nodes.literal("", "", ref), nodes.Text(f": {what}" if what else ""))
        items += nodes.list_item("", para)
    return items


def _section(docname: str, title: str, text: str, files: list[tuple[str, str]]) -> nodes.section:
    sec = nodes.section(ids=[f"{docname}-downloads"], names=[f"{docname}-downloads"])
    sec += nodes.title("", title)
    sec += nodes.paragraph("", text)
    sec += _links(files)
    return sec


def _what(key: str) -> str:
    return {"claims": "the paper's statements and our verdicts on them",
            "timing": "the time of each computation in this build (not part of the regression check)"}.get(key, "")


def linked_files(docname: str) -> list[str]:
    """The results files the page ``docname`` links (empty for a page without results)."""
    if docname == REPORT:
        return [f"{c.name}_claims.csv" for c in REGISTRY]
    return [f for c in REGISTRY if c.notebook == docname for f in c.result_files]


def add_downloads(app: Sphinx, doctree: nodes.document, docname: str) -> None:
    """Append the links to a chapter's results files (or, on the report, to every claims file)."""
    top = next(iter(doctree.findall(nodes.section)), None)
    if top is None:
        return
    if docname == REPORT:
        files = [(f"{c.name}_claims.csv", f"{c.paper}: {c.title}") for c in REGISTRY]
        top += _section(docname, "The claims files", "Every chapter's verdicts as it wrote them (CSV):", files)
        return
    chapters = [c for c in REGISTRY if c.notebook == docname]
    if not chapters:
        return
    files = [(f, _what(f[len(c.name) + 1:-len(".csv")])) for c in chapters for f in c.result_files]
    top += _section(docname, "The numbers behind this chapter",
                    "The tables this chapter's notebook wrote (CSV, SI units, the unit in each column's name):",
                    files)


def copy_results(app: Sphinx, exception: Exception | None) -> None:
    """Copy the results folder into the site; warn about every linked file that is not there."""
    if exception is not None or app.builder.format != "html":
        return
    src = results_dir()
    dest = Path(app.outdir) / SITE_FOLDER
    dest.mkdir(parents=True, exist_ok=True)
    for f in sorted(src.glob("*.csv")):
        shutil.copy2(f, dest / f.name)
    for docname in sorted(app.env.found_docs):
        for fname in linked_files(docname):
            if not (dest / fname).exists():
                logger.warning(f"{docname} links {SITE_FOLDER}/{fname}, which the build did not write to {src}",
                               location=docname)




# --------------------------------------------------------------------------
# the API reference: every public name, documented once, where it lives
# --------------------------------------------------------------------------
def public_modules() -> list[str]:
    """The package's public modules: ``driveline`` and every module without an underscore in its path."""
    import pkgutil

    import driveline

    out = ["driveline"]
    for m in pkgutil.walk_packages(driveline.__path__, "driveline."):
        if m.name != "driveline.__main__" and not any(p.startswith("_") for p in m.name.split(".")[1:]):
            out.append(m.name)
    return out


def public_names(module: str) -> list[str]:
    """A module's public names: its ``__all__``, or (without one) the names it defines without an underscore."""
    import importlib

    mod = importlib.import_module(module)
    names = getattr(mod, "__all__", None)
    if names is not None:
        return list(names)
    return [n for n, o in vars(mod).items() if not n.startswith("_") and getattr(o, "__module__", None) == module]


def home(module: str, name: str) -> str:
    """The module whose page documents ``module.name``.

    A class or function is documented in the module that defines it
    (``__module__``) when that module is public and lists it; an object of a private
    module (``studies._base``, ``plotting._style``) and a constant are
    documented in the most specific public module that lists it in its
    ``__all__``.
    """
    import importlib
    import inspect

    obj = getattr(importlib.import_module(module), name)
    mods = public_modules()
    own = getattr(obj, "__module__", None) if (inspect.isclass(obj) or inspect.isroutine(obj)
                                                or callable(obj)) else None
    if own in mods and name in public_names(own):
        return own
    listing = [m for m in mods if name in public_names(m) and getattr(importlib.import_module(m), name, None) is obj]
    return max(listing, key=len) if listing else module


def api_objects() -> dict[tuple[str, str], object]:
    """Every public object of the package (modules left out) once: (home module, name) -> object."""
    import importlib
    import inspect

    out = {}
    for m in public_modules():
        mod = importlib.import_module(m)
        for n in public_names(m):
            obj = getattr(mod, n)
            if not inspect.ismodule(obj):
                out[(home(m, n), n)] = obj
    return out


def _directives(module: str) -> list[str]:
    """The reST that documents a module: its docstring, the names it is home to, the ones it re-exports."""
    import importlib
    import inspect

    mod = importlib.import_module(module)
    lines = [f".. automodule:: {module}", "   :no-members:", ""]
    again, submodules = [], []
    for n in public_names(module):
        obj = getattr(mod, n)
        if inspect.ismodule(obj):
            submodules.append(obj.__name__)
            continue
        where = home(module, n)
        if where != module:
            again.append((n, where))
            continue
        if inspect.isclass(obj):
            lines += [f".. autoclass:: {module}.{n}", "   :members:", ""]
        elif callable(obj):
            lines += [f".. autofunction:: {module}.{n}", ""]
        else:
            lines += [f".. autodata:: {module}.{n}", "   :no-value:", ""]
    if again or submodules:
        lines += [f"Also in ``{module}``:", ""]
        lines += [f"- ``{s.rsplit('.', 1)[-1]}``: the module :py:mod:`{s}`" for s in submodules]
        lines += [""]
        # a name re-exported here is a target too (so ``driveline.hbm.solve`` resolves), pointing home
        for n, where in again:
            obj = getattr(mod, n)
            kind = "class" if inspect.isclass(obj) else "function" if callable(obj) else "data"
            lines += [f".. py:{kind}:: {n}", f"   :module: {module}", "   :no-index-entry:", "",
                      f"   The same as :py:obj:`{where}.{n}`.", ""]
    return lines


def _api_directive():
    from docutils.parsers.rst import Directive, Parser
    from docutils.utils import new_document

    class DrivelineModule(Directive):
        """``driveline-module``: a module's docstring and every public name it is home to (reST, whatever
        the page's own markup: docstrings are reST)."""

        required_arguments = 1

        def run(self):
            module = self.arguments[0]
            title = f"``{module}``"
            text = "\n".join([title, "=" * len(title), "", *_directives(module)])
            doc = new_document(f"<driveline-module {module}>", self.state.document.settings)
            Parser().parse(text, doc)
            return list(doc.children)

    return DrivelineModule


def setup_api(app: Sphinx) -> None:
    app.add_directive("driveline-module", _api_directive())


def setup(app: Sphinx) -> dict:
    app.connect("doctree-resolved", add_downloads)
    app.connect("build-finished", copy_results)
    setup_api(app)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
