"""Doctest namespace: every docstring example may use ``np`` and the public API."""

import numpy as np
import pytest

import omni_analysis


@pytest.fixture(autouse=True)
def _doctest_namespace(doctest_namespace):
    doctest_namespace["np"] = np
    for name in omni_analysis.__all__:
        doctest_namespace[name] = getattr(omni_analysis, name)
