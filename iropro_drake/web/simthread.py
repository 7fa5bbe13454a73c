"""What the web server asks of the workcell: each a function run in the simulation
thread (``web.simloop``) between slices, awaited by the request handler.

Everything that touches the simulation is here and in ``web.simloop``.
"""

from __future__ import annotations

import dataclasses
import json

from iropro_drake.errors import UserInputError
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.web.simloop import SLICE_S, SimulationLoop, SimulationStopped, as_dict
from iropro_drake.world import WorldState

__all__ = ["SLICE_S", "SimThread", "SimulationStopped"]


class SimThread(SimulationLoop):
    """The simulation thread with the workcell's API for the request handlers: each
    method runs a function of the workcell in the thread; the handler awaits it."""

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
            pose = as_dict(wc.jog(axis, step))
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
            pose = as_dict(wc.move_to(tool_down_pose((x, y, top + height), lm.pose.yaw())))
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
            saved = as_dict(wc.save_pose())
            step = {"kind": "keyframe", "anchor": saved["anchor"], "index": saved["index"]}
            demo["steps"].append(step)
            return saved

        return await self.call(run)

    async def gripper(self, action: str) -> None:
        def run(wc):
            demo = self._demo()
            self._idle(wc, "action")
            try:
                wc.gripper(action)
            except ValueError as error:  # a verb this arm's gripper has not (pydantic's)
                raise UserInputError(f"action: {error}") from None
            demo["steps"].append({"kind": "gripper", "action": action})
            self.publish("demo", f"gripper {action}")

        await self.call(run, f"Gripper {action}")

    async def finish_demo(self, name: str) -> TaughtAction:
        """The demonstration's taught action, named ``name`` (its program too)."""

        def run(wc):
            self._demo()
            taught = wc.finish_demo().renamed(name)
            self.state["demo"] = None
            world = wc.perceive()
            self.state["world"] = json.loads(world.model_dump_json())
            self.publish("world", "demonstration finished")
            return taught

        return await self.call(run, "Inferring the action from the demonstration")

    async def finish_refinement(self, library: ActionLibrary, action: str):
        """The running demonstration finished as another showing of ``action``: the
        refined library and what changed (``Workcell.finish_refinement``). The
        demonstration ends either way; a showing of another kind is refused in words."""

        def run(wc):
            self._demo()
            try:
                return wc.finish_refinement(library, action)
            finally:
                self.state["demo"] = None
                world = wc.perceive()
                self.state["world"] = json.loads(world.model_dump_json())
                self.publish("world", "demonstration finished")

        return await self.call(run, f"Comparing the demonstration with {action}")

    async def show_goal(self, op: str, **args):
        """A goal shown by hand: ``start``, ``put_on`` (block, support), ``use``
        (all_on) or ``cancel`` (``Workcell.start_showing_goal`` and the rest). ``use``
        returns the proposal; the others what the camera sees after."""
        calls = {"start": "start_showing_goal", "put_on": "put_on", "use": "use_as_goal",
                 "cancel": "cancel_showing_goal"}

        def run(wc):
            self._idle(wc, "goal")
            if self.state.get("demo") is not None:
                raise UserInputError("goal: finish or cancel the demonstration first")
            result = getattr(wc, calls[op])(**args)
            world = wc.perceive()
            self._draw_landmarks(wc, world)
            self.state["world"] = json.loads(world.model_dump_json())
            self.publish("world", "goal shown" if op == "use" else "blocks set by hand")
            return result

        return await self.call(run, "Setting the blocks by hand")

    async def cancel_demo(self) -> None:
        def run(wc):
            wc.cancel_demo()
            self.state["demo"] = None

        await self.call(run)

    async def replay(self, library: ActionLibrary, action: str,
                     binding: dict[str, str] | None) -> dict:
        """Run ``action`` of ``library`` (on the landmarks it was taught on by default)."""

        def run(wc):
            self._idle(wc, "try")
            outcome = wc.replay(library, action, binding)
            world = wc.perceive()
            self.state["world"] = json.loads(world.model_dump_json())
            self.publish("world", "tried the action")
            return as_dict(outcome)

        return await self.call(run, f"Trying {action}")

    async def plan(self, library: ActionLibrary, goals: list[str], world: WorldState) -> dict:
        """Plan from ``world``: ok, steps (PDDL), seconds, reason, hints (plain words),
        and the PDDL the planner saw."""

        def run(wc):
            result = wc.plan(library, goals, world=world)
            return {
                "ok": bool(result.ok),
                "steps": [getattr(s, "to_pddl", lambda s=s: str(s))() for s in result.steps],
                "seconds": float(result.seconds),
                "reason": result.reason or "",
                "hints": [hint_json(h) for h in result.hints],
                "domain_pddl": result.domain_pddl,
                "problem_pddl": result.problem_pddl,
            }

        return await self.call(run, "Planning")

    async def execute(self, library: ActionLibrary, steps: list[str], goals: list[str]) -> None:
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


def hint_json(hint) -> dict:
    """A workcell hint (``planning.words.Hint``) as the JSON the pages read."""
    if dataclasses.is_dataclass(hint):
        return dataclasses.asdict(hint)
    return {"code": "planner", "message": str(hint)}
