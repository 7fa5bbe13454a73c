"""The workcell: ONE diagram and ONE Simulator for teaching, replay and plan execution.

Diagram: station (Baxter, table, head camera, drivers) -> perception (depth -> landmarks)
-> task-planning supervisor -> one keyframe trajectory source per arm -> station. The
plant holds an inventory of blocks, enough of each type for every scene in ``diagrams/``;
a scene (``reset``) puts the blocks it names on the table and parks the rest out of the
camera's view, locked, so every scene runs in the same simulation.

The API is plain Python (no Drake types): one thread calls it (the web layer's
simulation thread, or a script). Every motion goes through the supervisor and the arm's
trajectory source; ``advance`` lets simulated time pass and delivers events.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from iropro_drake.errors import UserInputError
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.perception.scene import perception_for
from iropro_drake.perception.system import PerceptionSystem
from iropro_drake.planning.hints import review
from iropro_drake.planning.pddl_io import write_domain, write_problem
from iropro_drake.planning.planner import Solved, solve
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.reach import without_reach
from iropro_drake.station.kinematics import arm_kinematics_for, kinematics_plant
from iropro_drake.station.scenario import (
    SceneObject,
    load_scenario,
    replace,
    scene_files,
)
from iropro_drake.station.station import fix_default_inputs, make_station
from iropro_drake.teaching.program import (
    ARMS,
    GRIPPER_OF_ARM,
    TORSO,
    X_W_TORSO,
    GripperStep,
    KeyframeStep,
    Program,
)
from iropro_drake.teaching.source import KeyframeTrajectorySource
from iropro_drake.workcell import execution
from iropro_drake.workcell.demo import DemoRecorder, SavedPose
from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.reach import reach_of
from iropro_drake.workcell.supervisor import (
    ExecuteRequest,
    ModeRequest,
    MotionRequest,
    PerceiveRequest,
    StopRequest,
    SupervisorState,
    TaskSupervisor,
)
from iropro_drake.workcell.taught import ActionLibrary, TaughtAction
from iropro_drake.world import Landmark, Pose, WorldState

log = logging.getLogger(__name__)

GRIPPER_PORT = {"claw": "claw.command", "suction": "suction.command"}
SLICE_S = 0.05
PLANNER_TIMEOUT_S = 60.0
MOTION_TIMEOUT_S = 60.0
EXECUTION_TIMEOUT_S = 600.0
# Unused blocks wait here, locked in place: behind the robot, out of the camera's view.
PARK_X, PARK_Z, PARK_SPACING = -0.8, 0.3, 0.15
REACH_EXIT_CODE = 7
MAX_JOG_STEP_M, MAX_JOG_TURN_RAD = 0.3, 1.6  # a pose or landmark an arm cannot reach


class ReachError(UserInputError):
    """A pose or landmark the arm cannot reach (exit code 7)."""

    exit_code = REACH_EXIT_CODE


@dataclass(frozen=True)
class Outcome:
    """How a replay or an execution ended: ``ok`` only when the camera saw it done."""

    ok: bool
    status: str  # done failed stopped
    reason: str | None
    events: tuple[Event, ...] = ()
    sim_seconds: float = 0.0
    wall_seconds: float = 0.0
    replans: int = 0
    steps: tuple[str, ...] = ()


@dataclass(frozen=True)
class PlanResult:
    ok: bool
    steps: tuple[PlanStep, ...] = ()
    seconds: float = 0.0
    reason: str | None = None
    hints: tuple[str, ...] = ()
    domain_pddl: str = ""
    problem_pddl: str = ""
    world: WorldState | None = None
    reach: Mapping[str, Sequence[str]] = field(default_factory=dict)


def resolve_scene(scene: str | Path) -> Path:
    """A scene name (``task1``) or a YAML path."""
    path = Path(scene)
    if path.suffix != ".yaml":
        path = DIAGRAMS_DIR / f"{scene}.yaml"
    return path


def inventory(scenes: Sequence) -> Counter:
    """How many blocks of each type the scenes need at most at once."""
    needed: Counter = Counter()
    for scenario in scenes:
        for kind, count in Counter(o.type for o in scenario.objects).items():
            needed[kind] = max(needed[kind], count)
    return needed


class Workcell:
    """Teach, replay, plan and execute on one simulated Baxter (see module docstring)."""

    def __init__(self, scene: str | Path = "task8", *, meshcat=None, max_replans: int = 3):
        self.max_replans = int(max_replans)
        self.scenario = load_scenario(resolve_scene(scene))
        scenes = [load_scenario(p) for p in scene_files()] + [self.scenario]
        self._slots = _slots(inventory(scenes))
        stocked = replace(self.scenario, objects=[
            SceneObject(name=slot, type=kind, X_WO=Transform(_park_transform(i)))
            for i, (slot, kind) in enumerate(self._slots)
        ])
        self._meshcat = meshcat
        self._build(stocked)
        self._subscribers: list[Callable[[Event], None]] = []
        self._seen_events = 0
        self._sequence = 0
        self._demo: DemoRecorder | None = None
        self.reset(scene)

    # ---- the diagram -------------------------------------------------------------------
    def _build(self, stocked) -> None:
        builder = DiagramBuilder()
        station = builder.AddNamedSystem("station", make_station(
            scenario=stocked, meshcat=self._meshcat, mouse_dragging=self._meshcat is not None))
        perception = builder.AddNamedSystem(
            "perception", PerceptionSystem(perception_for(self.scenario)))
        builder.Connect(station.GetOutputPort("camera.depth_image"),
                        perception.GetInputPort("depth_image"))
        builder.Connect(station.GetOutputPort("camera.X_WC"), perception.GetInputPort("X_WC"))
        plant = kinematics_plant(self.scenario.directives)  # one robot plant for both arms
        self.kinematics = {arm: arm_kinematics_for(self.scenario, arm, plant) for arm in ARMS}
        self._q0 = {arm: np.array(self.scenario.initial_arm_positions[arm]) for arm in ARMS}
        self._reach_cache: dict[tuple, bool] = {}
        self._park = self._park_programs()
        supervisor = builder.AddNamedSystem("supervisor", TaskSupervisor(
            planner=lambda d, p: solve(d, p, timeout_s=PLANNER_TIMEOUT_S),
            reach=self.reach, explain=_explain, park=self._park))
        builder.Connect(perception.GetOutputPort("world_state"),
                        supervisor.GetInputPort("world_state"))
        builder.Connect(supervisor.GetOutputPort("mental_model"),
                        perception.GetInputPort("previous"))
        for arm in ARMS:
            gripper = GRIPPER_OF_ARM[arm]
            source = builder.AddNamedSystem(f"{arm}_keyframes", KeyframeTrajectorySource(
                self.kinematics[arm], gripper=gripper))
            split = builder.AddNamedSystem(f"{arm}_desired_split", Demultiplexer([7, 7]))
            builder.Connect(station.GetOutputPort(f"{arm}_arm.state_measured"),
                            source.GetInputPort("arm.state_measured"))
            builder.Connect(supervisor.GetOutputPort(f"{arm}.mode"),
                            source.GetInputPort("arm.mode"))
            builder.Connect(supervisor.GetOutputPort(f"{arm}.mode"),
                            station.GetInputPort(f"{arm}_arm.mode"))
            builder.Connect(supervisor.GetOutputPort(f"{arm}.command"),
                            source.GetInputPort("command"))
            builder.Connect(source.GetOutputPort("status"),
                            supervisor.GetInputPort(f"{arm}.status"))
            builder.Connect(source.GetOutputPort("arm.desired_state"), split.get_input_port())
            builder.Connect(split.get_output_port(0), station.GetInputPort(f"{arm}_arm.position"))
            builder.Connect(source.GetOutputPort("gripper.command"),
                            station.GetInputPort(GRIPPER_PORT[gripper]))
        builder.ExportInput(supervisor.GetInputPort("request"), "request")
        self.diagram = builder.Build()
        self.diagram.set_name("workcell")
        self.station, self.supervisor = station, supervisor
        self.plant = station.GetSubsystemByName("plant")
        self.simulator = Simulator(self.diagram)
        if self._meshcat is not None:
            self.simulator.set_target_realtime_rate(1.0)

    def _park_programs(self) -> dict[str, Program]:
        programs = {}
        for arm in ARMS:
            X_WG = self.kinematics[arm].fk(self._q0[arm])
            step = KeyframeStep(anchor=TORSO, pose=X_W_TORSO.inverse() @ X_WG,
                                seed=tuple(self._q0[arm].tolist()))
            programs[arm] = Program(name="park", arm=arm, steps=(step,))
        return programs

    def reach(self, landmarks: Sequence[Landmark]) -> dict[str, list[str]]:
        """Reach per arm, cached per landmark type and pose (5 mm, 0.05 rad)."""
        result = {arm: [] for arm in ARMS}
        for landmark in landmarks:
            for arm in ARMS:
                key = (arm, landmark.type, *np.round(np.array(landmark.pose.xyz) / 0.005),
                       round(landmark.pose.yaw() / 0.05), round(landmark.dims[2] / 0.005))
                if key not in self._reach_cache:
                    found = reach_of({arm: self.kinematics[arm]}, self._q0, [landmark])
                    self._reach_cache[key] = bool(found[arm])
                if self._reach_cache[key]:
                    result[arm].append(landmark.name)
        return result

    # ---- scene ------------------------------------------------------------------------------
    @property
    def context(self):
        return self.simulator.get_context()

    @property
    def time(self) -> float:
        return self.context.get_time()

    def reset(self, scene: str | Path | None = None) -> WorldState:
        """Put the table as a scene file describes it (arms at their start, blocks placed,
        the rest parked); the same diagram and simulator, time going on."""
        if scene is not None:
            scenario = load_scenario(resolve_scene(scene))
        else:
            scenario = self.scenario
        self._check_stock(scenario)
        context = self.diagram.CreateDefaultContext()
        context.SetTime(self.time)
        fix_default_inputs(self.station, self.station.GetMyMutableContextFromRoot(context),
                           scenario)
        self._names: dict[str, str] = {}
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        free = list(self._slots)
        for obj in scenario.objects:
            slot = next(s for s, kind in free if kind == obj.type)
            free = [(s, k) for s, k in free if s != slot]
            self._names[obj.name] = slot
            self._set_body(plant_context, slot, obj.X_WO.GetDeterministicValue(), locked=False)
        for slot, _ in free:
            self._set_body(plant_context, slot, self._park_pose(slot), locked=True)
        self.scenario = scenario
        self._demo = None
        self._sequence += 1
        self.diagram.GetInputPort("request").FixValue(
            context, AbstractValue.Make(PerceiveRequest(self._sequence)))
        self.simulator.reset_context(context)
        self.simulator.Initialize()
        self._seen_events = 0
        self._wait_handled()
        self._emit_local("world_changed", f"scene {Path(str(scene or 'current')).stem} set up")
        return self.world

    def _check_stock(self, scenario) -> None:
        stock = Counter(kind for _, kind in self._slots)
        for kind, count in Counter(o.type for o in scenario.objects).items():
            if count > stock[kind]:
                raise UserInputError(
                    f"objects: the workcell has {stock[kind]} block(s) of type {kind}, "
                    f"the scene asks for {count}"
                )

    def _slot_body(self, slot: str):
        kind = dict(self._slots)[slot]
        return self.plant.GetBodyByName(kind, self.plant.GetModelInstanceByName(slot))

    def _set_body(self, plant_context, slot: str, X_WO: RigidTransform, *, locked: bool):
        body = self._slot_body(slot)
        joint = self.plant.get_joint(self.plant.GetJointIndices(body.model_instance())[0])
        joint.Unlock(plant_context)
        self.plant.SetFreeBodyPose(plant_context, body, X_WO)
        self.plant.SetFreeBodySpatialVelocity(plant_context, body, _zero_velocity())
        if locked:
            joint.Lock(plant_context)

    def _park_pose(self, slot: str) -> RigidTransform:
        return _park_transform([s for s, _ in self._slots].index(slot))

    def place(self, name: str, pose: Pose) -> None:
        """Move a block of the scene to ``pose`` (X_WO, box centre), at rest."""
        slot = self._slot_of(name)
        plant_context = self.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())
        self._set_body(plant_context, slot, RigidTransform(pose.matrix()), locked=False)
        self._emit_local("world_changed", f"{name} moved by hand")

    def remove(self, name: str) -> None:
        """Take a block off the table (it is parked out of view)."""
        slot = self._slot_of(name)
        plant_context = self.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())
        self._set_body(plant_context, slot, self._park_pose(slot), locked=True)
        del self._names[name]
        self._emit_local("world_changed", f"{name} taken off the table")

    def true_pose(self, name: str) -> Pose:
        """Ground truth X_WO of a scene block (a cheat for tests and benchmarks)."""
        body = self._slot_body(self._slot_of(name))
        X = self.plant.EvalBodyPoseInWorld(self.plant.GetMyContextFromRoot(self.context), body)
        return Pose.from_matrix(X.GetAsMatrix4())

    def block_names(self) -> list[str]:
        return sorted(self._names)

    def _slot_of(self, name: str) -> str:
        if name not in self._names:
            raise UserInputError(f"block: no block {name!r} on the table "
                                 f"(blocks: {', '.join(sorted(self._names)) or 'none'})")
        return self._names[name]

    # ---- time and events ------------------------------------------------------------
    def subscribe(self, callback: Callable[[Event], None]) -> None:
        self._subscribers.append(callback)

    def unsubscribe(self, callback: Callable[[Event], None]) -> None:
        self._subscribers.remove(callback)

    def advance(self, seconds: float) -> None:
        """Let simulated time pass (dragging, motions and executions go on meanwhile)."""
        end = self.time + float(seconds)
        while self.time < end - 1e-9:
            self.simulator.AdvanceTo(min(end, self.time + SLICE_S))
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
            for callback in self._subscribers:
                callback(event)

    def _emit_local(self, kind: str, text: str, **data) -> None:
        event = Event(kind, self.time, text, None, data)
        for callback in self._subscribers:
            callback(event)

    def _request(self, make) -> None:
        self._sequence += 1
        self.diagram.GetInputPort("request").FixValue(
            self.simulator.get_mutable_context(), AbstractValue.Make(make(self._sequence)))

    def _wait_handled(self, timeout: float = 1.0) -> None:
        end = self.time + timeout
        while self.state.handled != self._sequence and self.time < end:
            self.advance(SLICE_S)

    def run_until_idle(self, timeout: float = EXECUTION_TIMEOUT_S) -> SupervisorState:
        end = self.time + timeout
        while self.busy and self.time < end:
            self.advance(0.1)
        return self.state

    # ---- perception -------------------------------------------------------------------
    def perceive(self) -> WorldState:
        """What the head camera shows now: positions, blocks and the atoms true of them."""
        self._request(PerceiveRequest)
        self._wait_handled()
        return self.world

    # ---- demonstration ------------------------------------------------------------------
    def start_demo(self, arm: str, name: str = "action") -> WorldState:
        """Perceive the table (O1) and relax ``arm`` so it can be dragged."""
        if arm not in ARMS:
            raise UserInputError(f"arm: {arm!r} is not one of {', '.join(ARMS)}")
        if self._demo is not None:
            raise UserInputError(f"arm: a demonstration with the {self._demo.arm} arm is "
                                 "already running; finish or cancel it first")
        before = self.perceive()
        self._demo = DemoRecorder(arm=arm, name=name, before=before)
        self.relax()
        return before

    @property
    def demo(self) -> DemoRecorder | None:
        return self._demo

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
        step = KeyframeStep(anchor=TORSO, pose=X_W_TORSO.inverse() @ pose, seed=tuple(q.tolist()))
        program = Program(name="move_to", arm=arm, steps=(step,))
        self._run_motion(program, f"the {arm} arm cannot reach {_xyz(pose)}")
        return self.tool_pose(arm)

    def jog(self, axis: str, step: float) -> Pose:
        """Move the demo arm's tool by ``step`` m along base x/y/z, or turn it by ``step``
        rad about the vertical (yaw); it holds there."""
        return self.move_to(jogged(self.tool_pose(), axis, step))

    def gripper(self, action: str) -> None:
        """Claw open/close or suction on/off: done now and recorded in the demo."""
        arm = self._demo_arm()
        self._demo.add_gripper(action)
        self._set_mode(arm, relaxed=False)
        program = Program(name="gripper", arm=arm, steps=(GripperStep(action=action),))
        self._run_motion(program, f"the {GRIPPER_OF_ARM[arm]} cannot {action}")

    def save_pose(self) -> SavedPose:
        """Record a keyframe where the demo arm's tool is (relative to the nearest
        landmark within 0.4 m, else to the robot)."""
        arm = self._demo_arm()
        q = self.joint_positions(arm)
        saved = self._demo.add_keyframe(self.kinematics[arm].fk(q), q)
        self._emit_local("pose_saved", f"pose {saved.index + 1} saved relative to "
                         f"{saved.anchor}", index=saved.index, anchor=saved.anchor)
        return saved

    def finish_demo(self) -> TaughtAction:
        """Perceive the table again (O2) and infer the action: the taught action."""
        arm = self._demo_arm()
        self._set_mode(arm, relaxed=False)
        # The arm goes back to its start, out of the camera's view, before it looks.
        self._run_motion(self._park[arm], f"the {arm} arm cannot get back to its start")
        after = self.perceive()
        taught = self._demo.finish(after)
        self._demo = None
        return taught

    def cancel_demo(self) -> None:
        if self._demo is not None:
            self._set_mode(self._demo.arm, relaxed=False)
        self._demo = None

    def _demo_arm(self) -> str:
        if self._demo is None:
            raise UserInputError("demo: no demonstration running: start one first")
        return self._demo.arm

    def _run_motion(self, program: Program, what: str) -> None:
        self._request(lambda seq: MotionRequest(seq, program))
        st = self.run_until_idle(MOTION_TIMEOUT_S)
        if st.busy:
            self.stop()
            raise ReachError(f"{what}: the arm did not get there in {MOTION_TIMEOUT_S:.0f} s")
        if st.mode == "failed":
            raise ReachError(f"{what}: {st.reason}")

    # ---- replay, planning, execution --------------------------------------------------
    def replay(self, action: TaughtAction, binding: Mapping[str, str] | None = None) -> Outcome:
        """Run a taught action on landmarks the camera sees now (parameter -> landmark
        name; by default the landmarks it was taught on); done only when seen done."""
        world = self.perceive()
        step = replay_step(action, binding, world)
        library = ActionLibrary(actions=(action,))
        return self.execute(library, [step], goals=(), max_replans=0)

    def plan(self, library: ActionLibrary, goals: Sequence[str], *,
             world: WorldState | None = None) -> PlanResult:
        """Plan from what the camera sees now (or ``world``) to ``goals``."""
        world = world or self.perceive()
        parsed = execution.parse_goals(goals)
        reach = self.reach(world.landmarks)
        domain, problem = execution.planning_problem(library, world, parsed, reach)
        texts = {"domain_pddl": write_domain(domain), "problem_pddl": write_problem(problem),
                 "world": world, "reach": reach}
        missing = execution.check_goals_name_seen_objects(parsed, world)
        if missing:
            return PlanResult(False, reason=missing, **texts)
        started = time.perf_counter()
        outcome = solve(domain, problem, timeout_s=PLANNER_TIMEOUT_S)
        seconds = time.perf_counter() - started
        if isinstance(outcome, Solved):
            return PlanResult(True, outcome.plan, seconds, **texts)
        hints = tuple(h.message for h in review(domain, problem))
        reason = getattr(outcome, "reason", None) or getattr(outcome, "message", None)
        return PlanResult(False, (), seconds, _plain_unsolvable(hints, reason), hints, **texts)

    def start_execution(self, library: ActionLibrary, steps: Sequence[PlanStep | str],
                        goals: Sequence[str], *, max_replans: int | None = None) -> None:
        """Begin carrying out ``steps`` (plan from the camera first when empty); drive it
        with ``advance``; events say how it goes."""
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
        started_sim, started_wall = self.time, time.perf_counter()
        first_event = self.state.event_count
        self.start_execution(library, steps, goals, max_replans=max_replans)
        st = self.run_until_idle(timeout)
        if st.busy:
            self.stop()
            st = self.state
            reason = f"took longer than {timeout:.0f} s of simulated time"
        else:
            reason = st.reason
        events = st.events[-(st.event_count - first_event):] if st.event_count > first_event else ()
        steps_done = tuple(e.data.get("step", "") for e in events if e.kind == "step_started")
        return Outcome(st.mode == "done", st.mode, reason, tuple(events),
                       self.time - started_sim, time.perf_counter() - started_wall,
                       st.replans, steps_done)

    def resume(self, library: ActionLibrary, goals: Sequence[str]) -> Outcome:
        """Go on after a stop: replan from what the camera sees and execute."""
        return self.execute(library, (), goals)

    def stop(self) -> None:
        """Halt both arms where they are (within 0.5 s of simulated time) and hold."""
        self._request(StopRequest)
        self._wait_handled()

    def user_domain(self, library: ActionLibrary):
        """The domain as the user edits it (reach stripped)."""
        return without_reach(library.domain())


def replay_step(action: TaughtAction, binding: Mapping[str, str] | None,
                world: WorldState) -> PlanStep:
    """The plan step that runs ``action`` with each parameter bound to a landmark."""
    taught_on = {p: action.program.role(r).taught_on for p, r in action.roles.items()}
    names = {lm.name for lm in world.landmarks}
    chosen = dict(taught_on)
    for parameter, landmark in (binding or {}).items():
        variable = parameter if parameter.startswith("?") else "?" + parameter
        if variable not in {p.name for p in action.model.parameters}:
            known = ", ".join(p.name[1:] for p in action.model.parameters)
            raise UserInputError(f"bind: {action.name} has no parameter {parameter!r} "
                                 f"(parameters: {known})")
        chosen[variable] = landmark
    args = []
    for parameter in action.model.parameters:
        landmark = chosen.get(parameter.name)
        if landmark is None or landmark not in names:
            raise UserInputError(
                f"bind: {parameter.name[1:]} = {landmark!r}: the camera sees no such landmark "
                f"(it sees {', '.join(sorted(names))})")
        args.append(landmark)
    return PlanStep(action.name, tuple(args))


def jogged(X_WG: Pose, axis: str, step: float) -> Pose:
    """The tool pose moved ``step`` m along base x/y/z or turned ``step`` rad (yaw) about
    the vertical through the tool tip."""
    if axis not in ("x", "y", "z", "yaw"):
        raise UserInputError(f"jog axis: {axis!r} is not one of x, y, z, yaw")
    limit = MAX_JOG_TURN_RAD if axis == "yaw" else MAX_JOG_STEP_M
    if not np.isfinite(step) or abs(step) > limit:
        unit = "rad" if axis == "yaw" else "m"
        raise UserInputError(f"jog step: {step!r} must be a number of at most {limit} {unit}")
    X = X_WG.matrix()
    if axis == "yaw":
        c, s = np.cos(step), np.sin(step)
        X[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ X[:3, :3]
    else:
        X[:3, 3] += step * np.eye(3)["xyz".index(axis)]
    return Pose.from_matrix(X)


def _slots(needed: Counter) -> list[tuple[str, str]]:
    return [(f"slot_{kind}_{k + 1}", kind) for kind in sorted(needed) for k in range(needed[kind])]


def _park_transform(index: int) -> RigidTransform:
    return RigidTransform([PARK_X, (index - 4) * PARK_SPACING, PARK_Z])


def _zero_velocity() -> SpatialVelocity:
    return SpatialVelocity(np.zeros(3), np.zeros(3))


def _explain(domain, problem) -> str:
    hints = review(domain, problem)
    return hints[0].message if hints else "the planner proved there is none"


def _plain_unsolvable(hints: Sequence[str], reason: str | None) -> str:
    if hints:
        return hints[0]
    return "no plan reaches the goal from what the camera sees" + (f" ({reason})" if reason else "")


def _xyz(pose: Pose) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in pose.xyz) + ")"
