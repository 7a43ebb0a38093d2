"""One BLAS thread around the small LAPACK calls of scenario sampling and planning.

scipy's ``Delaunay.find_simplex`` computes its barycentric transforms on first use, one LAPACK
factorization per triangle; OpenBLAS's threads synchronise on each of these tiny calls, and when
the cores are busy (two processes side by side, a learner beside the env) they wait on each other:
for 8 actuators 3.8-7.5 ms instead of 0.1-0.2 ms with two processes on the 2-core machine, and
113-141 ms with three trainings beside (2026-12-20). The limit here is scoped, so the user's own BLAS calls
keep their threads outside it; while it is held, BLAS calls of other Python threads of the process
run single-threaded too (OpenBLAS's thread count is process-wide).
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from contextlib import contextmanager

from threadpoolctl import ThreadpoolController


@functools.cache
def _controller() -> ThreadpoolController:
    # Created at first use, when numpy and scipy (imported by every caller) have loaded their BLAS.
    return ThreadpoolController()


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Hold every loaded BLAS library (numpy's and scipy's OpenBLAS) to one thread inside the block."""
    with _controller().limit(limits=1, user_api="blas"):
        yield
