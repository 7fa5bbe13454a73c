"""Keyframe teaching benchmark: one taught move per gripper, replayed on random placements.

In one workcell, a move is taught once per gripper by a scripted demonstration through
the demo API (claw: a CUBE from C to M; suction: a BASE from C to B), then replayed on
``--trials`` seeded random start poses (a marked position the arm reaches, up to 2.5 cm
off its centre, any yaw) onto another marked position the arm reaches. Success: the
replay reports done (the camera saw the block on the target), and by ground truth the
block ends within 2 cm of the position's centre, resting on the table, upright (tilt
< 10 degrees). Prints one JSON line.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import statistics
import time

import numpy as np

from iropro_drake.knowledge.blocks import block_dims
from iropro_drake.planning.study import STUDY_REACH
from iropro_drake.positions import marked_positions
from iropro_drake.robots import robot
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell.scripted import demonstrate_pick_and_place
from iropro_drake.workcell.workcell import Workcell
from iropro_drake.world import Pose

# gripper: (block type, scene with the block on C, taught target); the arm is the
# default robot's arm carrying that gripper
SETUPS = {
    "claw": ("cube", "task4", "posm"),
    "suction": ("base", "task1", "posb"),
}
BLOCK = {"cube": "cube1", "base": "base1"}
JITTER_M = 0.025
SUCCESS_DISTANCE_M = 0.02
UPRIGHT_TILT_DEG = 10.0
TABLE_Z = 0.78


def tilt_deg(pose: Pose) -> float:
    return float(np.degrees(np.arccos(np.clip(pose.rotation()[2, 2], -1.0, 1.0))))


def sample_trial(rng, positions: dict[str, tuple[float, float]]):
    """(start position, target position, x, y, yaw) for one trial."""
    names = sorted(positions)
    start, target = rng.choice(names, size=2, replace=False)
    x, y = np.add(positions[start], rng.uniform(-JITTER_M, JITTER_M, 2))
    return str(start), str(target), float(x), float(y), float(rng.uniform(-np.pi, np.pi))


def run_gripper(workcell, gripper: str, trials: int, rng) -> dict:
    kind, scene, taught_to = SETUPS[gripper]
    arm = robot().arm_with(gripper)
    block = BLOCK[kind]
    workcell.reset(scene)
    if kind != "base":  # task 4's scene has a BASE on M too: take it away
        workcell.remove("base1")
    taught = demonstrate_pick_and_place(workcell, arm, block, taught_to)
    library = ActionLibrary(actions=(taught,))
    positions = {p.landmark: p.xy for p in marked_positions() if p.landmark in STUDY_REACH[arm]}
    successes, errors, walls, sims, failures = 0, [], [], [], []
    for trial in range(trials):
        workcell.reset(scene)
        if kind != "base":
            workcell.remove("base1")
        start, target, x, y, yaw = sample_trial(rng, positions)
        height = block_dims(kind)[2]
        workcell.place(block, Pose.from_xyz_rpy((x, y, TABLE_Z + height / 2), (0, 0, yaw)))
        workcell.advance(0.3)
        outcome = workcell.replay(library, taught.name, {"from": start, "to": target})
        final = workcell.true_pose(block)
        goal = (*positions[target], TABLE_Z + height / 2)
        error = float(np.linalg.norm(np.subtract(final.xyz, goal)))
        ok = outcome.ok and error < SUCCESS_DISTANCE_M and tilt_deg(final) < UPRIGHT_TILT_DEG
        successes += ok
        errors.append(error)
        if outcome.ok:
            walls.append(outcome.wall_seconds)
            sims.append(outcome.sim_seconds)
        if not ok:
            failures.append({"trial": trial, "status": outcome.status,
                             "reason": outcome.reason, "error_m": round(error, 4),
                             "start": [round(v, 3) for v in (x, y, yaw)], "target": target})
        logging.info("%s trial %d: %s error %.4f m", gripper, trial, outcome.status, error)
    return {
        "block": kind,
        "trials": trials,
        "success_rate": successes / trials if trials else None,
        "error_mm_median": round(1000 * statistics.median(errors), 1) if errors else None,
        "error_mm_max": round(1000 * max(errors), 1) if errors else None,
        "mean_replay_sim_s": round(statistics.fmean(sims), 2) if sims else None,
        "mean_replay_wall_s": round(statistics.fmean(walls), 2) if walls else None,
        "failures": failures,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--grippers", nargs="+", default=list(SETUPS), choices=list(SETUPS))
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    started = time.perf_counter()
    workcell = Workcell("task1")
    rng = np.random.default_rng(args.seed)
    results = {g: run_gripper(workcell, g, args.trials, rng) for g in args.grippers}
    print(json.dumps({
        "bench": "pbd",
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "seed": args.seed,
        "grippers": results,
        "total_wall_s": round(time.perf_counter() - started, 1),
    }))


if __name__ == "__main__":
    main()
