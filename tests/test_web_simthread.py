"""The simulation thread alone: commands run between slices in the one thread, the
event loop keeps running while a long command does, events reach asyncio subscribers,
a failing slice does not stop it, and closing answers what was still queued."""

from __future__ import annotations

import asyncio
import dataclasses
import threading
import time

import pytest

from iropro_drake.errors import UserInputError
from iropro_drake.web.simthread import SimThread, SimulationStopped
from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.states import EventKind


class Ticking:
    """A stand-in workcell (the parts of ``WorkcellAPI`` the thread itself uses): time
    advances; ``fail_once`` makes one slice raise."""

    busy = False
    showing_goal = False
    meshcat_url = None
    arm_grippers: dict = {}
    robot_name = "the robot"
    scene = "none"
    execution = None
    world = None

    def __init__(self):
        self.time = 0.0
        self.threads: set[int] = set()
        self.listeners = []
        self.fail_once = False

    def subscribe(self, callback):
        self.listeners.append(callback)

    def advance(self, seconds):
        self.threads.add(threading.get_ident())
        if self.fail_once:
            self.fail_once = False
            raise RuntimeError("solver diverged")
        self.time += seconds


@pytest.fixture
def sim():
    thread = SimThread(Ticking, rate=10.0).start()
    yield thread
    thread.close()


def test_commands_run_in_the_simulation_thread_and_errors_reach_the_caller(sim):
    ran_in = sim.submit(lambda wc: threading.get_ident()).result(5)
    assert ran_in != threading.get_ident() and sim.wc.threads == {ran_in}

    def refuse(wc):
        raise UserInputError("arm: no such arm")

    with pytest.raises(UserInputError, match="arm"):
        sim.submit(refuse).result(5)
    assert sim.submit(lambda wc: wc.time).result(5) > 0


def test_the_event_loop_runs_while_a_long_command_does(sim):
    async def scenario():
        ticks = 0

        async def tick():
            nonlocal ticks
            while True:
                await asyncio.sleep(0.01)
                ticks += 1

        queue = sim.subscribe()
        # a slow listener delays each event: "done" must still reach the page before
        # the command's answer does (a page reloading on the answer saw it still busy)
        sim.add_listener(lambda event: time.sleep(0.05))
        ticker = asyncio.create_task(tick())
        await sim.call(lambda wc: time.sleep(0.5), "Thinking")
        ticker.cancel()
        kinds = []
        while not queue.empty():
            event = queue.get_nowait()
            kinds.append((event["kind"], event["data"].get("state")))
        sim.unsubscribe(queue)
        return ticks, kinds

    ticks, kinds = asyncio.run(scenario())
    assert ticks > 5  # the loop was never blocked by the command
    assert kinds == [("progress", "started"), ("progress", "done")]
    assert sim.snapshot().busy is None


def test_a_failing_slice_is_reported_and_the_thread_goes_on(sim):
    seen = []
    sim.add_listener(seen.append)
    sim.submit(lambda wc: setattr(wc, "fail_once", True)).result(5)
    deadline = time.monotonic() + 10
    while not any(e["kind"] == "error" for e in seen):
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert "solver diverged" in [e for e in seen if e["kind"] == "error"][0]["text"]
    assert sim.submit(lambda wc: "still here").result(5) == "still here"


def test_after_close_commands_are_refused():
    sim = SimThread(Ticking).start()
    sim.close()
    with pytest.raises(SimulationStopped):
        sim.submit(lambda wc: None)


def test_a_snapshot_is_an_immutable_copy_the_thread_replaces(sim):
    taken = sim.snapshot()
    with pytest.raises(dataclasses.FrozenInstanceError):
        taken.time = 99.0
    then = taken.time
    sim.wake(5.0)  # the simulation rests when nothing moves (issue 18): let it run
    deadline = time.monotonic() + 10
    while sim.snapshot().time <= then:
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert taken.time == then  # what a handler holds does not change under it
    assert sim.snapshot().as_dict()["time"] > then


class Replaying(Ticking):
    """Records what a replay and a demonstration's end are asked with."""

    def __init__(self):
        super().__init__()
        self.replayed = None

    def replay(self, library, action, binding):
        self.replayed = (library, action, binding)
        return {"ok": True}

    def finish_demo(self):
        from workcell_scenes import teach_move

        return teach_move()

    def perceive(self):
        from iropro_drake.world import WorldState

        return WorldState()

    def start_demo(self, arm, name):
        return self.perceive()

    def demo_steps(self):
        return ()


def test_replay_runs_the_action_of_the_library_it_is_given_and_a_demo_is_named():
    from workcell_scenes import teach_move

    from iropro_drake.teaching.library import ActionLibrary

    sim = SimThread(Replaying, rate=10.0).start()
    try:
        library = ActionLibrary(name="mine", actions=(teach_move(),))
        outcome = asyncio.run(sim.replay(library, "move", {"to": "posm"}))
        assert outcome == {"ok": True}
        assert sim.wc.replayed == (library, "move", {"to": "posm"})
        asyncio.run(sim.start_demo("right", "action"))
        taught = asyncio.run(sim.finish_demo("place"))
        assert taught.name == taught.program.name == "place"
    finally:
        sim.close()


def test_every_workcell_event_kind_reaches_the_pages(sim):
    """Each kind of event the workcell emits (from inside its step) becomes a page event
    and none raises into the simulation: a collateral event once raised there, and the
    execution it belonged to stalled, "running" for good (the novice walk, task 4)."""
    heard = []
    sim.add_listener(heard.append)

    def emit(kind):
        def run(wc):
            for listener in wc.listeners:
                listener(Event(kind, wc.time, f"{kind} happened", 0))

        return run

    for kind in EventKind:
        sim.submit(emit(kind)).result(5)
    kinds = {e["kind"] for e in heard}
    assert {"collateral", "grasp_missed", "pose_collides"} <= kinds
    assert "error" not in kinds
