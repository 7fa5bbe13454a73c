"""The workcell: ONE diagram and ONE Simulator for teaching, replay and plan execution.

Diagram: station (the scenario's robot, table, camera, drivers) -> perception (depth -> landmarks)
-> task-planning supervisor -> one keyframe trajectory source per arm -> station. The
plant holds an inventory of blocks, enough of each type for every scene in ``diagrams/``;
a scene (``reset``) puts the blocks it names on the table and parks the rest out of the
camera's view, locked, so every scene runs in the same simulation.

The API is ``workcell.api.WorkcellAPI``, plain Python (no Drake types): one thread calls
it (the web layer's simulation thread, or a script). Every motion goes through the
supervisor and the arm's trajectory source; ``advance`` lets simulated time pass and
delivers events. With a Meshcat, each perception draws the landmarks it found there.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from iropro_drake.camera.scene import scene_types
from iropro_drake.errors import UserInputError
from iropro_drake.perception.sensor import SensorKind, sensor_model
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.shown_goal import ShownGoal
from iropro_drake.robots import robot as robot_names
from iropro_drake.station.cli import VIEW_EYE_W, VIEW_TARGET_W
from iropro_drake.station.collision import RobotCollisions
from iropro_drake.station.kinematics import arm_kinematics_for, kinematics_plant
from iropro_drake.station.scenario import (
    load_scenario,
    robot_base_pose,
    scene_files,
)
from iropro_drake.station.station import fix_default_inputs
from iropro_drake.teaching.demo import (
    Demonstrated,
    DemoRecorder,
    SavedPose,
    jogged,
    seen_landmark,
)
from iropro_drake.teaching.grasp import LIFTED_MIN_KG, lifted_nothing_text
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.program import TORSO, GripperStep, KeyframeStep, Program
from iropro_drake.teaching.refine import Refinement
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.workcell import execution
from iropro_drake.workcell.diagram import SENSOR_NOISE, make_workcell_diagram
from iropro_drake.workcell.execution import Event, replay_step
from iropro_drake.workcell.goal_showing import GoalShowing, showing
from iropro_drake.workcell.landmark_view import LandmarkView
from iropro_drake.workcell.plan_once import plan_and_explain, plan_from_world
from iropro_drake.workcell.progress import EventHub, Tracked
from iropro_drake.workcell.reach import ReachCache
from iropro_drake.workcell.results import Outcome, PlanResult, ReachError
from iropro_drake.workcell.scripted import pose_above
from iropro_drake.workcell.states import EventKind, FailureKind, Mode
from iropro_drake.workcell.stock import BlockStock, inventory, resolve_scene
from iropro_drake.workcell.supervisor import (
    ExecuteRequest,
    ModeRequest,
    MotionRequest,
    ParkRequest,
    PerceiveRequest,
    StopRequest,
    SupervisorState,
    TaskSupervisor,
)
from iropro_drake.world import Landmark, Pose, WorldState

log = logging.getLogger(__name__)

# Simulated time advanced at most at once before the supervisor's new events are
# delivered to subscribers (the web thread has its own, shorter COMMAND_SLICE_S).
EVENT_SLICE_S = 0.05
MOTION_TIMEOUT_S = 60.0
EXECUTION_TIMEOUT_S = 600.0


class Workcell(Tracked, Demonstrated):
    """Teach, replay, plan and execute on one simulated robot (see module docstring);
    events, the execution state and the outcome are ``Tracked``'s, the demonstration's
    steps ``Demonstrated``'s."""

    def __init__(self, scene: str | Path = "task8", *, robot: str | None = None,
                 meshcat=None, max_replans: int = 3,
                 landmark_colours: Mapping[str, str] | None = None,
                 sensor: SensorKind | str = SensorKind.IDEAL):
        """``robot``: the folder of its scenario (``diagrams/<robot>/robot.yaml``; None:
        the default robot); ``meshcat``: a Meshcat to show the simulation in (made in the
        thread that will call this workcell); ``landmark_colours``: type -> "#rrggbb" of
        the boxes drawn there for the landmarks perceived (the page's legend); ``sensor``:
        the head camera's depth errors (``perception.sensor``), drawn from ``sensor_seed``."""
        self.max_replans = int(max_replans)
        self._sensor = sensor_model(sensor)
        self.sensor_seed = 0  # a new seed takes effect at the next reset
        self.robot = robot
        self.scenario = self._load(scene)
        self.arms = self.scenario.robot.arm_names()
        self.claw = robot_names(robot).claw  # the robot's claw: what it can hold
        # the torso keyframes are relative to: the robot's base frame, from its scenario
        self.robot_base = Pose.from_matrix(robot_base_pose(self.scenario))
        scenes = [self._load(p) for p in scene_files()] + [self.scenario]
        self._stock = BlockStock(inventory(scenes))
        self._meshcat = meshcat
        if meshcat is not None:  # looking at the table, as ``iropro run`` does
            meshcat.SetCameraPose(np.array(VIEW_EYE_W), np.array(VIEW_TARGET_W))
        self._view = LandmarkView(meshcat, landmark_colours or {})
        self._build(self._stock.stocked(self.scenario))
        self._stock.plant = self.plant
        self._hub = EventHub()
        self._seen_events = 0
        self._sequence = 0
        self._demo: DemoRecorder | None = None
        self._goal: GoalShowing | None = None
        self._set_up(scene)

    def _load(self, scene: str | Path):
        """A scene loaded with this workcell's robot."""
        return load_scenario(resolve_scene(scene), self.robot)

    def gripper_of(self, arm: str) -> str:
        """The gripper ``arm`` carries; UserInputError if the robot has no such arm."""
        return self.scenario.robot.gripper_of_arm()[self._arm(arm)]

    def _arm(self, arm: str) -> str:
        if arm not in self.arms:
            raise UserInputError(f"arm: {arm!r} is not an arm of {self.scenario.robot.name} "
                                 f"(arms: {', '.join(self.arms)})")
        return arm

    def _check_arms(self, library: ActionLibrary) -> None:
        """UserInputError naming an action taught with an arm this robot does not have."""
        for name, arm in sorted(library.arms().items()):
            if arm not in self.arms:
                raise UserInputError(
                    f"action: {name} was taught with the {arm} arm; {self.scenario.robot.name} "
                    f"has {', '.join(self.arms)}: teach it again on this robot")

    # ---- the diagram -------------------------------------------------------------------
    def _build(self, stocked) -> None:
        plant = kinematics_plant(self.scenario.directives)  # one robot plant for all arms
        collisions = RobotCollisions(self.scenario.directives)  # plans check their paths
        self.kinematics = {arm: arm_kinematics_for(self.scenario, arm, plant, collisions)
                           for arm in self.arms}
        self._q0 = {arm: np.array(self.scenario.initial_arm_positions[arm]) for arm in self.arms}
        self._reach_cache = ReachCache(self.kinematics, self._q0)
        self.supervisor = TaskSupervisor(
            planner=plan_and_explain, reach=self.reach,
            park=self.scenario.clear_view_arm_positions, claw=self.claw)
        self.diagram = make_workcell_diagram(
            scenario=self.scenario, stocked=stocked, supervisor=self.supervisor,
            kinematics=self.kinematics, meshcat=self._meshcat, sensor=self._sensor)
        self.station = self.diagram.GetSubsystemByName("station")
        self.plant = self.station.GetSubsystemByName("plant")
        self.simulator = Simulator(self.diagram)
        if self._meshcat is not None:
            self.simulator.set_target_realtime_rate(1.0)

    def reach(self, landmarks: Sequence[Landmark]) -> dict[str, list[str]]:
        """For each arm, the landmarks it reaches with its tool pointing down (IK)."""
        return self._reach_cache(landmarks)

    # ---- scene ------------------------------------------------------------------------------
    @property
    def context(self):
        return self.simulator.get_context()

    @property
    def time(self) -> float:
        return self.context.get_time()

    @property
    def scene(self) -> str:
        """The scene on the table: its name in ``diagrams/`` or its file."""
        return self._scene

    @property
    def meshcat_url(self) -> str | None:
        return self._meshcat.web_url() if self._meshcat is not None else None

    @property
    def robot_name(self) -> str:
        return self.scenario.robot.name

    @property
    def arm_grippers(self) -> dict[str, str]:
        return self.scenario.robot.gripper_of_arm()

    def reset(self, scene: str | Path | None = None) -> WorldState:
        """Put the table as a scene file describes it (arms at their start, blocks placed,
        the rest parked); the same diagram and simulator, time going on. Refused while
        a plan executes."""
        if self.busy:
            raise UserInputError("scene: stop the execution before changing the scene")
        return self._set_up(scene)

    def _set_up(self, scene: str | Path | None) -> WorldState:
        scenario = self._load(scene) if scene is not None else self.scenario
        self._stock.check(scenario)
        context = self.diagram.CreateDefaultContext()
        context.SetTime(self.time)
        fix_default_inputs(self.station, self.station.GetMyMutableContextFromRoot(context),
                           scenario)
        self._stock.set_up(self.plant.GetMyMutableContextFromRoot(context), scenario)
        # The camera types what it sees among the blocks this scene puts on the table.
        self.diagram.GetSubsystemByName("perception").perception.use_catalogue(
            scene_types(scenario))
        if self._sensor is not None:
            noise = self.diagram.GetSubsystemByName(SENSOR_NOISE)
            noise.set_seed(noise.GetMyMutableContextFromRoot(context), self.sensor_seed)
        self.scenario = scenario
        if scene is not None:
            self._scene = str(scene)
        self._demo = None
        self._goal = None  # a new table ends a goal being shown
        self._sequence += 1
        self.diagram.GetInputPort("request").FixValue(
            context, AbstractValue.Make(PerceiveRequest(self._sequence)))
        self.simulator.reset_context(context)
        self.simulator.Initialize()
        self._seen_events = 0
        self._wait_handled()
        self._emit_local(EventKind.WORLD_CHANGED,
                         f"scene {Path(str(scene or 'current')).stem} set up")
        world = self.world
        self._view.draw(world)
        return world

    def _plant_context(self):
        return self.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())

    def place(self, name: str, pose: Pose) -> None:
        """Move a block of the scene to ``pose`` (X_WO, box centre), at rest."""
        self._stock.place(self._plant_context(), name, pose)
        self._emit_local(EventKind.WORLD_CHANGED, f"{name} moved by hand")

    def remove(self, name: str) -> None:
        """Take a block off the table (it is parked out of view)."""
        self._stock.remove(self._plant_context(), name)
        self._emit_local(EventKind.WORLD_CHANGED, f"{name} taken off the table")

    def true_pose(self, name: str) -> Pose:
        """Ground truth X_WO of a scene block (a cheat for tests and benchmarks)."""
        return self._stock.pose(self.plant.GetMyContextFromRoot(self.context), name)

    def block_names(self) -> list[str]:
        return self._stock.names()

    # ---- time and events ------------------------------------------------------------
    def advance(self, seconds: float) -> None:
        """Let simulated time pass (dragging, motions and executions go on meanwhile)."""
        end = self.time + float(seconds)
        while self.time < end - 1e-9:
            self.simulator.AdvanceTo(min(end, self.time + EVENT_SLICE_S))
            self._deliver()

    @property
    def state(self) -> SupervisorState:
        return self.supervisor.GetOutputPort("state").Eval(
            self.supervisor.GetMyContextFromRoot(self.context))

    @property
    def busy(self) -> bool:
        st = self.state
        return st.handled != self._sequence or st.busy

    @property
    def world(self) -> WorldState:
        return self.state.world or WorldState()

    def _deliver(self) -> None:
        st = self.state
        new = st.event_count - self._seen_events
        if new <= 0:
            return
        self._seen_events = st.event_count
        for event in st.events[-new:] if new <= len(st.events) else st.events:
            self._hub.publish(event)

    def _emit_local(self, kind: EventKind, text: str, **data) -> None:
        self._hub.publish(Event(kind, self.time, text, None, data))

    def _request(self, make) -> None:
        self._sequence += 1
        self.diagram.GetInputPort("request").FixValue(
            self.simulator.get_mutable_context(), AbstractValue.Make(make(self._sequence)))

    def _wait_handled(self, timeout: float = 1.0) -> None:
        end = self.time + timeout
        while self.state.handled != self._sequence and self.time < end:
            self.advance(EVENT_SLICE_S)

    def run_until_idle(self, timeout: float = EXECUTION_TIMEOUT_S) -> SupervisorState:
        end = self.time + timeout
        while self.busy and self.time < end:
            self.advance(0.1)
        return self.state

    # ---- perception -------------------------------------------------------------------
    def perceive(self) -> WorldState:
        """What the head camera shows now: positions, blocks and the atoms true of them.
        While a plan executes, the supervisor's latest look (it looks after each step;
        a request now would overwrite its mental model)."""
        if self.busy:
            return self.world
        self._request(PerceiveRequest)
        self._wait_handled()
        world = self.world
        self._view.draw(world)
        return world

    # ---- demonstration ------------------------------------------------------------------
    def start_demo(self, arm: str, name: str = "action") -> WorldState:
        """Perceive the table (O1) and relax ``arm`` so it can be dragged."""
        self._arm(arm)
        if self._demo is not None:
            raise UserInputError(f"arm: a demonstration with the {self._demo.arm} arm is "
                                 "already running; finish or cancel it first")
        before = self.perceive()
        self._demo = DemoRecorder(arm=arm, name=name, before=before,
                                  robot_base=self.robot_base)
        self.relax()
        return before

    def relax(self) -> None:
        """The demo arm goes limp (gravity compensated): drag it, it stays where left."""
        self._set_mode(self._demo_arm(), relaxed=True)

    def hold(self) -> None:
        """The demo arm holds where it is (no jump: the source starts from there)."""
        self._set_mode(self._demo_arm(), relaxed=False)

    def _set_mode(self, arm: str, *, relaxed: bool) -> None:
        self._request(lambda seq: ModeRequest(seq, arm, relaxed))
        self._wait_handled()
        self.advance(0.05)  # the source latches the measured joints

    def joint_positions(self, arm: str) -> np.ndarray:
        port = self.station.GetOutputPort(f"{arm}_arm.state_measured")
        return port.Eval(self.station.GetMyContextFromRoot(self.context))[:7].copy()

    def tool_pose(self, arm: str | None = None) -> Pose:
        """X_WG of the arm's end effector, measured."""
        arm = arm or self._demo_arm()
        return self.kinematics[arm].fk(self.joint_positions(arm))

    def move_to(self, pose: Pose) -> Pose:
        """Move the demo arm's tool to ``pose`` (X_WG) and hold it there; ReachError if
        the arm cannot get there."""
        arm = self._demo_arm()
        self._set_mode(arm, relaxed=False)
        q = self.joint_positions(arm)
        step = KeyframeStep(anchor=TORSO, pose=self.robot_base.inverse() @ pose,
                            seed=tuple(q.tolist()))
        program = Program(name="move_to", arm=arm, steps=(step,), robot_base=self.robot_base)
        self._run_motion(lambda seq: MotionRequest(seq, program),
                         f"the {arm} arm cannot reach {_xyz(pose)}")
        return self.tool_pose(arm)

    def move_above(self, landmark: str, height: float) -> Pose:
        """The demo arm's tool pointing down, ``height`` m above the top of ``landmark`` as
        last perceived (a coarse move; jogs do the fine ones)."""
        self._demo_arm()
        return self.move_to(pose_above(seen_landmark(self.world, landmark), height))

    def jog(self, axis: str, step: float) -> Pose:
        """Move the demo arm's tool by ``step`` m along base x/y/z, or turn it by ``step``
        rad about the vertical (yaw); it holds there."""
        arm = self._demo_arm()
        self._set_mode(arm, relaxed=False)
        return self.move_to(jogged(self._held_tool_pose(arm), axis, step))

    def _held_tool_pose(self, arm: str) -> Pose:
        """Where the arm is held (its source's target), not where it sags to: jogs from
        here do not add up the small tracking error of each."""
        source = self.diagram.GetSubsystemByName(f"{arm}_keyframes")
        desired = source.GetOutputPort("arm.desired_state").Eval(
            source.GetMyContextFromRoot(self.context))
        return self.kinematics[arm].fk(desired[:7])

    def gripper(self, action: str) -> str | None:
        """Claw open/close or suction on/off: done now and recorded in the demo. A grasp
        that holds nothing is told at once (a ``grasp_missed`` event) and marked on its
        step; the words are returned (None when all is well)."""
        arm = self._demo_arm()
        index = self._demo.add_gripper(action)
        self._set_mode(arm, relaxed=False)
        program = Program(name="gripper", arm=arm, steps=(GripperStep(action=action),))
        seen = {lm.name: lm for lm in self._demo.before.landmarks}  # what the words name
        self._request(lambda seq: MotionRequest(seq, program, seen))
        st = self.run_until_idle(MOTION_TIMEOUT_S)
        if st.busy:
            self.stop()
            raise ReachError(f"the {self.gripper_of(arm)} cannot {action}: it did not finish "
                             f"in {MOTION_TIMEOUT_S:.0f} s")
        if st.mode is not Mode.FAILED:
            return None
        self._demo.mark(index, st.reason)
        self._emit_local(EventKind.GRASP_MISSED, st.reason, index=index)
        return st.reason

    def save_pose(self) -> SavedPose:
        """Record a keyframe where the demo arm's tool is (relative to the nearest
        landmark within 0.4 m, else to the robot)."""
        arm = self._demo_arm()
        q = self.joint_positions(arm)
        X_WG = self.kinematics[arm].fk(q)
        saved = self._demo.add_keyframe(X_WG, q)
        self._emit_local(EventKind.POSE_SAVED, f"pose {saved.index + 1} saved relative to "
                         f"{saved.anchor}", index=saved.index, anchor=saved.anchor)
        collides = self._demo.collision(saved.index, X_WG)
        if collides:  # a demonstration that swept through a block: said now, step marked
            self._demo.mark(saved.index, collides)
            self._emit_local(EventKind.POSE_COLLIDES, collides, index=saved.index)
        self._check_lift(arm, saved.index)
        return saved

    def _check_lift(self, arm: str, index: int) -> None:
        """The pose after a grasp is the lift: something should hang from the gripper now;
        if nothing does, the user is told at once and the pose is marked."""
        lift, block = self._demo.lifted_block(index)
        if not lift:
            return
        gripper = self.gripper_of(arm)
        mass = self.station.GetOutputPort(f"{gripper}.lifted_mass").Eval(
            self.station.GetMyContextFromRoot(self.context))[0]
        if mass < LIFTED_MIN_KG:
            text = lifted_nothing_text(gripper, block)
            self._demo.mark(index, text)
            self._emit_local(EventKind.GRASP_MISSED, text, index=index)

    def finish_demo(self) -> TaughtAction:
        """Perceive the table again (O2) and infer the action: the taught action."""
        arm = self._demo_arm()
        self._set_mode(arm, relaxed=False)
        # The arm goes out of the camera's view before it looks.
        self._run_motion(lambda seq: ParkRequest(seq, arm),
                         f"the {arm} arm cannot get out of the camera's view")
        after = self.perceive()
        taught = self._demo.finish(after)
        self._demo = None
        return taught

    def finish_refinement(self, library: ActionLibrary,
                          action: str) -> tuple[ActionLibrary, Refinement]:
        """Finish the running demonstration as another showing of ``action``: perceive
        (O2), and refine the action with it (``teaching.refine``). Returns the new library
        (one new version) and what changed; DemonstrationMismatch (a UserInputError) in
        words when it is another kind of move, and nothing is merged."""
        library.action(action.lower())
        return library.refined(action, self.finish_demo())

    def cancel_demo(self) -> None:
        if self._demo is not None:
            self._set_mode(self._demo.arm, relaxed=False)
        self._demo = None

    def _run_motion(self, make: Callable[[int], object], what: str) -> None:
        """Move an arm by the request ``make`` makes from a sequence number, and wait."""
        self._request(make)
        st = self.run_until_idle(MOTION_TIMEOUT_S)
        if st.busy:
            self.stop()
            raise ReachError(f"{what}: the arm did not get there in {MOTION_TIMEOUT_S:.0f} s")
        if st.mode is Mode.FAILED:
            raise ReachError(f"{what}: {st.reason}")

    # ---- a goal shown by hand ------------------------------------------------------------
    @property
    def showing_goal(self) -> bool:
        return self._goal is not None

    def start_showing_goal(self) -> WorldState:
        """Perceive the start and remember where each block stands; then set blocks where
        they should end (``put_on``, ``place``, or drag them in the 3D view)."""
        start = self.perceive()
        self._goal = GoalShowing(start, {n: self.true_pose(n) for n in self.block_names()})
        return start

    def put_on(self, block: str, support: str) -> WorldState:
        """Set ``block`` down on ``support`` by hand (not by the robot); what the camera
        sees then."""
        goal = showing(self._goal)
        self.place(block, goal.on_top(self.perceive(), block, support))
        self.advance(0.2)  # it settles
        return self.perceive()

    def arrange(self, scene: str | Path) -> WorldState:
        """Set the blocks a scene file names where it puts them, by hand (a goal shown
        from a file); blocks it does not name stay where they are."""
        showing(self._goal)
        scenario = self._load(scene)
        on_table = set(self.block_names())
        for obj in scenario.objects:
            if obj.name not in on_table:
                raise UserInputError(f"goal scene: {obj.name} is not on the table at the start "
                                     f"(blocks: {', '.join(sorted(on_table))})")
        for obj in scenario.objects:
            self.place(obj.name, Pose.from_matrix(obj.X_WO.GetDeterministicValue().GetAsMatrix4()))
        self.advance(0.2)
        return self.perceive()

    def use_as_goal(self, *, all_on: bool = False) -> ShownGoal:
        """Perceive the shown arrangement and propose its goal rows (the ``on`` relations
        that changed, or all); then the table goes back to the start. UserInputError in
        words when it cannot be a goal (the showing goes on, to fix it)."""
        goal = showing(self._goal)
        proposal = goal.proposal(self.perceive(), all_on=all_on)
        self.cancel_showing_goal()
        return proposal

    def cancel_showing_goal(self) -> WorldState:
        """Every block back where it stood at the start."""
        goal, self._goal = self._goal, None
        if goal is not None:
            for name, pose in goal.start_poses.items():
                self.place(name, pose)
            self.advance(0.2)
        return self.perceive()

    # ---- replay, planning, execution --------------------------------------------------
    def replay(self, library: ActionLibrary, action: str,
               binding: Mapping[str, str] | None = None) -> Outcome:
        """Run the library's ``action`` on landmarks the camera sees now (parameter ->
        landmark name; by default the landmarks it was taught on); done only when seen
        done."""
        world = self.perceive()
        step = replay_step(library.action(action), binding, world)
        return self.execute(library, [step], goals=(), max_replans=0)

    def plan(self, library: ActionLibrary, goals: Sequence[str], *,
             world: WorldState | None = None) -> PlanResult:
        """Plan from what the camera sees now (or ``world``) to ``goals``."""
        self._check_arms(library)
        world = world or self.perceive()
        started = time.perf_counter()
        result = plan_from_world(library, world, goals, self.reach(world.landmarks),
                                 self.claw)
        return dataclasses.replace(result, seconds=time.perf_counter() - started)

    def start_execution(self, library: ActionLibrary, steps: Sequence[PlanStep | str],
                        goals: Sequence[str], *, max_replans: int | None = None) -> None:
        """Begin carrying out ``steps`` (plan from the camera first when empty); drive it
        with ``advance``; events say how it goes. One at a time: refused while busy."""
        if self.busy:
            raise UserInputError("plan: the robot is already executing a plan; "
                                 "wait or press Stop")
        self._check_arms(library)
        parsed_steps = tuple(s if isinstance(s, PlanStep) else execution.parse_step(s)
                             for s in steps)
        parsed_goals = execution.parse_goals(goals) if goals else ()
        replans = self.max_replans if max_replans is None else max_replans
        self._request(lambda seq: ExecuteRequest(seq, library, parsed_steps, parsed_goals,
                                                 replans))

    def execute(self, library: ActionLibrary, steps: Sequence[PlanStep | str],
                goals: Sequence[str], *, max_replans: int | None = None,
                timeout: float = EXECUTION_TIMEOUT_S) -> Outcome:
        """Carry out a plan and wait until it is done, failed or stopped."""
        self.start_execution(library, steps, goals, max_replans=max_replans)
        if self.run_until_idle(timeout).busy:
            self.stop()
            return dataclasses.replace(
                self.outcome(), failure=FailureKind.TIMEOUT,
                reason=f"took longer than {timeout:.0f} s of simulated time")
        return self.outcome()

    def resume(self, library: ActionLibrary, goals: Sequence[str]) -> Outcome:
        """Go on after a stop: replan from what the camera sees and execute."""
        return self.execute(library, (), goals)

    def stop(self) -> None:
        """Halt every arm where it is (within 0.5 s of simulated time) and hold."""
        self._request(StopRequest)
        self._wait_handled()


def _xyz(pose: Pose) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in pose.xyz) + ")"
