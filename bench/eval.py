"""Evaluation at scale: ``iropro eval`` on task 8 with nudges, 1 worker then 2, same seeds.

Each evaluation runs inside a network namespace with only loopback (as root), asserts
that Ray registered only 127.0.0.1, and uses its own temp dirs. Reports runs per minute
(after Ray and the workers' Workcells are up), whether the same seeds gave the same
outcomes, Ray's overhead per run against the run's own time, and the paper estimate of
10,000 runs on 64 cores from the measured per-run cost. Prints one JSON line.

Usage: python bench/eval.py [--actions ACTIONS.json] [--runs N] [--workers 1,2]
(without --actions the taught actions come from ``iropro study 8 --save-actions``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

from iropro_drake.evaluation.loopback import loopback_command

CLUSTER_CORES = 64
CLUSTER_RUNS = 10_000


def taught_actions(folder: Path) -> Path:
    path = folder / "actions.json"
    subprocess.run([sys.executable, "-m", "iropro_drake.cli", "study", "8",
                    "--save-actions", str(path)], check=True, capture_output=True)
    return path


def evaluate(actions: Path, out: Path, runs: int, workers: int, seed: int) -> dict:
    command = loopback_command([
        sys.executable, "-m", "iropro_drake.cli", "eval", str(actions), "--tasks", "8",
        "--runs", str(runs), "--seed", str(seed), "--faults", "nudge", "--anywhere", "0",
        "--workers", str(workers), "--out", str(out), "--require-loopback", "--no-progress"])
    subprocess.run(command, check=True, capture_output=True, timeout=7200)
    report = json.loads((out / "report.json").read_text())
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    running = report["elapsed_seconds"] - report["ray"]["start_seconds"]
    mean_run = report["run_wall_seconds"]["mean"]
    overhead = report["ray"]["overhead_per_run_seconds"]
    return {"workers": workers, "nodes": report["ray"]["nodes"],
            "start_s": report["ray"]["start_seconds"], "running_s": round(running, 1),
            "runs_per_minute": round(60.0 * runs / running, 2),
            "mean_run_wall_s": mean_run, "ray_overhead_per_run_s": overhead,
            "ray_overhead_share": round(overhead / mean_run, 4) if mean_run else None,
            "success_rate": report["success_rate"], "by_kind": report["by_kind"],
            "kinds": {r["run_id"]: r["kind"] for r in records},
            "plans": {r["run_id"]: r.get("plan") for r in records}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", type=Path)
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--workers", default="1,2")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--keep", type=Path, help="write the evaluations under this folder")
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="iropro-bench-eval-") as temp:
        root = args.keep or Path(temp)
        actions = args.actions or taught_actions(Path(temp))
        results = [evaluate(actions, root / f"workers{k}", args.runs, int(k), args.seed)
                   for k in args.workers.split(",")]
    first = results[0]
    same = all(r["kinds"] == first["kinds"] and r["plans"] == first["plans"] for r in results)
    per_run = first["mean_run_wall_s"]
    figures = {
        "bench": "eval", "machine": f"{platform.machine()}, {os.cpu_count()} cpus",
        "load_before": [round(v, 2) for v in load_before],
        "load_after": [round(v, 2) for v in os.getloadavg()], "runs": args.runs,
        "same_seeds_same_outcomes": same,
        "speedup": (round(results[-1]["runs_per_minute"] / first["runs_per_minute"], 2)
                    if len(results) > 1 else None),
        "estimate_10000_runs_64_cores_h": round(CLUSTER_RUNS * per_run / CLUSTER_CORES / 3600,
                                                2),
        "results": [{k: v for k, v in r.items() if k not in ("kinds", "plans")}
                    for r in results]}
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
