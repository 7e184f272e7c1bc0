"""The solver's thread policy: the default count from the cores other processes leave free,
the ``SIMULATE_THREADS`` override, the cap a study puts on its jobs — all from fake machine
samples (no timing)."""
import numpy as np
import pytest

from simulate import parallel
from simulate.parallel import (
    at_most,
    chunks,
    free_threads,
    n_threads,
    others_busy,
    threads,
    threads_used,
)
from studies._common import compute_chunks


@pytest.mark.parametrize("ncores", [1, 2, 4, 16])
def test_free_threads_idle_machine_uses_every_core_and_busy_one_never_more_than_free(ncores):
    assert free_threads(0.0, ncores) == ncores
    loads = np.linspace(0.0, 2.0 * ncores, 97)
    picked = np.array([free_threads(x, ncores) for x in loads])
    assert np.all(np.diff(picked) <= 0)                   # more load, never more threads
    assert picked.min() == 1 and picked.max() == ncores
    # a thread never lands on a core the others use more than FREE_MARGIN of
    assert np.all(picked <= np.maximum(1, ncores - loads + parallel.FREE_MARGIN))
    assert free_threads(ncores + 5.0, ncores) == 1        # all taken: still one thread


def test_free_threads_two_cores_one_spinning_process_gives_one_thread():
    assert free_threads(1.0, 2) == 1
    assert free_threads(0.6, 2) == 1       # a busy job that got 2/3 of a core from CFS
    assert free_threads(0.1, 2) == 2       # background noise leaves the core free


@pytest.mark.parametrize("bad", [float("nan"), -0.5, float("inf")])
def test_free_threads_rejects_a_load_that_is_not_a_core_count(bad):
    with pytest.raises(ValueError, match="non-negative number of cores"):
        free_threads(bad, 2)


def test_others_busy_subtracts_this_process(monkeypatch):
    monkeypatch.setattr(parallel.os, "cpu_count", lambda: 2)
    # 1 s wall, this process used 1 CPU-second, the machine was busy 2 of its 2 CPU-seconds
    before, after = (10.0, 5.0, (100.0, 200.0)), (11.0, 6.0, (102.0, 202.0))
    assert others_busy(before, after) == pytest.approx(1.0)
    # the machine busy only with this process: nobody else
    assert others_busy(before, (11.0, 6.0, (101.0, 202.0))) == pytest.approx(0.0)
    # without /proc/stat: the load average less this process
    monkeypatch.setattr(parallel.os, "getloadavg", lambda: (3.0, 0.0, 0.0))
    assert others_busy((10.0, 5.0, None), (11.0, 6.0, None)) == pytest.approx(2.0)


def test_default_follows_the_free_cores_one_thread_until_the_first_look(monkeypatch):
    monkeypatch.delenv("SIMULATE_THREADS", raising=False)
    monkeypatch.setattr(parallel, "cores", lambda: 2)
    clock = {"t": 100.0}
    samples = iter([(100.0, 0.0, (0.0, 0.0)),            # first look
                    (101.0, 1.0, (1.1, 2.0)),            # we used 1, others 0.1 (2 CPUs)
                    (102.0, 2.0, (3.1, 4.0))])           # we used 1, others 1.0
    monkeypatch.setattr(parallel.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(parallel, "_cpu_sample", lambda: next(samples))
    monkeypatch.setattr(parallel.time, "monotonic", lambda: clock["t"])
    policy = parallel._FreeCores()
    monkeypatch.setattr(parallel, "_free_cores", policy)
    assert parallel.default_threads() == 1
    clock["t"] = 100.2                                   # within the interval: no new look
    assert parallel.default_threads() == 1
    clock["t"] = 101.0
    assert parallel.default_threads() == 2
    clock["t"] = 102.0
    assert parallel.default_threads() == 1


def test_simulate_threads_env_wins_over_the_free_cores(monkeypatch):
    monkeypatch.setattr(parallel, "_free_cores", lambda: 2)
    monkeypatch.setenv("SIMULATE_THREADS", "1")
    assert parallel.default_threads() == 1
    monkeypatch.setenv("SIMULATE_THREADS", "")
    assert parallel.default_threads() == 2


@pytest.mark.parametrize("bad", ["two", "1.5", "0", "-1", "true"])
def test_simulate_threads_env_must_be_a_positive_integer(monkeypatch, bad):
    monkeypatch.setenv("SIMULATE_THREADS", bad)
    with pytest.raises(ValueError, match="SIMULATE_THREADS must be a positive integer"):
        parallel.default_threads()


@pytest.mark.parametrize("bad", [True, "2", 1.0, 0])
def test_threads_and_cap_reject_what_is_not_a_positive_integer(bad):
    with pytest.raises(ValueError, match="positive integer"):
        with threads(bad):
            pass
    with pytest.raises(ValueError, match="positive integer"):
        with at_most(bad):
            pass


def test_threads_used_records_the_most_threads_a_loop_got():
    with threads(parallel.cores()):
        chunks(10)                                       # few pairs: one thread
        assert threads_used() == 1
        chunks(10**7)
        assert threads_used() == parallel.cores()
    with threads(1):
        assert threads_used() == 1


def _asks_two():
    with threads(min(2, parallel.numba.config.NUMBA_NUM_THREADS)):
        return n_threads()


def test_study_jobs_share_the_cores(monkeypatch):
    import dask
    monkeypatch.setattr(parallel, "cores", lambda: 4)
    # 4 cores, 4 jobs at once: one thread each even when a job asks for two
    with dask.config.set(num_workers=4):
        got = compute_chunks(_asks_two, [{}] * 4, scheduler="threads", progress=False)
    assert got == [1] * 4
    # 4 cores, 2 jobs at once (or a cluster with 2 worker threads on this host): two each
    with dask.config.set(num_workers=2):
        got = compute_chunks(_asks_two, [{}] * 2, scheduler="threads", progress=False)
    assert got == [min(2, parallel.numba.config.NUMBA_NUM_THREADS)] * 2
    # one job at a time (sync): the cap is every core
    assert compute_chunks(_asks_two, [{}], scheduler="sync", progress=False) == \
        [min(2, parallel.numba.config.NUMBA_NUM_THREADS)]


@pytest.mark.skipif(not parallel.os.path.exists("/proc/stat"), reason="no /proc/stat")
def test_real_samples_give_a_core_count_within_the_machine():
    a = parallel._cpu_sample()
    sum(i * i for i in range(200_000))                   # some CPU time of our own
    b = parallel._cpu_sample()
    busy, total = b[2][0] - a[2][0], b[2][1] - a[2][1]
    # busy within total, both grow (whole clock ticks as seconds: 1e-9 for the rounding)
    assert -1e-9 <= busy <= total + 1e-9
    assert b[1] >= a[1]
    others = others_busy(a, b)
    assert np.isfinite(others) and 0 <= others <= parallel.os.cpu_count()
    assert 1 <= free_threads(others, parallel.cores()) <= parallel.cores()


def _pid_once_both_run(folder):
    """This worker's pid, once two tasks have started (each leaves a file; one worker
    running both would wait here for the second until the 60 s timeout)."""
    import os
    import time

    open(os.path.join(folder, f"{os.getpid()}-{time.monotonic_ns()}"), "w").close()
    t0 = time.monotonic()
    while len(os.listdir(folder)) < 2 and time.monotonic() - t0 < 60:
        time.sleep(0.02)
    return os.getpid()


def test_process_pool_runs_two_tasks_on_two_workers(tmp_path):
    """dask's process pool hands out 6 ready tasks at once by default: two tasks then ran
    in one worker, one after the other (the main job on one core)."""
    import os

    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs two cores")
    pids = compute_chunks(_pid_once_both_run, [{"folder": str(tmp_path)}] * 2,
                          scheduler="processes", progress=False)
    assert len(set(pids)) == 2 and os.getpid() not in pids


def test_workers_are_forked_only_when_nothing_else_runs():
    import threading

    from studies._common import _start_method

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert _start_method() == "spawn"       # a second thread may hold a lock
    finally:
        stop.set()
        t.join()
    from numba.np.ufunc import parallel as numba_pool

    expect = "spawn" if numba_pool._is_initialized else "fork"
    assert _start_method() == expect


def _pid_and(x):
    import os

    return os.getpid(), x


def _fails(x):
    raise ValueError(f"bad {x}")


def test_side_by_side_runs_the_others_in_their_own_processes_and_keeps_order():
    import os

    from studies._common import _start_method, side_by_side

    out = side_by_side([(_pid_and, (1,)), (_pid_and, (2,)), (_pid_and, (3,))])
    assert [x for _, x in out] == [1, 2, 3]
    assert out[0][0] == os.getpid()
    if _start_method() == "fork":
        assert len({p for p, _ in out}) == 3
    with pytest.raises(ValueError, match="bad 2"):
        side_by_side([(_pid_and, (1,)), (_fails, (2,))])
