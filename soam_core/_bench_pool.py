"""soam bench's executors: a local process pool or a Dask distributed cluster.

Split from :mod:`soam_core.bench`, which re-exports these names.
"""

from __future__ import annotations

import os
from collections import deque
from typing import Callable


from ._bench_args import BenchUsageError
from ._bench_jobs import Job, failed_result, run_job

#: Seconds to wait for a Dask scheduler to answer (``soam bench`` passes
#: :data:`soam_core.bench.CONNECT_TIMEOUT`, this value unless changed there).
CONNECT_TIMEOUT = 15.0


# ============================================================================ executors
def _init_worker() -> None:
    # Ctrl-C is the parent's business: it stops the pool and keeps what finished.
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _dead_worker_reason(pool) -> str:
    codes = []
    try:
        for p in list(getattr(pool, "_processes", {}).values()):
            if p.exitcode not in (None, 0):
                codes.append(p.exitcode)
    except Exception:
        pass
    how = ""
    if codes:
        c = codes[0]
        how = f" (killed by signal {-c}{', likely the out-of-memory killer' if c == -9 else ''})" \
            if c < 0 else f" (exit status {c})"
    return f"the worker process running this job died{how}"


def _kill_pool(pool) -> None:
    try:
        for p in list(getattr(pool, "_processes", {}).values()):
            p.terminate()
    except Exception:
        pass
    pool.shutdown(wait=False, cancel_futures=True)


def run_local(jobs: list[Job], *, workers: int, on_result: Callable[[dict], None],
              on_tick: Callable[[int], None] | None = None,
              fn: Callable[[Job], dict] = run_job) -> None:
    """Run ``jobs`` on a local process pool; ``on_result`` gets every job's result.

    At most ``workers`` jobs are in flight, so those are the running ones.  If a
    worker dies (``BrokenProcessPool``), the pool is replaced: a job that was
    alone in flight is the culprit and fails; the jobs of a round with several
    in flight are run again one at a time, so only the culprit fails.
    """
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context("spawn")
    pending = deque(jobs)
    suspects: deque[Job] = deque()  # run alone, after a crash with several in flight
    inflight: dict = {}  # future -> Job
    pool = None
    try:
        while pending or suspects or inflight:
            if pool is None:
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                           initializer=_init_worker)
            if suspects:
                if not inflight:
                    job = suspects.popleft()
                    inflight[pool.submit(fn, job)] = job
            else:
                while pending and len(inflight) < workers:
                    job = pending.popleft()
                    inflight[pool.submit(fn, job)] = job
            done, _ = wait(list(inflight), timeout=0.5, return_when=FIRST_COMPLETED)
            crashed: list[Job] = []
            for f in done:
                job = inflight.pop(f)
                if on_tick is not None:
                    on_tick(len(inflight))
                try:
                    res = f.result()
                except BrokenProcessPool:
                    crashed.append(job)
                    continue
                except Exception as e:  # e.g. the job or its result could not be pickled
                    res = failed_result(job, f"{type(e).__name__}: {e}")
                on_result(res)
            if crashed:
                reason = _dead_worker_reason(pool)
                for f, job in list(inflight.items()):
                    try:
                        on_result(f.result())
                    except Exception:
                        crashed.append(job)
                inflight.clear()
                _kill_pool(pool)
                pool = None
                if len(crashed) == 1:
                    on_result(failed_result(crashed[0], reason))
                else:
                    suspects.extend(sorted(crashed, key=lambda j: j.index))
            if on_tick is not None:
                on_tick(len(inflight))
    except BaseException:
        if pool is not None:
            _kill_pool(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True)


def run_dask(jobs: list[Job], address: str, *, on_result: Callable[[dict], None],
             on_tick: Callable[[int], None] | None = None,
             fn: Callable[[Job], dict] = run_job, connect_timeout: float | None = None) -> None:
    """Run ``jobs`` on the Dask distributed cluster whose scheduler is at ``address``."""
    try:
        import distributed
    except ImportError:
        raise BenchUsageError("--scheduler needs Dask distributed: pip install 'soam[cluster]'"
                              ) from None
    try:
        client = distributed.Client(address, timeout=f"{connect_timeout or CONNECT_TIMEOUT}s",
                                    set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise BenchUsageError(f"--scheduler {address}: cannot connect to a Dask scheduler "
                              f"({e})") from None
    futures: dict = {}
    try:
        try:
            client.wait_for_workers(1, timeout=60)
        except (TimeoutError, OSError):
            raise BenchUsageError(f"--scheduler {address}: the scheduler has no worker") from None
        threads = max(1, sum(client.nthreads().values()))
        token = os.urandom(4).hex()
        for job in jobs:
            f = client.submit(fn, job, key=f"soam-bench-{token}-{job.id}", pure=False,
                              retries=0)
            futures[f] = job
        left = len(futures)
        if on_tick is not None:
            on_tick(min(left, threads))
        for f in distributed.as_completed(list(futures), loop=client.loop):
            job = futures[f]
            if f.status == "finished":
                try:
                    res = f.result()
                except Exception as e:
                    res = failed_result(job, f"{type(e).__name__}: {e}")
            else:
                exc = f.exception() if f.status == "error" else None
                if exc is not None and type(exc).__name__ == "KilledWorker":
                    reason = ("the Dask workers running this job died (killed, e.g. out of "
                              f"memory): {exc}")
                elif exc is not None:
                    reason = f"{type(exc).__name__}: {exc}"
                else:
                    reason = f"Dask task {f.status}"
                res = failed_result(job, reason)
            f.release()
            left -= 1
            if on_tick is not None:
                on_tick(min(left, threads))
            on_result(res)
    except BaseException:
        try:
            client.cancel(list(futures), force=True)
        except Exception:
            pass
        raise
    finally:
        client.close()
