"""The results cache (never stale, survives interrupted writes) and the command line."""

import pickle
import subprocess
import sys

import pytest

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


def test_a_run_with_other_parameters_writes_beside_the_reference(tmp_path, monkeypatch):
    import nbformat
    import pandas as pd

    from driveline.paths import DATA_DIR

    monkeypatch.setattr(cli, "RUNS", tmp_path / "runs")
    before = _tree_digest(DATA_DIR / "results")
    assert cli.main(["run", "fig03", "-p", "num=101", "-p", "half_width=0.004"]) == 0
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


def test_a_run_refuses_unknown_or_mistyped_parameters(capsys):
    assert cli.main(["run", "fig07", "-p", "harmonic=8"]) == 2
    err = capsys.readouterr().err
    assert "no parameter 'harmonic'" in err and "harmonics (now 6)" in err
    assert cli.main(["run", "fig07", "-p", "harmonics=eight"]) == 2
    assert "must be like its value in the notebook (6: int)" in capsys.readouterr().err
    assert cli.main(["run", "fig07", "-p", "harmonics"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err
