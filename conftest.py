"""Doctest namespace: every docstring example may use ``np`` and the public API; one BLAS
thread per pytest-xdist worker (two workers each spinning two OpenBLAS threads on two cores run
slower than one process)."""

import os

import numpy as np
import pytest

import omni_analysis


@pytest.fixture(autouse=True, scope="session")
def _one_blas_thread_per_worker():
    if "PYTEST_XDIST_WORKER" not in os.environ:
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        yield


@pytest.fixture(autouse=True)
def _doctest_namespace(doctest_namespace):
    doctest_namespace["np"] = np
    for name in omni_analysis.__all__:
        doctest_namespace[name] = getattr(omni_analysis, name)
