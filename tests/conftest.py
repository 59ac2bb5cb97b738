"""The suite's scheduling on several workers (``pytest -n auto --dist loadgroup``).

A test with no ``xdist_group`` mark joins its module's group, so a module's tests share one
worker and a closed-loop run made by a module-scoped fixture is made once. A module whose
tests read several independent runs (tests/test_faults.py: one run per fault) puts each
run's tests in a group of their own, and the groups spread over the workers.
"""

import pytest


def pytest_collection_modifyitems(items):
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
