"""The reproduction report: every checkable statement of the paper in one table.

Generated from ``data/paper/claims.toml`` (what the paper says) and the
``data/results/*_claims.csv`` that the chapters write (what we found), so it
cannot go stale: a claim that no chapter checks shows as "not checked".
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import yaml

from ._paths import DATA_DIR, REPO_ROOT
from .claims import load_claims

__all__ = ["CHAPTERS", "chapter_of", "reproduction_table", "styled", "figure_table"]

BOOK = REPO_ROOT / "book"

#: results name -> (book chapter, what it reproduces, library entry point, test module)
CHAPTERS: dict[str, tuple[str, str, str, str]] = {
    "model": ("model", "Eq. (1), Tables 1-2, Eq. (3), omega_N", "studies.model_summary", "tests/test_system.py"),
    "fig02": ("fig02_mesh_force", "Fig. 2b", "studies.fig02_mesh_force", "tests/test_smoothing.py"),
    "fig03": ("fig03_unit_steps", "Fig. 3", "studies.fig03_unit_steps", "tests/test_smoothing.py"),
    "fig04": ("fig04_model3_order", "Fig. 4", "studies.fig04_model3_order", "tests/test_smoothing.py"),
    "fig05": ("fig05_model3_eps2", "Fig. 5", "studies.fig05_model3_eps2", "tests/test_smoothing.py"),
    "fig06": ("fig06_model_comparison", "Fig. 6", "studies.fig06_model_comparison", "tests/test_smoothing.py"),
    "fig07": ("fig07_hbm_models", "Fig. 7", "studies.fig07_model_sweeps", "tests/test_hbm.py"),
    "fig13": ("fig13_eps2_effect", "Fig. 13", "studies.fig13_eps2_effect", "tests/test_hbm.py"),
    "ns_accuracy": ("ns_method", "NS accuracy", "studies.ns_accuracy", "tests/test_ns.py"),
    "fig08": ("fig08_hbm_vs_ns", "Fig. 8", "studies.fig08_hbm_vs_ns", "tests/test_ns.py"),
    "fig09": ("fig09_time_histories", "Fig. 9", "studies.fig09_time_histories", "tests/test_ns.py"),
    "fig10": ("fig10_mesh_force", "Fig. 10", "studies.fig10_mesh_force", "tests/test_ns.py"),
    "fig11": ("fig11_spectra_delta2", "Fig. 11", "studies.fig11_spectra_delta2", "tests/test_ns.py"),
    "fig12": ("fig12_spectra_force", "Fig. 12", "studies.fig12_spectra_force", "tests/test_ns.py"),
    "table3": ("table3_feasibility", "Table 3", "studies.table3_feasibility", "tests/test_studies.py"),
    "table4": ("table4_min_eps2", "Table 4", "studies.table4_min_eps2", "tests/test_studies.py"),
    "fig14": ("fig14_eps2_accuracy", "Fig. 14", "studies.fig14_eps2_accuracy", "tests/test_studies.py"),
}


def chapter_of(name: str) -> str:
    """Book chapter (file stem) of a results name such as ``"fig07"``."""
    if name not in CHAPTERS:
        raise ValueError(f"unknown result {name!r}; known: {sorted(CHAPTERS)}")
    return CHAPTERS[name][0]


def reproduction_table(results: str | Path | None = None) -> pd.DataFrame:
    """One row per claim of ``claims.toml``, with our verdict and the chapter that explains it.

    Columns: ``statement``, ``where``, ``paper``, ``ours``, ``tolerance``,
    ``status`` (reproduced / differs / not reproducible / not checked),
    ``chapter`` (file stem in ``book/``).
    """
    # the committed reference, which the regeneration check keeps equal to what
    # the chapters compute (the report may run before them in a build)
    folder = Path(results) if results is not None else DATA_DIR / "results"
    verdicts = {}
    for f in sorted(folder.glob("*_claims.csv")):
        name = f.name[: -len("_claims.csv")]
        df = pd.read_csv(f, keep_default_na=False)
        for r in df.to_dict("records"):
            verdicts[r["claim"]] = (r, name)
    rows = []
    for cid, c in load_claims().items():
        if cid in verdicts:
            r, name = verdicts[cid]
            rows.append({"statement": c.statement, "where": c.where, "paper": r["paper"], "ours": r["ours"],
                         "tolerance": r["tolerance"], "status": r["status"],
                         "chapter": CHAPTERS.get(name, (name,))[0]})
        else:
            rows.append({"statement": c.statement, "where": c.where, "paper": str(c.paper_value),
                         "ours": "", "tolerance": c.tolerance_text(), "status": "not checked",
                         "chapter": ""})
    return pd.DataFrame(rows)


def styled(table: pd.DataFrame):
    """The report as HTML: status coloured, each row linked to its chapter."""
    colours = {"reproduced": "#d4edda", "differs": "#f8d7da", "not reproducible": "#fff3cd",
               "not checked": "#e2e3e5"}
    t = table.copy()
    import html

    for col in ("statement", "where", "paper", "ours", "tolerance"):
        t[col] = t[col].astype(str).map(html.escape)
    label = {v[0]: v[1] for v in CHAPTERS.values()}
    t["chapter"] = t["chapter"].map(lambda c: f'<a href="{c}.html">{label.get(c, c)}</a>' if c else "")
    return (t.style.hide(axis="index")
            .map(lambda s: f"background-color: {colours.get(s, '')}", subset=["status"]))


def figure_table() -> pd.DataFrame:
    """Every figure and table: chapter notebook, library function, results files, test."""
    toc = yaml.safe_load((BOOK / "_toc.yml").read_text())
    in_toc = {ch["file"] for part in toc["parts"] for ch in part["chapters"]}
    rows = []
    for name, (chapter, what, func, test) in CHAPTERS.items():
        rows.append({"paper": what, "notebook": f"book/{chapter}.ipynb", "library": func,
                     "results": f"data/results/{name}_*.csv", "test": test,
                     "in_book": chapter in in_toc})
    return pd.DataFrame(rows)
