"""The results cache (never stale, survives interrupted writes) and the command line."""

import os
import pickle
import subprocess
import sys

import pytest
from hang import HANG_S

from driveline import cache, cli


@pytest.fixture
def counted(tmp_path, monkeypatch):
    monkeypatch.setenv("DRIVELINE_CACHE", "1")
    monkeypatch.setenv("DRIVELINE_CACHE_DIR", str(tmp_path / "cache"))
    calls = []

    @cache.cached
    def study(x, scale=1.0):
        calls.append(x)
        return {"x": x * scale}

    return study, calls, tmp_path / "cache"


def test_cache_serves_a_repeat_and_recomputes_for_other_arguments(counted):
    study, calls, _ = counted
    assert study(2) == {"x": 2.0} and study(2) == {"x": 2.0}
    assert calls == [2]
    assert study(2, scale=3.0) == {"x": 6.0}
    assert calls == [2, 2]


def test_cache_keys_on_the_values_defaults_included(counted):
    # a chapter's parameters cell passes its defaults by name: that is the same computation
    study, calls, _ = counted
    study(2)
    study(2, scale=1.0)
    study(x=2)
    assert calls == [2]


def test_cache_reads_params_none_as_the_papers_parameters(tmp_path, monkeypatch):
    # a notebook's study() and another study's study(p) are one computation
    import driveline as dl

    monkeypatch.setenv("DRIVELINE_CACHE", "1")
    monkeypatch.setenv("DRIVELINE_CACHE_DIR", str(tmp_path / "cache"))
    calls = []

    @cache.cached
    def study(params=None, n=1):
        calls.append(params)
        return n

    study()
    study(dl.DrivelineParams.paper())
    study(params=None, n=1)
    assert len(calls) == 1
    study(dl.DrivelineParams.paper().replace(eps2=1e-9))
    assert len(calls) == 2


def test_cache_recomputes_after_a_library_change(counted, monkeypatch):
    study, calls, _ = counted
    study(1)
    real = cache.source_hash()
    monkeypatch.setattr(cache, "source_hash", lambda: real + "-edited")
    study(1)
    assert calls == [1, 1]


def test_source_hash_follows_the_source(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "a.py").write_text("x = 1\n")
    monkeypatch.setattr(cache, "PACKAGE", pkg)
    h1 = cache.source_hash()
    (pkg / "a.py").write_text("x = 2\n")
    assert cache.source_hash() != h1


def test_corrupt_or_interrupted_entries_are_recomputed(counted):
    study, calls, folder = counted
    study(5)
    (entry,) = folder.glob("*.pkl")
    # an interrupted write: only the first bytes made it
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 3])
    assert study(5) == {"x": 5.0}
    # a tampered payload: the checksum no longer matches
    key, digest, payload = pickle.loads(entry.read_bytes())
    entry.write_bytes(pickle.dumps((key, digest, pickle.dumps({"x": 999}))))
    assert study(5) == {"x": 5.0}
    assert calls == [5, 5, 5]
    # a leftover temporary file from a crash is never read as an entry
    (folder / (entry.name + "crash.tmp")).write_bytes(b"garbage")
    assert study(5) == {"x": 5.0} and calls == [5, 5, 5]


_SLOW_STUDY = """
import os, sys, time
from driveline.cache import cached

@cached
def slow(x):
    with open(os.environ["COUNT_FILE"], "a") as fh:
        fh.write("computed\\n")
    time.sleep(1.5)
    return x * 2

print(slow(int(sys.argv[1])))
"""


@pytest.mark.processes
def test_two_processes_asking_for_one_result_compute_it_once(tmp_path):
    # the second waits on the entry's lock, then reads what the first stored
    (tmp_path / "slowstudy.py").write_text(_SLOW_STUDY)
    count = tmp_path / "count.txt"
    path = os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")]))
    env = {**os.environ, "DRIVELINE_CACHE": "1", "DRIVELINE_CACHE_DIR": str(tmp_path / "cache"),
           "COUNT_FILE": str(count), "PYTHONPATH": path}
    procs = [subprocess.Popen([sys.executable, str(tmp_path / "slowstudy.py"), "21"], env=env,
                              stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=HANG_S)[0].strip() for p in procs]
    assert outs == ["42", "42"]
    assert count.read_text().splitlines() == ["computed"]
    # another argument is another key and another lock: computed again
    subprocess.run([sys.executable, str(tmp_path / "slowstudy.py"), "1"], env=env, check=True, timeout=HANG_S)
    assert count.read_text().splitlines() == ["computed", "computed"]


def test_cache_can_be_switched_off(counted, monkeypatch):
    study, calls, _ = counted
    monkeypatch.setenv("DRIVELINE_CACHE", "0")
    study(7)
    study(7)
    assert calls == [7, 7]


def test_cli_list_and_unknown_name(capsys):
    assert cli.main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("fig07", "table3", "fig14"):
        assert name in out
    assert cli.main(["run", "fig99"]) == 2
    err = capsys.readouterr().err
    assert "unknown name 'fig99'" in err and "fig07" in err


@pytest.mark.processes
def test_cli_runs_as_a_module():
    res = subprocess.run([sys.executable, "-m", "driveline", "list"], capture_output=True, text=True)
    assert res.returncode == 0 and "fig10_mesh_force" in res.stdout


def _tree_digest(folder):
    import hashlib

    h = hashlib.sha256()
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


@pytest.mark.processes
def test_a_run_with_other_parameters_writes_beside_the_reference(tmp_path, monkeypatch):
    import nbformat
    import pandas as pd

    from driveline.paths import DATA_DIR

    monkeypatch.setattr(cli, "RUNS", tmp_path / "runs")
    monkeypatch.setenv("DRIVELINE_CACHE_DIR", str(tmp_path / "cache"))   # not the checkout's cache
    before = _tree_digest(DATA_DIR / "results")
    assert cli.main(["run", "fig03", "-p", "num=101", "-p", "half_width=0.004"]) == 0
    # computed once: by the check of the values, before the notebook, which read it from the cache
    log = (tmp_path / "cache" / "computed.log").read_text().splitlines()
    assert len(log) == 1 and log[0].startswith("fig03_unit_steps-"), log
    out = tmp_path / "runs" / "fig03_half_width=0.004_num=101"
    curves = pd.read_csv(out / "fig03_curves.csv")
    assert len(curves) == 101 and abs(curves.iloc[:, 0].abs().max() - 0.004) < 1e-12
    committed = pd.read_csv(DATA_DIR / "results" / "fig03_curves.csv")
    assert len(committed) != 101
    # the executed notebook is kept, with the values it ran with
    nb = nbformat.read(out / "fig03_unit_steps.ipynb", as_version=4)
    injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert len(injected) == 1 and "num = 101" in injected[0].source
    assert _tree_digest(DATA_DIR / "results") == before


@pytest.mark.processes
def test_a_plain_run_names_the_folder_it_wrote(tmp_path, monkeypatch, capsys):
    # with $DRIVELINE_RESULTS_DIR the results go there, and the message says so (not data/results)
    from driveline.paths import DATA_DIR

    monkeypatch.setenv("DRIVELINE_RESULTS_DIR", str(tmp_path / "results"))
    monkeypatch.setenv("DRIVELINE_CACHE_DIR", str(tmp_path / "cache"))
    before = _tree_digest(DATA_DIR / "results")
    assert cli.main(["run", "fig03"]) == 0
    assert capsys.readouterr().out.strip().endswith(f"fig03: results written to {tmp_path / 'results'}")
    assert (tmp_path / "results" / "fig03_curves.csv").exists()
    assert _tree_digest(DATA_DIR / "results") == before


def test_a_run_refuses_unknown_or_mistyped_parameters(capsys):
    assert cli.main(["run", "fig07", "-p", "harmonic=8"]) == 2
    err = capsys.readouterr().err
    assert "no parameter 'harmonic'" in err and "harmonics (now 6)" in err
    assert cli.main(["run", "fig07", "-p", "harmonics=eight"]) == 2
    assert "must be like its value in the notebook (6: int)" in capsys.readouterr().err
    assert cli.main(["run", "fig07", "-p", "harmonics"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err


def test_a_run_folder_keeps_every_character_of_the_values():
    from urllib.parse import unquote

    assert cli.run_folder("fig03", {"half_width": -1}) != cli.run_folder("fig03", {"half_width": 1})
    assert cli.run_folder("fig03", {"half_width": -1}).name == "fig03_half_width=-1"
    assert cli.run_folder("fig03", {"num": 101, "half_width": 0.004}).name == "fig03_half_width=0.004_num=101"
    values = [-1, 1, -1.0, 1.0, -0.0, 0.0, 1e-05, True, None, "None", "True", "a_b", "a b", "a/b", "a%2Fb",
              "x=1_y=2", "", (0.5, 1.5), [0.5, 1.5], (0.5,), "-1", "'-1'", "\u00e9", ".."]
    names = [cli.run_folder("fig03", {"sigma": v}).name for v in values]
    assert len(set(names)) == len(values), names                          # never one folder for two values
    for v, n in zip(values, names):
        assert "/" not in n and n not in (".", "..")
        assert unquote(n.split("=", 1)[1]) == repr(v)                     # every character, escaped
    # two keys: the separators cannot be confused with a value's characters
    assert cli.run_folder("x", {"a": "1_b=2"}) != cli.run_folder("x", {"a": 1, "b": 2})
    long1, long2 = (cli.run_folder("x", {"a": tuple(range(200)) + (k,)}).name for k in (1, 2))
    assert long1 != long2 and len(long1.encode()) <= 255


def test_a_run_checks_values_against_the_study_before_any_notebook(capsys, monkeypatch):
    from driveline.studies.registry import chapter

    def no_notebook(*a, **k):
        raise AssertionError("a notebook ran")

    monkeypatch.setattr(cli, "_execute", no_notebook)
    # the parameters cell says None; the study says float | None
    assert cli.main(["run", "fig03", "-p", "sigma=abc"]) == 2
    err = capsys.readouterr().err
    assert "-p sigma must be float | None (the type of fig03_unit_steps's argument 'sigma'), got 'abc'" in err
    assert cli.main(["run", "fig07", "-p", "omega_bar=(0.5,)"]) == 2
    assert "-p omega_bar must be tuple[float, float]" in capsys.readouterr().err
    assert cli.main(["run", "table3", "-p", "harmonics=(6, 8.5)"]) == 2
    assert "-p harmonics must be tuple[int, ...]" in capsys.readouterr().err
    # a study's own check, when it has one, runs on the bound values (none has one yet: a hook)
    seen = []

    def validate(**kw):
        seen.append(kw)
        if kw.get("half_width", 1) <= 0:
            raise ValueError(f"half_width must be > 0, got {kw['half_width']}")

    monkeypatch.setattr(chapter("fig03").study, "validate", validate, raising=False)
    assert cli.main(["run", "fig03", "-p", "half_width=-1"]) == 2
    assert "half_width must be > 0, got -1" in capsys.readouterr().err
    assert seen == [{"half_width": -1}]


def test_a_run_checks_the_values_against_the_study_itself_before_any_notebook(tmp_path, capsys, monkeypatch):
    """The studies declare types, not ranges: the values are checked by computing the study with them (its
    own checks, and those of every library function it calls), before the notebook and before anything is
    written; the notebook then reads the study from the cache."""
    from pathlib import Path

    monkeypatch.setattr(cli, "RUNS", tmp_path / "runs")
    monkeypatch.setenv("DRIVELINE_CACHE", "1")
    monkeypatch.setenv("DRIVELINE_CACHE_DIR", str(tmp_path / "cache"))
    ran = []
    monkeypatch.setattr(cli, "_execute", lambda name, env, values=None, save=None: ran.append((name, env, values)))
    assert cli.main(["run", "fig02", "-p", "num=-5"]) == 2
    assert capsys.readouterr().err == ("python -m driveline run: -p num=-5: fig02_mesh_force cannot run with it: "
                                       "Number of samples, -5, must be non-negative (the notebook's value: 801)\n")
    # a library check names its parameter among those given
    assert cli.main(["run", "fig04", "-p", "eps2=-1.0", "-p", "num=11"]) == 2
    err = capsys.readouterr().err
    assert err == ("python -m driveline run: -p eps2=-1.0: fig04_model3_order cannot run with it: eps2 must be a "
                   "positive number, got -1.0 (the notebook's value: 1e-06)\n")
    # an error that names none of them names each value given
    assert cli.main(["run", "fig04", "-p", "n_range=(20, 2)", "-p", "num=11"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("python -m driveline run: -p n_range=(20, 2), num=11: fig04_model3_order cannot run "
                          "with them: IndexError: ") and err.endswith("(the notebook's values: (2, 20), 1201)\n")
    assert ran == [] and not (tmp_path / "runs").exists() and not list((tmp_path / "cache").glob("*.pkl"))
    # values the study runs with go on to the notebook, which finds the study computed
    assert cli.main(["run", "fig02", "-p", "num=11"]) == 0
    assert [(n, v) for n, _, v in ran] == [("fig02", {"num": 11})] and (tmp_path / "runs" / "fig02_num=11").is_dir()
    log = (tmp_path / "cache" / "computed.log").read_text().splitlines()
    assert len(log) == 1 and log[0].startswith("fig02_mesh_force-")
    # with the cache off, the check and the notebook share a cache of this run only, gone after it
    monkeypatch.setenv("DRIVELINE_CACHE", "0")
    assert cli.main(["run", "fig02", "-p", "num=12"]) == 0
    env = ran[-1][1]
    assert env["DRIVELINE_CACHE"] == "1" and env["DRIVELINE_CACHE_DIR"] != str(tmp_path / "cache")
    assert not Path(env["DRIVELINE_CACHE_DIR"]).exists()
    assert len((tmp_path / "cache" / "computed.log").read_text().splitlines()) == 1


@pytest.mark.slow
def test_the_profile_times_each_chapter_and_counts_its_solver_calls():
    from driveline.profile import counting, profile

    table = profile(["fig07"])
    row = table[table["chapter"] == "fig07"].iloc[0]
    assert row["seconds"] > 0 and row["hbm.sweep"] >= 3, table
    assert table.iloc[-1]["chapter"] == "total" and table.iloc[-1]["hbm.sweep"] == row["hbm.sweep"]
    # outermost calls only: a sweep's own solves are not counted again, and the patch is undone
    import driveline as dl

    original = dl.hbm.solve
    with counting() as calls:
        assert dl.hbm.solve is not original
        dl.hbm.solve(dl.Driveline(dl.DrivelineParams.paper()), 1.0, 4)
    assert calls == {"hbm.solve": 1}
    assert dl.hbm.solve is original
    assert {"repeated", "repeated_s"} <= set(table.columns) and table.iloc[-1]["repeated"] == row["repeated"]
    with pytest.raises(ValueError, match="chapters must be chapter names"):
        profile(["fig99"])


def test_the_profile_counts_a_call_with_the_same_argument_values_as_repeated_work():
    import driveline as dl
    from driveline.profile import counting

    seen: set[str] = set()
    with counting(seen) as calls:
        for w in (1.0, 1.1, 1.0):   # the third solves what the first did: same system, same values
            dl.hbm.solve(dl.Driveline(dl.DrivelineParams.paper()), w, 4)
    assert calls["hbm.solve"] == 3 and calls["repeated"] == 1 and calls["repeated_s"] > 0
    with counting(seen) as later:   # across blocks sharing `seen` (one profile run, chapter after chapter)
        dl.hbm.solve(dl.Driveline(dl.DrivelineParams.paper()), 1.1, 4)
        dl.hbm.solve(dl.Driveline(dl.DrivelineParams.paper()), 1.1, 6)
    assert later["repeated"] == 1 and later["hbm.solve"] == 2
    # a callback cannot be compared: a call with one has no key, so it is never counted as a repeat
    from driveline.profile import _call_key

    assert _call_key("hbm.sweep", (), {"progress": lambda w: None}) is None
    assert _call_key("hbm.solve", (1.0,), {}) == _call_key("hbm.solve", (1.0,), {}) != _call_key("hbm.solve", (1.1,), {})


def test_compute_stores_the_studies_the_notebooks_then_read(tmp_path, monkeypatch, capsys):
    from driveline import prefetch
    from driveline.studies.registry import chapter

    monkeypatch.setenv("DRIVELINE_CACHE", "1")
    monkeypatch.setenv("DRIVELINE_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("DRIVELINE_RESULTS_DIR", str(tmp_path / "results"))
    table = prefetch.compute(["fig03", "fig02"], workers=1)
    assert list(table["chapter"]) == ["fig03", "fig02"] and (table["seconds"] > 0).all()
    stored = sorted(p.name for p in (tmp_path / "cache").glob("*.pkl"))
    assert len(stored) == 2, stored
    # what a notebook calls next is read back, not computed (a computed result would be stored)
    def no_store(*a):
        raise AssertionError("computed again")

    with monkeypatch.context() as m:
        m.setattr(cache, "_store", no_store)
        assert chapter("fig03").study().name == "fig03" and chapter("fig02").study().name == "fig02"
    # the command line writes the timing table the design page shows
    assert cli.main(["compute", "fig03", "--workers", "1"]) == 0
    timing = (tmp_path / "results" / prefetch.TIMING_FILE).read_text().splitlines()
    assert timing[0] == "chapter,seconds" and timing[1].startswith("fig03,") and "all studies (wall)" in timing[2]
    assert "studies computed in" in capsys.readouterr().err


def test_every_chapter_study_is_cached_so_compute_leaves_the_notebooks_nothing():
    from driveline.studies.registry import REGISTRY

    assert [c.name for c in REGISTRY if not hasattr(c.study, "uncached")] == []


def test_compute_refuses_what_it_cannot_do(monkeypatch, capsys):
    from driveline import prefetch

    with pytest.raises(ValueError, match=r"chapters must be chapter names \(model, fig02.*got \['fig99'\]"):
        prefetch.compute(["fig99"])
    monkeypatch.setenv("DRIVELINE_CACHE", "0")
    with pytest.raises(ValueError, match="DRIVELINE_CACHE must be on for compute"):
        prefetch.compute(["fig03"])
    assert cli.main(["compute", "fig03"]) == 2
    assert "DRIVELINE_CACHE must be on" in capsys.readouterr().err
    monkeypatch.setenv("DRIVELINE_CACHE", "1")
    assert cli.main(["compute", "fig99"]) == 2
    assert "unknown name 'fig99'" in capsys.readouterr().err
    assert cli.main(["compute", "fig03", "--workers", "two"]) == 2
    assert "--workers must be a positive integer, got 'two'" in capsys.readouterr().err
    assert cli.main(["compute", "fig03", "--workers", "0"]) == 2
    assert "--workers must be" in capsys.readouterr().err


def test_the_kernels_compilation_names_a_bad_number_of_workers():
    from driveline.prefetch import compile_kernels

    for bad in (0, 1.5, "2"):
        with pytest.raises(ValueError, match=f"workers must be an integer >= 1, got {bad!r}"):
            compile_kernels(bad)
