"""One run of an evaluation in a Workcell: set the run's table, perceive, plan, execute
with verification (and the run's fault), look again, record.

Everything goes through the Workcell's API (reset, place, perceive, plan,
start_execution, advance); the run's randomness comes from its seed alone, so the same
spec on any worker (or ``iropro eval --replay``) does the same.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from iropro_drake.evaluation.outcomes import RunKind, classify
from iropro_drake.evaluation.tables import MIN_GAP_M, RunSpec
from iropro_drake.positions import marked_positions
from iropro_drake.workcell.states import FailureKind, OutcomeStatus
from iropro_drake.world import Pose

NUDGE_M = (0.02, 0.04)
NUDGE_GAP_M = 0.09  # a nudged block keeps this far (centre to centre) from the others
LIFT_M = 0.05  # a carried block is this far above where it stood: the target moves now
LIFT_WAIT_S = 8.0
RUN_TIMEOUT_S = 300.0  # simulated seconds an execution may take
IMAGES_DIR = "images"


def place_table(workcell, spec: RunSpec, stacks: Mapping[str, Sequence[str]]) -> None:
    """Each stack of the scene moved as a whole to its placement, turned by its yaw."""
    stack_of = {blocks[0]: blocks for blocks in stacks.values() if blocks}
    for placement in spec.placements:
        for name in stack_of[placement.block]:
            pose = workcell.true_pose(name)
            c, s = np.cos(placement.yaw), np.sin(placement.yaw)
            X = pose.matrix()
            X[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ X[:3, :3]
            X[:2, 3] = placement.xy
            workcell.place(name, Pose.from_matrix(X))


def stack_shifts(stacks: Mapping[str, Sequence[str]], rng: np.random.Generator,
                 most: float) -> dict[str, tuple[float, float]]:
    """A random xy shift up to ``most`` for each stack of a scene (position -> blocks, the
    lowest first), the same for every block in it: a block shifted apart from the one it
    stands on can be left hanging over an edge and fall by itself (a roof across a base
    shifted 1.6 cm along its 4 cm fell before the arm moved)."""
    shifts = {}
    for blocks in stacks.values():
        dx, dy = rng.uniform(-most, most, 2)
        shifts.update({name: (float(dx), float(dy)) for name in blocks})
    return shifts


class Fault:
    """The run's fault, acted out between simulation slices (never inside a callback)."""

    def __init__(self, kind: str, plan, rng: np.random.Generator):
        self.kind, self.plan, self.rng = kind, plan, rng
        self.pending: list[tuple[str, int]] = []
        self.done = 0
        self._lift_from: tuple[str, float, float] | None = None

    def on_event(self, event) -> None:
        if event.kind in ("verified", "step_started"):
            self.pending.append((event.kind, event.step))

    def tick(self, workcell) -> None:
        while self.pending:
            kind, step = self.pending.pop(0)
            self._on(workcell, kind, step)
        if self._lift_from is not None:
            self._move_target_when_lifted(workcell)

    def _on(self, workcell, kind: str, step: int) -> None:
        more = step is not None and step + 1 < len(self.plan)
        if self.kind == "nudge" and kind == "verified" and more:
            self.done += nudge_random_block(workcell, self.rng)
        elif self.kind == "remove" and kind == "verified" and more and not self.done:
            needed = [a for s in self.plan[step + 1:] for a in s.args
                      if a in workcell.block_names()]
            if needed:
                workcell.remove(needed[int(self.rng.integers(len(needed)))])
                self.done = 1
        elif self.kind == "move-target" and kind == "step_started" and not self.done:
            carried = self.plan[step].args[0]
            if carried in workcell.block_names():
                self._lift_from = (carried, workcell.true_pose(carried).xyz[2], workcell.time)

    def _move_target_when_lifted(self, workcell) -> None:
        carried, z0, since = self._lift_from
        lifted = workcell.true_pose(carried).xyz[2] > z0 + LIFT_M
        if not lifted and workcell.time < since + LIFT_WAIT_S:
            return
        self._lift_from = None
        self.done = 1
        step = next(s for s in self.plan if s.args and s.args[0] == carried)
        target = step.args[-1]
        if target not in workcell.block_names():
            return
        poses = {n: workcell.true_pose(n).xyz for n in workcell.block_names()}
        spots = [p.xy for p in marked_positions()
                 if all(np.hypot(p.xy[0] - q[0], p.xy[1] - q[1]) >= MIN_GAP_M
                        for q in poses.values())]
        if spots:
            x, y = spots[int(self.rng.integers(len(spots)))]
            pose = workcell.true_pose(target)
            workcell.place(target, Pose(xyz=(x, y, pose.xyz[2]), quat_wxyz=pose.quat_wxyz))


def nudge_random_block(workcell, rng: np.random.Generator) -> int:
    """Push a random block 2-4 cm in a random direction (what stands on it goes along),
    keeping clear of the others; 1 if one was pushed."""
    names = workcell.block_names()
    poses = {n: workcell.true_pose(n) for n in names}
    for _ in range(20):
        name = names[int(rng.integers(len(names)))]
        angle, distance = rng.uniform(0, 2 * np.pi), rng.uniform(*NUDGE_M)
        shift = distance * np.array([np.cos(angle), np.sin(angle), 0.0])
        x, y, z = poses[name].xyz
        riding = [n for n, p in poses.items()
                  if np.hypot(p.xyz[0] - x, p.xyz[1] - y) < 0.05 and p.xyz[2] >= z]
        others = [p.xyz for n, p in poses.items() if n not in riding]
        if all(np.hypot(x + shift[0] - o[0], y + shift[1] - o[1]) >= NUDGE_GAP_M for o in others):
            for n in sorted(riding, key=lambda n: poses[n].xyz[2]):
                workcell.place(n, Pose(xyz=tuple(np.add(poses[n].xyz, shift)),
                                       quat_wxyz=poses[n].quat_wxyz))
            return 1
    return 0


def execute_with_fault(workcell, library, plan, goals, fault: Fault):
    """Carry the plan out with the fault acting; (mode, reason, failure kind) at the end."""
    workcell.subscribe(fault.on_event)
    try:
        workcell.start_execution(library, plan, goals)
        end = workcell.time + RUN_TIMEOUT_S
        workcell.advance(0.1)
        while workcell.busy and workcell.time < end:
            fault.tick(workcell)
            workcell.advance(0.1)
        if workcell.busy:
            workcell.stop()
            return (str(OutcomeStatus.FAILED),
                    f"took longer than {RUN_TIMEOUT_S:.0f} s of simulated time",
                    str(FailureKind.TIMEOUT))
        state = workcell.state
        failure = None if state.failure is None else str(state.failure)
        return str(state.mode), state.reason, failure
    finally:
        workcell.unsubscribe(fault.on_event)


def run_once(workcell, library, spec: RunSpec, task, out: Path | None) -> dict:
    """Carry out ``spec`` on ``task`` (a StudyTask-like: scene, stacks, goal_texts); the
    run's record (and its camera image under ``out/images`` when it did not succeed)."""
    from iropro_drake.workcell.execution import goals_met, parse_goals

    started = time.perf_counter()
    # Every run starts at simulated time 0: the plant's discrete steps and the
    # perception's samples then fall at the same instants of the run, whatever ran before
    # on this worker (a run is then the same on any worker and in a replay).
    workcell.simulator.get_mutable_context().SetTime(0.0)
    workcell.sensor_seed = spec.seed  # the camera's errors (if any) are the run's too
    workcell.reset(task.scene)
    place_table(workcell, spec, task.stacks)
    goals = tuple(task.goal_texts)
    result = workcell.plan(library, goals)
    status, reason, failure, replans, fault_acts = None, result.reason, None, 0, 0
    if result.ok:
        fault = Fault(spec.fault, result.steps, np.random.default_rng([spec.seed, 1]))
        status, reason, failure = execute_with_fault(workcell, library, result.steps, goals,
                                                     fault)
        replans, fault_acts = workcell.state.replans, fault.done
    world = workcell.perceive()
    goal_seen = goals_met(parse_goals(goals), world)
    kind = classify(planned=result.ok, status=status, reason=reason, goal_seen=goal_seen,
                    failure=failure)
    if kind is RunKind.FAILED and status == "done":
        reason = "the plan ran, but the camera does not see the goal"
    record = {**spec.as_dict(), "kind": str(kind), "status": status, "failure": failure,
              "reason": None if kind is RunKind.GOAL_SEEN else reason,
              "plan": [s.to_pddl() for s in result.steps], "replans": replans,
              "fault_acts": fault_acts, "sim_seconds": round(workcell.time, 2),
              "wall_seconds": round(time.perf_counter() - started, 3),
              "seen": _boxes_in_image(workcell, world)}
    if out is not None and kind is not RunKind.GOAL_SEEN:
        record["image"] = save_camera_image(workcell, out, spec.run_id)
    return record


def _boxes_in_image(workcell, world) -> list[dict]:
    """Each detected block with its top face's corners in the camera's pixels."""
    from iropro_drake.station.scenario import camera_intrinsics, camera_pose

    K = camera_intrinsics(workcell.scenario)
    X_CW = np.linalg.inv(camera_pose(workcell.scenario))
    boxes = []
    for lm in world.landmarks:
        if lm.type == "position":
            continue
        hx, hy, hz = np.array(lm.dims) / 2.0
        corners = np.array([[sx * hx, sy * hy, hz, 1.0]
                            for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
        p_C = (X_CW @ lm.pose.matrix() @ corners.T)[:3]
        uv = np.stack([K.fx * p_C[0] / p_C[2] + K.cx, K.fy * p_C[1] / p_C[2] + K.cy], axis=1)
        boxes.append({"name": lm.name, "type": lm.type,
                      "xyz": [round(v, 4) for v in lm.pose.xyz],
                      "corners_px": np.round(uv, 1).tolist()})
    return boxes


def save_camera_image(workcell, out: Path, run: str) -> str:
    """The head camera's colour image now, as ``images/<run>.png`` (relative path)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    station = workcell.station
    image = station.GetOutputPort("camera.rgb_image").Eval(
        station.GetMyContextFromRoot(workcell.context))
    rgb = np.array(image.data, copy=True)[:, :, :3]
    (out / IMAGES_DIR).mkdir(exist_ok=True)
    relative = f"{IMAGES_DIR}/{run}.png"
    plt.imsave(out / relative, rgb)
    return relative
