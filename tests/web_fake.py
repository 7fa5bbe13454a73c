"""A symbolic workcell for the web tests: the real ``Workcell``'s API over a scene file,
with instant motion.

For the API tests, the OpenAPI fuzz test and the browser test of task 3's fix (through
``tests/web_fake_server.py``). It keeps the scene's blocks as landmarks (their true
poses, as perception reports them) and computes the atoms with perception's own
predicate rules. What it shares with the real workcell is everything but the physics:
the demonstration is recorded by the workcell's ``DemoRecorder`` (so a finished demo is a
real ``TaughtAction``), planning and the binding and checking of plan steps are the
workcell's ``execution`` functions, results are its ``Outcome`` / ``PlanResult`` /
``Event``. The differences: a jog moves the tool point at once (a block the gripper
closed on goes with it, and drops on what is under it when released); a plan step moves
its block where the action model says (no keyframes are run), one step per ``STEP_S`` of
simulated time; an arm reaches the positions of ``planning.study.STUDY_REACH`` (a block
where its stack stands) instead of asking IK.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from iropro_drake.errors import UserInputError
from iropro_drake.planning.shown_goal import ShownGoal
from iropro_drake.planning.study import STUDY_REACH
from iropro_drake.teaching.demo import DemoRecorder, SavedPose, jogged
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.refine import Refinement
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.vocabulary import ARMS, GRIPPER_OF_ARM, POSITION_TYPE
from iropro_drake.workcell import Event, Outcome, PlanResult, ReachError, execution
from iropro_drake.workcell.goal_showing import GoalShowing, showing
from iropro_drake.world import Landmark, Pose, WorldState

STEP_S = 0.6  # simulated seconds per executed plan step
REACH_RADIUS_M = 0.35  # tool xy within this of a reached position counts as reachable
STACK_RADIUS_M = 0.1  # a block this close (xy) to a position stands in its stack
GRASP_XY_M = 0.04
GRASP_Z_M = 0.04
HOME = {"left": (0.6, 0.3, 0.95), "right": (0.6, -0.3, 0.95)}
GRIPS = {"close": True, "on": True, "open": False, "off": False}
NO_JOINTS = np.zeros(7)


def _scene_path(scene: str | Path) -> Path:
    from iropro_drake.paths import DIAGRAMS_DIR

    path = Path(scene)
    return path if path.suffix == ".yaml" else DIAGRAMS_DIR / f"{scene}.yaml"


class SymbolicWorkcell:
    def __init__(self, scene: str | Path = "task1", *, meshcat=None, max_replans: int = 3):
        del meshcat
        self.max_replans = max_replans
        self.time = 0.0
        self._listeners: list[Callable[[Event], None]] = []
        self._execution: dict[str, Any] | None = None
        self._ended: tuple[str, str | None] = ("done", None)
        self._demo: DemoRecorder | None = None
        self._goal: GoalShowing | None = None
        self.reset(scene)

    # ---------------------------------------------------------------- scene
    def reset(self, scene: str | Path | None = None) -> WorldState:
        from iropro_drake.perception.knowledge import load_types
        from iropro_drake.perception.scene import scene_truth
        from iropro_drake.station.scenario import load_scenario, position_landmarks, table_top_z

        if scene is not None:
            self.scene = str(scene)
            self._scenario = load_scenario(_scene_path(scene))
        self._positions = position_landmarks(self._scenario)
        self._objects = {lm.name: lm for lm in scene_truth(self._scenario)}
        self._table_z = table_top_z(self._scenario)
        self._knowledge = load_types()
        self._demo = None
        self._goal = None  # a new table ends a goal being shown
        self._execution = None
        self._emit("world_changed", "scene set up")
        return self.perceive()

    def perceive(self) -> WorldState:
        from iropro_drake.perception.predicates import state_atoms

        objects = sorted(self._objects.values(), key=lambda lm: lm.name)
        atoms = state_atoms(
            objects,
            self._positions,
            table_z=self._table_z,
            knowledge=self._knowledge,
            on_distance=0.07,
            tolerance=0.015,
        )
        return WorldState(landmarks=(*self._positions, *objects), atoms=atoms)

    @property
    def world(self) -> WorldState:
        return self.perceive()

    def reach(self, landmarks: Sequence[Landmark]) -> dict[str, list[str]]:
        """For each arm, the landmarks it reaches: ``STUDY_REACH``'s positions, and each
        block standing in the stack of one of them."""
        positions = [lm for lm in landmarks if lm.type == POSITION_TYPE] or self._positions
        reached = {}
        for arm, names in STUDY_REACH.items():
            reached[arm] = sorted(
                lm.name for lm in landmarks if self._stack_of(lm, positions) in names
            )
        return reached

    @staticmethod
    def _stack_of(landmark: Landmark, positions: Sequence[Landmark]) -> str | None:
        if landmark.type == POSITION_TYPE:
            return landmark.name
        for position in positions:
            gap = np.subtract(landmark.pose.xyz[:2], position.pose.xyz[:2])
            if np.hypot(*gap) <= STACK_RADIUS_M:
                return position.name
        return None

    def place(self, name: str, pose: Pose) -> None:
        lm = self._objects[name]
        self._objects[name] = lm.model_copy(update={"pose": pose})
        self._emit("world_changed", f"{name} moved by hand")

    def remove(self, name: str) -> None:
        self._objects.pop(name, None)
        self._emit("world_changed", f"{name} taken off the table")

    # ---------------------------------------------------------------- a goal shown by hand
    def start_showing_goal(self) -> WorldState:
        start = self.perceive()
        self._goal = GoalShowing(start, {n: lm.pose for n, lm in self._objects.items()})
        return start

    def put_on(self, block: str, support: str) -> WorldState:
        goal = showing(self._goal)
        self.place(block, goal.on_top(self.perceive(), block, support))
        return self.perceive()

    def arrange(self, scene: str | Path) -> WorldState:
        from iropro_drake.perception.scene import scene_truth
        from iropro_drake.station.scenario import load_scenario

        showing(self._goal)
        for lm in scene_truth(load_scenario(_scene_path(scene))):
            if lm.name not in self._objects:
                raise UserInputError(f"goal scene: {lm.name} is not on the table at the start")
            self.place(lm.name, lm.pose)
        return self.perceive()

    def use_as_goal(self, *, all_on: bool = False) -> ShownGoal:
        proposal = showing(self._goal).proposal(self.perceive(), all_on=all_on)
        self.cancel_showing_goal()
        return proposal

    def cancel_showing_goal(self) -> WorldState:
        goal, self._goal = self._goal, None
        for name, pose in (goal.start_poses.items() if goal else ()):
            self.place(name, pose)
        return self.perceive()

    def advance(self, seconds: float) -> None:
        self.time += seconds
        if self._execution is not None:
            self._step_execution()

    def subscribe(self, callback: Callable[[Event], None]) -> None:
        self._listeners.append(callback)

    def _emit(self, kind: str, text: str, step: int | None = None, data=None) -> None:
        event = Event(kind, self.time, text, step, dict(data or {}))
        for callback in self._listeners:
            callback(event)

    # ---------------------------------------------------------------- demonstration
    def start_demo(self, arm: str, name: str = "action") -> WorldState:
        if arm not in ARMS:
            raise UserInputError(f"arm: {arm!r} is not one of {', '.join(ARMS)}")
        if self._demo is not None:
            raise UserInputError(
                f"arm: a demonstration with the {self._demo.arm} arm is already running; "
                "finish or cancel it first"
            )
        before = self.perceive()
        self._demo = DemoRecorder(arm=arm, name=name, before=before)
        self._tool = Pose.from_xyz_rpy(HOME[arm], (np.pi, 0.0, 0.0))
        self._held: str | None = None
        self.relax()
        return before

    @property
    def demo(self) -> DemoRecorder | None:
        return self._demo

    def _demo_arm(self) -> str:
        if self._demo is None:
            raise UserInputError("demo: no demonstration running: start one first")
        return self._demo.arm

    def relax(self) -> None:
        self._demo_arm()

    def hold(self) -> None:
        self._demo_arm()

    def tool_pose(self, arm: str | None = None) -> Pose:
        self._demo_arm()
        return self._tool

    def jog(self, axis: str, step: float) -> Pose:
        return self.move_to(jogged(self.tool_pose(), axis, step))

    def move_to(self, pose: Pose) -> Pose:
        arm = self._demo_arm()
        self._check_reach(arm, np.array(pose.xyz))
        delta = np.subtract(pose.xyz, self._tool.xyz)
        self._tool = pose
        if self._held:
            lm = self._objects[self._held]
            xyz = tuple(float(v) for v in np.add(lm.pose.xyz, delta))
            self._objects[lm.name] = lm.model_copy(update={"pose": Pose(xyz=xyz)})
        return self.tool_pose()

    def _check_reach(self, arm: str, xyz: np.ndarray) -> None:
        reached = [p for p in self._positions if p.name in STUDY_REACH[arm]]
        near = any(np.hypot(*(xyz[:2] - p.pose.xyz[:2])) <= REACH_RADIUS_M for p in reached)
        low = xyz[2] < self._table_z - 0.01
        if not near or low or xyz[2] > self._table_z + 0.6:
            where = ", ".join(f"{v:.3f}" for v in xyz)
            raise ReachError(f"the {arm} arm cannot reach ({where})")

    def save_pose(self) -> SavedPose:
        self._demo_arm()
        saved = self._demo.add_keyframe(self._tool, NO_JOINTS)
        self._emit(
            "pose_saved",
            f"pose {saved.index + 1} saved relative to {saved.anchor}",
            data={"index": saved.index, "anchor": saved.anchor},
        )
        return saved

    def gripper(self, action: str) -> None:
        gripper = GRIPPER_OF_ARM[self._demo_arm()]
        allowed = ("open", "close") if gripper == "claw" else ("on", "off")
        if action not in allowed:
            raise UserInputError(f"action: the {gripper} does {' or '.join(allowed)}")
        self._demo.add_gripper(action)
        if GRIPS[action]:
            self._held = self._block_at_tool(np.array(self._tool.xyz))
        elif self._held:
            self._drop(self._held)
            self._held = None

    def _block_at_tool(self, xyz: np.ndarray) -> str | None:
        for lm in self._objects.values():
            top = lm.pose.xyz[2] + lm.dims[2] / 2
            near = np.hypot(*(xyz[:2] - lm.pose.xyz[:2])) <= GRASP_XY_M
            if near and abs(xyz[2] - top) <= GRASP_Z_M:
                return lm.name
        return None

    def _drop(self, name: str) -> None:
        lm = self._objects[name]
        floor = self._table_z
        for other in self._objects.values():
            gap = np.subtract(lm.pose.xyz[:2], other.pose.xyz[:2])
            if other.name != name and np.hypot(*gap) < 0.05:
                floor = max(floor, other.pose.xyz[2] + other.dims[2] / 2)
        xyz = (lm.pose.xyz[0], lm.pose.xyz[1], floor + lm.dims[2] / 2)
        self._objects[name] = lm.model_copy(update={"pose": Pose(xyz=xyz)})

    def finish_demo(self) -> TaughtAction:
        self._demo_arm()
        taught = self._demo.finish(self.perceive())
        self._demo = None
        return taught

    def finish_refinement(self, library: ActionLibrary,
                          action: str) -> tuple[ActionLibrary, Refinement]:
        library.action(action.lower())
        return library.refined(action, self.finish_demo())

    def cancel_demo(self) -> None:
        self._demo = None

    # ---------------------------------------------------------------- replay, planning
    def replay(self, library: ActionLibrary, action: str,
               binding: Mapping[str, str] | None = None) -> Outcome:
        step = execution.replay_step(library.action(action), binding, self.perceive())
        return self.execute(library, [step], goals=(), max_replans=0)

    def plan(
        self, library: ActionLibrary, goals: Sequence[str], *, world: WorldState | None = None
    ) -> PlanResult:
        from iropro_drake.planning.hints import EXPLAIN_TIMEOUT_S, explain
        from iropro_drake.planning.pddl_io import write_domain, write_problem
        from iropro_drake.planning.planner import Solved, solve

        world = world or self.perceive()
        parsed = execution.parse_goals(goals)
        reach = self.reach(world.landmarks)
        domain, problem = execution.planning_problem(library, world, parsed, reach)
        texts = {
            "domain_pddl": write_domain(domain),
            "problem_pddl": write_problem(problem),
            "world": world,
            "reach": reach,
        }
        missing = execution.check_goals_name_seen_objects(parsed, world)
        if missing:
            return PlanResult(False, reason=missing, **texts)
        outcome = solve(domain, problem)
        seconds = float(getattr(outcome, "seconds", 0.0))
        if isinstance(outcome, Solved):
            return PlanResult(True, tuple(outcome.plan), seconds, **texts)
        hints = explain(domain, problem, timeout_s=EXPLAIN_TIMEOUT_S)
        reason = getattr(outcome, "reason", None) or getattr(outcome, "message", "no plan")
        return PlanResult(False, (), seconds, hints[0].message if hints else reason, hints, **texts)

    # ---------------------------------------------------------------- execution
    @property
    def busy(self) -> bool:
        return self._execution is not None

    def start_execution(
        self, library: ActionLibrary, steps, goals, *, max_replans: int | None = None
    ) -> None:
        del max_replans  # a symbolic step does what its model says: nothing to replan
        if self._execution is not None:
            raise UserInputError("execution: the robot is already executing a plan")
        parsed = [s if not isinstance(s, str) else execution.parse_step(s) for s in steps]
        self._execution = {
            "library": library,
            "steps": parsed,
            "goals": execution.parse_goals(goals) if goals else (),
            "index": 0,
            "due": self.time + STEP_S,
        }
        if parsed:
            self._emit("step_started", f"step 1 of {len(parsed)}: {parsed[0]}", 0)

    def execute(
        self, library: ActionLibrary, steps, goals, *, max_replans: int | None = None
    ) -> Outcome:
        started = self.time
        self.start_execution(library, steps, goals, max_replans=max_replans)
        while self.busy:
            self.advance(STEP_S)
        status, reason = self._ended
        return Outcome(status == "done", status, reason, sim_seconds=self.time - started)

    def stop(self) -> None:
        if self._execution is not None:
            index = self._execution["index"]
            self._end("stopped", "stopped: the arms hold where they are")
            self._emit("stopped", "stopped: the arms hold where they are", index)

    def _end(self, status: str, reason: str | None) -> None:
        self._execution = None
        self._ended = (status, reason)

    def _step_execution(self) -> None:
        ex = self._execution
        if ex is None or self.time < ex["due"]:
            return
        if ex["index"] >= len(ex["steps"]):
            self._finish(ex)
            return
        index, step = ex["index"], ex["steps"][ex["index"]]
        world = self.perceive()
        domain, problem = execution.planning_problem(
            ex["library"], world, ex["goals"], self.reach(world.landmarks)
        )
        try:
            bound = execution.bind_step(ex["library"], domain, problem, world, step)
        except UserInputError as error:
            self._end("failed", str(error))
            self._emit("failed", f"failed: {error}", index)
            return
        for block, support in execution.supports(
            execution.dynamic(bound.expected) - world.atom_set()
        ).items():
            self._put_on(block, support)
        self._emit("step_done", f"step {index + 1} done: {step}", index)
        wrong = execution.differences(bound.expected, self.perceive())
        if wrong:
            self._emit("mismatch", f"step {index + 1} {step}: {wrong[0]}", index)
            self._end("failed", wrong[0])
            self._emit("failed", "failed: the step did not do what it should", index)
            return
        self._emit("verified", f"step {index + 1} verified: {step}", index)
        ex["index"] += 1
        ex["due"] = self.time + STEP_S
        if ex["index"] < len(ex["steps"]):
            following = ex["steps"][ex["index"]]
            total = len(ex["steps"])
            self._emit("step_started", f"step {index + 2} of {total}: {following}", index + 1)

    def _put_on(self, block: str, support: str) -> None:
        marks = {lm.name: lm for lm in (*self._positions, *self._objects.values())}
        below, lm = marks[support], self._objects[block]
        top = below.pose.xyz[2] + (below.dims[2] / 2 if below.type != POSITION_TYPE else 0.0)
        xyz = (below.pose.xyz[0], below.pose.xyz[1], top + lm.dims[2] / 2)
        self._objects[block] = lm.model_copy(update={"pose": Pose(xyz=xyz)})

    def _finish(self, ex) -> None:
        ok = execution.goals_met(ex["goals"], self.perceive())
        self._emit("world_changed", "blocks moved")
        if ok:
            self._end("done", None)
            self._emit("done", "done: the goal is seen to hold")
        else:
            self._end("failed", "the goal does not hold")
            self._emit("failed", "failed: the goal does not hold")
