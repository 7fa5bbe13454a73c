"""The one thread that owns the workcell (Simulator and Meshcat) for the web server.

Everything that touches the simulation is in this file. The thread advances the
workcell in ``SLICE_S`` slices at real-time rate and, between slices, runs the commands
queued by request handlers; each command carries a ``concurrent.futures.Future`` that an
``async`` handler awaits with ``asyncio.wrap_future`` (the event loop never waits on the
simulation). Events (the workcell's own: step started/done/verified/replanned/failed;
and this thread's: world state changed, demo pose saved, progress of a long command)
reach SSE subscribers through ``loop.call_soon_threadsafe``; ``snapshot()`` gives a page
that reconnects the current state.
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
from iropro_drake.world import WorldState

log = logging.getLogger(__name__)

SLICE_S = 0.02


class SimulationStopped(UserInputError):
    """The simulation thread is gone (HTTP 503)."""

    status_code = 503


RECENT_EVENTS = 200
Listener = Callable[[dict[str, Any]], None]


def _as_dict(value: Any) -> Any:
    if hasattr(value, "model_dump"):
        return json.loads(value.model_dump_json())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {k: _as_dict(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, list | tuple):
        return [_as_dict(v) for v in value]
    if isinstance(value, dict):
        return {k: _as_dict(v) for k, v in value.items()}
    return value


class SimThread:
    """Owns a workcell built by ``factory()`` inside the thread (Meshcat must be made
    and called from one thread)."""

    def __init__(self, factory: Callable[[], Any], *, slice_s: float = SLICE_S, rate: float = 1.0):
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

    def start(self, timeout_s: float = 300.0) -> SimThread:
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
            "data": _as_dict(dict(data or {})),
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
        return _as_dict(state)

    # ------------------------------------------------------------------ the workcell API
    # Each runs ``fn(wc)`` in the simulation thread; the handlers await them.

    @staticmethod
    def _idle(wc, what: str) -> None:
        if wc.busy:
            raise UserInputError(f"{what}: the robot is executing a plan; wait or press Stop")

    def _draw_landmarks(self, wc, world: WorldState) -> None:
        """Each perceived landmark as a translucent box in Meshcat, coloured as the page's
        legend (Meshcat cannot draw text: the page's map names them)."""
        view = getattr(wc, "meshcat_view", None)
        if view is None:
            return
        from pydrake.geometry import Box, Rgba
        from pydrake.math import RigidTransform

        from iropro_drake.web.views import TYPE_COLOURS

        view.Delete("/iropro/landmarks")
        for lm in world.landmarks:
            colour = TYPE_COLOURS.get(lm.type, "#757575")
            r, g, b = (int(colour[i : i + 2], 16) / 255 for i in (1, 3, 5))
            path = f"/iropro/landmarks/{lm.name}"
            dx, dy, dz = (max(d, 0.002) + 0.01 for d in lm.dims)
            view.SetObject(path, Box(dx, dy, dz), Rgba(r, g, b, 0.35))
            view.SetTransform(path, RigidTransform(lm.pose.matrix()))

    async def perceive(self) -> WorldState:
        def run(wc):
            # while a plan executes, the supervisor perceives after each step: a new
            # request would interrupt it, so its latest view is what the camera saw
            busy_world = getattr(wc, "world", None) if wc.busy else None
            world = busy_world if busy_world is not None else wc.perceive()
            self._draw_landmarks(wc, world)
            self.state["world"] = json.loads(world.model_dump_json())
            self.publish("world", f"{len(world.landmarks)} landmarks seen", data={})
            return world

        return await self.call(run, "Detecting the table")

    async def reset(self, scene: str | None) -> WorldState:
        def run(wc):
            if wc.busy:
                raise UserInputError("scene: stop the execution before changing the scene")
            if self.state.get("demo") is not None:
                wc.cancel_demo()
            world = wc.reset(scene)
            wc.scene = scene
            self.state["world"] = json.loads(world.model_dump_json())
            self.state["demo"] = None
            self.state["scene"] = scene
            self.publish("world", "scene reloaded")
            return world

        return await self.call(run, "Resetting the scene")

    async def start_demo(self, arm: str, name: str) -> WorldState:
        def run(wc):
            self._idle(wc, "arm")
            world = wc.start_demo(arm, name)
            self.state["world"] = json.loads(world.model_dump_json())
            self.state["demo"] = {  # the workcell relaxes the demo arm at the start
                "arm": arm,
                "name": name,
                "steps": [],
                "pose": None,
                "relaxed": True,
            }
            self.publish("demo", f"demonstration started with the {arm} arm")
            return world

        return await self.call(run, "Starting the demonstration")

    def _demo(self) -> dict:
        if self.state.get("demo") is None:
            raise UserInputError("demo: start a demonstration first (choose an arm)")
        return self.state["demo"]

    async def set_relaxed(self, relaxed: bool) -> None:
        """Relax the demo arm (drag it; it stays where left) or hold it where it is."""

        def run(wc):
            self._demo()
            wc.relax() if relaxed else wc.hold()
            self._demo()["relaxed"] = relaxed
            self.publish("demo", "arm relaxed: drag it" if relaxed else "arm held")

        await self.call(run)

    async def jog(self, axis: str, step: float) -> dict:
        def run(wc):
            self._demo()
            self._idle(wc, "axis")
            pose = _as_dict(wc.jog(axis, step))
            self._demo().update(pose=pose, relaxed=False)  # a jog holds the arm there
            return {**pose, "relaxed": False}

        return await self.call(run, f"Moving the arm ({axis} {step:+g})")

    async def move_above(self, landmark: str, height: float) -> dict:
        """The demo arm's tool pointing down, ``height`` m above the top of a landmark
        seen at the last detection (a coarse move; the jog buttons do the fine ones)."""

        def run(wc):
            demo = self._demo()
            self._idle(wc, "landmark")
            from iropro_drake.station.kinematics import tool_down_pose

            world = WorldState.model_validate(self.state.get("world") or {})
            try:
                lm = world.landmark(landmark)
            except KeyError:
                names = ", ".join(m.name for m in world.landmarks) or "none: detect first"
                raise UserInputError(f"landmark: no {landmark!r} seen (seen: {names})") from None
            x, y, z = lm.pose.xyz
            top = z if lm.type == "position" else z + lm.dims[2] / 2.0
            pose = _as_dict(wc.move_to(tool_down_pose((x, y, top + height), lm.pose.yaw())))
            demo.update(pose=pose, relaxed=False)
            return {**pose, "relaxed": False}

        return await self.call(run, f"Moving the arm above {landmark}")

    def _demo_steps(self, wc) -> list[dict]:
        """The demonstration's steps so far, anchors named by landmark."""
        from iropro_drake.teaching.program import TORSO

        program = wc.demo.program if wc.demo is not None else None
        out = []
        for step in program.steps if program else ():
            if step.kind == "gripper":
                out.append({"kind": "gripper", "action": step.action})
            else:
                anchor = TORSO if step.anchor == TORSO else program.role(step.anchor).taught_on
                out.append({"kind": "keyframe", "anchor": anchor})
        return out

    async def demo_steps(self) -> list[dict]:
        def run(wc):
            demo = self._demo()
            demo["steps"] = self._demo_steps(wc)
            return demo["steps"]

        return await self.call(run)

    async def edit_demo_step(self, op: str, index: int, to: int | None, anchor: str | None):
        """Delete, move or re-anchor a step of the running demonstration."""

        def run(wc):
            demo = self._demo()
            steps = self._demo_steps(wc)
            if not 0 <= index < len(steps):
                raise UserInputError(f"index: there is no step {index + 1} ({len(steps)} so far)")
            if op == "move" and (to is None or not 0 <= to < len(steps)):
                raise UserInputError(f"to: choose a place from 1 to {len(steps)}")
            if op == "reanchor" and steps[index]["kind"] != "keyframe":
                raise UserInputError(f"index: step {index + 1} is a gripper step, not a pose")
            if op == "reanchor" and not anchor:
                raise UserInputError("anchor: choose the landmark the pose is relative to")
            recorder = wc.demo
            try:
                if op == "delete":
                    recorder.set_program(recorder.program.deleted(index))
                elif op == "move":
                    recorder.set_program(recorder.program.moved(index, to))
                else:
                    recorder.reanchor(index, anchor)
            except (KeyError, ValueError) as error:
                raise UserInputError(f"anchor: {error}") from None
            demo["steps"] = self._demo_steps(wc)
            return demo["steps"]

        return await self.call(run)

    async def save_pose(self) -> dict:
        def run(wc):
            demo = self._demo()
            saved = _as_dict(wc.save_pose())
            step = {"kind": "keyframe", "anchor": saved["anchor"], "index": saved["index"]}
            demo["steps"].append(step)
            return saved

        return await self.call(run)

    async def gripper(self, action: str) -> None:
        def run(wc):
            demo = self._demo()
            self._idle(wc, "action")
            wc.gripper(action)
            demo["steps"].append({"kind": "gripper", "action": action})
            self.publish("demo", f"gripper {action}")

        await self.call(run, f"Gripper {action}")

    async def finish_demo(self, name: str) -> dict:
        def run(wc):
            self._demo()
            taught = wc.finish_demo()
            self.state["demo"] = None
            doc = _as_dict(taught)
            doc["name"] = name
            world = wc.perceive()
            self.state["world"] = json.loads(world.model_dump_json())
            self.publish("world", "demonstration finished")
            return doc

        return await self.call(run, "Inferring the action from the demonstration")

    async def cancel_demo(self) -> None:
        def run(wc):
            wc.cancel_demo()
            self.state["demo"] = None

        await self.call(run)

    def library(self, base_pddl: str, documents: list[dict]):
        """What the workcell plans and executes with, from stored action documents."""
        from iropro_drake.planning.problems import load_partial_domain
        from iropro_drake.web.actions import base_domain
        from iropro_drake.workcell import ActionLibrary, TaughtAction

        base = base_domain(base_pddl)
        known = dict(load_partial_domain().types.parents)
        extra = {c: p for c, p in base.types.parents if known.get(c) != p}
        try:
            actions = tuple(TaughtAction.model_validate(d) for d in documents if d.get("program"))
            return ActionLibrary(name=base.name, extra_types=extra, actions=actions)
        except ValueError as error:
            raise UserInputError(f"actions: {error}") from None

    @staticmethod
    def taught_binding(doc: dict) -> dict[str, str]:
        """Parameter -> the landmark the action was taught on (the default for Try it)."""
        program = doc.get("program") or {}
        roles = {r["name"]: r["taught_on"] for r in program.get("roles", [])}
        return {p: roles[r] for p, r in (doc.get("roles") or {}).items() if r in roles}

    async def replay(self, library, doc: dict, binding: dict[str, str]) -> dict:
        def run(wc):
            self._idle(wc, "try")
            from iropro_drake.workcell import TaughtAction

            outcome = wc.replay(TaughtAction.model_validate(doc), binding or None)
            world = wc.perceive()
            self.state["world"] = json.loads(world.model_dump_json())
            self.publish("world", "tried the action")
            return _as_dict(outcome)

        return await self.call(run, f"Trying {doc['name']}")

    async def plan(self, library, goals: list[str], world: WorldState) -> dict:
        """Plan from ``world``: ok, steps (PDDL), seconds, reason, hints (plain words),
        and the PDDL the planner saw."""

        def run(wc):
            result = wc.plan(library, goals, world=world)
            return {
                "ok": bool(result.ok),
                "steps": [getattr(s, "to_pddl", lambda s=s: str(s))() for s in result.steps],
                "seconds": float(result.seconds),
                "reason": result.reason or "",
                "hints": [{"code": "planner", "message": str(h)} for h in result.hints],
                "domain_pddl": result.domain_pddl,
                "problem_pddl": result.problem_pddl,
            }

        return await self.call(run, "Planning")

    async def execute(self, library, steps: list[str], goals: list[str]) -> None:
        def run(wc):
            if wc.busy:
                raise UserInputError("plan: the robot is already executing a plan")
            self.publish(
                "execution_started", f"executing {len(steps)} step(s)", None, {"steps": list(steps)}
            )
            wc.start_execution(library, steps, goals)

        await self.call(run)

    async def stop(self) -> None:
        await self.call(lambda wc: wc.stop())

    async def busy(self) -> bool:
        return await self.call(lambda wc: bool(wc.busy))


def _offer(q: asyncio.Queue, event: dict) -> None:
    try:
        q.put_nowait(event)
    except asyncio.QueueFull:  # a stalled page loses old events; it resyncs by snapshot
        pass
