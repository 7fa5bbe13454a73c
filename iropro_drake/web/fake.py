"""A symbolic workcell: the workcell's API over a scene file, with instant motion.

For API tests, the OpenAPI fuzz test and a GUI without a simulator (``iropro gui
--symbolic``). It keeps the scene's blocks as landmarks (their true poses, as
perception reports them), moves the tool point by the jog steps, carries a block the
gripper closed on, drops it on what is under it when released, and computes the atoms
with perception's own predicate rules. A plan executes one step per ``STEP_S`` of
simulated time, each verified against a fresh perception. No Drake systems, no IK: an
arm "reaches" the positions listed in the scene's ``reach`` (within ``REACH_RADIUS_M``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from iropro_drake.errors import UserInputError
from iropro_drake.vocabulary import GRIPPER_OF_ARM
from iropro_drake.world import Pose, WorldState

log = logging.getLogger(__name__)

STEP_S = 0.6  # simulated seconds per executed plan step
REACH_RADIUS_M = 0.35  # tool xy within this of a reached position counts as reachable
GRASP_XY_M = 0.04
GRASP_Z_M = 0.04
HOME = {"left": (0.6, 0.3, 0.95), "right": (0.6, -0.3, 0.95)}
GRIPS = {"close": True, "on": True, "open": False, "off": False}


@dataclass
class Event:
    kind: str
    time: float
    text: str
    step: int | None = None
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class SavedPose:
    index: int
    anchor: str


@dataclass
class Outcome:
    ok: bool
    reason: str = ""
    steps_done: int = 0
    replans: int = 0


@dataclass
class PlanResult:
    ok: bool
    steps: list  # PlanStep
    seconds: float
    reason: str = ""
    hints: list[str] = field(default_factory=list)
    domain_pddl: str = ""
    problem_pddl: str = ""


@dataclass(frozen=True)
class SymbolicLibrary:
    """The symbolic workcell's library: the planning domain and each action's arm."""

    planning_domain: Any
    arm_of: dict[str, str]

    def domain(self):
        return self.planning_domain

    def arms(self) -> dict[str, str]:
        return dict(self.arm_of)


def _scene_path(scene: str | Path) -> Path:
    from iropro_drake.paths import DIAGRAMS_DIR

    path = Path(scene)
    return path if path.suffix == ".yaml" else DIAGRAMS_DIR / f"{scene}.yaml"


class SymbolicWorkcell:
    def __init__(self, scene: str | Path = "task1", meshcat=None, max_replans: int = 3):
        del meshcat
        self.max_replans = max_replans
        self.time = 0.0
        self._listeners: list[Callable[[Event], None]] = []
        self._execution: dict[str, Any] | None = None
        self._demo: dict[str, Any] | None = None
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
        self._reach = {
            arm: {f"pos{p.lower()}" for p in names} for arm, names in self._scenario.reach.items()
        }
        self._demo = None
        self._execution = None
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

    def place(self, name: str, pose: Pose) -> None:
        lm = self._objects[name]
        self._objects[name] = lm.model_copy(update={"pose": pose})

    def remove(self, name: str) -> None:
        self._objects.pop(name, None)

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
        if arm not in GRIPPER_OF_ARM:
            raise UserInputError(f"arm: {arm!r} is not an arm (left or right)")
        before = self.perceive()
        self._demo = {
            "arm": arm,
            "name": name,
            "before": before,
            "tool": np.array(HOME[arm], dtype=float),
            "yaw": 0.0,
            "held": None,
            "steps": [],
        }
        return before

    def _require_demo(self) -> dict[str, Any]:
        if self._demo is None:
            raise UserInputError("demo: start a demonstration first (choose an arm)")
        return self._demo

    def relax(self) -> None:
        self._require_demo()

    def hold(self) -> None:
        self._require_demo()

    def tool_pose(self) -> Pose:
        demo = self._require_demo()
        return Pose.from_xyz_rpy(tuple(demo["tool"]), (np.pi, 0.0, demo["yaw"]))

    def jog(self, axis: str, step: float) -> Pose:
        demo = self._require_demo()
        target = demo["tool"].copy()
        yaw = demo["yaw"]
        if axis == "yaw":
            yaw += step
        elif axis in "xyz" and len(axis) == 1:
            target["xyz".index(axis)] += step
        else:
            raise UserInputError(f"axis: {axis!r} (one of x, y, z, yaw)")
        self._check_reach(demo["arm"], target)
        delta = target - demo["tool"]
        demo["tool"], demo["yaw"] = target, yaw
        if demo["held"]:
            lm = self._objects[demo["held"]]
            xyz = tuple(float(v) for v in np.add(lm.pose.xyz, delta))
            self._objects[lm.name] = lm.model_copy(update={"pose": Pose(xyz=xyz)})
        return self.tool_pose()

    def move_to(self, pose: Pose) -> Pose:
        demo = self._require_demo()
        target = np.array(pose.xyz, dtype=float)
        self._check_reach(demo["arm"], target)
        delta = target - demo["tool"]
        demo["tool"], demo["yaw"] = target, pose.yaw()
        if demo["held"]:
            lm = self._objects[demo["held"]]
            xyz = tuple(float(v) for v in np.add(lm.pose.xyz, delta))
            self._objects[lm.name] = lm.model_copy(update={"pose": Pose(xyz=xyz)})
        return self.tool_pose()

    def _check_reach(self, arm: str, xyz: np.ndarray) -> None:
        reached = [p for p in self._positions if p.name in self._reach.get(arm, set())]
        near = any(np.hypot(*(xyz[:2] - p.pose.xyz[:2])) <= REACH_RADIUS_M for p in reached)
        low = xyz[2] < self._table_z - 0.01
        if not near or low or xyz[2] > self._table_z + 0.6:
            where = ", ".join(f"{v:.2f}" for v in xyz)
            raise UserInputError(f"pose: the {arm} arm cannot reach ({where})")

    def save_pose(self) -> SavedPose:
        demo = self._require_demo()
        anchor = self._anchor(demo["tool"], demo["held"])
        demo["steps"].append({"kind": "keyframe", "anchor": anchor, "xyz": list(demo["tool"])})
        saved = SavedPose(len(demo["steps"]) - 1, anchor)
        self._emit(
            "pose_saved",
            f"pose {saved.index + 1} saved relative to {anchor}",
            data={"index": saved.index, "anchor": anchor},
        )
        return saved

    def _anchor(self, xyz: np.ndarray, held: str | None) -> str:
        best, best_d = "torso", 0.12
        for lm in (*self._objects.values(), *self._positions):
            if lm.name == held:
                continue
            d = float(np.hypot(*(xyz[:2] - lm.pose.xyz[:2])))
            if d < best_d:
                best, best_d = lm.name, d
        return best

    def gripper(self, action: str) -> None:
        demo = self._require_demo()
        gripper = GRIPPER_OF_ARM[demo["arm"]]
        allowed = ("open", "close") if gripper == "claw" else ("on", "off")
        if action not in allowed:
            raise UserInputError(f"action: the {gripper} does {' or '.join(allowed)}")
        demo["steps"].append({"kind": "gripper", "action": action})
        if GRIPS[action]:
            demo["held"] = self._block_at_tool(demo["tool"])
        elif demo["held"]:
            self._drop(demo["held"])
            demo["held"] = None

    def _block_at_tool(self, xyz: np.ndarray) -> str | None:
        for lm in self._objects.values():
            top = lm.pose.xyz[2] + lm.dims[2] / 2
            if np.hypot(*(xyz[:2] - lm.pose.xyz[:2])) <= GRASP_XY_M and abs(xyz[2] - top) <= (
                GRASP_Z_M
            ):
                return lm.name
        return None

    def _drop(self, name: str) -> None:
        lm = self._objects[name]
        floor = self._table_z
        for other in self._objects.values():
            if (
                other.name != name
                and np.hypot(*np.subtract(lm.pose.xyz[:2], other.pose.xyz[:2])) < 0.05
            ):
                floor = max(floor, other.pose.xyz[2] + other.dims[2] / 2)
        xyz = (lm.pose.xyz[0], lm.pose.xyz[1], floor + lm.dims[2] / 2)
        self._objects[name] = lm.model_copy(update={"pose": Pose(xyz=xyz)})

    def finish_demo(self) -> dict[str, Any]:
        """The taught action as a document (see ``web.actions``)."""
        from iropro_drake.planning.inference import infer_action
        from iropro_drake.web.actions import document_of

        demo = self._require_demo()
        after = self.perceive()
        action = infer_action(demo["name"], demo["before"], after, program_id=demo["name"])
        self._demo = None
        before = {a.args[0]: a.args[1] for a in demo["before"].atoms if a.predicate == "on"}
        now = {a.args[0]: a.args[1] for a in after.atoms if a.predicate == "on"}
        taught_on = {}
        for thing in set(before) & set(now):
            if before[thing] != now[thing]:
                taught_on = {"?obj": thing, "?from": before[thing], "?to": now[thing]}
        program = {
            "arm": demo["arm"],
            "steps": demo["steps"],
            "symbolic": True,
            "taught_on": taught_on,
        }
        return document_of(action, arm=demo["arm"], program=program, roles={})

    def cancel_demo(self) -> None:
        self._demo = None

    # ---------------------------------------------------------------- motion of a step
    def replay(self, action: dict[str, Any], binding: dict[str, str]) -> Outcome:
        """Carry ``binding['?obj']`` onto ``binding['?to']`` (what a move program does)."""
        thing, target = binding.get("?obj"), binding.get("?to")
        marks = {lm.name: lm for lm in self.perceive().landmarks}
        if thing not in self._objects or target not in marks:
            return Outcome(False, f"cannot bind ?obj/?to to {thing}/{target}")
        arm = action.get("arm", "right")
        for where in (self._objects[thing], marks[target]):
            try:
                self._check_reach(arm, np.array(where.pose.xyz) + (0, 0, 0.05))
            except UserInputError as error:
                return Outcome(False, str(error))
        below = marks[target]
        top = below.pose.xyz[2] + below.dims[2] / 2
        lm = self._objects[thing]
        xyz = (below.pose.xyz[0], below.pose.xyz[1], top + lm.dims[2] / 2)
        self._objects[thing] = lm.model_copy(update={"pose": Pose(xyz=xyz)})
        return Outcome(True)

    # ---------------------------------------------------------------- planning
    def plan(self, library, goals: list[str], *, world: WorldState | None = None) -> PlanResult:
        from iropro_drake.planning import (
            edits,
            planner,
            problem_from_world,
            review,
            write_domain,
            write_problem,
        )

        domain = library.domain() if hasattr(library, "domain") else library
        world = world or self.perceive()
        literals = [edits.parse_literal(g) for g in goals]
        problem = problem_from_world(world, literals, domain=domain)
        outcome = planner.solve(domain, problem)
        texts = dict(domain_pddl=write_domain(domain), problem_pddl=write_problem(problem))
        if isinstance(outcome, planner.Solved):
            return PlanResult(True, list(outcome.plan), outcome.seconds, **texts)
        hints = [h.message for h in review(domain, problem)]
        reason = getattr(outcome, "reason", None) or getattr(outcome, "message", "no plan")
        return PlanResult(False, [], getattr(outcome, "seconds", 0.0), reason, hints, **texts)

    # ---------------------------------------------------------------- execution
    @property
    def busy(self) -> bool:
        return self._execution is not None

    def start_execution(self, library, steps: list[str], goals: list[str]) -> None:
        if self._execution is not None:
            raise UserInputError("execution: the robot is already executing a plan")
        self._execution = {
            "library": library,
            "steps": list(steps),
            "goals": goals,
            "index": 0,
            "due": self.time + STEP_S,
            "replans": 0,
        }
        if steps:
            self._emit("step_started", f"step 1 of {len(steps)}: {steps[0]}", 0)

    def stop(self) -> None:
        if self._execution is not None:
            index = self._execution["index"]
            self._execution = None
            self._emit("stopped", "stopped: the arms hold where they are", index)

    def _step_execution(self) -> None:
        ex = self._execution
        if ex is None or self.time < ex["due"]:
            return
        if ex["index"] >= len(ex["steps"]):
            self._finish(ex)
            return
        step_text = str(ex["steps"][ex["index"]])
        words = step_text.strip("()").split()
        domain = ex["library"].domain() if hasattr(ex["library"], "domain") else ex["library"]
        action = domain.action(words[0])
        binding = {p.name: arg for p, arg in zip(action.parameters, words[1:], strict=False)}
        outcome = self.replay({"arm": self._arm_of(ex, words[0])}, binding)
        number = ex["index"] + 1
        if not outcome.ok:
            self._execution = None
            self._emit("failed", f"failed: {outcome.reason}", number - 1)
            return
        self._emit("step_done", f"step {number} done: {step_text}", number - 1)
        atoms = self.perceive().atom_set()
        from iropro_drake.planning.plans import ground

        missing = [a for a in action.add_effects if ground(a, binding) not in atoms]
        if missing:
            self._execution = None
            self._emit("mismatch", f"step {number} {step_text}: effects not seen", number - 1)
            self._emit("failed", "failed: the step did not do what it should", number - 1)
            return
        self._emit("verified", f"step {number} verified: {step_text}", number - 1)
        ex["index"] += 1
        ex["due"] = self.time + STEP_S
        if ex["index"] < len(ex["steps"]):
            total = len(ex["steps"])
            following = ex["steps"][ex["index"]]
            self._emit("step_started", f"step {number + 1} of {total}: {following}", number)

    def _arm_of(self, ex, name: str) -> str:
        library = ex["library"]
        arms = getattr(library, "arms", None)
        if callable(arms):
            return arms().get(name, "right")
        return "right"

    def _finish(self, ex) -> None:
        from iropro_drake.planning import edits

        atoms = self.perceive().atom_set()
        goals = [edits.parse_literal(g) for g in ex["goals"]]
        ok = all((g.atom in atoms) == g.positive for g in goals)
        self._execution = None
        self._emit("world_changed", "blocks moved")
        if ok:
            self._emit("done", "done: the goal is seen to hold")
        else:
            self._emit("failed", "failed: the goal does not hold")
