"""Independent tasks through an executor: the results keep the tasks' order, whatever the cost order."""

import pytest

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
