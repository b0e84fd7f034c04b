"""Makes the docstring examples of the package runnable under pytest --doctest-modules."""

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _doctest_names(doctest_namespace):
    from kinemath import Rotation

    doctest_namespace["np"] = np
    doctest_namespace["Rotation"] = Rotation
