"""``iropro eval`` end to end: 6 runs of task 8 on 2 local Ray workers inside a network
namespace with only loopback (Ray registers 127.0.0.1 and nothing else), the report
files, resuming with the same --out (more runs asked for), and the replay of one run
ending as recorded."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from iropro_drake.cli import main
from iropro_drake.evaluation.loopback import loopback_command
from iropro_drake.evaluation.tables import run_seed

SEED = 12  # with --anywhere 0.5: two of the six tables have every block on a position
RUNS = 6
PNG = b"\x89PNG"


def eval_command(actions, out, runs=RUNS) -> list[str]:
    return loopback_command([
        sys.executable, "-m", "iropro_drake.cli", "eval", str(actions), "--tasks", "8",
        "--runs", str(runs), "--seed", str(SEED), "--faults", "none", "--anywhere", "0.5",
        "--workers", "2",
        "--out", str(out), "--require-loopback", "--no-progress"])


# The study (the actions it taught) comes first when no earlier test made it.
@pytest.mark.timeout(1800)
def test_six_runs_on_two_loopback_workers_report_and_replay(study, tmp_path, capsys):
    _, library, _, _ = study
    actions, out = tmp_path / "actions.json", tmp_path / "eval"
    actions.write_text(library.to_json())
    # Four runs first, then the same --out asked for six: the four are kept, two more run.
    for runs in (RUNS - 2, RUNS):
        done = subprocess.run(eval_command(actions, out, runs), capture_output=True,
                              text=True, timeout=1200)
        assert done.returncode == 0, done.stderr[-3000:]

    report = json.loads((out / "report.json").read_text())
    assert report["ray"]["nodes"] == ["127.0.0.1"]
    assert report["ray"]["workers"] == 2 and report["ray"]["runs_this_time"] == 2
    assert report["resumed_runs"] == RUNS - 2
    assert report["runs"] == RUNS and sum(report["by_kind"].values()) == RUNS
    assert "error" not in report["by_kind"], (out / "runs.jsonl").read_text()
    low, high = report["ci95"]
    assert low <= report["success_rate"] <= high
    assert (out / report["heat_maps"]["8"]).read_bytes().startswith(PNG)
    page = (out / "report.html").read_text()
    assert "heatmap-task8.png" in page and f"{RUNS} runs" in page
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted(r["seed"] for r in records) == sorted(run_seed(SEED, i) for i in range(RUNS))
    for run in report["worst"]:
        record = next(r for r in records if r["run_id"] == run)
        if "image" in record:
            assert (out / f"worst-{run}.png").read_bytes().startswith(PNG)

    assert len((out / "runs.jsonl").read_text().splitlines()) == RUNS

    # Replay the run with the longest plan (most to go wrong), in this process.
    chosen = max(records, key=lambda r: (len(r.get("plan", [])), r["run_id"]))
    capsys.readouterr()
    code = main(["eval", "--replay", str(out), chosen["run_id"], "--no-meshcat"])
    replayed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert replayed["recorded"] == chosen["kind"]
    assert (code, replayed["same"], replayed["replayed"]) == (0, True, chosen["kind"])
    assert replayed["plan"] == chosen["plan"]
