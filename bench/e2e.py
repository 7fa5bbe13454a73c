"""End-to-end benchmark: the user study and the Tower of Hanoi in one workcell, then faults.

1. The study session (tasks 1-8 in order, then Hanoi-3): wall time per task split into
   teach / perceive / plan / execute, wall time per pick-and-place step (step started to
   step verified), steps that succeeded first time, replans.
2. Fault runs on task 8 (build a house) with the taught actions: ``--nudge-runs`` seeded
   runs with a random block nudged 2-4 cm in a random direction before each step, and
   ``--move-runs`` runs with base1 moved to M while the cube is carried to it. The share
   that reaches the goal (seen by the camera) is reported.

Targets (BENCHMARKS.md): every task succeeds; a pick-and-place step <= 6 s wall; task 8
from solve to goal perceived <= 30 s wall; Hanoi-3 <= 60 s wall; >= 95 % of fault runs
reach the goal. Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import statistics
import time

import numpy as np

from iropro_drake.evaluation.runner import nudge_random_block
from iropro_drake.planning.study import study_tasks
from iropro_drake.workcell.study_session import run_study, solve_task
from iropro_drake.workcell.workcell import Workcell
from iropro_drake.world import Pose

HOUSE = study_tasks()[7]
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
    workcell.reset(HOUSE.scene)
    plan = workcell.plan(library, HOUSE.goal_texts)
    if not plan.ok:
        return False
    if kind == "nudge":
        nudge_random_block(workcell, rng)

        def before_next_step(event):
            if event.kind == "verified" and event.step + 1 < len(plan.steps):
                nudge_random_block(workcell, rng)

        workcell.subscribe(before_next_step)
        outcome = workcell.execute(library, plan.steps, HOUSE.goal_texts)
        workcell.unsubscribe(before_next_step)
        return outcome.ok
    started = []

    def note_start(event):
        if event.kind == "step_started":
            started.append(event)

    workcell.subscribe(note_start)
    workcell.start_execution(library, plan.steps, HOUSE.goal_texts)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nudge-runs", type=int, default=20)
    parser.add_argument("--move-runs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)

    workcell = Workcell("task1")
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
    solve_task(workcell, library, HOUSE.scene, HOUSE.goal_texts, [], house_seconds)
    rng = np.random.default_rng(args.seed)
    nudged = [fault_run(workcell, library, "nudge", rng) for _ in range(args.nudge_runs)]
    moved = [fault_run(workcell, library, "move", rng) for _ in range(args.move_runs)]
    runs = nudged + moved
    figures = {
        "bench": "e2e",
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
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
