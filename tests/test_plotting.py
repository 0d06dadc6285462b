"""The plotting package mirrors the studies package, and the registry names every drawing."""

import inspect
import json
import re

import pytest

import driveline as dl
from driveline import REPO_ROOT, plotting
from driveline.studies import REGISTRY


def test_plotting_modules_are_the_studies_modules():
    studies = {p.stem for p in (REPO_ROOT / "driveline" / "studies").glob("*.py")} - {"__init__", "_base", "registry"}
    drawings = {m.__name__.rsplit(".", 1)[-1] for m in plotting.MODULES}
    assert drawings == studies


def test_the_package_exports_every_drawing_and_nothing_else():
    names = [n for m in plotting.MODULES for n in m.__all__]
    assert len(names) == len(set(names))
    exported = set(plotting.__all__) - {"DPI", "MM", "PAGE_WIDTH", "MODULES", "drawing", "fit_page", "for_the_page",
                                         "show_claims", "use_book_style", "sweep_response"}
    assert exported == set(names)
    for m in plotting.MODULES:
        for n in m.__all__:
            fn = getattr(m, n)
            assert getattr(plotting, n) is fn
            assert getattr(fn, "__wrapped__", None) is not None, f"{n} is not decorated with for_the_page"


def test_the_registry_names_every_drawing_and_each_notebook_calls_its_own():
    named = [d for c in REGISTRY for d in c.drawings]
    assert len(named) == len(set(named))
    every = {f"{m.__name__.rsplit('.', 1)[-1]}.{n}" for m in plotting.MODULES for n in m.__all__}
    assert set(named) == every
    for c in REGISTRY:
        for d in c.drawings:
            assert d.split(".")[0] == c.part, (c.name, d)
            fn = plotting.drawing(d)
            assert "study" in inspect.signature(fn).parameters or "frame" in inspect.signature(fn).parameters
        nb = json.loads((REPO_ROOT / "book" / f"{c.notebook}.ipynb").read_text())
        code = "\n".join("".join(cell["source"]) for cell in nb["cells"] if cell["cell_type"] == "code")
        called = set(re.findall(r"plotting\.(\w+)\(", code)) - {"show_claims"}
        assert called == {d.split(".")[1] for d in c.drawings}, (c.notebook, called)
    with pytest.raises(ValueError, match="name must be '<module>.<drawing>'"):
        plotting.drawing("hbm_sweeps.nothing")


def test_plotting_reads_no_data():
    """Plotting draws what a study holds: no file, no paper table, no study call."""
    for m in (*plotting.MODULES, plotting._style):
        src = inspect.getsource(m)
        for bad in ("read_csv", "load_paper", "load_claims", "paper_data_path", "open("):
            assert bad not in src, (m.__name__, bad)
        assert not re.search(r"studies\.\w+\(", src), m.__name__   # no study is called
    assert dl.plotting.drawing("effect.smoothing_effect") is plotting.smoothing_effect


def test_one_s_own_sweep_is_drawn_from_its_table_with_its_units():
    """``dl.plotting`` is there without importing it; ``sweep_response`` draws any sweep's table of any
    system (here a two-mass clearance chain by the exact solver): one panel per output and the force,
    each labelled with the table's unit; a table it cannot draw is named."""
    import numpy as np

    import driveline as dl

    s = dl.systemfile.load_system(dl.REPO_ROOT / "data" / "examples" / "clearance_oscillator.toml")
    df = dl.exact.sweep(s, np.linspace(0.8, 1.2, 5)).to_frame()
    fig = dl.plotting.sweep_response(df)
    outs = [c[:-4] for c in df.columns if c.endswith("_max") and c != "force_max"]
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert len(fig.axes) == len(outs) + 1
    for name, label in zip([*outs, "force"], labels):
        assert label == f"{name} [{df.attrs['units'][name + '_max']}]"
    with pytest.raises(ValueError, match="outputs must name outputs of the table"):
        dl.plotting.sweep_response(df, outputs=["nothing"])
    with pytest.raises(ValueError, match="omega_bar"):
        dl.plotting.sweep_response(df.drop(columns="omega_bar"))
