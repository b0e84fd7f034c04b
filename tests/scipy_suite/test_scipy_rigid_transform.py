"""scipy's own ``test_rigid_transform.py``, run against kinemath (see ``_harness.py``)."""

from ._harness import load_scipy_tests

load_scipy_tests("test_rigid_transform.py", globals())
