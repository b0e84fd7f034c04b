"""scipy's own ``test_rotation_spline.py``, run against kinemath (see ``_harness.py``)."""

from ._harness import load_scipy_tests

load_scipy_tests("test_rotation_spline.py", globals())
