"""The simulation thread rests when nothing can move (issue 18: an idle server used a
whole core): it advances only on a command (and a moment after, while things settle), a
relaxed demonstration arm, an execution, a goal being shown (issue 21: blocks dragged in
the 3D view), or a page that asks; a command wakes it within one slice."""

from __future__ import annotations

import threading
import time

import pytest

from iropro_drake.web import simloop
from iropro_drake.web.simloop import COMMAND_SLICE_S, DemoState, SimulationLoop


class CountingWorkcell:
    """Counts ``advance`` calls; ``busy`` as a test sets it."""

    def __init__(self):
        self.advances = 0
        self.first_advance_after: float | None = None
        self.busy = False
        self.showing_goal = False
        self.time = 0.0
        self.meshcat_url = None
        self.arm_grippers = {}
        self.robot_name = "the robot"
        self.scene = "task1"
        self.execution = None
        self.lock = threading.Lock()

    def subscribe(self, callback) -> None:
        pass

    def advance(self, seconds: float) -> None:
        with self.lock:
            self.advances += 1
            self.time += seconds
            if self.first_advance_after is not None and self.first_advance_after < 0:
                self.first_advance_after = time.monotonic()

    def count(self) -> int:
        with self.lock:
            return self.advances


@pytest.fixture
def loop(monkeypatch):
    monkeypatch.setattr(simloop, "AWAKE_AFTER_S", 0.3, raising=False)
    wc = CountingWorkcell()
    sim = SimulationLoop(lambda: wc, slice_s=COMMAND_SLICE_S).start()
    yield sim, wc
    sim.close()


def advances_during(wc: CountingWorkcell, seconds: float) -> int:
    before = wc.count()
    time.sleep(seconds)
    return wc.count() - before


def test_an_idle_simulation_does_not_advance(loop):
    sim, wc = loop
    time.sleep(0.4)  # past the settling moment after start
    assert advances_during(wc, 0.5) == 0


def test_a_command_wakes_it_within_a_slice_then_it_rests_again(loop):
    sim, wc = loop
    time.sleep(0.4)
    wc.first_advance_after = -1.0
    asked = time.monotonic()
    sim.submit(lambda w: None).result(timeout=1)
    deadline = time.monotonic() + 1.0
    while wc.first_advance_after is not None and wc.first_advance_after < 0:
        assert time.monotonic() < deadline, "the command did not wake the simulation"
        time.sleep(0.002)
    assert wc.first_advance_after - asked < 2 * COMMAND_SLICE_S
    time.sleep(0.4)  # the settling moment is over
    assert advances_during(wc, 0.4) == 0


@pytest.mark.parametrize("why", ["busy", "relaxed", "showing a goal", "asked"])
def test_it_runs_while_executing_while_relaxed_and_when_a_page_asks(loop, why):
    sim, wc = loop
    time.sleep(0.4)
    if why == "busy":
        wc.busy = True
    elif why == "showing a goal":  # blocks are dragged in the 3D view meanwhile
        wc.showing_goal = True
    elif why == "relaxed":
        sim._update(demo=DemoState(arm="right", name="shown", relaxed=True))
    else:
        sim.wake(1.0)
    # at real-time rate about 0.4 / COMMAND_SLICE_S slices; leave room for a loaded machine
    assert advances_during(wc, 0.4) >= 5
