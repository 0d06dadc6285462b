"""Rattle maps: the impacts and the rattle index against analytic values, resuming an interrupted
map, the Dask path against the serial one, and the command line on a driveline of the book's own."""

import json
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import driveline as dl
from driveline import parallel, rattle
from driveline.systemfile import load_assembly

TWO_PAIRS = dl.REPO_ROOT / "data" / "examples" / "two_gear_pairs.toml"


def test_impacts_and_rattle_index_of_a_known_motion():
    """w(t) = A sin(omega t) in a clearance of half-gap h < A: one impact on each flank per period,
    at the velocity A omega cos(asin(h / A)); RI = m_e v^2 / T."""
    A, h, om, m = 2.0, 1.0, 3.0, 0.5
    T = 2 * np.pi / om
    t = np.arange(20000) * T / 20000
    system = dl.ClearanceOscillator(m, 0.0, 1.0, dl.ExactBacklash(2 * h))
    sol = SimpleNamespace(system=system, period=T,
                          samples=lambda: (t, A * np.sin(om * t)[None], A * om * np.cos(om * t)[None]))
    imp = rattle.impacts(sol)
    v = A * om * np.cos(np.arcsin(h / A))
    assert list(imp["flank"]) == [1, -1]
    np.testing.assert_allclose(imp["t"], [np.arcsin(h / A) / om, (np.pi + np.arcsin(h / A)) / om], rtol=1e-7)
    np.testing.assert_allclose(imp["velocity"], [v, -v], rtol=1e-6)
    assert rattle.rattle_index(sol) == pytest.approx(m * v**2 / T, rel=1e-6)


def test_exact_events_and_samples_give_the_same_impacts():
    p = dl.DrivelineParams.paper()
    r = dl.exact.steady_state(dl.Driveline(p, dl.ExactBacklash), 1.0)
    from_events = rattle.impacts(r)
    from_samples = rattle.impacts(SimpleNamespace(system=r.system, period=r.period, samples=lambda: r.samples(20000)))
    assert len(from_events) == len(from_samples) == 11
    np.testing.assert_allclose(from_samples["velocity"], from_events["velocity"], rtol=1e-3)
    # the NS of Model III at the paper's eps2 sees the same rattle within 1 %
    rn = dl.ns.steady_state(dl.Driveline(p), 1.0)
    assert rattle.rattle_index(rn) == pytest.approx(rattle.rattle_index(r), rel=0.01)


@pytest.fixture(scope="module")
def two_pairs():
    return load_assembly(TWO_PAIRS)


def test_a_map_resumes_from_the_rows_it_wrote(tmp_path, two_pairs):
    kw = dict(speed_rpm=[1100.0, 1300.0, 1500.0], amplitude=[50.0, 150.0], element="idle", workers=1)
    full = rattle.rattle_map(two_pairs, **kw)
    assert full.success and full.settings["method"] == "exact" and len(full.frame) == 6
    assert set(full.frame["regime"]) <= set(dl.response.REGIMES)
    csv = tmp_path / "m.csv"
    first = rattle.rattle_map(two_pairs, csv=csv, **kw)
    pd.testing.assert_frame_equal(first.frame, full.frame)
    assert json.loads(csv.with_suffix(".json").read_text())["settings"]["element"] == "idle"
    # an interruption after the first row: its journal holds that row only
    journal = rattle._journal(csv)
    raw = rattle._row_task(two_pairs, None, 50.0, None, None, full.frame["omega_bar"].unique(), "exact", 1)
    pd.DataFrame(raw).assign(row="mean=None|amplitude=50.0").to_csv(journal, index=False, float_format="%.10g")
    seen = []
    again = rattle.rattle_map(two_pairs, csv=csv, progress=lambda d, n: seen.append((d, n)), **kw)
    assert (again.resumed, again.computed) == (1, 1) and seen == [(6, 6)]
    pd.testing.assert_frame_equal(again.frame, full.frame, check_exact=False, rtol=1e-9)
    assert not journal.exists()
    # a journal of another grid is refused, and nothing is overwritten
    pd.DataFrame(raw).assign(row="mean=None|amplitude=50.0").to_csv(journal, index=False)
    with pytest.raises(ValueError, match="another grid or system"):
        rattle.rattle_map(two_pairs, csv=csv, **{**kw, "amplitude": [60.0, 150.0]})


def test_map_arguments_are_checked(two_pairs):
    with pytest.raises(ValueError, match="exactly one of them"):
        rattle.rattle_map(two_pairs, amplitude=[1.0])
    with pytest.raises(ValueError, match="at least one of them"):
        rattle.rattle_map(two_pairs, omega_bar=[1.0])
    with pytest.raises(ValueError, match="element must be the name of a mesh or clearance"):
        rattle.rattle_map(two_pairs, omega_bar=[1.0], amplitude=[1.0], element="clutch")
    with pytest.raises(ValueError, match="'lo:hi:n'"):
        rattle.grid_axis("omega_bar", "1:0.5")
    np.testing.assert_allclose(rattle.grid_axis("x", "0:1:3"), [0.0, 0.5, 1.0])
    paper = load_assembly(dl.REPO_ROOT / "data" / "paper" / "driveline.toml")
    with pytest.raises(ValueError, match="firing_per_rev must be set"):
        rattle.rattle_map(paper, speed_rpm=[1000.0], amplitude=[1.0])


def test_the_dask_path_gives_the_serial_map(two_pairs):
    kw = dict(speed_rpm=[1200.0, 1400.0], amplitude=[80.0, 160.0], element="idle")
    serial = rattle.rattle_map(two_pairs, workers=1, **kw)
    with parallel.dask_executor(n_workers=2) as ex:
        on_dask = rattle.rattle_map(two_pairs, executor=ex, **kw)
    pd.testing.assert_frame_equal(on_dask.frame, serial.frame)


def test_the_command_line_maps_a_file_from_a_fresh_folder(tmp_path):
    out = tmp_path / "maps"
    r = subprocess.run([sys.executable, "-m", "driveline", "map", str(TWO_PAIRS), "--speed-rpm", "1000:1600:4",
                        "--amplitude", "60:180:3", "--element", "idle", "--workers", "2", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""            # no progress bar when standard error is not a terminal
    df = pd.read_csv(out / "two_gear_pairs_map.csv")
    assert len(df) == 12 and {"speed_rpm", "amplitude_N_m", "regime", "peak_force_N", "rattle_index_W"} <= set(df)
    assert (out / "two_gear_pairs_map.png").stat().st_size > 10_000
    assert "rattle index" in r.stdout and not (out / "two_gear_pairs_map.partial.csv").exists()
