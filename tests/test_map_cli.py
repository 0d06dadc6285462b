"""``python -m driveline map`` against bad input, failed points, interrupts and large grids.

The fast tests call ``cli.main`` in this process; the ones marked ``processes`` start the command
and watch its processes (psutil): the workers it starts, the signals it gets, the memory it takes.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import psutil
import pytest
from hang import HANG_S

import driveline as dl
from driveline import cli, parallel, rattle

PAPER = dl.REPO_ROOT / "data" / "paper" / "driveline.toml"
TWO_PAIRS = dl.REPO_ROOT / "data" / "examples" / "two_gear_pairs.toml"
DISC = dl.REPO_ROOT / "data" / "examples" / "clearance_oscillator.toml"      # one coordinate: cheap maps


def run_cli(capsys, *args):
    rc = cli.main(["map", *map(str, args)])
    o = capsys.readouterr()
    return rc, o.out, o.err


def edited(tmp_path, source, name, *pairs):
    text = source.read_text()
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new)
    f = tmp_path / name
    f.write_text(text)
    return f


# -- every error: exit 2, one line "error: ...", nothing written -----------------------------------------
def _cases(tmp_path):
    text = TWO_PAIRS.read_text()
    noload = tmp_path / "noload.toml"
    noload.write_text(text[:text.index("[[load]]")])
    afile = tmp_path / "afile"
    afile.write_text("")
    shaft_named = edited(tmp_path, TWO_PAIRS, "shaft_named.toml", ('name = "clutch"', 'name = "input"'),
                         ('coordinates = ["clutch", ', 'coordinates = ['))
    no_backlash = edited(tmp_path, DISC, "no_backlash.toml", ("[[clearance]]", "[[contact]]"),
                         ("backlash_rad = 0.2", "gap_rad = 0.1"), ('model = "exact"\n', ""))
    rpm = ["--speed-rpm", "1000:1600:4", "--amplitude", "60:180:3"]
    w = ["--omega-bar", "0.5:1.5:3", "--amplitude", "0:1:2"]
    return [
        ("no [[load]]", [noload, *rpm], [str(noload), "[[load]] must be given at least once"]),
        ("--out a file", [TWO_PAIRS, *rpm, "--out", afile], ["--out must be a folder", str(afile), "it is a file"]),
        ("--out under a file", [TWO_PAIRS, *rpm, "--out", afile / "sub"], ["--out must be a folder", "is a file"]),
        ("--workers 0", [TWO_PAIRS, *rpm, "--workers", "0"], ["--workers must be an integer >= 1, got '0'"]),
        ("--workers x", [TWO_PAIRS, *rpm, "--workers", "two"], ["--workers must be an integer >= 1, got 'two'"]),
        ("--at", [TWO_PAIRS, *rpm, "--at", "input"],
         ["--at must be the name of an inertia with a load (flywheel), got 'input'"]),
        ("shaft named as an inertia", [shaft_named, *rpm],
         [str(shaft_named), "[[shaft]] 1 ('input'), key 'name' must be different from every inertia's"]),
        ("no backlash", [no_backlash, *w], [str(no_backlash), "[[mesh]] or [[clearance]] must be given"]),
        ("lo > hi", [DISC, "--omega-bar", "1.5:0.5:3", "--amplitude", "0:1:2"],
         ["--omega-bar must be 'lo:hi:n' with lo < hi"]),
        ("n < 1", [DISC, "--omega-bar", "0.5:1.5:0", "--amplitude", "0:1:2"], ["an integer >= 1, got '0.5:1.5:0'"]),
        ("negative count", [DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "0:1:-4"],
         ["--amplitude must be 'lo:hi:n' with a count n that is an integer >= 1"]),
        ("nan", [DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "nan:1:3"], ["finite lo and hi"]),
        ("inf", [DISC, "--omega-bar", "0.5:inf:3", "--amplitude", "0:1:3"], ["--omega-bar must be", "finite"]),
        ("not numbers", [DISC, "--omega-bar", "a:b:3", "--amplitude", "0:1:3"], ["three numbers"]),
        ("negative amplitude", [DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "-1:1:3"],
         ["--amplitude must be amplitudes >= 0"]),
        ("negative speed", [TWO_PAIRS, "--speed-rpm", "-600:1600:3", "--mean", "-50:50:3"],
         ["--speed-rpm must be positive engine speeds"]),
        ("zero frequency", [DISC, "--omega-bar", "0:1.5:3", "--amplitude", "0:1:3"],
         ["--omega-bar must be positive frequencies"]),
        ("no firing_per_rev", [PAPER, *rpm], ["firing_per_rev must be set"]),
        ("exact on Model III", [PAPER, *w, "--method", "exact"], ["--method must be 'auto' or 'ns' for this system"]),
        ("unknown method", [DISC, *w, "--method", "rk45"], ["--method must be one of 'auto', 'exact', 'ns'"]),
        ("--order 0", [DISC, *w, "--order", "0"], ["--order must be an integer >= 1, got '0'"]),
        ("--max-points 0", [DISC, *w, "--max-points", "0"], ["--max-points must be an integer >= 1"]),
        ("--element", [TWO_PAIRS, *rpm, "--element", "clutch"],
         ["--element must be the name of a mesh or clearance (loaded, idle), got 'clutch'"]),
        ("--dask", [DISC, *w, "--dask", "localhost"], ["--dask must be 'local' or a scheduler address"]),
        ("no torque axis", [DISC, "--omega-bar", "0.5:1.5:3"], ["--amplitude or --mean must be given"]),
        ("no file", [tmp_path / "missing.toml", *w], ["missing.toml: no such system file"]),
        # axes the map could not keep finite (a torque of 1e300 made the rattle index inf)
        ("huge amplitude", [DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "0:1e300:2"],
         ["--amplitude must be amplitudes from 0 to 1e+12 N m (", "got 1e+300"]),
        ("huge mean", [DISC, "--omega-bar", "0.5:1.5:3", "--mean", "-1e300:0:2"],
         ["--mean must be means from -1e+12 to 1e+12 N m (", "got -1e+300"]),
        ("omega_bar too low", [DISC, "--omega-bar", "1e-6:1:3", "--amplitude", "0:1:2"],
         ["--omega-bar must be positive frequencies, from 0.001 to 1000 (omega_bar = f / f_ref", "got 1e-06"]),
        ("speed too high", [TWO_PAIRS, "--speed-rpm", "600:1e9:3", "--amplitude", "0:1:2"],
         ["--speed-rpm must be positive engine speeds, from 1.2 to 1.2e+06 rpm (omega_bar from 0.001 to 1000"]),
        ("a span that overflows", [DISC, "--omega-bar", "0.5:1.5:3", "--mean", "-1.7e308:1.7e308:3"],
         ["--mean must be means from -1e+12 to 1e+12"]),
        *_unwritable(w),
    ]


def _unwritable(w):
    """``--out`` under /sys/kernel, where the permission bits say yes to root and making a folder fails."""
    base = Path("/sys/kernel")
    if not base.is_dir():
        return []
    try:
        os.rmdir(tempfile.mkdtemp(dir=base))
        return []                       # writable here after all
    except OSError:
        pass
    return [("--out not creatable", [DISC, *w, "--out", base / "newdir"],
             ["--out must be a folder you may write to, got '/sys/kernel/newdir': '/sys/kernel' is not"])]


def test_every_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    for i, (what, args, fragments) in enumerate(_cases(tmp_path)):
        out = tmp_path / f"out{i}"
        if "--out" not in map(str, args):
            args = [*args, "--out", out]
        rc, so, err = run_cli(capsys, *args)
        assert rc == 2, (what, so, err)
        assert err.startswith("error: ") and err.count("\n") == 1, (what, err)
        for frag in fragments:
            assert frag in err, (what, err)
        assert not out.exists(), what
        assert so == "", what


def test_the_output_folder_is_checked_before_anything_else(tmp_path, capsys, monkeypatch):
    """A folder the map could not be written to is refused before the file is read, the grid planned or
    the estimate timed (it was found only when the first row was written)."""
    afile = tmp_path / "afile"
    afile.write_text("")

    def nothing(*a, **k):
        raise AssertionError("planned or timed before the folder was checked")

    monkeypatch.setattr(rattle, "plan_map", nothing)
    monkeypatch.setattr(rattle, "time_sample", nothing)
    rc, so, err = run_cli(capsys, tmp_path / "missing.toml", "--omega-bar", "0.5:1.5:3", "--amplitude", "0:1:2",
                          "--out", afile / "sub")
    assert rc == 2 and so == "" and err.startswith("error: --out must be a folder") and err.count("\n") == 1
    assert afile.read_text() == ""
    # a folder that can be made is made only by the map: the check leaves nothing behind
    ok = tmp_path / "ok"
    monkeypatch.undo()
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:1:2", "--workers", "1",
                          "--out", ok / "deeper")
    assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "ok"]
    assert not [p for p in ok.rglob(".driveline-probe-*")]


def test_the_environment_and_the_parser_give_one_line_too(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("DRIVELINE_WORKERS", "many")
    rc, _, err = run_cli(capsys, DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "0:1:2", "--out", tmp_path / "o")
    assert rc == 2 and err == "error: DRIVELINE_WORKERS must be a positive integer, got 'many'\n"
    for argv, fragment in ((["map", str(DISC), "--omega-bar", "1:2:3", "--amplitude", "0:1:2", "--bogus"],
                            "unrecognized arguments"),
                           (["map", str(DISC), "--amplitude", "0:1:2"], "one of the arguments --omega-bar")):
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.startswith("error: ") and err.count("\n") == 1 and fragment in err
    assert not (tmp_path / "o").exists()


def test_a_journal_of_another_grid_is_refused_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    journal = out / "clearance_oscillator_map.partial.csv"
    journal.write_text(",".join(rattle.JOURNAL_COLUMNS) + "\n0,1.0\n")
    rc, _, err = run_cli(capsys, DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "0:1:2", "--out", out)
    assert rc == 2 and "another grid or system" in err and "--fresh" in err and err.count("\n") == 1
    assert sorted(p.name for p in out.iterdir()) == [journal.name]


def test_a_grid_above_max_points_is_refused_at_once_naming_its_size_and_the_flag(tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"

    def listed(self):
        raise AssertionError(f"the axis {self.name} was listed: its size must come from its spec")

    # at once: nothing is listed (a billion points), the size comes from the axes' specs
    monkeypatch.setattr(rattle.Axis, "values", listed)
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.5:1.5:1000", "--amplitude", "0:2:1000000", "--out", out)
    assert rc == 2 and so == "" and not out.exists()
    assert err == ("error: the grid has 1000000000 points (1000 omega_bar x 1000000 amplitude, 1000000 rows), more "
                   "than --max-points 100000: give a coarser grid, or raise --max-points\n")
    monkeypatch.undo()
    rc, _, err = run_cli(capsys, DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "0:2:3", "--max-points", "8",
                         "--out", out)
    assert rc == 2 and "9 points" in err and "--max-points 8" in err


# -- a map: its size and time first; failed points do not fail the command -------------------------------
def _flaky(monkeypatch, bad):
    real = rattle._solve

    def solve(system, w, y0, method, retry=False):
        if w in bad:
            return SimpleNamespace(success=False, message="no convergence (scaled residual 3.8e-10, tolerance 1e-11)")
        return real(system, w, y0, method, retry)

    monkeypatch.setattr(rattle, "_solve", solve)


def test_failed_points_are_marked_and_summarised_and_fail_only_with_strict(tmp_path, capsys, monkeypatch):
    _flaky(monkeypatch, {1.2})
    out = tmp_path / "o"
    args = [DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:1:2", "--workers", "1", "--out", out]
    rc, so, err = run_cli(capsys, *args)
    assert rc == 0 and err == ""
    lines = so.splitlines()
    assert lines[0] == ("clearance_oscillator: 6 points (3 omega_bar x 2 amplitude, 2 rows), method exact, "
                        "in this process")
    assert lines[1].startswith("  estimated ") and "timed in this process" in lines[1]
    assert "2 of 6 points did not reach a steady state" in so
    assert [x for x in lines if x.startswith("  failed: 2 of 6 points (regime 'failed' in the table, hatched")]
    df = pd.read_csv(out / "clearance_oscillator_map.csv")
    assert (df["regime"] == "failed").sum() == 2 and df.loc[df["regime"] == "failed", "rattle_index_W"].isna().all()
    assert (out / "clearance_oscillator_map.png").stat().st_size > 10_000
    rc, so, _ = run_cli(capsys, *args, "--strict")
    assert rc == 1 and "0 rows resumed, 2 computed" in so


def test_workers_1_runs_in_this_process_without_a_pool(tmp_path, capsys, monkeypatch):
    def no_pool(*a, **k):
        raise AssertionError("a pool was started")

    monkeypatch.setattr(parallel, "ProcessPoolExecutor", no_pool)
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:1:4", "--workers", "1",
                          "--out", tmp_path / "o")
    assert rc == 0, err
    assert "in this process" in so.splitlines()[0]
    monkeypatch.setenv("DRIVELINE_WORKERS", "1")            # the default follows the environment
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:1:4", "--out",
                          tmp_path / "o2")
    assert rc == 0 and "in this process" in so.splitlines()[0], err


def test_an_interrupt_keeps_the_finished_rows_and_a_rerun_resumes(tmp_path, capsys, monkeypatch):
    real = rattle._row_task
    calls = []

    def row(*args, **kw):
        if len(args[5]) < 3:                     # the sample the command times for its estimate
            return real(*args, **kw)
        calls.append(args[2])
        if len(calls) == 3:
            raise KeyboardInterrupt              # Ctrl-C while the third row is computed
        return real(*args, **kw)

    monkeypatch.setattr(rattle, "_row_task", row)
    out = tmp_path / "o"
    args = [DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:2:4", "--workers", "1", "--out", out]
    rc, so, err = run_cli(capsys, *args)
    assert rc == 130 and err == "interrupted; 2 of 4 rows kept, rerun to resume\n"
    journal = out / "clearance_oscillator_map.partial.csv"
    assert len(journal.read_text().splitlines()) == 1 + 2 * 3
    assert not (out / "clearance_oscillator_map.csv").exists()
    rc, so, err = run_cli(capsys, *args)
    assert rc == 0 and "2 rows resumed from clearance_oscillator_map.partial.csv" in so.splitlines()[0]
    assert "(2 rows resumed, 2 computed" in so and not journal.exists()
    settings = json.loads((out / "clearance_oscillator_map.json").read_text())["settings"]
    assert settings["amplitude"] == {"lo": 0.5, "hi": 2.0, "n": 4}


def _compiled_solver(monkeypatch, swallow=False):
    """Every solve interrupted inside, as a compiled solver lets the KeyboardInterrupt out: a SystemError caused
    by it, or (``swallow``) a failed solve, the signal recorded by the command's handler (SIGTERM)."""

    def solve(system, w, y0, method, retry=False):
        if swallow:
            parallel.request_stop(signal.SIGTERM)
            return SimpleNamespace(success=False, message="shooting did not converge")
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise SystemError("CPUDispatcher(<function _march>) returned a result with an exception set") from ki

    monkeypatch.setattr(rattle, "_solve", solve)


@pytest.mark.parametrize("swallow, code", [(False, 130), (True, 143)], ids=["system-error", "swallowed"])
def test_an_interrupt_in_the_compiled_solver_during_the_estimate_stops_the_command(tmp_path, capsys, monkeypatch,
                                                                                  swallow, code):
    """The estimate took the SystemError for a solver's failure (no estimate) and went on to the map."""
    _compiled_solver(monkeypatch, swallow)
    out = tmp_path / "o"
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:1:4", "--workers", "2",
                          "--out", out)
    assert rc == code, err
    assert err == "interrupted; 0 of 4 rows kept, rerun to resume\n"
    assert so.count("\n") == 1 and "estimated" not in so         # the plan's line only
    assert not out.exists()
    assert parallel.stop_requested() is None                     # the command forgets it when it returns


def test_an_interrupt_in_the_compiled_solver_during_a_row_stops_the_map_keeping_the_rows(tmp_path, capsys,
                                                                                        monkeypatch):
    real = rattle._row_task
    calls = []

    def row(*args, **kw):
        if len(args[5]) < 3:                     # the sample the command times for its estimate
            return real(*args, **kw)
        calls.append(args[2])
        if len(calls) == 3:                      # the third row is interrupted inside the solver
            _compiled_solver(monkeypatch)
        return real(*args, **kw)

    monkeypatch.setattr(rattle, "_row_task", row)
    out = tmp_path / "o"
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:2:4", "--workers", "1",
                          "--out", out)
    assert rc == 130 and err == "interrupted; 2 of 4 rows kept, rerun to resume\n"
    journal = out / "clearance_oscillator_map.partial.csv"
    assert len(journal.read_text().splitlines()) == 1 + 2 * 3 and "failed" not in journal.read_text()
    assert len(calls) == 3                       # the fourth row never started


def test_a_signal_raises_again_while_the_work_goes_on_and_not_while_it_stops(monkeypatch):
    """The handler records every signal; it raises unless the first one's interrupt is being handled."""
    parallel.clear_stop()
    try:
        with pytest.raises(KeyboardInterrupt):
            cli._interrupt(signal.SIGTERM, None)
        try:
            raise SystemError("a failure swallowing nothing")
        except SystemError:
            with pytest.raises(KeyboardInterrupt):       # a failure being handled: the work goes on, stop it
                cli._interrupt(signal.SIGINT, None)
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            cli._interrupt(signal.SIGINT, None)         # the cleanup of the first: recorded only
        assert parallel.stop_requested() == signal.SIGTERM
    finally:
        parallel.clear_stop()


# -- the processes of the command -------------------------------------------------------------------------
def _start(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "driveline", "map", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=dl.REPO_ROOT, **kw)


def _children_while_running(p):
    """The most child processes the command had at once, and every one seen."""
    proc, most, seen = psutil.Process(p.pid), 0, set()
    while p.poll() is None:
        try:
            kids = proc.children(recursive=True)
        except psutil.NoSuchProcess:
            break
        most = max(most, len(kids))
        seen |= {k.pid for k in kids}
        time.sleep(0.01)
    return most, seen


def _gone(pid):
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


@pytest.mark.processes
@pytest.mark.parametrize("workers, expected", [(1, 0), (2, 2)])
def test_the_command_starts_the_workers_it_is_told(tmp_path, workers, expected):
    p = _start(DISC, "--omega-bar", "0.5:1.5:30", "--amplitude", "0:2:6", "--workers", workers, "--out", tmp_path)
    most, seen = _children_while_running(p)
    o, e = p.communicate(timeout=HANG_S)
    assert p.returncode == 0, e
    assert most == expected, (most, o)
    assert all(_gone(k) for k in seen)


def _rows_in(journal):
    try:
        return max(0, len(journal.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


@pytest.mark.processes
@pytest.mark.parametrize("sig, to_group, code", [(signal.SIGINT, True, 130), (signal.SIGTERM, False, 143)])
def test_an_interrupt_stops_within_seconds_keeps_every_row_and_leaves_no_worker(tmp_path, sig, to_group, code):
    """Ctrl-C reaches the whole process group (a terminal sends it so); SIGTERM only the command."""
    p = _start(DISC, "--omega-bar", "0.5:1.5:20", "--amplitude", "0:2:4000", "--workers", 2, "--out", tmp_path,
               start_new_session=True)
    journal = tmp_path / "clearance_oscillator_map.partial.csv"
    deadline = time.monotonic() + 60
    while _rows_in(journal) < 3 * 20 and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = [c.pid for c in psutil.Process(p.pid).children(recursive=True)]
    assert len(workers) == 2
    t0 = time.monotonic()
    os.killpg(p.pid, sig) if to_group else os.kill(p.pid, sig)
    o, e = p.communicate(timeout=HANG_S)            # a hang bound, not a timing: the stop's time is printed
    print(f"{signal.Signals(sig).name}: stopped in {time.monotonic() - t0:.2f} s")
    assert p.returncode == code, e
    kept = _rows_in(journal)
    assert kept % 20 == 0 and kept >= 60
    assert e.splitlines()[-1] == f"interrupted; {kept // 20} of 4000 rows kept, rerun to resume"
    assert "Traceback" not in e
    assert all(_gone(w) for w in workers), [w for w in workers if not _gone(w)]


@pytest.mark.processes
def test_the_workers_do_not_outlive_a_killed_command(tmp_path):
    p = _start(DISC, "--omega-bar", "0.5:1.5:20", "--amplitude", "0:2:4000", "--workers", 2, "--out", tmp_path)
    journal = tmp_path / "clearance_oscillator_map.partial.csv"
    deadline = time.monotonic() + 60
    while _rows_in(journal) < 20 and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = [c.pid for c in psutil.Process(p.pid).children(recursive=True)]
    assert len(workers) == 2
    p.kill()
    p.communicate(timeout=HANG_S)
    deadline = time.monotonic() + 60             # a hang bound: they exit as soon as they notice
    while not all(_gone(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert all(_gone(w) for w in workers)


@pytest.mark.processes
def test_an_unreachable_scheduler_is_named_after_a_few_seconds(tmp_path):
    with socket.socket() as s:                    # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    out = tmp_path / "o"
    p = _start(DISC, "--omega-bar", "0.5:1.5:3", "--amplitude", "0:1:2", "--dask", address, "--out", out)
    try:
        o, e = p.communicate(timeout=HANG_S)          # a hang bound: the command gives up by itself after 5 s
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        pytest.fail("still waiting for the scheduler after 120 s")
    assert p.returncode == 2, e
    assert e.startswith(f"error: --dask {address}: no Dask scheduler answered at {address} within 5 s")
    assert e.count("\n") == 1 and not out.exists()


@pytest.mark.processes
def test_a_large_accepted_grid_keeps_memory_and_settings_small(tmp_path):
    """Four million points accepted (--max-points 1e7): the command states them, starts at once, and its
    memory does not grow with the grid; the settings hold the axes' specs."""
    p = _start(DISC, "--omega-bar", "0.9:1.1:2", "--amplitude", "0:2:2000000", "--max-points", "1e7",
               "--workers", 2, "--out", tmp_path, start_new_session=True)
    first = p.stdout.readline()
    assert first.startswith("clearance_oscillator: 4000000 points (2 omega_bar x 2000000 amplitude, 2000000 rows)")
    assert p.stdout.readline().startswith("  estimated ")
    proc = psutil.Process(p.pid)
    t0 = time.monotonic()
    base = proc.memory_info().rss
    most = base
    journal = tmp_path / "clearance_oscillator_map.partial.csv"
    while time.monotonic() - t0 < 4.0:
        most = max(most, proc.memory_info().rss)
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGTERM)
    _, e = p.communicate(timeout=HANG_S)
    assert p.returncode == 143, e
    assert _rows_in(journal) > 0
    assert most - base < 40e6, (base, most)
    settings = tmp_path / "clearance_oscillator_map.json"
    assert settings.stat().st_size < 4000
    assert json.loads(settings.read_text())["settings"]["amplitude"] == {"lo": 0.0, "hi": 2.0, "n": 2000000}


def test_an_estimate_the_rows_contradict_is_restated_as_the_map_goes(tmp_path, capsys, monkeypatch):
    """The sample said a microsecond a point; the rows say otherwise, and the command says so."""
    monkeypatch.setattr(rattle, "time_sample", lambda plan: (0.0, 1e-6, 1))
    monkeypatch.setattr(rattle, "PACE_QUIET", 0.0)              # a map of a second: re-estimated all the same
    rc, so, err = run_cli(capsys, DISC, "--omega-bar", "0.8:1.2:3", "--amplitude", "0.5:2:4", "--workers", "1",
                          "--out", tmp_path / "o")
    assert rc == 0, err
    lines = so.splitlines()
    assert lines[1].startswith("  estimated 1.2e-05 s")
    again = [x for x in lines if x.startswith("  re-estimated ")]
    assert again and "3 of 12 points done" in again[0] and "(the estimate before: 1.2e-05 s)" in again[0], so
