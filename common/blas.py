"""One BLAS thread by default, whatever was imported first.

The testbed's matrices are small to medium, and OpenBLAS threads spin-waiting on busy cores made
solves 25-60x slower when other work shares the CPU (measured on a 2-core machine). ``sim``,
``learners`` and ``scenarios`` call :func:`default_to_one_blas_thread` when they are imported:

* when none of :data:`BLAS_ENV_VARS` is set, ``OPENBLAS_NUM_THREADS=1`` goes into the environment,
  which holds for a numpy imported later;
* when numpy was imported before (its BLAS already started with one thread per core), the running
  BLAS is limited to one thread through ``threadpoolctl``.

Setting any of :data:`BLAS_ENV_VARS` yourself (``OMP_NUM_THREADS=2`` too) leaves the thread count
to you.
"""

from __future__ import annotations

import os
import sys

__all__ = ["BLAS_ENV_VARS", "default_to_one_blas_thread"]

#: environment variables that set the thread count of the BLAS/OpenMP libraries numpy and scipy load
BLAS_ENV_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")

_applied = False


def default_to_one_blas_thread() -> None:
    """One BLAS thread unless the user chose a count (see the module's docstring); idempotent."""
    global _applied
    if _applied or any(name in os.environ for name in BLAS_ENV_VARS):
        return
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    _applied = True
    if "numpy" in sys.modules:
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:  # a dependency of the testbed; without it the environment variable holds for later loads
            return
        threadpool_limits(limits=1, user_api="blas")
