"""Shared test set-up: plots render off-screen; notebooks count as slow tests.

``pytest -m "not slow"`` is the developer's quick loop (well under a minute):
it skips every notebook under nbval and the tests marked ``slow`` (whole
preset trainings, notebook executions, the browser pass). The README's test
command runs everything.
"""

import matplotlib
import pytest

matplotlib.use("Agg")


def pytest_collection_modifyitems(config, items):
    """Mark every nbval cell of a notebook as slow."""
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.slow)
