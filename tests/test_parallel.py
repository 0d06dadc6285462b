"""Independent tasks through an executor: the results keep the tasks' order, whatever the cost order; the
interrupts a compiled function mangles are still interrupts; the pool's workers never run a signal handler
of the parent's and end with it."""

import os
import signal
import subprocess
import sys
import time

import psutil
import pytest
from hang import HANG_S

from driveline import parallel


def _square_plus(x, y):
    return x * x + y


def test_run_keeps_the_order_of_the_tasks_serially_and_on_a_pool():
    tasks = [(i, 1) for i in range(6)]
    want = [i * i + 1 for i in range(6)]
    assert parallel.run(_square_plus, tasks) == want
    assert parallel.run(_square_plus, tasks, cost=[0, 5, 1, 4, 2, 3]) == want
    seen = []
    parallel.run(_square_plus, tasks, progress=lambda d, n: seen.append((d, n)), cost=[1] * 6)
    assert seen == [(d, 6) for d in range(1, 7)]


@pytest.mark.processes
def test_run_keeps_the_order_on_a_pool():
    tasks = [(i, 1) for i in range(6)]
    with parallel.local_executor(2) as ex:
        assert parallel.run(_square_plus, tasks, ex, cost=[0, 5, 1, 4, 2, 3]) == [i * i + 1 for i in range(6)]


def test_run_rejects_a_cost_per_task_mismatch():
    with pytest.raises(ValueError, match="cost must be one estimate per task"):
        parallel.run(_square_plus, [(1, 2), (3, 4)], cost=[1.0])


def _blas_threads_here():
    from threadpoolctl import threadpool_info

    return sorted({d["num_threads"] for d in threadpool_info() if d.get("user_api") == "blas"})


@pytest.mark.processes
def test_pool_workers_share_the_cores_out_between_their_blas_threads():
    with parallel.local_executor(2) as ex:
        got = parallel.run(_blas_threads_here, [()] * 2, ex)
    assert got == [[parallel.blas_threads(2)]] * 2
    assert parallel.blas_threads(2) == max(1, (__import__("os").cpu_count() or 1) // 2)
    assert parallel.blas_threads(10 ** 6) == 1


def _compiled_system_error():
    """A KeyboardInterrupt as a numba dispatcher lets it out: a SystemError raised from it."""
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise SystemError("CPUDispatcher(<function _march>) returned a result with an exception set") from ki
    except SystemError as exc:
        return exc


def test_an_interrupt_is_told_from_a_failure_also_when_a_compiled_function_mangled_it():
    parallel.clear_stop()
    assert parallel.is_interrupt(KeyboardInterrupt())
    assert parallel.is_interrupt(_compiled_system_error())
    assert not parallel.is_interrupt(ValueError("shooting did not converge"))
    assert not parallel.is_interrupt(SystemError("a compiled function's own error"))
    assert [type(e) for e in parallel.exception_chain(_compiled_system_error())] == [SystemError, KeyboardInterrupt]
    parallel.check_stop()                       # nothing recorded: nothing raised
    # once a stop signal is recorded, whatever comes is the interrupt, and an interrupt swallowed is raised
    parallel.request_stop(signal.SIGTERM)
    parallel.request_stop(signal.SIGINT)
    try:
        assert parallel.stop_requested() == signal.SIGTERM          # the first decides
        assert parallel.is_interrupt(ValueError("a pool whose workers the signal ended"))
        with pytest.raises(KeyboardInterrupt):
            parallel.check_stop()
    finally:
        parallel.clear_stop()
    assert parallel.stop_requested() is None


def test_a_handler_can_tell_whether_an_interrupt_is_being_handled():
    assert not parallel.unwinding_interrupt()
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        assert parallel.unwinding_interrupt()
        try:
            raise OSError("while the pool stops")
        except OSError:
            assert parallel.unwinding_interrupt()          # raised while handling the interrupt
    try:
        raise ValueError("a failed point")
    except ValueError:
        assert not parallel.unwinding_interrupt()
    try:
        raise _compiled_system_error()
    except SystemError:
        assert parallel.unwinding_interrupt()


#: a parent whose pool workers start slowly (a second in front of their initializer), with handlers that
#: raise KeyboardInterrupt as the command's do; it prints each worker's pid as it starts, then what the
#: tasks saw: SIGINT ignored and no signal blocked in the worker
_SLOW_START = """
import os, signal, sys, time
from driveline import parallel

real = parallel._worker_init

def slow_init(*args):
    print("starting", os.getpid(), flush=True)
    time.sleep(1.0)
    real(*args)

def seen():
    return (signal.getsignal(signal.SIGINT) is signal.SIG_IGN,
            sorted(signal.pthread_sigmask(signal.SIG_BLOCK, [])))

def interrupt(signum, frame):
    raise KeyboardInterrupt

parallel._worker_init = slow_init
signal.signal(signal.SIGINT, interrupt)
signal.signal(signal.SIGTERM, interrupt)
with parallel.local_executor(2) as ex:
    print("results", parallel.run(seen, [()] * 4, ex), flush=True)
"""


@pytest.mark.processes
def test_a_signal_while_the_workers_start_never_reaches_their_python_code():
    """The workers inherit the parent's handlers (which raise KeyboardInterrupt); forked with the stop
    signals blocked, they take a Ctrl-C only once they ignore it: no 'Exception in initializer'."""
    p = subprocess.Popen([sys.executable, "-c", _SLOW_START], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, start_new_session=True)
    try:
        pids = [int(p.stdout.readline().split()[1]) for _ in range(2)]
        for pid in pids:                    # Ctrl-C reaches the workers too (a terminal signals the group)
            os.kill(pid, signal.SIGINT)
        out, err = p.communicate(timeout=HANG_S)
    finally:
        p.kill()
    assert p.returncode == 0, err
    assert "Traceback" not in err and "Exception in initializer" not in err, err
    assert out.strip().splitlines()[-1] == "results " + repr([(True, [])] * 4)


#: a parent whose two pool workers sit in one long call in C that never gives the interpreter's lock back
_HOLDING = """
import time
from driveline import parallel

def hold():
    return sum(range(10 ** 14))

with parallel.local_executor(2) as ex:
    futures = [ex.submit(hold) for _ in range(2)]
    time.sleep(1.0)
    print("holding", flush=True)
    time.sleep(600)
"""


@pytest.mark.processes
def test_the_workers_end_with_a_killed_parent_even_inside_a_call_that_holds_the_interpreter():
    """SIGKILL of the parent: the kernel's parent-death signal ends the workers at once; a thread watching
    the parent could not run before the call gave the lock back (hours here)."""
    p = subprocess.Popen([sys.executable, "-c", _HOLDING], stdout=subprocess.PIPE, text=True,
                         start_new_session=True)
    assert p.stdout.readline() == "holding\n"
    workers = [c.pid for c in psutil.Process(p.pid).children()]
    assert len(workers) == 2
    p.kill()
    p.wait(60)
    deadline = time.monotonic() + 60                # a hang bound, not a timing
    while not all(_gone(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    alive = [w for w in workers if not _gone(w)]
    for w in alive:
        os.kill(w, signal.SIGKILL)
    assert alive == []


def _gone(pid):
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True
