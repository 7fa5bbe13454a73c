"""How a run ended, in one of a few kinds, and the record kept of it (no Drake)."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path

from iropro_drake.workcell.states import FailureKind

RUNS_FILE = "runs.jsonl"


class RunKind(StrEnum):
    GOAL_SEEN = "goal_seen"  # executed, and the camera sees the goal at the end
    FAILED = "failed"  # execution failed (the reason says why) or ended off the goal
    UNSOLVABLE = "unsolvable"  # refused: no plan from what the camera saw
    OUT_OF_REACH = "out_of_reach"  # a block or landmark the arms cannot get to
    ERROR = "error"  # the run itself broke (a bug, not the robot)


REACH_WORDS = ("cannot reach", "out of reach", "no IK solution")


def classify(*, planned: bool, status: str | None, reason: str | None,
             goal_seen: bool, failure: str | None = None) -> RunKind:
    """The kind of a run from the plan's verdict, the execution's status (``done failed
    stopped``) and typed failure kind, and the reason's words (a refusal says whether an
    arm's reach was what lacked only in words); the one place that reads them. An
    execution's typed failure is believed over its words: a grasp that held nothing
    (``grasp_missed``) is a failure, whatever its sentence says of reaching."""
    said_reach = any(w in (reason or "") for w in REACH_WORDS)
    if not planned:
        reach = failure == FailureKind.UNREACHABLE or said_reach
        return RunKind.OUT_OF_REACH if reach else RunKind.UNSOLVABLE
    if status == "done" and goal_seen:
        return RunKind.GOAL_SEEN
    reach = failure == FailureKind.UNREACHABLE if failure is not None else said_reach
    return RunKind.OUT_OF_REACH if reach else RunKind.FAILED


def append_record(out: Path, record: dict) -> None:
    """Add a finished run to ``out/runs.jsonl`` at once (an interrupt keeps it)."""
    with (out / RUNS_FILE).open("a") as stream:
        stream.write(json.dumps(record, sort_keys=True) + "\n")
        stream.flush()


def load_records(out: Path) -> dict[str, dict]:
    """The runs already finished in ``out`` (run id -> record); a line cut short by an
    interrupt is dropped."""
    path = out / RUNS_FILE
    records: dict[str, dict] = {}
    if not path.is_file():
        return records
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        records[record["run_id"]] = record
    return records
