"""Fixtures and marks that scipy's own conftest provides to its test suite.

Only the numpy backend runs. ``skip_xp_backends`` / ``xfail_xp_backends`` marks that
name ``"numpy"`` skip or xfail as in scipy; all others name backends that do not run
here. The expected failures of ``expected_failures.py`` become strict xfails.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from .expected_failures import EXPECTED_FAILURES


def pytest_configure(config):
    for name in ("skip_xp_backends", "xfail_xp_backends"):
        config.addinivalue_line("markers", f"{name}(*backends, reason=None, **kw): scipy's backend selection")
    for name in ("array_api_backends", "slow", "xslow", "thread_unsafe", "fail_slow", "parallel_threads_limit", "iterations"):
        config.addinivalue_line("markers", f"{name}: a mark of scipy's test suite")


def _numpy_mark(request, kind: str):
    for mark in request.node.iter_markers(f"{kind}_xp_backends"):
        if "numpy" in mark.args:
            getattr(pytest, kind)(reason=mark.kwargs.get("reason") or f"{kind}ped on numpy by scipy")


@pytest.fixture(params=[pytest.param(np, id="numpy")])
def xp(request):
    """The array namespace of scipy's tests: numpy only, as scipy wraps it."""
    from scipy._lib._array_api import array_namespace

    _numpy_mark(request, "skip")
    _numpy_mark(request, "xfail")
    return array_namespace(np.empty(0))


def pytest_collection_modifyitems(config, items):
    here = Path(__file__).parent
    for item in items:
        if item.path.parent != here:  # the hook sees every item of the session
            continue
        key = f"{item.path.name}::{item.name}"
        original = getattr(item, "originalname", item.name)
        reason = EXPECTED_FAILURES.get(key) or EXPECTED_FAILURES.get(f"{item.path.name}::{original}")
        if reason:
            item.add_marker(pytest.mark.xfail(strict=True, reason=reason))
