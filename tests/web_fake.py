"""A symbolic workcell for the web tests: ``WorkcellAPI`` over a scene file, with instant
motion (``tests/test_workcell_contract.py`` holds it in step with the real one).

For the API tests, the OpenAPI fuzz test and the browser test of task 3's fix (through
``tests/web_fake_server.py``). It keeps the scene's blocks as landmarks (their true
poses, as perception reports them) and computes the atoms with perception's own
predicate rules. What it shares with the real workcell is everything but the physics:
the demonstration is recorded by the workcell's ``DemoRecorder`` (so a finished demo is a
real ``TaughtAction``), planning (and its explanation) and the binding and checking of
plan steps are the workcell's own functions, events go through its ``EventHub`` (so the
execution state and the ``Outcome`` are made as the real one's), and execution follows
the supervisor's rules: a surprise is looked at twice, then replanned (at most
``max_replans`` times). The differences: a jog moves the tool point at once (a block the
gripper closed on goes with it, and drops on what is under it when released); a plan step
moves its block where the action model says (no keyframes are run), one step per
``STEP_S`` of simulated time; an arm reaches the positions of
``planning.study.STUDY_REACH`` (a block where its stack stands) instead of asking IK.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import Literal
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.shown_goal import ShownGoal
from iropro_drake.planning.study import STUDY_REACH
from iropro_drake.planning.words import counted
from iropro_drake.robots import gripper_of_arm, robot
from iropro_drake.teaching.demo import (
    Demonstrated,
    DemoRecorder,
    SavedPose,
    jogged,
    seen_landmark,
)
from iropro_drake.teaching.grasp import missed_text
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.refine import Refinement
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.vocabulary import GRIPPING_VERBS, POSITION_TYPE
from iropro_drake.workcell import Outcome, PlanResult, ReachError, execution
from iropro_drake.workcell.execution import StepError
from iropro_drake.workcell.goal_showing import GoalShowing, showing
from iropro_drake.workcell.plan_once import plan_and_explain, plan_from_world, replan_failed
from iropro_drake.workcell.progress import EventHub, Tracked
from iropro_drake.workcell.states import EventKind, FailureKind
from iropro_drake.world import Landmark, Pose, WorldState

ARMS = robot().arm_names  # the default robot's, as the GUI's workcell has them
BASE_URL = "http://127.0.0.1:8000"  # the tests' server address (it answers only to its names)
STEP_S = 0.6  # simulated seconds per executed plan step
RELOOK_S = 0.3  # as the supervisor's: a surprise is looked at again this much later
SETTLE_S = 0.15  # as the supervisor's: after a motion, before the camera looks
REACH_RADIUS_M = 0.35  # tool xy within this of a reached position counts as reachable
STACK_RADIUS_M = 0.1  # a block this close (xy) to a position stands in its stack
GRASP_XY_M = 0.04
GRASP_Z_M = 0.04
HOME = {"left": (0.6, 0.3, 0.95), "right": (0.6, -0.3, 0.95)}
NO_JOINTS = np.zeros(7)


def _scene_path(scene: str | Path) -> Path:
    from iropro_drake.paths import DIAGRAMS_DIR

    path = Path(scene)
    return path if path.suffix == ".yaml" else DIAGRAMS_DIR / f"{scene}.yaml"


@dataclass
class _Run:
    """The execution in progress (the supervisor's state, symbolically)."""

    library: ActionLibrary
    steps: tuple[PlanStep, ...]
    goals: tuple[Literal, ...]
    max_replans: int
    due: float
    phase: str = "next"  # next: start the step; moving; verify: look at what it did
    index: int = 0
    replans: int = 0
    relooked: bool = False
    bound: execution.BoundStep | None = None


class SymbolicWorkcell(Tracked, Demonstrated):
    """``WorkcellAPI`` over a scene's blocks as landmarks (see the module docstring)."""

    def __init__(self, scene: str | Path = "task1", *, max_replans: int = 3):
        self.max_replans = max_replans
        self.time = 0.0
        self.meshcat_url: str | None = None
        self.arm_grippers = {arm: gripper_of_arm()[arm] for arm in ARMS}
        self.robot_name = robot().name
        self._hub = EventHub()
        self._run: _Run | None = None
        self._demo: DemoRecorder | None = None
        self._goal: GoalShowing | None = None
        self.reset(scene)

    # ---------------------------------------------------------------- scene
    def reset(self, scene: str | Path | None = None) -> WorldState:
        from iropro_drake.camera.scene import scene_truth
        from iropro_drake.knowledge.rules import load_types
        from iropro_drake.station.scenario import load_scenario, position_landmarks, table_top_z

        if self._run is not None:
            raise UserInputError("scene: stop the execution before changing the scene")
        if scene is not None:
            self.scene = str(scene)
            self._scenario = load_scenario(_scene_path(scene))
        self._positions = position_landmarks(self._scenario)
        self._objects = {lm.name: lm for lm in scene_truth(self._scenario)}
        self._table_z = table_top_z(self._scenario)
        self._knowledge = load_types()
        self._demo = None
        self._goal = None  # a new table ends a goal being shown
        self._emit(EventKind.WORLD_CHANGED, "scene set up")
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
        self._emit(EventKind.WORLD_CHANGED, f"{name} moved by hand")

    def remove(self, name: str) -> None:
        self._objects.pop(name, None)
        self._emit(EventKind.WORLD_CHANGED, f"{name} taken off the table")

    # ---------------------------------------------------------------- a goal shown by hand
    @property
    def showing_goal(self) -> bool:
        return self._goal is not None

    def start_showing_goal(self) -> WorldState:
        start = self.perceive()
        self._goal = GoalShowing(start, {n: lm.pose for n, lm in self._objects.items()})
        return start

    def put_on(self, block: str, support: str) -> WorldState:
        goal = showing(self._goal)
        self.place(block, goal.on_top(self.perceive(), block, support))
        return self.perceive()

    def arrange(self, scene: str | Path) -> WorldState:
        from iropro_drake.camera.scene import scene_truth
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

    def true_pose(self, name: str) -> Pose:
        return self._objects[name].pose

    # ---------------------------------------------------------------- time and events
    def advance(self, seconds: float) -> None:
        end = self.time + seconds
        while self._run is not None and self._run.due <= end:
            self.time = max(self.time, self._run.due)
            self._tick(self._run)
        self.time = end

    def _emit(self, kind: EventKind, text: str, step: int | None = None, data=None) -> None:
        self._hub.emit(kind, self.time, text, step, data)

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

    def relax(self) -> None:
        self._demo_arm()

    def hold(self) -> None:
        self._demo_arm()

    def tool_pose(self, arm: str | None = None) -> Pose:
        self._demo_arm()
        return self._tool

    def jog(self, axis: str, step: float) -> Pose:
        return self.move_to(jogged(self.tool_pose(), axis, step))

    def move_above(self, landmark: str, height: float) -> Pose:
        from iropro_drake.workcell.scripted import pose_above

        self._demo_arm()
        return self.move_to(pose_above(seen_landmark(self.world, landmark), height))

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
            EventKind.POSE_SAVED,
            f"pose {saved.index + 1} saved relative to {saved.anchor}",
            data={"index": saved.index, "anchor": saved.anchor},
        )
        return saved

    def gripper(self, action: str) -> str | None:
        arm = self._demo_arm()
        index = self._demo.add_gripper(action)  # refuses a verb this gripper does not do
        if action in GRIPPING_VERBS:  # holds once done; on nothing it is said, as the real one
            self._held = self._block_at_tool(np.array(self._tool.xyz))
            if self._held is None:
                missed = missed_text(self.arm_grippers[arm], self._tool.xyz,
                                     list(self._objects.values()))
                self._demo.mark(index, missed)
                self._emit(EventKind.GRASP_MISSED, missed, data={"index": index})
                return missed
        elif self._held:
            self._drop(self._held)
            self._held = None
        return None

    def _block_at_tool(self, xyz: np.ndarray) -> str | None:
        for lm in self._objects.values():
            top = lm.top_z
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
                floor = max(floor, other.top_z)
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
        world = world or self.perceive()
        return plan_from_world(library, world, goals, self.reach(world.landmarks))

    # ---------------------------------------------------------------- execution
    @property
    def busy(self) -> bool:
        return self._run is not None

    def start_execution(
        self, library: ActionLibrary, steps, goals, *, max_replans: int | None = None
    ) -> None:
        if self._run is not None:
            raise UserInputError("plan: the robot is already executing a plan; wait or press Stop")
        parsed = tuple(s if isinstance(s, PlanStep) else execution.parse_step(s) for s in steps)
        replans = self.max_replans if max_replans is None else max_replans
        goals = execution.parse_goals(goals) if goals else ()
        self._run = _Run(library, parsed, goals, replans, due=self.time + STEP_S)
        plan = execution.plan_text(parsed)
        self._emit(EventKind.STARTED, f"executing {counted(len(plan), 'step')}",
                   data={"steps": plan})
        if not parsed:
            self._replan(self._run, self.perceive(), "planning from what the camera sees")

    def execute(
        self, library: ActionLibrary, steps, goals, *, max_replans: int | None = None
    ) -> Outcome:
        self.start_execution(library, steps, goals, max_replans=max_replans)
        while self.busy:
            self.advance(STEP_S)
        return self.outcome()

    def stop(self) -> None:
        index = self._run.index if self._run is not None else None
        interrupted = " (execution interrupted)" if self._run is not None else ""
        self._run = None
        self._emit(EventKind.STOPPED, "stopped: the arms hold where they are" + interrupted, index)

    # ---- the supervisor's rules, symbolically ------------------------------------
    def _tick(self, run: _Run) -> None:
        run.due = self.time + STEP_S
        world = self.perceive()
        if run.phase == "verify":
            self._verify(run, world)
        elif run.phase == "moving":
            self._move(run, world)
        elif run.index >= len(run.steps):
            self._finish(run, world)
        else:
            self._start_step(run, world)

    def _finish(self, run: _Run, world: WorldState) -> None:
        if not run.goals or execution.goals_met(run.goals, world):
            self._run = None
            self._emit(EventKind.DONE, "done: the goal is seen to hold" if run.goals else "done")
            return
        missing = [str(g) for g in run.goals if not execution.goals_met((g,), world)]
        self._replan(run, world, f"goal {' '.join(missing)} does not hold", resume=True)

    def _start_step(self, run: _Run, world: WorldState) -> None:
        step = run.steps[run.index]
        try:
            domain, problem = self._problem(run, world)
            bound = execution.bind_step(run.library, domain, problem, world, step)
        except StepError as error:
            self._replan(run, world, str(error), error.kind, resume=True)
            return
        except UserInputError as error:
            self._fail(run, str(error), FailureKind.CANNOT_RUN)
            return
        run.relooked, run.bound, run.phase = False, bound, "moving"
        total = len(run.steps)
        self._emit(EventKind.STEP_STARTED, f"step {run.index + 1} of {total}: {step}",
                   run.index, {"step": step.to_pddl()})

    def _move(self, run: _Run, world: WorldState) -> None:
        """The step's block goes where its action model says, at once."""
        expected = execution.dynamic(run.bound.expected)
        for block, support in execution.supports(expected - world.atom_set()).items():
            self._put_on(block, support)
        self._emit(EventKind.STEP_DONE, f"step {run.index + 1} done: {run.bound.step}", run.index)
        run.phase, run.due = "verify", self.time + SETTLE_S

    def _verify(self, run: _Run, world: WorldState) -> None:
        step = run.steps[run.index]
        wrong = execution.differences(execution.dynamic(run.bound.expected), world)
        if wrong and not run.relooked:
            run.relooked, run.due = True, self.time + RELOOK_S
            self._emit(EventKind.RELOOK, f"looking again: {'; '.join(wrong)}", run.index)
            return
        if wrong:
            self._emit(EventKind.MISMATCH, f"step {run.index + 1} {step}: {'; '.join(wrong)}",
                       run.index, {"differences": wrong})
            self._replan(run, world, "; ".join(wrong))
            return
        self._emit(EventKind.VERIFIED, f"step {run.index + 1} verified: {step}", run.index)
        run.index, run.phase, run.relooked, run.bound = run.index + 1, "next", False, None

    def _replan(self, run: _Run, world: WorldState, why: str,
                cause: FailureKind = FailureKind.NOT_AS_EXPECTED, resume: bool = False) -> None:
        if resume and not run.relooked and run.steps:
            run.relooked, run.due = True, self.time + RELOOK_S
            self._emit(EventKind.RELOOK, f"looking again: {why}", run.index)
            return
        first = not run.steps
        if not run.goals:
            return self._fail(run, why, cause)
        if not first and run.replans >= run.max_replans:
            gave_up = f"gave up after {counted(run.replans, 'replan')}"
            return self._fail(run, f"{why} ({gave_up})", cause)
        missing = execution.check_goals_name_seen_objects(run.goals, world)
        if missing:
            return self._fail(run, missing, FailureKind.NO_REPLAN)
        expected = run.bound.expected if run.bound is not None else None
        result = plan_and_explain(*self._problem(run, world), expected)
        if not result.ok:
            kind = FailureKind.UNSOLVABLE if first else FailureKind.NO_REPLAN
            return self._fail(run, replan_failed(result), kind)
        replanned = dataclasses.replace(run, steps=result.steps, index=0, phase="next",
                                        replans=run.replans + (0 if first else 1),
                                        relooked=False)
        self._run = replanned
        kind = EventKind.PLANNED if first else EventKind.REPLANNED
        plan = execution.plan_text(result.steps)
        self._emit(kind, f"{kind} ({why}): {' '.join(plan) or 'nothing to do'}",
                   data={"plan": plan, "why": why})

    def _fail(self, run: _Run, reason: str, failure: FailureKind) -> None:
        self._run = None
        self._emit(EventKind.FAILED, f"failed: {reason}", run.index,
                   {"failure": failure, "reason": reason})

    def _problem(self, run: _Run, world: WorldState):
        return execution.planning_problem(run.library, world, run.goals,
                                          self.reach(world.landmarks))

    def _put_on(self, block: str, support: str) -> None:
        marks = {lm.name: lm for lm in (*self._positions, *self._objects.values())}
        below, lm = marks[support], self._objects[block]
        xyz = (below.pose.xyz[0], below.pose.xyz[1], below.top_z + lm.dims[2] / 2)
        self._objects[block] = lm.model_copy(update={"pose": Pose(xyz=xyz)})
