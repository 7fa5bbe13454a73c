"""Keyframe teaching benchmark: one taught move per gripper, replayed on random placements.

For each gripper a move is taught once by a scripted demo (claw: CUBE from C to M;
suction: BASE from A to B), then replayed on ``--trials`` seeded random start poses
(x, y, yaw) and goal positions across the table the arm reaches. Success: the block ends
within 2 cm of the goal (centre, resting on the table) and upright (tilt < 10°).
Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import statistics
import time

import numpy as np

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.blocks import OBJECT_DIMS
from iropro_drake.station.scenario import load_scenario, table_top_z
from iropro_drake.teaching.demo import Demonstration
from iropro_drake.teaching.rig import ReplayRig, position_landmark
from iropro_drake.teaching.scripted import scene_with, teach_pick_and_place
from iropro_drake.world import Landmark, Pose

# gripper: (arm, block type, taught from, taught to, reachable x range, y range)
SETUPS = {
    "claw": ("left", "cube", "C", "M", (0.60, 0.78), (-0.06, 0.28)),
    "suction": ("right", "base", "A", "B", (0.60, 0.78), (-0.36, 0.04)),
}
MIN_SEPARATION_M = 0.13
SUCCESS_DISTANCE_M = 0.02
UPRIGHT_TILT_DEG = 10.0


def sample_placement(rng, x_range, y_range):
    """Start (x, y, yaw) and goal (x, y) at least MIN_SEPARATION_M apart."""
    while True:
        start = rng.uniform(*x_range), rng.uniform(*y_range)
        goal = rng.uniform(*x_range), rng.uniform(*y_range)
        if np.hypot(start[0] - goal[0], start[1] - goal[1]) >= MIN_SEPARATION_M:
            return (*start, rng.uniform(-np.pi / 2, np.pi / 2)), goal


def tilt_deg(pose: Pose) -> float:
    return float(np.degrees(np.arccos(np.clip(pose.rotation()[2, 2], -1.0, 1.0))))


def run_gripper(gripper: str, trials: int, seed: int) -> dict:
    arm, kind, start, goal, x_range, y_range = SETUPS[gripper]
    defaults = load_scenario(DIAGRAMS_DIR / "task8.yaml")
    start_xy = position_landmark(defaults, start).pose.xyz[:2]
    scene = scene_with(defaults, [("b1", kind, *start_xy, 0.0)])
    program = teach_pick_and_place(Demonstration(scene), arm, "b1",
                                   position_landmark(scene, goal))
    object_role = next(r.name for r in program.roles if r.type == kind)
    goal_role = next(r.name for r in program.roles if r.taught_on == f"pos{goal.lower()}")
    rig = ReplayRig(scene)
    table_z = table_top_z(scene)
    rng = np.random.default_rng(seed)
    successes, sim_times, wall_times, ik_times, failures = 0, [], [], [], []
    plan_times, errors = [], []
    for trial in range(trials):
        (x, y, yaw), (gx, gy) = sample_placement(rng, x_range, y_range)
        z = table_z + OBJECT_DIMS[kind][2] / 2
        rig.reset({"b1": Pose.from_xyz_rpy((x, y, z), (0.0, 0.0, yaw))})
        block = next(lm for lm in rig.landmarks() if lm.name == "b1")
        target = Landmark(name="posgoal", type="position", pose=Pose(xyz=(gx, gy, table_z)),
                          dims=(0.05, 0.05, 0.001))
        result = rig.run(program, {object_role: block, goal_role: target})
        plan = rig.sources[arm].last_plan
        ik_times.extend(plan.ik_seconds)
        plan_times.append(plan.seconds)
        final = next(lm for lm in rig.landmarks() if lm.name == "b1").pose
        error = float(np.linalg.norm(np.subtract(final.xyz, (gx, gy, z))))
        ok = result.done and error < SUCCESS_DISTANCE_M and tilt_deg(final) < UPRIGHT_TILT_DEG
        successes += ok
        errors.append(error)
        if result.done:
            sim_times.append(result.sim_seconds)
            wall_times.append(result.wall_seconds)
        if not ok:
            failures.append({"trial": trial, "status": result.status,
                             "error_m": round(error, 4), "tilt_deg": round(tilt_deg(final), 1),
                             "start": [round(v, 3) for v in (x, y, yaw)],
                             "goal": [round(gx, 3), round(gy, 3)]})
        logging.info("%s trial %d: %s error %.4f m", gripper, trial, result.status, error)
    return {
        "block": kind,
        "trials": trials,
        "success_rate": successes / trials,
        "mean_execution_sim_s": round(statistics.fmean(sim_times), 2) if sim_times else None,
        "mean_wall_s_per_execution": round(statistics.fmean(wall_times), 2)
        if wall_times else None,
        "error_mm_median": round(1000 * statistics.median(errors), 1),
        "error_mm_max": round(1000 * max(errors), 1),
        "ik_ms_per_keyframe_median": _ms(statistics.median, ik_times),
        "ik_ms_per_keyframe_mean": _ms(statistics.fmean, ik_times),
        "plan_ms_per_execution_median": _ms(statistics.median, plan_times),
        "failures": failures,
    }


def _ms(statistic, seconds: list[float]) -> float | None:
    return round(1000 * statistic(seconds), 2) if seconds else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grippers", nargs="+", default=list(SETUPS), choices=list(SETUPS))
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    started = time.perf_counter()
    results = {g: run_gripper(g, args.trials, args.seed) for g in args.grippers}
    print(json.dumps({
        "bench": "pbd",
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "seed": args.seed,
        "grippers": results,
        "total_wall_s": round(time.perf_counter() - started, 1),
    }))


if __name__ == "__main__":
    main()
