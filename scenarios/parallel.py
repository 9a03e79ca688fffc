"""One process pool for the testbed's independent work (fits, episodes, learners, seeds).

:func:`parallel_map` maps a module-level function over items and returns the results in the items'
order, whatever order the workers finish in. With ``workers=1`` it is a plain loop in this process,
so a scenario has one code path for both. Results are bit-identical between worker counts as long
as every random draw is made up front by the caller (one seed per item, drawn in item order) and
not inside the workers from shared state.

Workers are started with the ``spawn`` method (a fresh interpreter: no MuJoCo, EGL or OpenBLAS
thread state inherited from the parent) and limited to one BLAS thread each. The limit is set twice:
``OPENBLAS_NUM_THREADS`` and friends are put in the environment the worker starts with, so numpy
loads single-threaded, and the initializer also applies ``threadpoolctl.threadpool_limits(1)`` in
case a library was loaded with another setting. Two workers with two BLAS threads each would put
four busy threads on a two-core machine; spin-waiting BLAS threads then dominate small solves.

``shared`` is an object every call needs (a data set, a configuration): it is pickled once per
worker, through the initializer, rather than once per item; the function is then called as
``fn(shared, item)``.

>>> parallel_map(abs, [-2, 3, -4])
[2, 3, 4]
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait
from typing import Any, Callable, Iterable, Iterator, Sequence

from common.blas import BLAS_ENV_VARS
from common.errors import ConfigError

__all__ = ["parallel_map", "parallel_imap", "draw_seeds", "check_workers", "blas_thread_counts", "BLAS_ENV_VARS",
           "MAX_WORKERS"]

#: the most worker processes one pool may have. Each worker is a fresh interpreter that loads numpy,
#: MuJoCo and its share of the work (a few hundred MB each); past a few per core they only queue for
#: the CPU. 64 is a fixed number, not one that follows this machine's core count, so a command that is
#: valid on one machine is valid on every other.
MAX_WORKERS = 64


_NOTHING = object()
_worker_state: dict = {}  # the worker's copy of ``shared`` under "shared", when one was given


def check_workers(workers: Any, owner: str = "workers") -> int:
    """A worker count as an int in [1, MAX_WORKERS], or a :class:`ConfigError` (a ValueError) naming the bad value."""
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"{owner}: the number of workers must be a whole number from 1 to {MAX_WORKERS}, "
                          f"got {workers!r}")
    return int(workers)


def draw_seeds(rng, n: int) -> list[int]:
    """``n`` integer seeds drawn one after the other from ``rng`` (the order a serial loop draws them)."""
    return [int(rng.integers(2**31)) for _ in range(int(n))]


def _limit_blas() -> None:
    for name in BLAS_ENV_VARS:
        os.environ[name] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the environment variables alone then hold, for libraries not loaded yet
        return
    threadpool_limits(limits=1)


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _end_with_parent(parent_pid: int) -> None:
    """End this worker when the process that started it dies, however it died (``kill -9`` included).

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``); a parent
    that died before the call is caught by comparing ``getppid``. Elsewhere a daemon thread polls
    ``getppid`` once a second and ends the worker when it changes. Without this a worker whose parent
    was killed would finish its item (and its queue) for nobody.
    """
    import signal
    import sys
    import threading

    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent_pid:  # the parent died before the call
                    os._exit(1)
                return
        except (OSError, AttributeError):  # no prctl in this libc: fall back on polling
            pass

    def watch() -> None:
        import time

        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="testbed-parent-watch", daemon=True).start()


def _init_worker(has_shared: bool, shared: Any, parent_pid: int | None = None) -> None:
    if parent_pid is not None:
        _end_with_parent(parent_pid)
    _limit_blas()
    if has_shared:  # (the sentinel itself would not survive pickling)
        _worker_state["shared"] = shared


def _call(fn: Callable, item: Any) -> Any:
    return fn(_worker_state["shared"], item) if "shared" in _worker_state else fn(item)


def blas_thread_counts(_: Any = None) -> list[int]:
    """Thread counts of the BLAS/OpenMP libraries loaded in this process (to check the limit)."""
    import numpy  # noqa: F401  (loads the BLAS numpy uses)
    from threadpoolctl import threadpool_info

    return [int(info["num_threads"]) for info in threadpool_info()]


@contextlib.contextmanager
def _single_threaded_env():
    # spawned workers copy os.environ when they start: set the limit for their start, then restore
    saved = {name: os.environ.get(name) for name in BLAS_ENV_VARS}
    for name in BLAS_ENV_VARS:
        os.environ[name] = "1"
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def parallel_map(fn: Callable, items: Iterable, workers: int = 1, *, shared: Any = _NOTHING,
                 weights: Sequence[float] | None = None, progress: Callable | None = None,
                 desc: str = "") -> list:
    """``[fn(item) for item in items]`` (or ``fn(shared, item)``) on ``workers`` processes, in order.

    ``weights`` (optional, one per item) are expected costs: items are handed to the workers heaviest
    first, so a long item does not start last (the results keep the items' order). ``progress`` is a
    tqdm-like factory (``RunContext.progress``) for a bar over items. An exception in an item is
    raised here as it was raised in the worker, with a note naming the item; items not started yet
    are cancelled.
    """
    workers = check_workers(workers, "parallel_map")
    items = list(items)
    if weights is not None and len(weights) != len(items):
        raise ValueError(f"parallel_map: {len(weights)} weights for {len(items)} items")
    bar = progress(total=len(items), desc=desc) if progress is not None else None
    try:
        if workers == 1 or len(items) <= 1:
            out = []
            for item in items:
                out.append(fn(item) if shared is _NOTHING else fn(shared, item))
                if bar is not None:
                    bar.update(1)
            return out
        order = list(range(len(items)))
        if weights is not None:
            order.sort(key=lambda i: -float(weights[i]))  # stable: equal weights keep item order
        results: list = [None] * len(items)
        context = multiprocessing.get_context("spawn")
        with _single_threaded_env():
            pool = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context,
                                       initializer=_init_worker,
                                       initargs=(shared is not _NOTHING, None if shared is _NOTHING else shared,
                                             os.getpid()))
            try:
                futures = {pool.submit(_call, fn, items[i]): i for i in order}
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
        with pool:
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_EXCEPTION)
                for future in done:
                    i = futures[future]
                    error = future.exception()
                    if error is not None:
                        for other in pending:
                            other.cancel()
                        error.add_note(f"in parallel_map item {i}: {_describe(items[i])}")
                        raise error
                    results[i] = future.result()
                    if bar is not None:
                        bar.update(1)
        return results
    finally:
        if bar is not None:
            bar.close()


def parallel_imap(fn: Callable, items: Iterable, workers: int = 1, *, shared: Any = _NOTHING,
                  window: int | None = None) -> Iterator:
    """Like :func:`parallel_map`, but yields each result as soon as it and every earlier one are done.

    Results come in the items' order, so a caller that saves each one as it arrives (a dataset that
    writes its manifest after every episode) keeps what a serial run would have kept when it stops
    early. With ``workers=1`` every item is computed in this process when its result is asked for.
    At most ``window`` items (default ``2 * workers``) are handed out ahead of the oldest unfinished
    one, which bounds the results held back. Leaving the loop early (an exception, ``break``) cancels
    the items not started and waits for the running ones.
    """
    workers = check_workers(workers, "parallel_imap")
    items = list(items)
    call = (lambda item: fn(item)) if shared is _NOTHING else (lambda item: fn(shared, item))
    if workers == 1 or len(items) <= 1:
        for item in items:
            yield call(item)
        return
    ahead = max(1, int(window) if window is not None else 2 * workers)
    context = multiprocessing.get_context("spawn")
    with _single_threaded_env():
        pool = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=context,
                                   initializer=_init_worker,
                                   initargs=(shared is not _NOTHING, None if shared is _NOTHING else shared,
                                             os.getpid()))
    futures: dict = {}
    try:
        submitted = 0
        for i in range(len(items)):
            while submitted < len(items) and submitted < i + ahead:
                futures[submitted] = pool.submit(_call, fn, items[submitted])
                submitted += 1
            future = futures.pop(i)
            error = future.exception()
            if error is not None:
                error.add_note(f"in parallel_imap item {i}: {_describe(items[i])}")
                raise error
            yield future.result()
    finally:
        for future in futures.values():
            future.cancel()
        pool.shutdown(wait=True, cancel_futures=True)


def _describe(item: Any) -> str:
    text = repr(item)
    return text if len(text) <= 80 else text[:77] + "..."
