"""parallel.run keeps few tasks in flight, consumes its tasks lazily and cancels what is queued on an
interrupt (a thread pool here: the same code path as a process pool, without starting processes)."""

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from driveline import parallel


def _slow_square(x):
    time.sleep(0.01)
    return x * x


class _Watched(ThreadPoolExecutor):
    """A pool that counts the tasks submitted and not yet finished."""

    def __init__(self, n):
        super().__init__(n)
        self.lock, self.outstanding, self.most, self.submitted = threading.Lock(), 0, 0, 0

    def submit(self, fn, *args):
        with self.lock:
            self.outstanding += 1
            self.submitted += 1
            self.most = max(self.most, self.outstanding)
        f = super().submit(fn, *args)
        f.add_done_callback(self._done)
        return f

    def _done(self, _):
        with self.lock:
            self.outstanding -= 1


def test_run_keeps_a_bounded_window_and_reads_its_tasks_lazily():
    made = []

    def tasks():
        for i in range(200):
            made.append(i)
            yield (i,)

    seen = []
    with _Watched(2) as ex:
        out = parallel.run(_slow_square, tasks(), ex, in_flight=4, total=200,
                           on_result=lambda i, r: seen.append((len(made), i)))
    assert out == [i * i for i in range(200)]
    assert ex.most <= 4
    assert seen[0][0] <= 5            # the first result came when only the window had been read
    # the default window is twice the workers
    with _Watched(3) as ex:
        assert parallel.run(_slow_square, [(i,) for i in range(30)], ex) == [i * i for i in range(30)]
    assert ex.most <= 6
    # collect=False keeps nothing: the results go to on_result only
    got = {}
    assert parallel.run(_slow_square, [(i,) for i in range(5)], collect=False,
                        on_result=lambda i, r: got.setdefault(i, r)) == []
    assert got == {i: i * i for i in range(5)}


def test_an_interrupt_cancels_the_queued_tasks():
    def stop(i, r):
        if i == 3:
            raise KeyboardInterrupt

    with _Watched(2) as ex:
        with pytest.raises(KeyboardInterrupt):
            parallel.run(_slow_square, [(i,) for i in range(1000)], ex, on_result=stop)
    assert ex.submitted < 20


def test_local_executor_names_the_flag_of_a_bad_count():
    with pytest.raises(ValueError, match="--workers must be an integer >= 1, got 0"):
        with parallel.local_executor(0, name="--workers"):
            pass
    with parallel.local_executor(1) as ex:
        assert ex is None             # one worker: this process, no pool
