"""Worker processes and BLAS threads of the studies and the command line.

guideway's linear algebra is on small matrices (4 x 4 matrix exponentials, 20 x 20
systems): a multi-threaded BLAS gains nothing there, and with worker processes or other
programs on the machine its threads contend for the cores (Fig. 5.1 on the 2-core machine
under load: 13.7 s of CPU with the default BLAS threads, 2.2 s with one). So the studies'
worker processes and the command line run with one BLAS thread per process; parallelism
comes from the worker processes (``workers=``, ``--workers``). threadpoolctl sets the
limit at run time for whichever BLAS numpy and scipy loaded.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits

__all__ = ["init_worker", "one_blas_thread"]


def one_blas_thread() -> threadpool_limits:
    """One BLAS thread from now; as a context manager, until its end (the previous limits
    are restored)."""
    return threadpool_limits(limits=1, user_api="blas")


def init_worker() -> None:
    """Initializer of the studies' worker processes: one BLAS thread."""
    one_blas_thread()
