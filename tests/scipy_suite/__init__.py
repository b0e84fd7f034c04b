"""scipy's own ``spatial.transform`` tests run against kinemath (see ``_harness.py``).

A package, so that its ``conftest`` does not clash with ``tests/python/conftest.py``
when both folders are collected in one pytest run.
"""
