"""Ctrl-C and SIGTERM stop ``python -m driveline map`` at every stage, and nothing outlives it.

Each test starts the command on a slow system (``data/three_dof_chain.toml``: three
inertias and an unsmoothed backlash, solved by the exact solver, whose points near the lowest
frequencies a map may have take up to a second, most of it inside numba-compiled code), waits
for a stage (the start, the estimate, the pool starting, a long point), sends the signal and
checks the end: exit status 130 (SIGINT) or 143 (SIGTERM), one line and no traceback on standard
error, every process it started gone. Ctrl-C goes to the whole process group, as a terminal sends
it; SIGTERM to the command alone, as ``kill`` does. A run that has not ended ``HANG`` seconds after
its signal has hung: the tests bound the wait, they do not time the stop (the machine is shared).
The stop times are printed (``pytest -s``).

A single compiled call that runs for minutes keeps the interpreter (Python runs a signal handler
between bytecodes; numba's nopython code holds it until it returns): the command's hard stop ends it
a few seconds after the signal all the same, with the same status and line (tested with a call in C
that never gives the interpreter back). On this file the exact solver's retry of the point
omega_bar = 0.001, amplitude 31.4 N m (settle_periods 50) stays in one ``_march`` call for more
than a quarter of an hour: the grids here keep clear of it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest
from hang import HANG_S

import driveline as dl

pytestmark = [pytest.mark.processes,
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/<pid>/status")]

SLOW = Path(__file__).parent / "data" / "three_dof_chain.toml"
#: 200 points near the lowest frequencies a map may have (long periods: 0.2 to 0.7 s a point here; at
#: 0.001 itself a retry of a point can stay long inside one compiled call: see the module's docstring)
GRID = ["--omega-bar", "0.002:0.004:10", "--amplitude", "20:40:20"]
#: seconds after its signal when a command still running has hung
HANG = HANG_S
#: seconds to wait for a stage (numba may compile the solver's kernels first, on a busy machine)
STAGE = HANG_S
CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


class _Command:
    """``python -m driveline map`` in a session of its own, its output read as it comes, its processes
    watched."""

    def __init__(self, tmp_path: Path, *args: str, python: tuple[str, ...] = (),
                 launch: tuple[str, ...] = ("-m", "driveline"), grid: list[str] = GRID,
                 env: dict[str, str] | None = None) -> None:
        self.out = tmp_path / "out"
        self.t0 = time.monotonic()
        self.p = subprocess.Popen([sys.executable, *python, *launch, "map", str(SLOW), *grid, *args,
                                   "--out", str(self.out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, errors="replace", cwd=dl.REPO_ROOT, start_new_session=True,
                                  env=env)
        self.lines: list[str] = []
        self.err: list[str] = []
        self.kids: set[int] = set()
        self._readers = [threading.Thread(target=self._read, args=(self.p.stdout, self.lines), daemon=True),
                         threading.Thread(target=self._read, args=(self.p.stderr, self.err), daemon=True),
                         threading.Thread(target=self._watch, daemon=True)]
        for t in self._readers:
            t.start()

    @staticmethod
    def _read(stream, into: list[str]) -> None:
        for line in stream:
            into.append(line)

    def _watch(self) -> None:
        proc = psutil.Process(self.p.pid)
        while self.p.poll() is None:
            try:
                self.kids |= {k.pid for k in proc.children(recursive=True)}
            except psutil.NoSuchProcess:
                return
            time.sleep(0.005)

    def wait_for(self, what: str, ready) -> None:
        deadline = time.monotonic() + STAGE
        while not ready():
            if self.p.poll() is not None:
                pytest.fail(f"the command ended (status {self.p.returncode}) before {what}: {''.join(self.err)}")
            if time.monotonic() > deadline:
                self.kill()
                pytest.fail(f"no {what} within {STAGE:g} s")
            time.sleep(0.001)

    def caught(self) -> set[int]:
        """The signals the command's process has handlers for (``SigCgt`` of /proc/<pid>/status)."""
        try:
            text = Path(f"/proc/{self.p.pid}/status").read_text()
        except OSError:
            return set()
        mask = int(next(x for x in text.splitlines() if x.startswith("SigCgt:")).split()[1], 16)
        return {s for s in range(1, 65) if mask >> (s - 1) & 1}

    def send(self, sig: int) -> None:
        self.sent = time.monotonic()
        if sig == signal.SIGINT:
            os.killpg(self.p.pid, sig)         # Ctrl-C: the terminal signals the whole process group
        else:
            os.kill(self.p.pid, sig)

    def end(self) -> tuple[int, float]:
        """The exit status and the seconds from the signal to the end (failing after ``HANG``)."""
        deadline = self.sent + HANG
        while self.p.poll() is None:
            if time.monotonic() > deadline:
                self.kill()
                pytest.fail(f"still running {HANG:g} s after the signal: hung; stderr: {''.join(self.err)}")
            time.sleep(0.01)
        took = time.monotonic() - self.sent
        for t in self._readers:
            t.join(10)
        return self.p.returncode, took

    def kill(self) -> None:
        for pid in [self.p.pid, *self.kids]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def left(self) -> list[int]:
        """Processes of the command still alive (a short grace: the kernel reaps the killed)."""
        deadline = time.monotonic() + 10
        while True:
            alive = [k for k in self.kids if not _gone(k)]
            if not alive or time.monotonic() > deadline:
                return alive
            time.sleep(0.05)


@pytest.fixture(scope="module", autouse=True)
def _kernels_compiled(tmp_path_factory):
    """One map run to its end first: numba compiles the solver's kernels into its cache once (a minute on a
    busy machine), so that each test's stage is the map's, not the compilation's."""
    out = tmp_path_factory.mktemp("warm")
    subprocess.run([sys.executable, "-m", "driveline", "map", str(SLOW), "--omega-bar", "1:1:1", "--amplitude",
                    "20:20:1", "--workers", "1", "--out", str(out)], cwd=dl.REPO_ROOT, capture_output=True,
                   check=True, timeout=HANG_S)


@pytest.fixture(scope="module")
def _import_kernels_only(tmp_path_factory):
    """A numba cache holding what the package compiles as it is imported, and not the exact solver's
    kernels, which a map then compiles in its estimate (seconds)."""
    cache = tmp_path_factory.mktemp("numba-import-only")
    subprocess.run([sys.executable, "-c", "import driveline"], env={**os.environ, "NUMBA_CACHE_DIR": str(cache)},
                   cwd=dl.REPO_ROOT, check=True, timeout=HANG_S)
    return cache


def _gone(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def _check_stopped(cmd: _Command, sig: int, stage: str, rows: int = 20, per_row: int = 10) -> None:
    code, took = cmd.end()
    err = "".join(cmd.err)
    print(f"{stage}: {signal.Signals(sig).name} -> exit {code} in {took:.2f} s "
          f"({len(cmd.kids)} child processes)")
    assert code == CODES[sig], (stage, code, err)
    assert "Traceback" not in err, err
    assert err.splitlines()[-1].startswith("interrupted"), err
    assert cmd.left() == [], f"{stage}: processes left: {cmd.left()}"
    # every row the message counts is in the journal, nothing else was written
    if (cmd.out / f"{SLOW.stem}_map.partial.csv").exists():
        lines = len((cmd.out / f"{SLOW.stem}_map.partial.csv").read_text().splitlines()) - 1
        assert f"interrupted; {max(0, lines) // per_row} of {rows} rows kept" in err, (lines, err)
    assert not (cmd.out / f"{SLOW.stem}_map.csv").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("delay", [0.0, 0.05, 0.3])
def test_a_signal_as_the_command_starts_stops_it(tmp_path, sig, delay):
    """From the moment the command handles the signals (right after the package's imports): the
    parsing, the file, the plan, the compilation of its hard stop."""
    cmd = _Command(tmp_path, "--workers", "2")
    cmd.wait_for("handler of SIGTERM", lambda: signal.SIGTERM in cmd.caught())
    time.sleep(delay)
    cmd.send(sig)
    _check_stopped(cmd, sig, f"start-up +{delay:g} s")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("delay", [0.0, 0.2, 0.5])
def test_a_signal_during_the_estimate_stops_it(tmp_path, sig, delay):
    """The estimate solves a point in the command's own process before any pool exists; a Ctrl-C there
    could come back from the compiled solver as a SystemError, which the estimate took for a failure."""
    cmd = _Command(tmp_path, "--workers", "2")
    cmd.wait_for("plan line", lambda: len(cmd.lines) >= 1)
    time.sleep(delay)
    assert len(cmd.lines) == 1, cmd.lines         # still estimating
    cmd.send(sig)
    _check_stopped(cmd, sig, f"estimate +{delay:g} s")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("delay", [0.0, 0.005, 0.01, 0.02])
def test_a_signal_while_the_pool_starts_stops_it(tmp_path, sig, delay):
    """Right after the estimate's line the pool is started: within milliseconds its workers are forked
    and set up (their initializer). A worker that ran the parent's handler there printed 'Exception in
    initializer ... KeyboardInterrupt', broke the pool, or hung in the fork's lock handling."""
    cmd = _Command(tmp_path, "--workers", "2")
    cmd.wait_for("estimate line", lambda: len(cmd.lines) >= 2)
    time.sleep(delay)
    cmd.send(sig)
    _check_stopped(cmd, sig, f"pool start +{delay:g} s")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("delay", [0.5, 1.5, 3.0])
def test_a_signal_during_a_long_point_in_this_process_stops_it(tmp_path, sig, delay):
    """--workers 1: the points are solved in the command's process, mostly inside compiled code; an
    interrupt there must stop the map, not fail the point (and leave every later signal ignored)."""
    cmd = _Command(tmp_path, "--workers", "1")
    cmd.wait_for("estimate line", lambda: len(cmd.lines) >= 2)
    time.sleep(delay)
    cmd.send(sig)
    _check_stopped(cmd, sig, f"long point (--workers 1) +{delay:g} s")
    assert cmd.kids == set()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_second_signal_while_it_stops_does_not_spoil_the_end(tmp_path, sig):
    """Two signals in a row (an impatient Ctrl-C): the first decides the status, the second neither
    prints a traceback nor keeps the command alive."""
    cmd = _Command(tmp_path, "--workers", "2")
    cmd.wait_for("estimate line", lambda: len(cmd.lines) >= 2)
    time.sleep(1.0)
    cmd.send(sig)
    time.sleep(0.05)
    try:
        os.killpg(cmd.p.pid, signal.SIGINT) if sig == signal.SIGINT else os.kill(cmd.p.pid, signal.SIGTERM)
    except ProcessLookupError:
        pass
    _check_stopped(cmd, sig, "two signals")


#: ``python -c`` with this runs ``python -m driveline`` with the exact solver wrapped as a long compiled
#: call (it says so on stderr, sleeps a second, then solves) out of which an interrupt comes as numba let
#: it out: as its dispatcher's SystemError (the cause kept), or not at all (the call returns as a failed
#: solve); argv[1] is the mode
_COMPILED = """
import runpy, sys, time, types
from driveline import exact
mode = sys.argv.pop(1)
real = exact.steady_state
def steady_state(*args, **kwargs):
    try:
        print("in the compiled solver", file=sys.stderr, flush=True)
        time.sleep(1.0)
        return real(*args, **kwargs)
    except KeyboardInterrupt as exc:
        if mode == "system-error":
            raise SystemError("CPUDispatcher(<function _march>) returned a result with an exception set") from exc
        return types.SimpleNamespace(success=False, message="shooting did not converge")
exact.steady_state = steady_state
runpy.run_module("driveline", run_name="__main__")
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("stage, workers, lines", [("estimate", 2, 1), ("long point", 1, 2)],
                         ids=["estimate", "long-point"])
@pytest.mark.parametrize("mode", ["system-error", "swallowed"])
def test_an_interrupt_the_compiled_solver_mangles_still_stops_the_map(tmp_path, sig, stage, workers, lines, mode):
    """What numba makes of a KeyboardInterrupt raised while a compiled function calls back into Python:
    a SystemError ('returned a result with an exception set'), once taken for a failed point (the map
    went on, and the handler ignored every later signal), or nothing at all. Either way the map stops."""
    # 64 points: the estimate solves one point (twice); the map would take minutes
    cmd = _Command(tmp_path, "--workers", str(workers), launch=("-c", _COMPILED, mode),
                   grid=["--omega-bar", "0.002:0.004:8", "--amplitude", "20:40:8"])
    cmd.wait_for(f"{lines} lines", lambda: len(cmd.lines) >= lines)
    solves = cmd.err.count("in the compiled solver\n")
    cmd.wait_for("a solve", lambda: cmd.err.count("in the compiled solver\n") > solves)
    time.sleep(0.2)                                   # inside its second asleep
    cmd.send(sig)
    _check_stopped(cmd, sig, f"{stage} ({mode})", rows=8, per_row=8)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("delay", [0.5, 2.0])
def test_a_signal_while_numba_compiles_the_solver_stops_the_map(tmp_path, _import_kernels_only, sig, delay):
    """The first map after a change of the solver compiles its kernels (seconds) in the estimate. An
    interrupt raised inside one of LLVM's callbacks is lost ('Exception ignored on calling ctypes callback
    function', with a traceback) and LLVM goes on with a bad value: a segmentation fault was seen. The
    handler holds the interrupt back while llvmlite runs and raises it a moment later."""
    import shutil

    cache = tmp_path / "numba"
    shutil.copytree(_import_kernels_only, cache)          # the exact solver's kernels not compiled yet
    cmd = _Command(tmp_path, "--workers", "2", env={**os.environ, "NUMBA_CACHE_DIR": str(cache)})
    cmd.wait_for("plan line", lambda: len(cmd.lines) >= 1)
    time.sleep(delay)
    assert len(cmd.lines) == 1, cmd.lines                 # still compiling and estimating
    cmd.send(sig)
    _check_stopped(cmd, sig, f"numba compiling +{delay:g} s")
    assert "Exception ignored" not in "".join(cmd.err)


#: ``python -c`` with this runs ``python -m driveline`` with the exact solver made, from its call argv[1] + 1
#: on, a call in C that keeps the interpreter for hours (a compiled solver that does not return)
_HOLDING = """
import runpy, sys
from driveline import exact
after = int(sys.argv.pop(1))
real = exact.steady_state
calls = [0]
def steady_state(*args, **kwargs):
    calls[0] += 1
    if calls[0] > after:
        print("holding the interpreter", file=sys.stderr, flush=True)
        sum(range(10 ** 14))
    return real(*args, **kwargs)
exact.steady_state = steady_state
runpy.run_module("driveline", run_name="__main__")
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("after, workers", [(1, 2), (20, 1)], ids=["estimate", "third-row"])
def test_a_compiled_call_that_keeps_the_interpreter_is_stopped_all_the_same(tmp_path, sig, after, workers):
    """No Python handler runs while compiled code holds the interpreter: the command's hard stop (a
    handler in C) ends it a few seconds after the signal, with its status and the rows kept."""
    cmd = _Command(tmp_path, "--workers", str(workers), launch=("-c", _HOLDING, str(after)),
                   grid=["--omega-bar", "0.002:0.004:8", "--amplitude", "20:40:8"])
    cmd.wait_for("the interpreter held", lambda: "holding the interpreter\n" in cmd.err)
    time.sleep(0.5)
    cmd.send(sig)
    _check_stopped(cmd, sig, f"a call keeping the interpreter ({'estimate' if after == 1 else 'a row'})",
                   rows=8, per_row=8)


def test_the_workers_end_with_a_killed_command_even_inside_a_long_point(tmp_path):
    """SIGKILL of the command while both workers are inside long compiled points: the kernel's
    parent-death signal ends them (a thread watching the parent would wait for the compiled code to
    give the interpreter back)."""
    cmd = _Command(tmp_path, "--workers", "2")
    cmd.wait_for("two workers", lambda: len(cmd.kids) >= 2)
    time.sleep(2.0)
    workers = sorted(cmd.kids)
    assert all(not _gone(w) for w in workers), "a worker ended before the kill"
    cmd.sent = time.monotonic()
    os.kill(cmd.p.pid, signal.SIGKILL)
    deadline = time.monotonic() + HANG
    while not all(_gone(w) for w in workers):
        if time.monotonic() > deadline:
            for w in workers:
                try:
                    os.kill(w, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            pytest.fail(f"workers alive {HANG:g} s after the command was killed")
        time.sleep(0.01)
    print(f"SIGKILL of the command: its {len(workers)} workers gone in {time.monotonic() - cmd.sent:.2f} s")
    cmd.p.wait(HANG)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_package_is_imported(tmp_path, sig):
    """Before the command's code runs, while ``python -m driveline`` imports the package: the package's
    start guard (``driveline._stop_while_starting``) ends it with 130 or 143 and one line, nothing started."""
    cmd = _Command(tmp_path, "--workers", "2", python=("-X", "importtime"))
    # the package's first modules imported (-X importtime writes a line as each import ends)
    cmd.wait_for("import of driveline._validate", lambda: any("driveline._validate" in x for x in cmd.err))
    assert signal.SIGTERM in cmd.caught()                  # the package's start guard holds already
    cmd.send(sig)
    code, took = cmd.end()
    err = "".join(x for x in cmd.err if not x.startswith("import time:"))
    print(f"package import: {signal.Signals(sig).name} -> exit {code} in {took:.2f} s")
    assert code == CODES[sig], (code, err)
    assert "Traceback" not in err and err == "interrupted while starting; nothing done\n", err
    assert cmd.kids == set() and not cmd.out.exists()


def test_the_start_guard_is_set_only_by_the_command_and_given_back_by_it():
    """Imported as a library (here, by pytest) the package leaves the signals alone; the command's
    main gives Python's handling back to every command but map (which sets its own)."""
    from driveline import _stop_while_starting, cli

    assert signal.getsignal(signal.SIGINT) is not _stop_while_starting
    old = {s: signal.signal(s, _stop_while_starting) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        cli._release_start_guard()
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    finally:
        for s, h in old.items():
            signal.signal(s, h)
