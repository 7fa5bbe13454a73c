"""Shared expensive fixtures: one workcell and one run of the user study for the session.

The study runs as one user's session in one workcell (tasks 1-8 in order, then the
Tower of Hanoi); the fault tests then reuse that workcell and the actions it was taught.

``make test`` runs the suite on two pytest-xdist workers (``-n 2 --dist loadgroup``).
Every test that uses the study goes to one worker, in file order, so the study is made
once, as in a serial run; the tests that use only the workcell form a second group (on
the other worker, with a workcell of its own: the same as running their files alone); the
rest are spread over both.
"""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config, items):
    """Under xdist's loadgroup: the study's tests in one group, the workcell's in another."""
    for item in items:
        for name in ("study", "workcell"):  # study needs the workcell: it is checked first
            if name in item.fixturenames:
                item.add_marker(pytest.mark.xdist_group(name))
                break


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
