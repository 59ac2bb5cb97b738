"""The suite's scheduling on several workers (``pytest -n auto --dist loadgroup``).

A test with no ``xdist_group`` mark joins its module's group, so a module's tests share one
worker and a closed-loop run made by a module-scoped fixture is made once. A module whose
tests read several independent runs (tests/test_faults.py: one run per fault) puts each
run's tests in a group of their own, and the groups spread over the workers.

The workers take the groups in collection order, so the modules' groups (the large ones)
go first and the groups of their own (one run each, small) after them, filling in while
the last large group ends: the longest-first order that keeps two workers busy to the end.
"""

import pytest


def _group(item) -> str:
    mark = item.get_closest_marker("xdist_group")
    return mark.args[0] if mark.args else mark.kwargs["name"]


def pytest_collection_modifyitems(items):
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
    items.sort(key=lambda item: _group(item) != item.module.__name__)  # stable
