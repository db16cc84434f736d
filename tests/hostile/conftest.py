"""The corpora's slow cases: one parametrized test runs every case, most in milliseconds;
the few over ~1 s (measured with ``--durations=0``) are marked ``slow`` here by their ids,
so the fast tier keeps the rest."""

from __future__ import annotations

import pytest

SLOW_CASES = {
    # run --ik of a user's solver through a joint file: a solver process per run (1-8 s)
    "test_corpus_jobs.py::test_hostile_job_gets_one_line[run-ik-joint]",
    "test_corpus_jobs.py::test_hostile_job_gets_one_line[run-ik-joint-copy]",
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if item.nodeid.rsplit("/", 1)[-1] in SLOW_CASES:
            item.add_marker(pytest.mark.slow)
