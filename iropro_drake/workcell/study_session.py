"""The user study's tasks as one user's session in one workcell, end to end.

For each task in order: a demonstration is shown through the demo API where the task
teaches one (no action model written by hand), the task's edits are made through the
action library's edit API, then the task's scene is set up, perceived, planned from,
executed with verification, and the goal checked in what the camera sees at the end.
The Tower of Hanoi (three discs) follows task 8 with its final domain.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from iropro_drake.planning.study import (
    HANOI_GOALS,
    HANOI_MOVES,
    StudyTask,
    hanoi_types,
    study_tasks,
)
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell.execution import goals_met, parse_goals
from iropro_drake.workcell.scripted import demonstrate_pick_and_place

HANOI = "hanoi"
TASK_IDS = (*(str(t.number) for t in study_tasks()), HANOI)


@dataclass(frozen=True)
class TaskResult:
    task: str  # "1" .. "8" or "hanoi"
    title: str
    ok: bool
    plan: tuple[str, ...] = ()
    expected_plan: bool = False
    reason: str | None = None
    replans: int = 0
    steps_first_time: int = 0
    seconds: dict[str, float] = field(default_factory=dict)  # teach perceive plan execute

    def as_dict(self) -> dict:
        return {"task": self.task, "title": self.title, "ok": self.ok, "plan": list(self.plan),
                "expected_plan": self.expected_plan, "reason": self.reason,
                "replans": self.replans, "steps_first_time": self.steps_first_time,
                "seconds": {k: round(v, 3) for k, v in self.seconds.items()}}


def teach_and_edit(workcell, task: StudyTask, library: ActionLibrary,
                   seconds: dict[str, float]) -> ActionLibrary:
    """What the user does in ``task`` before planning: demonstrate, then edit."""
    if task.teach is not None:
        started = time.perf_counter()
        workcell.reset(task.scene)
        demo = task.teach
        taught = demonstrate_pick_and_place(workcell, demo.arm, demo.block, demo.target,
                                            name=demo.action)
        library = library.with_action(taught)
        seconds["teach"] = time.perf_counter() - started
    for edit in task.edits:
        library = edit.apply(library)
    return library


def solve_task(workcell, library: ActionLibrary, scene: str, goals: Iterable[str],
               expected: Iterable[tuple[str, ...]], seconds: dict[str, float]):
    """Set up ``scene``, perceive, plan, execute; returns (ok, plan, expected?, reason,
    outcome)."""
    goals = tuple(goals)
    workcell.reset(scene)
    started = time.perf_counter()
    world = workcell.perceive()
    seconds["perceive"] = time.perf_counter() - started
    result = workcell.plan(library, goals, world=world)
    seconds["plan"] = result.seconds
    plan = tuple(s.to_pddl() for s in result.steps)
    if not result.ok:
        return False, plan, False, result.reason, None
    expected_plan = plan in {tuple(expected_plan) for expected_plan in expected}
    started = time.perf_counter()
    outcome = workcell.execute(library, result.steps, goals)
    seconds["execute"] = time.perf_counter() - started
    seen = workcell.perceive()
    reached = goals_met(parse_goals(goals), seen)
    reason = outcome.reason if not outcome.ok else (None if reached else "goal not seen")
    return outcome.ok and reached, plan, expected_plan, reason, outcome


def run_study(workcell, selected: Iterable[str] | None = None, *,
              on_result: Callable[[TaskResult], None] | None = None):
    """Run the study on the workcell's robot (all tasks, or ``selected`` ids, with every
    earlier task's teaching and edits); returns the results and the taught library."""
    wanted = set(selected or TASK_IDS)
    library = ActionLibrary()
    results = []
    for task in study_tasks(workcell.robot):
        seconds: dict[str, float] = {}
        library = teach_and_edit(workcell, task, library, seconds)
        if str(task.number) not in wanted:
            continue
        expected = [tuple(s.to_pddl() for s in plan) for plan in task.plans]
        ok, plan, is_expected, reason, outcome = solve_task(
            workcell, library, task.scene, task.goal_texts, expected, seconds)
        results.append(_result(str(task.number), task.title, ok and is_expected, plan,
                               is_expected, reason, outcome, seconds))
        if on_result:
            on_result(results[-1])
    if HANOI in wanted:
        library = library.add_types(hanoi_types())
        seconds = {}
        ok, plan, _, reason, outcome = solve_task(
            workcell, library, HANOI, tuple(g.to_pddl() for g in HANOI_GOALS), [], seconds)
        optimal = len(plan) == HANOI_MOVES
        results.append(_result(HANOI, "Tower of Hanoi, three discs", ok and optimal, plan,
                               optimal, reason, outcome, seconds))
        if on_result:
            on_result(results[-1])
    return results, library


def _result(task_id, title, ok, plan, expected, reason, outcome, seconds) -> TaskResult:
    if not expected and reason is None:
        reason = "the plan is not the expected one"
    replans = outcome.replans if outcome else 0
    first_time = 0
    if outcome is not None:
        verified = [e for e in outcome.events if e.kind in ("verified", "replanned")]
        for event in verified:
            if event.kind == "replanned":
                break
            first_time += 1
    return TaskResult(task_id, title, ok, plan, expected, reason, replans, first_time, seconds)
