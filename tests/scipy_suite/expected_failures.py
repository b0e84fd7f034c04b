"""The tests of scipy's suite that kinemath fails on purpose.

Keys are ``stub_file::test_name[params]`` (or without ``[params]`` for every
parametrisation); each reason names the deliberate difference, documented in
CONVENTIONS.md ("Differences from scipy"). Every entry is a strict xfail: a test
that starts passing fails the suite until its entry is removed.
"""

EXPECTED_FAILURES: dict[str, str] = {}
