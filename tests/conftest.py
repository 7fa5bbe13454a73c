"""Shared expensive fixtures: one workcell and one run of the user study for the session.

The study runs as one user's session in one workcell (tasks 1-8 in order, then the
Tower of Hanoi); the fault tests then reuse that workcell and the actions it was taught.

``make test`` runs the suite on two pytest-xdist workers (``-n 2 --dist loadgroup``):
every test that uses the shared workcell goes to one worker, in file order, so the
workcell and the study are made once, as in a serial run; the rest share the other core.
"""

from __future__ import annotations

import pytest

SHARED_WORKCELL = ("workcell", "study")  # session fixtures built once, on one worker


def pytest_collection_modifyitems(config, items):
    """Under xdist's loadgroup, the tests of the shared workcell form one group."""
    for item in items:
        if any(name in item.fixturenames for name in SHARED_WORKCELL):
            item.add_marker(pytest.mark.xdist_group("workcell"))


@pytest.fixture(scope="session")
def workcell():
    from iropro_drake.workcell.workcell import Workcell

    return Workcell("task1")


@pytest.fixture(scope="session")
def study(workcell):
    """(results, library, events, final ground-truth poses) of the whole study, run once."""
    from iropro_drake.workcell.study_session import run_study

    events = []
    workcell.subscribe(events.append)
    results, library = run_study(workcell)
    workcell.unsubscribe(events.append)
    final = {name: workcell.true_pose(name) for name in workcell.block_names()}
    return results, library, events, final
