"""Shared fixtures: one workcell and one run of the user study for the session; for the
web tests, one API client over the symbolic workcell and one headless browser per module.

The study runs as one user's session in one workcell (tasks 1-8 in order, then the
Tower of Hanoi); the fault tests then reuse that workcell and the actions it was taught.

``make test`` runs the suite on two pytest-xdist workers (``-n 2 --dist loadgroup``).
Every test that uses the study goes to one worker, in file order, so the study is made
once, as in a serial run; the tests that use only the workcell form a second group (on
the other worker, with a workcell of its own: the same as running their files alone); the
rest are spread over both.
"""

from __future__ import annotations

import time

import pytest


def pytest_collection_modifyitems(config, items):
    """Under xdist's loadgroup: the study's tests in one group, the workcell's in another,
    the Panda's study in a third (its fixture, made once, on one worker)."""
    for item in items:
        for name in ("panda_study", "study", "workcell"):  # study needs the workcell
            if name in item.fixturenames:
                item.add_marker(pytest.mark.xdist_group(name))
                break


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


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    """The web API (TestClient) over the symbolic workcell on task 1, its own store."""
    from fastapi.testclient import TestClient
    from web_fake import BASE_URL, SymbolicWorkcell

    from iropro_drake.web.app import create_app
    from iropro_drake.web.store import Store

    store = Store(tmp_path_factory.mktemp("web"))
    app = create_app(lambda: SymbolicWorkcell("task1"), store, rate=4.0)
    with TestClient(app, base_url=BASE_URL) as c:
        yield c
    store.close()


@pytest.fixture
def domain(client):
    """A new domain, the table back to task 1's."""
    client.post("/api/scene/reset", json={"scene": "task1"}).raise_for_status()
    response = client.post("/api/domains", json={"title": f"D{time.monotonic_ns()}"})
    assert response.status_code == 201, response.text
    return response.json()


@pytest.fixture(scope="module")
def browser():
    """Headless chromium (Debian's, the flags of ``test_web_browser.launch``)."""
    from playwright.sync_api import sync_playwright
    from test_web_browser import launch

    with sync_playwright() as p:
        b = launch(p)
        yield b
        b.close()
