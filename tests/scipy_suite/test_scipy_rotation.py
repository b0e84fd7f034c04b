"""scipy's own ``test_rotation.py``, run against kinemath (see ``_harness.py``)."""

from ._harness import load_scipy_tests

load_scipy_tests("test_rotation.py", globals())
