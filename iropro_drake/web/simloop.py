"""The one thread that owns the workcell (Simulator and Meshcat) for the web server: its
loop, its command queue and its events.

The thread advances the workcell in ``COMMAND_SLICE_S`` slices at real-time rate and, between
slices, runs the commands queued by request handlers; each command carries a
``concurrent.futures.Future`` that an ``async`` handler awaits with
``asyncio.wrap_future`` (the event loop never waits on the simulation). Events (the
workcell's own: step started/done/verified/replanned/failed; and this thread's: world
state changed, demo pose saved, progress of a long command) reach SSE subscribers through
``loop.call_soon_threadsafe``; ``snapshot()`` gives a page that reconnects the current
state. The commands themselves are ``web.simthread.SimThread``'s.
"""

from __future__ import annotations

import asyncio
import collections
import concurrent.futures
import dataclasses
import itertools
import json
import logging
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

from iropro_drake.errors import UserInputError

log = logging.getLogger(__name__)

# Simulated time between two looks at the command queue (real time at rate 1): how long
# a queued request waits, at most, while nothing else is queued before it.
COMMAND_SLICE_S = 0.02


class SimulationStopped(UserInputError):
    """The simulation thread is gone (HTTP 503)."""

    status_code = 503


RECENT_EVENTS = 200
Listener = Callable[[dict[str, Any]], None]


def as_dict(value: Any) -> Any:
    if hasattr(value, "model_dump"):
        return json.loads(value.model_dump_json())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: as_dict(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, list | tuple):
        return [as_dict(v) for v in value]
    if isinstance(value, dict):
        return {k: as_dict(v) for k, v in value.items()}
    return value


class SimulationLoop:
    """Owns a workcell built by ``factory()`` inside the thread (Meshcat must be made
    and called from one thread)."""

    def __init__(
        self, factory: Callable[[], Any], *, slice_s: float = COMMAND_SLICE_S, rate: float = 1.0
    ):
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
        self.recent: collections.deque = collections.deque(maxlen=RECENT_EVENTS)
        self.state: dict[str, Any] = {
            "time": 0.0,
            "busy": None,  # what long command runs now: {"what", "started"}
            "world": None,
            "demo": None,
            "execution": None,
            "meshcat_url": None,
            "scene": None,
        }
        self.wc: Any = None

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
            self.state["meshcat_url"] = getattr(self.wc, "meshcat_url", None)
            self.state["scene"] = getattr(self.wc, "scene", None)
            self._ready.set_result(True)
        except BaseException as error:  # noqa: BLE001 - handed to start()
            self._ready.set_exception(error)
            return
        next_wall = time.monotonic()
        while self._running.is_set():
            self._drain()
            if not self._running.is_set():
                break
            try:
                self.wc.advance(self._slice_s)
            except Exception as error:  # keep serving: the page shows what went wrong
                log.exception("the simulation failed to advance")
                self.publish("error", f"the simulation failed: {error}")
                time.sleep(1.0)
            self.state["time"] = float(self.wc.time)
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
        what, fn, future = command
        if not future.set_running_or_notify_cancel():
            return
        started = time.monotonic()
        long = what is not None
        if long:
            self.state["busy"] = {"what": what, "started": time.time()}
            self.publish("progress", what, data={"state": "started"})
        try:
            future.set_result(fn(self.wc))
        except BaseException as error:  # noqa: BLE001 - handed to the awaiting handler
            future.set_exception(error)
        finally:
            if long:
                self.state["busy"] = None
                elapsed = time.monotonic() - started
                self.publish(
                    "progress", what, data={"state": "done", "elapsed_s": round(elapsed, 3)}
                )

    # ------------------------------------------------------------------ commands
    def submit(
        self, fn: Callable[[Any], Any], what: str | None = None
    ) -> concurrent.futures.Future:
        """Queue ``fn(workcell)``; ``what`` (e.g. "Detecting the table") marks a long
        command: the page shows it as progress."""
        if not self._running.is_set() or not self._thread.is_alive():
            raise SimulationStopped("simulation: the simulation is not running (restart the GUI)")
        future: concurrent.futures.Future = concurrent.futures.Future()
        self._commands.put((what, fn, future))
        return future

    async def call(self, fn: Callable[[Any], Any], what: str | None = None) -> Any:
        return await asyncio.wrap_future(self.submit(fn, what))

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

    def publish(self, kind: str, text: str, step: int | None = None, data=None) -> dict:
        event = {
            "id": next(self._seq),
            "kind": kind,
            "time": round(float(getattr(self.wc, "time", 0.0)), 4),
            "text": text,
            "step": step,
            "data": as_dict(dict(data or {})),
            "wall": time.time(),
        }
        self.recent.append(event)
        self._track(event)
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

    def _on_workcell_event(self, event) -> None:
        """The workcell's events in the GUI's words: steps counted from 1; ``verified`` /
        ``mismatch`` -> ``step_verified`` (ok or not); ``failed`` -> ``step_failed`` and,
        during an execution, ``execution_done`` (not ok); ``done`` -> ``execution_done``."""
        data = dict(getattr(event, "data", {}) or {})
        step = getattr(event, "step", None)
        number = step + 1 if isinstance(step, int) else None
        kind = event.kind
        running = bool((self.state.get("execution") or {}).get("running"))
        if kind in ("perceived", "world_changed"):
            self.publish("world", event.text, data=data)
        elif kind in ("step_started", "step_done"):
            self.publish(kind, event.text, number, data)
        elif kind in ("verified", "mismatch"):
            self.publish("step_verified", event.text, number, {**data, "ok": kind == "verified"})
        elif kind in ("planned", "replanned"):
            self.publish("replanned", event.text, None, {**data, "steps": data.get("plan", [])})
        elif kind == "failed":
            self.publish("step_failed", event.text, number if running else None, data)
            if running:
                self.publish("execution_done", event.text, None, {"ok": False})
        elif kind == "done":
            if running:
                self.publish("execution_done", event.text, None, {"ok": True})
        elif kind == "stopped":
            self.publish("stopped", event.text, number if running else None, data)
        else:
            self.publish(kind, event.text, number, data)

    def _track(self, event: dict) -> None:
        """Keep the snapshot's execution state in step with the events."""
        ex = self.state.get("execution")
        kind = event["kind"]
        if kind == "execution_started":
            self.state["execution"] = {
                "steps": event["data"].get("steps", []),
                "current": 1,
                "status": {},
                "running": True,
                "ok": None,
                "text": event["text"],
                "replans": 0,
            }
        elif ex is None:
            return
        elif kind == "step_started" and event["step"]:
            ex["current"] = event["step"]
            ex["status"][str(event["step"])] = "running"
        elif kind == "step_done" and event["step"]:
            ex["status"][str(event["step"])] = "done"
        elif kind == "step_verified" and event["step"]:
            ok = event["data"].get("ok", True)
            ex["status"][str(event["step"])] = "verified" if ok else "not as expected"
        elif kind == "step_failed" and event["step"]:
            ex["status"][str(event["step"])] = "failed"
        elif kind == "replanned":
            ex["replans"] += 1
            if "steps" in event["data"]:
                ex["steps"] = event["data"]["steps"]
                ex["status"] = {}
        elif kind in ("execution_done", "stopped"):
            ex["running"] = False
            ex["ok"] = bool(event["data"].get("ok", False)) if kind == "execution_done" else False
            ex["text"] = event["text"]

    def snapshot(self) -> dict[str, Any]:
        state = dict(self.state)
        state["last_event"] = self.recent[-1]["id"] if self.recent else 0
        return as_dict(state)


def _offer(q: asyncio.Queue, event: dict) -> None:
    try:
        q.put_nowait(event)
    except asyncio.QueueFull:  # a stalled page loses old events; it resyncs by snapshot
        pass
