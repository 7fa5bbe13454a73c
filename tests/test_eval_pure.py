"""The evaluation's pure parts: seeds, the table randomizer, outcome kinds, report maths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from iropro_drake.evaluation.engine import EvalTask, EvalWorker
from iropro_drake.evaluation.loopback import loopback_command, only_loopback
from iropro_drake.evaluation.outcomes import RunKind, append_record, classify, load_records
from iropro_drake.evaluation.progress import progress_line
from iropro_drake.evaluation.report import heat_counts, summarize, wilson_interval, worst_runs
from iropro_drake.evaluation.runner import stack_shifts
from iropro_drake.evaluation.tables import (
    MIN_GAP_M,
    make_run,
    randomize_table,
    run_seed,
    working_area,
)
from iropro_drake.planning.study import study_tasks
from iropro_drake.positions import marked_positions
from iropro_drake.teaching.library import ActionLibrary

HOUSE = study_tasks()[7]
STACKS = {"8": HOUSE.stacks}
FAULTS = ("none", "nudge")


def test_run_seeds_are_distinct_and_depend_only_on_seed_and_index():
    seeds = [run_seed(1, i) for i in range(500)]
    assert len(set(seeds)) == 500
    assert run_seed(1, 7) == run_seed(1, 7) != run_seed(2, 7)


def test_a_run_is_made_again_alone_from_its_index():
    first = [make_run(3, i, ["8"], FAULTS, STACKS) for i in range(10)]
    assert make_run(3, 6, ["8"], FAULTS, STACKS) == first[6]
    assert len({r.placements for r in first}) == 10  # every table differs


def test_tables_keep_blocks_apart_in_the_working_area_and_turned_within_bounds():
    (x0, x1), (y0, y1) = working_area()
    landmarks = {p.landmark: p.xy for p in marked_positions()}
    ons = 0
    for i in range(300):
        table = randomize_table(HOUSE.stacks, np.random.default_rng(i), yaw_rad=0.3,
                                jitter_m=0.01, anywhere_share=0.3)
        assert sorted(p.block for p in table) == ["base1", "cube1", "roof1"]
        for a in table:
            assert x0 <= a.xy[0] <= x1 and y0 <= a.xy[1] <= y1
            assert abs(a.yaw) <= 0.3
            if a.on is not None:
                ons += 1
                assert math.dist(a.xy, landmarks[a.on]) <= 0.0101
            for b in table:
                if a is not b:
                    assert math.dist(a.xy, b.xy) >= MIN_GAP_M - 1e-3
    share_on = ons / 900
    assert 0.55 < share_on < 0.85  # about 70 % on positions, the rest anywhere


def test_all_on_positions_when_nothing_goes_anywhere():
    table = randomize_table(HOUSE.stacks, np.random.default_rng(0), anywhere_share=0.0)
    assert all(p.on for p in table) and len({p.on for p in table}) == 3


@pytest.mark.parametrize(("planned", "status", "reason", "seen", "kind"), [
    (True, "done", None, True, RunKind.GOAL_SEEN),
    (True, "done", None, False, RunKind.FAILED),
    (True, "failed", "cube1 is not where it should be", False, RunKind.FAILED),
    (True, "failed", "the claw cannot reach posa", False, RunKind.OUT_OF_REACH),
    (False, None, "no plan reaches the goal from what the camera sees", False,
     RunKind.UNSOLVABLE),
    (False, None, "the claw cannot reach position A", False, RunKind.OUT_OF_REACH),
])
def test_outcome_kinds(planned, status, reason, seen, kind):
    assert classify(planned=planned, status=status, reason=reason, goal_seen=seen) is kind


def test_the_typed_failure_kind_says_out_of_reach_whatever_the_words():
    from iropro_drake.workcell.states import FailureKind

    kind = classify(planned=True, status="failed", reason="no motion found", goal_seen=False,
                    failure=str(FailureKind.UNREACHABLE))
    assert kind is RunKind.OUT_OF_REACH


def test_a_grasp_that_held_nothing_is_a_failure_not_out_of_reach():
    from iropro_drake.workcell.states import FailureKind

    reason = ("(claw_move roof1 posc cube1): the left arm cannot do it: the claw closed on "
              "nothing: ROOF1 is 3 cm to the left of the fingers (gave up; out of reach?)")
    kind = classify(planned=True, status="failed", reason=reason, goal_seen=False,
                    failure=str(FailureKind.GRASP_MISSED))
    assert kind is RunKind.FAILED


def test_wilson_interval_matches_the_textbook_and_stays_in_0_1():
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-3) and high == pytest.approx(0.9433, abs=1e-3)
    assert wilson_interval(0, 10)[0] == pytest.approx(0.0, abs=1e-12)
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 10)[1] == pytest.approx(0.2775, abs=1e-3)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def _record(i, kind, xy=(0.656, -0.33), wall=1.0, fault="none"):
    return {"run_id": f"run{i:05d}", "task": "8", "kind": str(kind), "seed": i,
            "fault": fault, "reason": None if kind == RunKind.GOAL_SEEN else f"why {i}",
            "wall_seconds": wall, "placements": [{"block": "base1", "xy": list(xy)}]}


def test_summary_counts_kinds_and_puts_the_worst_first():
    records = [_record(0, RunKind.GOAL_SEEN), _record(1, RunKind.UNSOLVABLE),
               _record(2, RunKind.FAILED, wall=5.0), _record(3, RunKind.FAILED, wall=9.0),
               _record(4, RunKind.GOAL_SEEN, fault="nudge")]
    summary = summarize(records)
    assert summary["runs"] == 5 and summary["goal_seen"] == 2
    assert summary["success_rate"] == 0.4
    assert summary["by_kind"] == {"failed": 2, "goal_seen": 2, "unsolvable": 1}
    assert summary["by_fault"]["nudge"]["goal_seen"] == 1
    assert [r["run_id"] for r in worst_runs(records)] == ["run00003", "run00002", "run00001"]


def test_heat_counts_put_failed_and_successful_blocks_in_their_cells():
    records = [_record(0, RunKind.GOAL_SEEN, xy=(0.656, -0.33)),
               _record(1, RunKind.FAILED, xy=(0.656, 0.25)),
               _record(2, RunKind.FAILED, xy=(0.656, 0.25))]
    failed = heat_counts(records, "8", succeeded=False)
    ok = heat_counts(records, "8", succeeded=True)
    assert failed.sum() == 2 and ok.sum() == 1 and failed.max() == 2
    assert np.argmax(failed) != np.argmax(ok)


def test_records_survive_a_line_cut_short(tmp_path):
    append_record(tmp_path, _record(0, RunKind.GOAL_SEEN))
    append_record(tmp_path, _record(1, RunKind.FAILED))
    with (tmp_path / "runs.jsonl").open("a") as stream:
        stream.write('{"run_id": "run00002", "ki')
    assert sorted(load_records(tmp_path)) == ["run00000", "run00001"]


def test_progress_line_says_rate_and_time_left():
    line = progress_line(3, 6, 2, 60.0)
    assert "3/6 runs" in line and "2 goal seen" in line and "3.0 runs/min" in line
    assert "1m00s left" in line
    assert "? left" in progress_line(0, 6, 0, 0.0)


def test_loopback_wrapper_and_check():
    command = loopback_command(["iropro", "eval"])
    assert command[:2] == ["unshare", "--net"] and command[-2:] == ["iropro", "eval"]
    assert only_loopback(["127.0.0.1"]) and not only_loopback(["127.0.0.1", "10.0.0.2"])
    assert not only_loopback([])


def test_a_crowded_table_shifts_each_stack_as_a_whole():
    # Issue 19: the crowd bench shifted ROOF2 1.6 cm apart from the BASE1 it lies across
    # (each block on its own) and it fell off before the arm moved: a stack moves together.
    stacks = study_tasks()[4].stacks  # task 5: ROOF2 across BASE1 on M
    rng = np.random.default_rng(1)
    tables = [stack_shifts(stacks, rng, 0.01) for _ in range(50)]
    assert all(set(t) == {b for blocks in stacks.values() for b in blocks} for t in tables)
    assert all(t["roof2"] == t["base1"] for t in tables)
    assert all(max(map(abs, xy)) <= 0.01 for t in tables for xy in t.values())
    assert len({t["cube1"] for t in tables} | {t["cube2"] for t in tables}) == 100


def test_a_broken_run_is_recorded_and_the_next_run_gets_a_new_workcell(monkeypatch):
    """A run that raised may leave its Workcell mid-execution, refusing every later table
    ("stop the execution before changing the scene": 167 of 200 runs lost on a worker)."""
    import iropro_drake.evaluation.runner as runner
    import iropro_drake.workcell.workcell as workcell_module

    built = []

    class FakeWorkcell:
        def __init__(self, scene, sensor):
            built.append(self)

    def run_once(workcell, library, spec, task, out):
        if len(built) == 1:
            raise ValueError("broken inside the simulation")
        return {**spec.as_dict(), "kind": str(RunKind.GOAL_SEEN), "on": built.index(workcell)}

    monkeypatch.setattr(workcell_module, "Workcell", FakeWorkcell)
    monkeypatch.setattr(runner, "run_once", run_once)
    tasks = {"8": EvalTask("8", HOUSE.scene, HOUSE.stacks, HOUSE.goal_texts)}
    worker = EvalWorker(ActionLibrary().to_json(), tasks, None)
    specs = [make_run(1, k, ["8"], FAULTS, STACKS) for k in range(2)]
    broken, after = worker.run(specs[0]), worker.run(specs[1])
    assert broken["kind"] == str(RunKind.ERROR)
    assert broken["reason"] == "ValueError: broken inside the simulation"
    assert after["kind"] == str(RunKind.GOAL_SEEN) and after["on"] == 1 and len(built) == 2
