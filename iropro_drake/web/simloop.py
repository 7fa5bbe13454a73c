"""The one thread that owns the workcell (Simulator and Meshcat) for the web server: its
loop, its command queue and its events.

The thread advances the workcell in ``COMMAND_SLICE_S`` slices at real-time rate and, between
slices, runs the commands queued by request handlers; each command carries a
``concurrent.futures.Future`` that an ``async`` handler awaits with
``asyncio.wrap_future`` (the event loop never waits on the simulation). Events (the
workcell's own: step started/done/verified/replanned/failed; and this thread's: world
state changed, demo pose saved, progress of a long command) reach SSE subscribers through
``loop.call_soon_threadsafe``; ``snapshot()`` gives a page that reconnects the current
state: an immutable ``Snapshot`` replaced as a whole under a lock, the execution as the
workcell tracks it (each event of an execution carries it too, so the page only shows
it). The commands themselves are ``web.simthread.SimThread``'s.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import dataclasses
import itertools
import json
import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from pydantic import BaseModel

from iropro_drake.errors import UserInputError
from iropro_drake.teaching.demo import DemoStep
from iropro_drake.workcell.api import WorkcellAPI
from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.progress import ExecutionState
from iropro_drake.workcell.states import EventKind
from iropro_drake.world import Pose, WorldState

log = logging.getLogger(__name__)

# Simulated time between two looks at the command queue (real time at rate 1): how long
# a queued request waits, at most, while nothing else is queued before it.
COMMAND_SLICE_S = 0.02
AWAKE_AFTER_S = 1.0  # wall time the simulation runs on after a command (settling)
REST_CHECK_S = 0.5  # a resting loop looks this often whether it should run again


class SimulationStopped(UserInputError):
    """The simulation thread is gone (HTTP 503)."""

    status_code = 503


Listener = Callable[[dict[str, Any]], None]


class PageEvent(StrEnum):
    """The kinds of the events the page receives (the workcell's, in the GUI's words)."""

    WORLD = "world"
    PROGRESS = "progress"
    DEMO = "demo"
    ERROR = "error"
    EXECUTION_STARTED = "execution_started"
    STEP_STARTED = "step_started"
    STEP_DONE = "step_done"
    STEP_VERIFIED = "step_verified"
    STEP_FAILED = "step_failed"
    REPLANNED = "replanned"
    EXECUTION_DONE = "execution_done"
    STOPPED = "stopped"
    RELOOK = "relook"
    MOVED = "moved"
    POSE_SAVED = "pose_saved"
    COLLATERAL = "collateral"  # a step moved a block it should not have touched
    POSE_COLLIDES = "pose_collides"
    GRASP_MISSED = "grasp_missed"


# the workcell events after which its world is a fresh look at the table
SEEN_KINDS = frozenset({EventKind.PERCEIVED, EventKind.VERIFIED, EventKind.MISMATCH,
                        EventKind.DONE, EventKind.FAILED, EventKind.REPLANNED})
PASSED_ON = {EventKind.STEP_STARTED: PageEvent.STEP_STARTED,
             EventKind.STEP_DONE: PageEvent.STEP_DONE, EventKind.RELOOK: PageEvent.RELOOK,
             EventKind.MOVED: PageEvent.MOVED, EventKind.POSE_SAVED: PageEvent.POSE_SAVED,
             EventKind.COLLATERAL: PageEvent.COLLATERAL,
             EventKind.POSE_COLLIDES: PageEvent.POSE_COLLIDES,
             EventKind.GRASP_MISSED: PageEvent.GRASP_MISSED}


def as_dict(value: Any) -> Any:
    """Plain JSON-able data of a pydantic model, a dataclass or a container of them."""
    if isinstance(value, BaseModel):
        return json.loads(value.model_dump_json())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: as_dict(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, list | tuple):
        return [as_dict(v) for v in value]
    if isinstance(value, dict):
        return {k: as_dict(v) for k, v in value.items()}
    return value


@dataclass(frozen=True)
class DemoState:
    """The demonstration being recorded, as the page shows it."""

    arm: str
    name: str
    steps: tuple[DemoStep, ...] = ()
    pose: Pose | None = None
    relaxed: bool = True

    def as_dict(self) -> dict[str, Any]:
        return {"arm": self.arm, "name": self.name, "steps": [s.as_dict() for s in self.steps],
                "pose": as_dict(self.pose), "relaxed": self.relaxed}


@dataclass(frozen=True)
class Busy:
    what: str
    started: float  # wall clock (s since the epoch)


@dataclass(frozen=True)
class Snapshot:
    """The simulation's state as a page needs it when it (re)connects; immutable."""

    time: float = 0.0
    busy: Busy | None = None  # the long command running now
    world: WorldState | None = None
    world_stale: bool = False  # the table changed since the camera last looked
    demo: DemoState | None = None
    execution: ExecutionState | None = None
    meshcat_url: str | None = None
    scene: str | None = None
    last_event: int = 0
    arms: tuple[tuple[str, str], ...] = ()  # the robot's (arm, gripper)s
    robot: str = "the robot"  # what the user calls it (its scenario's name)

    def as_dict(self) -> dict[str, Any]:
        return {"time": self.time, "busy": as_dict(self.busy), "world": as_dict(self.world),
                "world_stale": self.world_stale,
                "demo": self.demo.as_dict() if self.demo else None,
                "execution": self.execution.as_dict() if self.execution else None,
                "meshcat_url": self.meshcat_url, "scene": self.scene,
                "last_event": self.last_event}


class SimulationLoop:
    """Owns a workcell built by ``factory()`` inside the thread (Meshcat must be made
    and called from one thread)."""

    def __init__(self, factory: Callable[[], WorkcellAPI], *, slice_s: float = COMMAND_SLICE_S,
                 rate: float = 1.0):
        self._factory = factory
        self._slice_s = slice_s
        self._rate = rate
        self._commands: queue.Queue = queue.Queue()
        self._subscribers: dict[asyncio.Queue, asyncio.AbstractEventLoop] = {}
        self._listeners: list[Listener] = []
        self._lock = threading.Lock()
        self._seq = itertools.count(1)
        self._running = threading.Event()
        self._ready = concurrent.futures.Future()
        self._thread = threading.Thread(target=self._main, name="simulation", daemon=True)
        self._snapshot = Snapshot()
        self.wc: WorkcellAPI | None = None
        self._awake_until = 0.0  # monotonic time until which the simulation runs on

    # ------------------------------------------------------------------ state
    def snapshot(self) -> Snapshot:
        """The state now: an immutable copy, taken under the lock the thread writes under."""
        with self._lock:
            return self._snapshot

    def _update(self, **changes) -> None:
        with self._lock:
            self._snapshot = dataclasses.replace(self._snapshot, **changes)

    # ------------------------------------------------------------------ lifecycle
    @property
    def started(self) -> bool:
        return self._thread.is_alive()

    def start(self, timeout_s: float = 300.0) -> SimulationLoop:
        self._running.set()
        self._thread.start()
        self._ready.result(timeout=timeout_s)  # re-raises a failure to build the workcell
        return self

    def close(self) -> None:
        self._running.clear()
        self._commands.put(None)
        if self._thread.is_alive():
            self._thread.join(timeout=10)
        while True:  # nothing left waiting for an answer
            try:
                command = self._commands.get_nowait()
            except queue.Empty:
                return
            if command is not None:
                command[2].set_exception(SimulationStopped("the server is stopping"))

    def _main(self) -> None:
        try:
            self.wc = self._factory()
            self.wc.subscribe(self._on_workcell_event)
            self._update(meshcat_url=self.wc.meshcat_url, scene=self.wc.scene,
                         arms=tuple(self.wc.arm_grippers.items()), robot=self.wc.robot_name)
            self._ready.set_result(True)
        except BaseException as error:  # noqa: BLE001 - handed to start()
            self._ready.set_exception(error)
            return
        next_wall = time.monotonic()
        while self._running.is_set():
            self._drain()
            if not self._running.is_set():
                break
            if not self._should_advance():
                self._rest()
                next_wall = time.monotonic()
                continue
            try:
                self.wc.advance(self._slice_s)
            except Exception as error:  # keep serving: the page shows what went wrong
                log.exception("the simulation failed to advance")
                self.publish(PageEvent.ERROR, f"the simulation failed: {error}")
                time.sleep(1.0)
            self._update(time=float(self.wc.time))
            next_wall += self._slice_s / self._rate
            delay = next_wall - time.monotonic()
            if delay > 0:
                try:
                    command = self._commands.get(timeout=delay)
                except queue.Empty:
                    continue
                self._run(command)
            else:
                next_wall = time.monotonic()  # behind: don't try to catch up

    # ------------------------------------------------------------------ resting
    def _should_advance(self) -> bool:
        """Simulated time passes only when something can move: a command ran a moment
        ago (the arm settles, blocks come to rest), a plan executes, the demonstration's
        arm is relaxed (it is dragged), a goal is being shown (blocks are dragged in the
        3D view), or a page asked (``wake``)."""
        if time.monotonic() < self._awake_until:
            return True
        demo = self.snapshot().demo
        relaxed = demo is not None and demo.relaxed
        return bool(relaxed or self.wc.busy or self.wc.showing_goal)

    def _rest(self) -> None:
        """Sleep until a command comes (it wakes the loop at once: within one slice)."""
        try:
            command = self._commands.get(timeout=REST_CHECK_S)
        except queue.Empty:
            return
        self._run(command)

    def wake(self, seconds: float = AWAKE_AFTER_S) -> None:
        """Let the simulation run for ``seconds`` of wall time (a page that asks, e.g.
        the 3D view attaching and wanting the robot drawn as it is now)."""
        self._awake_until = max(self._awake_until, time.monotonic() + seconds)
        self._commands.put(("", lambda wc: None, concurrent.futures.Future(), None))

    def set_world(self, world: WorldState) -> None:
        """``world`` is what the camera saw last."""
        self._update(world=world, world_stale=False)

    def _note_world(self, kind) -> None:
        """Keep the snapshot's world the latest perceived one (the supervisor looks after
        each step), and say when the table changed after the last look."""
        if kind in SEEN_KINDS:
            world = self.wc.world
            if world is not None and world.landmarks:
                self.set_world(world)
        elif kind is EventKind.WORLD_CHANGED:
            self._update(world_stale=True)

    def _drain(self) -> None:
        while True:
            try:
                command = self._commands.get_nowait()
            except queue.Empty:
                return
            self._run(command)

    def _run(self, command) -> None:
        if command is None:
            return
        what, fn, future, said = command
        if not future.set_running_or_notify_cancel():
            return
        started = time.monotonic()
        long = bool(what)
        if long:
            self._update(busy=Busy(what, time.time()))
            self.publish(PageEvent.PROGRESS, what, data={"state": "started"})
        note, error, result = None, None, None
        try:
            result = fn(self.wc)
            note = said(result) if said is not None else None
        except BaseException as raised:  # noqa: BLE001 - handed to the awaiting handler
            error = raised
        # the page hears "done" (and the snapshot is no longer busy) before the handler
        # answers: a page that reloads on the answer must not see the command still running
        self._awake_until = time.monotonic() + AWAKE_AFTER_S
        try:
            if long:
                self._update(busy=None)
                elapsed = time.monotonic() - started
                done = {"state": "done", "elapsed_s": round(elapsed, 3)}
                self.publish(PageEvent.PROGRESS, what,
                             data={**done, "note": note} if note else done)
        finally:
            if error is not None:
                future.set_exception(error)
            else:
                future.set_result(result)

    # ------------------------------------------------------------------ commands
    def submit(
        self, fn: Callable[[WorkcellAPI], Any], what: str | None = None,
        said: Callable[[Any], str | None] | None = None,
    ) -> concurrent.futures.Future:
        """Queue ``fn(workcell)``; ``what`` (e.g. "Detecting the table") marks a long
        command: the page shows it as progress, and when it ends ``said(result)`` if that
        has words (e.g. "it held nothing"), else how long it took."""
        if not self._running.is_set() or not self._thread.is_alive():
            raise SimulationStopped("simulation: the simulation is not running (restart the GUI)")
        future: concurrent.futures.Future = concurrent.futures.Future()
        self._commands.put((what, fn, future, said))
        return future

    async def call(self, fn: Callable[[WorkcellAPI], Any], what: str | None = None,
                   said: Callable[[Any], str | None] | None = None) -> Any:
        return await asyncio.wrap_future(self.submit(fn, what, said))

    # ------------------------------------------------------------------ events
    def subscribe(self) -> asyncio.Queue:
        """A queue of events for the calling event loop (an SSE stream)."""
        q: asyncio.Queue = asyncio.Queue(maxsize=1000)
        with self._lock:
            self._subscribers[q] = asyncio.get_running_loop()
        return q

    def unsubscribe(self, q: asyncio.Queue) -> None:
        with self._lock:
            self._subscribers.pop(q, None)

    def add_listener(self, listener: Listener) -> None:
        """``listener(event)`` runs in the simulation thread (e.g. to record events)."""
        self._listeners.append(listener)

    def publish(self, kind: PageEvent, text: str, step: int | None = None, data=None,
                execution: ExecutionState | None = None) -> dict:
        """Send an event to the pages (and the listeners); ``execution``: where the
        execution stands after it (the page shows that, it tracks nothing)."""
        event = {
            "id": next(self._seq),
            "kind": str(kind),
            "time": round(float(self.wc.time if self.wc is not None else 0.0), 4),
            "text": text,
            "step": step,
            "data": as_dict(dict(data or {})),
            "wall": time.time(),
        }
        if execution is not None:
            event["execution"] = execution.as_dict()
        self._update(last_event=event["id"])
        for listener in list(self._listeners):
            try:
                listener(event)
            except Exception:  # a recorder must not stop the simulation
                log.exception("event listener failed")
        with self._lock:
            targets = list(self._subscribers.items())
        for q, loop in targets:
            try:
                loop.call_soon_threadsafe(_offer, q, event)
            except RuntimeError:  # loop closed: the page went away
                self.unsubscribe(q)
        return event

    def _on_workcell_event(self, event: Event) -> None:
        """The workcell's events in the GUI's words (``_say_workcell_event``). It runs
        inside the workcell's step: whatever goes wrong here is logged, never raised into
        the simulation (a failure here once stalled an execution for good)."""
        try:
            self._say_workcell_event(event)
        except Exception:  # noqa: BLE001 - the simulation must go on
            log.exception("could not pass on the workcell's %s event", event.kind)

    def _say_workcell_event(self, event: Event) -> None:
        """Steps counted from 1; ``verified`` / ``mismatch`` -> ``step_verified`` (ok or
        not); ``failed`` -> ``step_failed`` and, during an execution, ``execution_done``
        (not ok); ``done`` -> ``execution_done``; the rest passed on (``PASSED_ON``)."""
        ex = self.wc.execution
        ours = ex is not None and bool(ex.events) and ex.events[-1] is event
        if ours:
            self._update(execution=ex)
        execution = ex if ours else None
        data, kind = dict(event.data), event.kind
        self._note_world(kind)
        number = event.step + 1 if event.step is not None else None

        def say(page: PageEvent, step: int | None = None, extra=None) -> None:
            self.publish(page, event.text, step, {**data, **(extra or {})}, execution)

        if kind in (EventKind.PERCEIVED, EventKind.WORLD_CHANGED):
            self.publish(PageEvent.WORLD, event.text, data=data)
        elif kind is EventKind.STARTED:
            say(PageEvent.EXECUTION_STARTED)
        elif kind in (EventKind.VERIFIED, EventKind.MISMATCH):
            say(PageEvent.STEP_VERIFIED, number, {"ok": kind is EventKind.VERIFIED})
        elif kind in (EventKind.PLANNED, EventKind.REPLANNED):
            say(PageEvent.REPLANNED, extra={"steps": data.get("plan", [])})
        elif kind is EventKind.FAILED:
            say(PageEvent.STEP_FAILED, number if ours else None)
            if ours:
                self.publish(PageEvent.EXECUTION_DONE, event.text, None, {"ok": False}, ex)
        elif kind is EventKind.DONE:
            if ours:
                self.publish(PageEvent.EXECUTION_DONE, event.text, None, {"ok": True}, ex)
        elif kind is EventKind.STOPPED:
            say(PageEvent.STOPPED, number if ours else None)
        else:
            say(PASSED_ON[kind], number)


def _offer(q: asyncio.Queue, event: dict) -> None:
    try:
        q.put_nowait(event)
    except asyncio.QueueFull:  # a stalled page loses old events; it resyncs by snapshot
        pass
