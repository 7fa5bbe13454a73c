"""End-to-end benchmark: the user study and the Tower of Hanoi in one workcell, then faults.

1. The study session (tasks 1-8 in order, then Hanoi-3): wall time per task split into
   teach / perceive / plan / execute, wall time per pick-and-place step (step started to
   step verified), steps that succeeded first time, replans.
2. Fault runs on task 8 (build a house) with the taught actions: ``--nudge-runs`` seeded
   runs with a random block nudged 2-4 cm in a random direction before each step, and
   ``--move-runs`` runs with base1 moved to M while the cube is carried to it. The share
   that reaches the goal (seen by the camera) is reported.
3. ``--crowd-runs`` crowded tables: task 5's scene (blocks beside and across each
   step's way) shifted at random, and a demonstration with a low transfer replayed with
   a base across its way. ``collateral_free_step_rate``: the share of steps after which
   no block the step did not carry moved more than 1.5 cm (ground truth), and how many
   of the others the workcell reported (``--crowd-only`` runs just these).

Targets (BENCHMARKS.md): every task succeeds; a pick-and-place step <= 6 s wall; task 8
from solve to goal perceived <= 30 s wall; Hanoi-3 <= 60 s wall; >= 95 % of fault runs
reach the goal; collateral_free_step_rate >= 0.98, every disturbance reported. Prints one
JSON line.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import statistics
import time

import numpy as np

from iropro_drake.evaluation.runner import nudge_random_block, stack_shifts
from iropro_drake.planning.study import action_arms, study_tasks
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell.study_session import run_study, solve_task
from iropro_drake.workcell.workcell import Workcell
from iropro_drake.world import Pose

M = (0.656, -0.02)


class StepClock:
    """Wall time from each step's start to its verification."""

    def __init__(self):
        self.started, self.seconds = None, []

    def __call__(self, event):
        if event.kind == "step_started":
            self.started = time.perf_counter()
        elif event.kind == "verified" and self.started is not None:
            self.seconds.append(time.perf_counter() - self.started)
            self.started = None


def fault_run(workcell, library, kind: str, rng) -> bool:
    house = study_tasks(workcell.robot)[7]
    workcell.reset(house.scene)
    plan = workcell.plan(library, house.goal_texts)
    if not plan.ok:
        return False
    if kind == "nudge":
        nudge_random_block(workcell, rng)

        def before_next_step(event):
            if event.kind == "verified" and event.step + 1 < len(plan.steps):
                nudge_random_block(workcell, rng)

        workcell.subscribe(before_next_step)
        outcome = workcell.execute(library, plan.steps, house.goal_texts)
        workcell.unsubscribe(before_next_step)
        return outcome.ok
    started = []

    def note_start(event):
        if event.kind == "step_started":
            started.append(event)

    workcell.subscribe(note_start)
    workcell.start_execution(library, plan.steps, house.goal_texts)
    while not started:
        workcell.advance(0.1)
    when = workcell.time + rng.uniform(3.9, 4.8)
    while workcell.time < when:
        workcell.advance(0.05)
    base = workcell.true_pose("base1")
    offset = rng.uniform(-0.01, 0.01, 2)
    workcell.place("base1", Pose(xyz=(M[0] + offset[0], M[1] + offset[1], base.xyz[2]),
                                 quat_wxyz=base.quat_wxyz))
    state = workcell.run_until_idle()
    workcell.unsubscribe(note_start)
    return state.mode == "done"


CROWDED = study_tasks()[4]  # task 5: a cube carried from A past BASE1 with ROOF2 on M
MOVED_M = 0.015  # a block the step should not touch that moved farther was disturbed


class StepWatch:
    """Ground truth around each step: which blocks the step did not carry moved, and
    whether the workcell reported it (a ``collateral`` event)."""

    def __init__(self, workcell):
        self.workcell, self.steps, self._open = workcell, [], None

    def __call__(self, event):
        if event.kind == "step_started":
            self.close()
            step = event.data.get("step", "()")
            carried = step.strip("()").split()[1:2]
            self._open = (set(carried), self._poses(), step, None)
        elif event.kind == "collateral" and self._open is not None:
            self._open = (*self._open[:3], event.text)

    def _poses(self):
        return {n: self.workcell.true_pose(n).xyz for n in self.workcell.block_names()}

    def close(self):
        if self._open is None:
            return
        carried, before, step, said = self._open
        after = self._poses()
        moved = {n: round(100 * float(np.linalg.norm(np.subtract(after[n], before[n]))), 1)
                 for n in sorted(before) if n not in carried}
        disturbed = [n for n, cm in moved.items() if cm > 100 * MOVED_M]
        self.steps.append({"step": step, "disturbed": disturbed,
                           "moved_cm": {n: moved[n] for n in disturbed},
                           "reported": said is not None, "said": said})
        self._open = None


def crowd_run(workcell, library, low_action, rng) -> list[dict]:
    """One crowded table: task 5's scene with its stacks shifted up to 1 cm (a block
    beside the way and one across it), solved with the study's actions; then the
    low-transfer demonstration replayed with a base standing across its way."""
    watch = StepWatch(workcell)
    workcell.reset(CROWDED.scene)
    for name, (dx, dy) in stack_shifts(CROWDED.stacks, rng, 0.01).items():
        pose = workcell.true_pose(name)
        workcell.place(name, Pose(xyz=(pose.xyz[0] + dx, pose.xyz[1] + dy, pose.xyz[2]),
                                  quat_wxyz=pose.quat_wxyz))
    workcell.subscribe(watch)
    workcell.execute(library, (), CROWDED.goal_texts)
    watch.close()
    workcell.reset("task2")
    c, m = (workcell.perceive().landmark(p).pose.xyz for p in ("posc", "posm"))
    t = rng.uniform(0.4, 0.6)
    base = workcell.true_pose("base1")
    workcell.place("base1", Pose.from_xyz_rpy(
        (c[0] + t * (m[0] - c[0]), c[1] + t * (m[1] - c[1]), base.xyz[2]),
        (0.0, 0.0, np.pi / 2 + rng.uniform(-0.3, 0.3))))
    workcell.replay(ActionLibrary(actions=(low_action,)), low_action.name)
    watch.close()
    workcell.unsubscribe(watch)
    return watch.steps


def teach_low_transfer(workcell):
    """The study's ``move`` arm shown carrying CUBE1 from C to M only 2 cm above the
    table."""
    from iropro_drake.station.kinematics import tool_down_pose
    from iropro_drake.vocabulary import GRIP_AND_RELEASE
    from iropro_drake.workcell.scripted import grasp_height

    workcell.reset("task2")
    workcell.remove("base1")
    arm = action_arms(workcell.robot)["move"]
    gripper = workcell.gripper_of(arm)
    grip, release = GRIP_AND_RELEASE[gripper]
    before = workcell.start_demo(arm, "low_move")
    if gripper == "claw":
        workcell.gripper("open")
    cube, target = before.landmark("cube1"), before.landmark("posm")
    x, y, z = cube.pose.xyz
    grasp_z = z - cube.dims[2] / 2 + grasp_height(gripper, cube.dims[2])
    gx, gy, gz = target.pose.xyz
    place_z = gz + 0.003 + grasp_height(gripper, cube.dims[2])
    for xyz, then in (((x, y, grasp_z + 0.08), None), ((x, y, grasp_z), grip),
                      ((x, y, grasp_z + 0.02), None), ((gx, gy, place_z + 0.02), None),
                      ((gx, gy, place_z), release), ((gx, gy, place_z + 0.08), None)):
        workcell.move_to(tool_down_pose(xyz, cube.pose.yaw()))
        workcell.save_pose()
        if then:
            workcell.gripper(then)
    return workcell.finish_demo()


def crowd_figures(steps: list[dict]) -> dict:
    disturbed = [s for s in steps if s["disturbed"]]
    return {"steps": len(steps),
            "collateral_free_step_rate": round(1 - len(disturbed) / len(steps), 3)
            if steps else None,
            "disturbed_steps_reported": sum(s["reported"] for s in disturbed),
            "disturbed_steps": len(disturbed),
            "remaining": disturbed}  # every step that moved a block it should not have


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nudge-runs", type=int, default=20)
    parser.add_argument("--move-runs", type=int, default=10)
    parser.add_argument("--crowd-runs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--crowd-only", action="store_true",
                        help="skip the study's timings and the other faults")
    parser.add_argument("--robot", default=None,
                        help="the robot's scenario folder in diagrams/ (default: the default)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)

    workcell = Workcell("task1", robot=args.robot)
    house = study_tasks(args.robot)[7]
    if args.crowd_only:
        print(json.dumps(crowd_only(workcell, args)))
        return
    clock = StepClock()
    workcell.subscribe(clock)
    started = time.perf_counter()
    results, library = run_study(workcell)
    study_wall = time.perf_counter() - started
    workcell.unsubscribe(clock)
    step_wall = clock.seconds
    tasks = {r.task: {"ok": r.ok, "plan": list(r.plan), "replans": r.replans,
                      "steps_first_time": r.steps_first_time,
                      "seconds": {k: round(v, 2) for k, v in r.seconds.items()}}
             for r in results}
    house_seconds = {}
    solve_task(workcell, library, house.scene, house.goal_texts, [], house_seconds)
    rng = np.random.default_rng(args.seed)
    nudged = [fault_run(workcell, library, "nudge", rng) for _ in range(args.nudge_runs)]
    moved = [fault_run(workcell, library, "move", rng) for _ in range(args.move_runs)]
    runs = nudged + moved
    low = teach_low_transfer(workcell) if args.crowd_runs else None
    crowd = [s for _ in range(args.crowd_runs) for s in crowd_run(workcell, library, low, rng)]
    figures = {
        "bench": "e2e",
        "robot": workcell.scenario.robot.name,
        "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}",
        "all_tasks_ok": all(r.ok for r in results),
        "study_wall_s": round(study_wall, 1),
        "tasks": tasks,
        "hanoi3_execute_wall_s": tasks.get("hanoi", {}).get("seconds", {}).get("execute"),
        "task8_solve_to_goal_wall_s": round(sum(house_seconds.values()), 2),
        "pick_and_place_step_wall_s": {
            "median": round(statistics.median(step_wall), 2) if step_wall else None,
            "max": round(max(step_wall), 2) if step_wall else None,
            "count": len(step_wall)},
        "faults": {"nudge_runs": len(nudged), "nudge_ok": sum(nudged),
                   "move_runs": len(moved), "move_ok": sum(moved),
                   "goal_reached_share": round(sum(runs) / len(runs), 3) if runs else None},
        "crowd": {"runs": args.crowd_runs, **crowd_figures(crowd)},
    }
    print(json.dumps(figures))


def crowd_only(workcell, args) -> dict:
    """Only the crowd runs, with the study's actions taught first (quicker to measure)."""
    _, library = run_study(workcell, ("1", "2", "3", "4", "5", "6", "7", "8"))
    low = teach_low_transfer(workcell)
    rng = np.random.default_rng(args.seed)
    crowd = [s for _ in range(args.crowd_runs) for s in crowd_run(workcell, library, low, rng)]
    return {"bench": "e2e", "crowd": {"runs": args.crowd_runs, **crowd_figures(crowd)},
            "machine": f"{platform.machine()}, {platform.processor() or 'cpu'}"}


if __name__ == "__main__":
    main()
