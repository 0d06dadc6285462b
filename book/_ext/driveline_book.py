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

The build's times
    ``.. driveline-build-times::`` (on the design page) is a table of this
    build: each chapter's study as ``python -m driveline compute`` timed it
    (``book_timing.csv`` of the results folder, written before the build) and
    its notebook's run time in the build (myst-nb's execution data). The table
    is made when the pages are written, after every notebook has run.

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

import pandas as pd
from docutils import nodes
from sphinx.application import Sphinx
from sphinx.transforms.post_transforms import SphinxPostTransform
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

from driveline.paths import results_dir
from driveline.prefetch import TIMING_FILE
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


class BuildTimesNode(nodes.General, nodes.Element):
    """Where the build's times go (replaced when the page is written)."""


class BuildTimes(SphinxDirective):
    """``.. driveline-build-times::``: the placeholder of the build's table of times."""

    def run(self) -> list[nodes.Node]:
        from myst_nb.sphinx_ import NbMetadataCollector

        # myst-nb's own marker: rewrite this page when a notebook's execution data change
        NbMetadataCollector.set_doc_data(self.env, self.env.docname, "has_exec_table", True)
        return [BuildTimesNode()]


def _row(cells: list[str]) -> nodes.row:
    row = nodes.row()
    for c in cells:
        row += nodes.entry("", nodes.paragraph(text=c))
    return row


def build_times_table(runtimes: dict[str, float | None], studies: pd.DataFrame | None) -> nodes.table:
    """The table: chapter, its study's seconds in the compute step, its notebook's seconds in the build.

    ``runtimes``: notebook (file stem) -> seconds or None; ``studies``: the
    compute step's table (``chapter``, ``seconds``; a row ``all studies
    (wall)``), or None when the build had no compute step.
    """
    study = {} if studies is None else dict(zip(studies["chapter"], studies["seconds"]))
    header = ["chapter", "notebook", "study in the compute step [s]", "notebook in the build [s]"]
    # (the compute step's time of a study a notebook computed first is its wait and read)
    table = nodes.table(classes=["colwidths-auto", "driveline-build-times"])
    group = nodes.tgroup(cols=len(header))
    table += group
    for _ in header:
        group += nodes.colspec(colwidth=25)
    head = nodes.thead()
    head += _row(header)
    group += head
    body = nodes.tbody()

    def fmt(v: float | None) -> str:
        return "-" if v is None or pd.isna(v) else f"{v:.0f}"

    total_nb = 0.0
    for c in REGISTRY:
        rt = runtimes.get(c.notebook)
        total_nb += rt or 0.0
        body += _row([c.name, c.notebook, fmt(study.get(c.name)), fmt(rt)])
    body += _row(["all", "", fmt(study.get("all studies (wall)")) + " (wall)" if study else "-",
                  f"{total_nb:.0f} (sum)"])
    group += body
    return table


class BuildTimesTransform(SphinxPostTransform):
    """Fill the build's table once every notebook has run."""

    default_priority = 8

    def run(self, **kwargs) -> None:
        from myst_nb.sphinx_ import NbMetadataCollector

        data = NbMetadataCollector.get_doc_data(self.env)
        runtimes = {name: (d.get("exec_data") or {}).get("runtime") for name, d in data.items()}
        path = results_dir() / TIMING_FILE
        studies = pd.read_csv(path) if path.exists() else None
        for node in list(self.document.findall(BuildTimesNode)):
            node.replace_self(build_times_table(runtimes, studies))


def setup_api(app: Sphinx) -> None:
    app.add_directive("driveline-module", _api_directive())


def setup(app: Sphinx) -> dict:
    app.connect("doctree-resolved", add_downloads)
    app.connect("build-finished", copy_results)
    setup_api(app)
    app.add_node(BuildTimesNode)
    app.add_directive("driveline-build-times", BuildTimes)
    app.add_post_transform(BuildTimesTransform)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
