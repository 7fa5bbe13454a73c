"""What the web server asks of the workcell: each a function run in the simulation
thread (``web.simloop``) between slices, awaited by the request handler.

Everything that touches the simulation is here and in ``web.simloop``; what is done is
the workcell's (``workcell.api.WorkcellAPI``): this layer only keeps the page's snapshot
in step and says what happened.
"""

from __future__ import annotations

import dataclasses

from iropro_drake.errors import UserInputError
from iropro_drake.planning.words import say_object
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.web.simloop import (
    COMMAND_SLICE_S,
    DemoState,
    PageEvent,
    SimulationLoop,
    SimulationStopped,
    as_dict,
)
from iropro_drake.workcell.api import WorkcellAPI
from iropro_drake.world import Pose, WorldState

__all__ = ["COMMAND_SLICE_S", "SimThread", "SimulationStopped"]

# what the page's progress line says while a gripper command runs
GRIPPING_WORDS = {"close": "Closing the claw", "open": "Opening the claw",
                  "on": "Switching the suction on", "off": "Switching the suction off"}


class SimThread(SimulationLoop):
    """The simulation thread with the workcell's API for the request handlers: each
    method runs a function of the workcell in the thread; the handler awaits it."""

    @staticmethod
    def _idle(wc: WorkcellAPI, what: str) -> None:
        if wc.busy:
            raise UserInputError(f"{what}: the robot is executing a plan; wait or press Stop")

    def _seen(self, world: WorldState, text: str) -> WorldState:
        self.set_world(world)
        self.publish(PageEvent.WORLD, text)
        return world

    def _demo(self) -> DemoState:
        demo = self.snapshot().demo
        if demo is None:
            raise UserInputError("demo: start a demonstration first (choose an arm)")
        return demo

    def _demo_changed(self, wc: WorkcellAPI, pose: Pose | None = None,
                      relaxed: bool | None = None) -> DemoState:
        """The snapshot's demonstration after a change: its steps from the workcell."""
        demo = self._demo()
        changes = {"steps": wc.demo_steps()}
        if pose is not None:
            changes["pose"] = pose
        if relaxed is not None:
            changes["relaxed"] = relaxed
        demo = dataclasses.replace(demo, **changes)
        self._update(demo=demo)
        return demo

    async def perceive(self) -> WorldState:
        def run(wc: WorkcellAPI):
            world = wc.perceive()
            return self._seen(world, f"{len(world.landmarks)} landmarks seen")

        return await self.call(run, "Detecting the table")

    async def reset(self, scene: str | None) -> WorldState:
        def run(wc: WorkcellAPI):
            world = wc.reset(scene)
            self._update(demo=None, scene=wc.scene)
            return self._seen(world, "scene reloaded")

        return await self.call(run, "Resetting the scene")

    async def start_demo(self, arm: str, name: str) -> WorldState:
        def run(wc: WorkcellAPI):
            self._idle(wc, "arm")
            world = wc.start_demo(arm, name)
            self._update(demo=DemoState(arm, name))  # the workcell relaxes the demo arm
            self.publish(PageEvent.DEMO, f"demonstration started with the {arm} arm")
            return self._seen(world, "demonstration started")

        return await self.call(run, "Starting the demonstration")

    async def set_relaxed(self, relaxed: bool) -> None:
        """Relax the demo arm (drag it; it stays where left) or hold it where it is."""

        def run(wc: WorkcellAPI):
            self._demo()
            wc.relax() if relaxed else wc.hold()
            self._demo_changed(wc, relaxed=relaxed)
            self.publish(PageEvent.DEMO, "arm relaxed: drag it" if relaxed else "arm held")

        await self.call(run)

    def _moved(self, wc: WorkcellAPI, pose: Pose) -> dict:
        self._demo_changed(wc, pose=pose, relaxed=False)  # a move holds the arm there
        return {**as_dict(pose), "relaxed": False}

    async def tool_pose(self) -> dict:
        """Where the demonstration arm's tool is now (read while it is dragged)."""

        def run(wc: WorkcellAPI):
            demo = self._demo()
            return {**as_dict(wc.tool_pose()), "relaxed": demo.relaxed}

        return await self.call(run)

    async def jog(self, axis: str, step: float) -> dict:
        def run(wc: WorkcellAPI):
            self._demo()
            self._idle(wc, "axis")
            return self._moved(wc, wc.jog(axis, step))

        return await self.call(run, f"Moving the arm ({axis} {step:+g})")

    async def move_above(self, landmark: str, height: float) -> dict:
        """The demo arm's tool pointing down, ``height`` m above the top of a landmark
        seen at the last detection (a coarse move; the jog buttons do the fine ones)."""

        def run(wc: WorkcellAPI):
            self._demo()
            self._idle(wc, "landmark")
            return self._moved(wc, wc.move_above(landmark, height))

        return await self.call(run, f"Moving the arm above {say_object(landmark)}")

    async def demo_steps(self) -> list[dict]:
        def run(wc: WorkcellAPI):
            self._demo()
            return [s.as_dict() for s in self._demo_changed(wc).steps]

        return await self.call(run)

    async def edit_demo_step(self, op: str, index: int, to: int | None, anchor: str | None):
        """Delete, move or re-anchor a step of the running demonstration."""

        def run(wc: WorkcellAPI):
            self._demo()
            wc.edit_demo(op, index, to, anchor)
            return [s.as_dict() for s in self._demo_changed(wc).steps]

        return await self.call(run)

    async def save_pose(self) -> dict:
        def run(wc: WorkcellAPI):
            self._demo()
            saved = wc.save_pose()
            self._demo_changed(wc)
            return as_dict(saved)

        return await self.call(run)

    async def gripper(self, action: str) -> str | None:
        """Grip or release now; the words when the grasp holds nothing (else None)."""

        def run(wc: WorkcellAPI):
            self._demo()
            self._idle(wc, "action")
            missed = wc.gripper(action)
            self._demo_changed(wc)
            self.publish(PageEvent.DEMO, missed or f"gripper {action}")
            return missed

        return await self.call(run, GRIPPING_WORDS[action],
                               said=lambda missed: "it held nothing" if missed else None)

    async def finish_demo(self, name: str) -> TaughtAction:
        """The demonstration's taught action, named ``name`` (its program too)."""

        def run(wc: WorkcellAPI):
            self._demo()
            taught = wc.finish_demo().renamed(name)
            self._update(demo=None)
            self._seen(wc.perceive(), "demonstration finished")
            return taught

        return await self.call(run, "Inferring the action from the demonstration")

    async def finish_refinement(self, library: ActionLibrary, action: str):
        """The running demonstration finished as another showing of ``action``: the
        refined library and what changed (``Workcell.finish_refinement``). The
        demonstration ends either way; a showing of another kind is refused in words."""

        def run(wc: WorkcellAPI):
            self._demo()
            try:
                return wc.finish_refinement(library, action)
            finally:
                self._update(demo=None)
                self._seen(wc.perceive(), "demonstration finished")

        return await self.call(run, f"Comparing the demonstration with {action}")

    async def show_goal(self, op: str, **args):
        """A goal shown by hand: ``start``, ``put_on`` (block, support), ``use``
        (all_on) or ``cancel`` (``Workcell.start_showing_goal`` and the rest). ``use``
        returns the proposal; the others what the camera sees after."""
        calls = {"start": "start_showing_goal", "put_on": "put_on", "use": "use_as_goal",
                 "cancel": "cancel_showing_goal"}

        def run(wc: WorkcellAPI):
            self._idle(wc, "goal")
            if self.snapshot().demo is not None:
                raise UserInputError("goal: finish or cancel the demonstration first")
            result = getattr(wc, calls[op])(**args)
            self._seen(wc.perceive(), "goal shown" if op == "use" else "blocks set by hand")
            return result

        return await self.call(run, "Setting the blocks by hand")

    async def cancel_demo(self) -> None:
        def run(wc: WorkcellAPI):
            wc.cancel_demo()
            self._update(demo=None)

        await self.call(run)

    async def replay(self, library: ActionLibrary, action: str,
                     binding: dict[str, str] | None) -> dict:
        """Run ``action`` of ``library`` (on the landmarks it was taught on by default)."""

        def run(wc: WorkcellAPI):
            self._idle(wc, "try")
            outcome = wc.replay(library, action, binding)
            self._seen(wc.perceive(), "tried the action")
            return as_dict(outcome)

        return await self.call(run, f"Trying {action}")

    async def plan(self, library: ActionLibrary, goals: list[str], world: WorldState) -> dict:
        """Plan from ``world``: ok, steps (PDDL), seconds, reason, hints (plain words),
        and the PDDL the planner saw."""

        def run(wc: WorkcellAPI):
            result = wc.plan(library, goals, world=world)
            return {
                "ok": bool(result.ok),
                "steps": [s.to_pddl() for s in result.steps],
                "seconds": float(result.seconds),
                "reason": result.reason or "",
                "hints": [hint_json(h) for h in result.hints],
                "domain_pddl": result.domain_pddl,
                "problem_pddl": result.problem_pddl,
            }

        return await self.call(run, "Planning")

    async def execute(self, library: ActionLibrary, steps: list[str], goals: list[str]) -> None:
        """Start executing (the workcell refuses while one runs); events say how it goes."""
        await self.call(lambda wc: wc.start_execution(library, steps, goals))

    async def stop(self) -> None:
        await self.call(lambda wc: wc.stop())

    async def busy(self) -> bool:
        return await self.call(lambda wc: bool(wc.busy))


def hint_json(hint) -> dict:
    """A workcell hint (``planning.words.Hint``) as the JSON the pages read."""
    if dataclasses.is_dataclass(hint):
        return dataclasses.asdict(hint)
    return {"code": "planner", "message": str(hint)}
