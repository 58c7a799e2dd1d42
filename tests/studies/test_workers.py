"""One BLAS thread in the studies' worker processes (guideway.studies.workers)."""

from __future__ import annotations

from threadpoolctl import threadpool_info

from guideway.studies.flexible import _map
from guideway.studies.workers import one_blas_thread


def _blas_threads(_: object = None) -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_one_blas_thread_limits_and_restores() -> None:
    before = _blas_threads()
    assert before, "numpy loaded no BLAS that threadpoolctl sees"
    with one_blas_thread():
        assert _blas_threads() == [1] * len(before)
    assert _blas_threads() == before


def test_study_worker_processes_run_one_blas_thread() -> None:
    threads = _map(_blas_threads, [0, 1], workers=2)
    assert len(threads) == 2
    assert all(t and all(n == 1 for n in t) for t in threads)
