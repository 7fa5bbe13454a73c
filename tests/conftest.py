"""Shared expensive fixtures: one workcell and one run of the user study for the session.

The study runs as one user's session in one workcell (tasks 1-8 in order, then the
Tower of Hanoi); the fault tests then reuse that workcell and the actions it was taught.
"""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def workcell():
    from iropro_drake.workcell.workcell import Workcell

    return Workcell("task1")


@pytest.fixture(scope="session")
def panda_study():
    """(results, library) of the whole study on the Panda (its own workcell, built for
    this run and dropped after it: the one other robot of the suite)."""
    from iropro_drake.workcell.study_session import run_study
    from iropro_drake.workcell.workcell import Workcell

    return run_study(Workcell("task1", robot="panda"))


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
