"""The book: every notebook executes, the site builds, the results regenerate.

The build runs with ``DRIVELINE_RESULTS_DIR`` pointing to a temporary folder,
so the notebooks' results can be compared with the committed
``data/results/`` without overwriting them.
"""

import os
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from hang import HANG_S
from prose_math import is_prose, running_words

from driveline import REPO_ROOT
from driveline.prefetch import build_book
from driveline.regression import compare_dirs
from driveline.studies import REGISTRY

pytestmark = pytest.mark.book

BOOK = REPO_ROOT / "book"


def _toc_files() -> list[str]:
    toc = yaml.safe_load((BOOK / "_toc.yml").read_text())
    files = [toc["root"]]
    for part in toc["parts"]:
        files += [ch["file"] for ch in part["chapters"]]
    return files


def _build(src: Path, out: Path, results: Path) -> subprocess.CompletedProcess:
    # results to a folder of their own; the studies' cache in a new, empty folder, so that
    # every result is computed from scratch once and shared by the chapters that use it. As
    # `make book` does, the studies are computed beside the build (python -m driveline compute,
    # several at once), whose notebooks read them back, wait for them, or compute them first
    env = dict(os.environ, DRIVELINE_RESULTS_DIR=str(results), DRIVELINE_CACHE="1",
               DRIVELINE_CACHE_DIR=str(results.parent / "cache"))
    # no time limit: a busy machine builds slowly, not wrongly (CI's own limit is the backstop of a hang)
    return build_book(src, out, env, capture=True, timeout=None)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("book")
    res = _build(BOOK, tmp / "out", tmp / "results")
    assert res.returncode == 0, f"book build failed:\n{res.stdout[-5000:]}\n{res.stderr[-5000:]}"
    return tmp


def test_the_build_computes_every_study_once(built):
    # the compute step and the notebooks share the cache: each entry is computed by one process,
    # once (the lock), and every chapter's study is among them
    from driveline.cache import JOURNAL

    lines = (built / "cache" / JOURNAL).read_text().split()
    names = lines[0::3]
    twice = sorted({n for n in names if names.count(n) > 1})
    assert not twice, f"computed more than once: {twice}"
    studies = {n.rsplit("-", 1)[0] for n in names}
    assert {c.study.__name__ for c in REGISTRY} <= studies, sorted({c.study.__name__ for c in REGISTRY} - studies)


def test_every_notebook_is_in_the_toc_and_stored_without_outputs():
    import json

    listed = set(_toc_files())
    for nb in BOOK.glob("*.ipynb"):
        assert nb.stem in listed, f"{nb.name} is not in _toc.yml, so the build would skip it"
        cells = json.loads(nb.read_text())["cells"]
        for c in cells:
            if c["cell_type"] == "code":
                assert not c.get("outputs") and not c.get("execution_count"), f"{nb.name} has outputs"


def test_every_chapter_is_built_without_errors(built):
    html = built / "out" / "_build" / "html"
    for name in _toc_files():
        page = html / f"{name}.html"
        assert page.exists(), f"{page.name} missing"
        text = page.read_text()
        # myst-nb renders an error output as "output traceback", warnings as "output stderr"
        for marker in ("output traceback", "output stderr", "output error"):
            assert marker not in text, f"{page.name} shows an {marker!r} cell"


def test_figure_chapters_show_a_figure_and_a_claims_table(built):
    html = built / "out" / "_build" / "html"
    for name in _toc_files():
        if not name.startswith("fig"):
            continue
        text = (html / f"{name}.html").read_text()
        assert "<img" in text, f"{name}: no figure"
        if name != "fig02_mesh_force":
            assert "reproduced" in text or "differs" in text, f"{name}: no claims table"


def test_the_design_page_shows_this_builds_times(built):
    # one row per chapter, with its study's time from the compute step and its notebook's from the build
    from bs4 import BeautifulSoup

    page = BeautifulSoup((built / "out" / "_build" / "html" / "design.html").read_text(), "html.parser")
    table = page.find("table", class_="driveline-build-times")
    assert table is not None, "the design page has no table of the build's times"
    rows = [[td.get_text(strip=True) for td in tr.find_all(["td", "th"])] for tr in table.find_all("tr")]
    body = {r[0]: r for r in rows[1:]}
    assert set(body) == {c.name for c in REGISTRY} | {"all"}, sorted(body)
    for c in REGISTRY:
        _, notebook, study, run = body[c.name]
        assert notebook == c.notebook and study.isdigit() and run.isdigit(), body[c.name]
    assert body["all"][2].endswith("(wall)") and body["all"][3].endswith("(sum)")


def test_every_drawing_passes_the_figure_check_on_the_build(built):
    """The figure check (tests/test_figures.py) on this build's results, its own timings included."""
    from test_figures import CASES, check_chapter

    problems = [p for c, d in CASES for p in check_chapter(c, d, built / "results")]
    assert not problems, "\n".join(problems)


def test_the_site_serves_every_linked_results_file(built):
    html = built / "out" / "_build" / "html"
    for c in REGISTRY:
        for f in c.result_files:
            assert (html / "results" / f).exists(), f"{c.notebook}: results/{f} is not in the site"


def test_results_regenerate_to_the_committed_reference(built):
    diffs = compare_dirs(built / "results", REPO_ROOT / "data" / "results")
    assert not diffs, "\n".join(f"{k}: {v}" for k, v in diffs.items())


# --------------------------------------------------------------------------
# the site as a reader sees it: headless Chromium
# --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    missing = [c for c in ("chromium", "chromedriver") if not shutil.which(c)]
    assert not missing, f"{missing} not found: run `make chromium` (the README's `make test` does)"
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which("chromium")
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1280,1600",
                 f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=opts)
    driver.set_page_load_timeout(HANG_S)
    driver.set_script_timeout(HANG_S)
    yield driver
    driver.quit()


# resolves with the number of typeset formulas, or -1 when MathJax did not load
MATHJAX_DONE = """
const done = arguments[arguments.length - 1];
if (!window.MathJax || !MathJax.startup || !MathJax.startup.promise) { done(-1); return; }
MathJax.startup.promise.then(() => done(document.querySelectorAll('mjx-container').length), () => done(-2));
"""
# TeX delimiters left in the visible text of the page, navigation included (code cells and their
# outputs may hold them literally); a title with a formula would show raw in the sidebar of a page
# without formulas, where no MathJax is loaded
RAW_TEX = r"""
const c = document.body.cloneNode(true);
c.querySelectorAll('pre, code, script, style, mjx-container, .cell_input, .cell_output').forEach(e => e.remove());
const t = c.textContent;
return ['\\(', '\\)', '\\[', '\\]', '$$'].filter(s => t.includes(s));
"""
# the TeX source of every formula MathJax typeset on the page (null when MathJax did not load)
MATH_SOURCES = """
const done = arguments[arguments.length - 1];
if (!window.MathJax || !MathJax.startup || !MathJax.startup.promise) { done(null); return; }
MathJax.startup.promise.then(() => done(MathJax.startup.document.getMathItemsWithin(document.body).map(m => m.math)),
                             () => done(null));
"""
# the code cells' lines that do not fit their box: [scroll width, box width, the widest line]
SCROLLING_CODE = """
return Array.from(document.querySelectorAll('.cell_input pre')).filter(p => p.scrollWidth > p.clientWidth + 1)
  .map(p => { const lines = p.textContent.split('\\n'); const w = Math.max(...lines.map(l => l.length));
              return [p.scrollWidth, p.clientWidth, lines.find(l => l.length === w)]; });
"""
# the href of every link of the page
LINKS = "return Array.from(document.links).map(a => a.getAttribute('href'))"
# the content column's width, and [src, natural width, rendered width] of every figure (2x PNGs)
FIGURE_WIDTHS = """
const a = document.querySelector('article.bd-article');
const figs = Array.from(a.querySelectorAll('.cell_output img')).map(
    i => [i.getAttribute('src'), i.naturalWidth, i.getBoundingClientRect().width]);
return [a.clientWidth, figs];
"""


@pytest.fixture(scope="module")
def pages(built, browser):
    """Every page of the site opened once in the browser, and what the tests below read of it.

    Per page (by its name in the table of contents): its images ``[src, complete, natural width]``,
    the count of error cells, its links (resolved and as written), the formulas typeset (after
    MathJax is done) and their TeX, the raw TeX left in its text, the content width and its figures,
    the code lines that do not fit their box. The report's and Fig. 10's screenshots are taken on
    the way.
    """
    html = built / "out" / "_build" / "html"
    shots = REPO_ROOT / "book" / "_build" / "screenshots"
    shots.mkdir(parents=True, exist_ok=True)
    seen = {}
    for name in _toc_files():
        browser.get((html / f"{name}.html").as_uri())
        browser.execute_script("return document.readyState")
        page = {
            "images": browser.execute_script(
                "return Array.from(document.images).map(i => [i.getAttribute('src'), i.complete, i.naturalWidth])"),
            "errors": browser.execute_script(
                "return document.querySelectorAll('.output.traceback, .output.stderr, .output.error').length"),
            "links": browser.execute_script("return Array.from(document.links).map(a => a.href)"),
            "math": browser.execute_script("return document.querySelectorAll('.math').length"),
            # every formula typeset by the site's own MathJax (no network here); then what is left raw
            "typeset": browser.execute_async_script(MATHJAX_DONE),
        }
        page["raw"] = browser.execute_script(RAW_TEX)
        page["sources"] = browser.execute_async_script(MATH_SOURCES) or []
        page["hrefs"] = set(browser.execute_script(LINKS))
        page["content"], page["figures"] = browser.execute_script(FIGURE_WIDTHS)
        page["scrolling"] = browser.execute_script(SCROLLING_CODE)
        if name in ("report", "fig10_mesh_force"):
            browser.save_screenshot(str(shots / f"{name}.png"))
        seen[name] = page
    return seen


def test_every_page_in_a_real_browser(pages):
    from urllib.parse import unquote, urlparse

    shots = REPO_ROOT / "book" / "_build" / "screenshots"
    images_seen = formulas = 0
    assert list(pages) == _toc_files()
    for name, page in pages.items():
        imgs = page["images"]
        broken = [src for src, complete, width in imgs if not (complete and width > 0)]
        assert not broken, f"{name}: images that did not load: {broken}"
        images_seen += len(imgs)
        assert page["errors"] == 0, f"{name}: {page['errors']} cells show an error or a traceback"
        for href in page["links"]:
            u = urlparse(href)
            if u.scheme != "file":
                continue
            target = Path(unquote(u.path))
            assert target.exists(), f"{name}: internal link to {target.name} does not resolve"
        # every formula typeset by the site's own MathJax (no network here), none left raw
        typeset = page["typeset"]
        if page["math"]:
            assert typeset > 0, f"{name}: MathJax did not typeset the page's formulas ({typeset})"
        formulas += max(typeset, 0)
        assert not page["raw"], f"{name}: formulas left as raw LaTeX: {page['raw']}"
        # no prose set as math: the TeX of every typeset formula (tests/prose_math.py)
        prose = [t for t in page["sources"] if is_prose(t)]
        assert not prose, f"{name}: prose set as math: " + "; ".join(
            f"{' '.join(t.split())[:100]!r} ({', '.join(running_words(t)[:5])})" for t in prose)
        # every results file of the chapter (on the report: every claims file) linked
        wanted = ([f"{c.name}_claims.csv" for c in REGISTRY] if name == "report"
                  else [f for c in REGISTRY if c.notebook == name for f in c.result_files])
        missing = [f for f in wanted if f"results/{f}" not in page["hrefs"]]
        assert not missing, f"{name}: no download link to {missing}"
        # every figure drawn for the page: not wider than the content, not shrunk below its own size
        content = page["content"]
        for src, natural, shown in page["figures"]:
            assert shown <= content + 1, f"{name}: a figure wider ({shown} px) than the page ({content} px): {src}"
            assert shown >= 0.95 * natural / 2, (f"{name}: a figure shrunk to {shown} px from its {natural / 2:.0f} px "
                                                 f"(its fonts would be smaller than the page's): {src}")
    # every chapter that draws a figure showed it
    drawing = [n for n in _toc_files() if (BOOK / f"{n}.ipynb").exists()
               and "plotting.fig" in (BOOK / f"{n}.ipynb").read_text()
               or n == "ns_method"]
    assert images_seen >= len(drawing) > 10
    assert formulas > 50, f"only {formulas} formulas typeset in the whole book"
    assert (shots / "report.png").stat().st_size > 10_000


def test_no_chapter_code_line_scrolls_sideways(pages):
    """Every code line of every chapter fits its box (88 columns fit, book/_static/driveline.css)."""
    offenders = [f"{name}: {scroll} px in a {box} px box: {line.strip()[:100]}"
                 for name, page in pages.items() for scroll, box, line in page["scrolling"]]
    assert not offenders, "code lines that scroll sideways:\n" + "\n".join(offenders)
