"""pytest-benchmark suite: collect ``bench_*.py`` files (the test suite's ``testpaths`` is
``tests``; run this one as ``pytest benchmarks --benchmark-only``)."""

from __future__ import annotations

import pytest


def pytest_collect_file(file_path, parent):
    if file_path.suffix == ".py" and file_path.name.startswith("bench_"):
        return pytest.Module.from_parent(parent, path=file_path)
    return None


@pytest.fixture(autouse=True, scope="session")
def _single_threaded_blas():
    """Tiny dense problems: threaded BLAS only adds contention and noise (as in the CLI)."""
    from gfobench.threads import single_threaded

    with single_threaded():
        yield
