"""benchmarks/busy.py: a command run beside CPU hogs keeps its exit status, and the hogs stop with it."""

import subprocess
import sys

import psutil
import pytest
from hang import HANG_S

from driveline import REPO_ROOT

pytestmark = [pytest.mark.processes, pytest.mark.book]


def test_the_command_runs_beside_the_hogs_and_its_status_is_returned():
    busy = REPO_ROOT / "benchmarks" / "busy.py"
    p = subprocess.run([sys.executable, str(busy), "--hogs", "2", "--", sys.executable, "-c", "raise SystemExit(3)"],
                       capture_output=True, text=True, timeout=HANG_S)
    assert p.returncode == 3, p.stderr
    lines = p.stdout.strip().splitlines()
    assert lines[-1].startswith("busy.py: ") and "exited 3" in lines[-1] and "with 2 hogs" in lines[-1]
    # the hogs are gone with the command (their pids are in the summary)
    pids = [int(x) for x in lines[-1].split("(pids ")[1].rstrip(")").split()]
    assert len(pids) == 2
    for pid in pids:
        alive = psutil.pid_exists(pid)
        if alive:
            try:
                alive = psutil.Process(pid).status() != psutil.STATUS_ZOMBIE and \
                    "busy.py" in " ".join(psutil.Process(pid).cmdline())
            except psutil.NoSuchProcess:
                alive = False
        assert not alive, pid


def test_no_command_is_an_error_that_says_what_to_pass():
    p = subprocess.run([sys.executable, str(REPO_ROOT / "benchmarks" / "busy.py")], capture_output=True, text=True,
                       timeout=HANG_S)
    assert p.returncode == 2 and "pass the command after --" in p.stderr
