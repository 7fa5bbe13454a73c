"""``iropro eval`` end to end, with one Ray start: 6 runs of task 8 seen through the
Kinect-like camera, on 2 local Ray workers inside a network namespace with only
loopback (Ray registers 127.0.0.1 and nothing else). The evaluation resumes one that
an interruption left with two runs finished (made here, in this process, as a worker
makes them); then the report files, and the replay of the run with the longest plan
ending as recorded."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from iropro_drake.cli import build_parser, main
from iropro_drake.evaluation.loopback import loopback_command
from iropro_drake.evaluation.tables import run_seed

# With --anywhere 0.5, seed 1900: run 4 has every block on a position (a 2-step plan, the
# one run that moves); the others have the cube or the roof 10 cm or more off every
# position (refused at once: nothing to pick it from).
SEED = 1900
RUNS = 6
EARLIER = 2  # runs an earlier, interrupted evaluation finished
PNG = b"\x89PNG"


def eval_argv(actions, out, runs=RUNS) -> list[str]:
    return ["eval", str(actions), "--tasks", "8", "--runs", str(runs), "--seed", str(SEED),
            "--faults", "none", "--anywhere", "0.5", "--sensor", "kinect", "--workers", "2",
            "--out", str(out), "--require-loopback", "--no-progress"]


def interrupted_evaluation(actions, out) -> list[str]:
    """``out`` as an evaluation interrupted after its first runs: its settings, and the
    records of runs 0 and 1 made by ``run_once`` on a Workcell with the same camera (the
    lines of runs.jsonl)."""
    from iropro_drake.evaluation.cli import eval_tasks, prepare_out, settings, specs_for
    from iropro_drake.evaluation.outcomes import append_record
    from iropro_drake.evaluation.runner import run_once
    from iropro_drake.teaching.library import ActionLibrary
    from iropro_drake.workcell.diagram import SENSOR_NOISE
    from iropro_drake.workcell.workcell import Workcell

    config, library_json = settings(build_parser().parse_args(eval_argv(actions, out)))
    prepare_out(out, config, library_json)
    cell = Workcell("task8", sensor="kinect")
    # The perception sees the camera's depth through the noise, not as rendered.
    def depth(system, port: str, inward: bool = False) -> np.ndarray:
        ports = system.GetInputPort if inward else system.GetOutputPort
        return np.asarray(ports(port).Eval(system.GetMyContextFromRoot(cell.context)).data)

    perception = cell.diagram.GetSubsystemByName("perception")
    seen = depth(perception, "depth_image", inward=True)
    assert np.array_equal(seen, depth(cell.diagram.GetSubsystemByName(SENSOR_NOISE),
                                      "depth_image"))
    assert not np.array_equal(seen, depth(cell.station, "camera.depth_image"))

    library, task = ActionLibrary.from_json(library_json), eval_tasks(config)["8"]
    for spec in specs_for(config, EARLIER):
        append_record(out, run_once(cell, library, spec, task, out))
    return (out / "runs.jsonl").read_text().splitlines()


# The study (the actions it taught) comes first when no earlier test made it.
@pytest.mark.timeout(1800)
def test_six_runs_on_two_loopback_workers_resume_report_and_replay(study, tmp_path, capsys):
    _, library, _, _ = study
    actions, out = tmp_path / "actions.json", tmp_path / "eval"
    actions.write_text(library.to_json())
    earlier = interrupted_evaluation(actions, out)

    command = loopback_command([sys.executable, "-m", "iropro_drake.cli",
                                *eval_argv(actions, out)])
    done = subprocess.run(command, capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr[-3000:]

    report = json.loads((out / "report.json").read_text())
    assert report["ray"]["nodes"] == ["127.0.0.1"]
    # Resumed: the two finished runs kept as they were, only the four others ran.
    assert report["ray"]["workers"] == 2 and report["ray"]["runs_this_time"] == RUNS - EARLIER
    assert report["resumed_runs"] == EARLIER
    lines = (out / "runs.jsonl").read_text().splitlines()
    assert lines[:EARLIER] == earlier and len(lines) == RUNS
    assert report["runs"] == RUNS and sum(report["by_kind"].values()) == RUNS
    assert "error" not in report["by_kind"], (out / "runs.jsonl").read_text()
    assert report["sensor"] == "kinect"
    low, high = report["ci95"]
    assert low <= report["success_rate"] <= high
    assert (out / report["heat_maps"]["8"]).read_bytes().startswith(PNG)
    page = (out / "report.html").read_text()
    assert "heatmap-task8.png" in page and f"{RUNS} runs" in page and "kinect" in page
    records = [json.loads(line) for line in lines]
    assert sorted(r["seed"] for r in records) == sorted(run_seed(SEED, i) for i in range(RUNS))
    for run in report["worst"]:
        record = next(r for r in records if r["run_id"] == run)
        if "image" in record:
            assert (out / f"worst-{run}.png").read_bytes().startswith(PNG)

    # Replay the run with the longest plan (most to go wrong), made by a Ray worker.
    chosen = max(records[EARLIER:], key=lambda r: (len(r.get("plan", [])), r["run_id"]))
    assert chosen["plan"], "no run executed a plan: nothing physical to replay"
    capsys.readouterr()
    code = main(["eval", "--replay", str(out), chosen["run_id"], "--no-meshcat"])
    replayed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert replayed["recorded"] == chosen["kind"]
    assert (code, replayed["same"], replayed["replayed"]) == (0, True, chosen["kind"])
    assert replayed["plan"] == chosen["plan"]
