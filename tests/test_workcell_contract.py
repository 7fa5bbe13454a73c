"""One contract, two workcells: the same cases run against the symbolic double of the web
tests (``web_fake.SymbolicWorkcell``, fast, every run) and the simulation (``Workcell``,
marked slow, the session's one workcell from ``conftest``), so the GUI meets the same
``WorkcellAPI`` whichever is behind it.

The cases: perceive; a demonstration with a gripper verb the gripper lacks (a user error
naming ``action``, nothing recorded, the demo goes on), a grasp on nothing (said, marked
on its step), saving poses and finishing (the
move is inferred); an unsolvable goal (no plan, why, exit code 3); executing a plan
(events, verified, seen done); stop; a second execution while one runs (refused on both)
and after it (taken); a block moved before its step (looked at twice, replanned, done);
a goal shown by hand (proposed, the table put back).
Each case sets task 1 up again (base1 on C); the simulated one's motions are one step.
"""

from __future__ import annotations

import pytest
from web_fake import SymbolicWorkcell

from iropro_drake.errors import UserInputError
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell import EventKind, FailureKind, OutcomeStatus
from iropro_drake.workcell.api import WorkcellAPI
from iropro_drake.workcell.scripted import demonstrate_pick_and_place
from iropro_drake.workcell.states import StepStatus, exit_code
from iropro_drake.world import Pose

MOVE_TO_M = "(move base1 posc posm)"
ON_M = ["(on base1 posm)"]


# The simulated cases use the session's workcell: in its xdist group (tests/conftest.py).
@pytest.fixture(scope="module", params=["symbolic", pytest.param(
    "simulated", marks=[pytest.mark.slow, pytest.mark.xdist_group("workcell")])])
def cell(request) -> WorkcellAPI:
    if request.param == "symbolic":
        return SymbolicWorkcell("task1")
    return request.getfixturevalue("workcell")  # the session's, shared with the others


@pytest.fixture(autouse=True)
def task1(cell):
    """Task 1's table before each case; nothing left running after it."""
    cell.reset("task1")
    yield
    if cell.busy:
        cell.stop()
    cell.cancel_demo()


@pytest.fixture(scope="module")
def taught(cell):
    """The suction arm shown moving base1 from C onto B (a scripted user)."""
    cell.reset("task1")
    return demonstrate_pick_and_place(cell, "right", "base1", "posb")


@pytest.fixture(scope="module")
def library(taught) -> ActionLibrary:
    return ActionLibrary(actions=(taught,))


def kinds(events) -> list[EventKind]:
    return [e.kind for e in events]


def in_order(wanted, seen) -> bool:
    remaining = iter(seen)
    return all(kind in remaining for kind in wanted)


def test_perceive_sees_the_positions_and_the_block_on_c(cell):
    world = cell.perceive()
    names = {lm.name for lm in world.landmarks}
    assert names == {"posa", "posb", "posc", "posm", "base1"}
    assert world.landmark("base1").type == "base"
    assert "(on base1 posc)" in {a.to_pddl() for a in world.atoms}
    assert cell.world.landmarks == world.landmarks and not cell.busy


def test_a_gripper_verb_the_gripper_lacks_is_a_user_error_and_the_demo_goes_on(cell):
    cell.start_demo("right")
    for verb in ("close", "grab"):
        with pytest.raises(UserInputError, match=r"^action: the suction does on or off"):
            cell.gripper(verb)
    assert cell.demo_steps() == ()  # nothing recorded
    saved = cell.save_pose()  # where the arm is
    assert [s.as_dict() for s in cell.demo_steps()] == [
        {"kind": "keyframe", "anchor": saved.anchor}]
    with pytest.raises(UserInputError, match="^landmark: no 'cube9' seen"):
        cell.move_above("cube9", 0.1)
    cell.gripper("on")
    assert [s.kind for s in cell.demo_steps()] == ["keyframe", "gripper"]
    cell.cancel_demo()
    assert cell.demo is None


def test_a_grasp_on_nothing_is_said_and_marked_on_its_step(cell):
    """The suction switched on 10 cm above BASE1: both say why in the same words."""
    cell.start_demo("right")
    cell.move_above("base1", 0.1)
    missed = cell.gripper("on")
    assert missed is not None and missed.startswith(
        "the suction cup sealed on nothing: BASE1 is "), missed
    assert missed.endswith(" cm below the cup"), missed
    assert [s.mark for s in cell.demo_steps()] == [missed]
    cell.cancel_demo()


def test_saved_poses_and_the_worlds_before_and_after_give_the_move(cell, taught):
    assert taught.signature() == "move(BASE, POSITION, POSITION)"
    assert [s.kind for s in taught.program.steps] == [
        "keyframe", "keyframe", "gripper", "keyframe", "keyframe", "keyframe", "gripper",
        "keyframe"]
    assert sorted(taught.program.role(r).taught_on for r in taught.roles.values()) == [
        "base1", "posb", "posc"]
    assert cell.demo is None


def test_an_unsolvable_goal_gets_no_plan_and_says_why(cell, library):
    result = cell.plan(library, ["(on base1 posa)", "(on base1 posc)"])
    assert not result.ok and not result.steps
    assert result.reason and result.hints and result.reason == result.hints[0].message
    assert result.failure is FailureKind.UNSOLVABLE and exit_code(result.failure) == 3
    assert "(:init" in result.problem_pddl
    unseen = cell.plan(library, ["(on cube9 posb)"])
    assert not unseen.ok and "cube9 is not on the table" in unseen.reason


def test_a_plan_is_executed_verified_and_seen_done(cell, library):
    result = cell.plan(library, ON_M)
    assert result.ok and [s.to_pddl() for s in result.steps] == [MOVE_TO_M]
    outcome = cell.execute(library, result.steps, ON_M)
    assert outcome.ok and outcome.status is OutcomeStatus.DONE, outcome.reason
    assert outcome.failure is None and exit_code(outcome.failure) == 0
    assert outcome.replans == 0 and outcome.steps == (MOVE_TO_M,)
    assert in_order([EventKind.STARTED, EventKind.STEP_STARTED, EventKind.STEP_DONE,
                     EventKind.VERIFIED, EventKind.DONE], kinds(outcome.events))
    assert outcome.sim_seconds > 0
    assert "(on base1 posm)" in {a.to_pddl() for a in cell.perceive().atoms}
    state = cell.execution
    assert not state.running and state.ok and state.status == ((1, StepStatus.VERIFIED),)
    assert state.as_dict()["status"] == {"1": "verified"}


def test_stop_ends_the_execution_stopped(cell, library):
    started = []
    cell.subscribe(started.append)
    try:
        cell.start_execution(library, [MOVE_TO_M], ON_M)
        while EventKind.STEP_STARTED not in kinds(started):
            cell.advance(0.05)
        assert cell.busy and cell.outcome() is None and cell.execution.running
        assert cell.execution.status == ((1, StepStatus.RUNNING),)
        cell.stop()
        cell.advance(0.2)
    finally:
        cell.unsubscribe(started.append)
    assert not cell.busy
    outcome = cell.outcome()
    assert outcome.status is OutcomeStatus.STOPPED and not outcome.ok
    assert outcome.failure is FailureKind.STOPPED and exit_code(outcome.failure) == 6
    assert outcome.events[-1].kind is EventKind.STOPPED


def test_a_second_execution_is_refused_while_one_runs_and_taken_after(cell, library):
    cell.start_execution(library, [MOVE_TO_M], ON_M)
    with pytest.raises(UserInputError, match="^plan: the robot is already executing"):
        cell.start_execution(library, [MOVE_TO_M], ON_M)
    with pytest.raises(UserInputError, match="^scene: stop the execution"):
        cell.reset("task1")
    cell.stop()
    cell.advance(0.2)
    again = cell.execute(library, (), ["(on base1 posc)"])  # it holds: nothing to do
    assert again.ok, again.reason
    assert kinds(again.events)[:2] == [EventKind.STARTED, EventKind.PLANNED]
    assert again.steps == () and again.replans == 0


def test_a_block_moved_before_its_step_is_looked_at_twice_and_replanned(cell, library):
    world = cell.perceive()
    base, m = world.landmark("base1"), world.landmark("posm")
    x, y, _ = m.pose.xyz
    cell.place("base1", Pose(xyz=(x, y, base.pose.xyz[2] + 0.002), quat_wxyz=base.pose.quat_wxyz))
    outcome = cell.execute(library, [MOVE_TO_M], ON_M)
    assert outcome.ok, outcome.reason
    assert outcome.replans == 1 and outcome.steps == ()  # the new plan: nothing to do
    assert in_order([EventKind.STARTED, EventKind.RELOOK, EventKind.REPLANNED, EventKind.DONE],
                    kinds(outcome.events))
    relook = next(e for e in outcome.events if e.kind is EventKind.RELOOK)
    assert "base1" in relook.text and "it can only start when" in relook.text
    assert cell.execution.replans == 1


def test_a_goal_shown_by_hand_is_proposed_and_the_table_goes_back(cell):
    start = cell.start_showing_goal()
    with pytest.raises(UserInputError, match="no block is anywhere other than at the start"):
        cell.use_as_goal()
    assert cell.showing_goal  # (a refused goal: the showing goes on)
    seen = cell.put_on("base1", "posm")
    assert any(a.to_pddl() == "(on base1 posm)" for a in seen.atoms)
    assert cell.use_as_goal().texts() == ("(on base1 posm)",)
    assert not cell.showing_goal
    on = {a.to_pddl() for a in cell.perceive().atoms if a.predicate == "on"}
    assert on == {a.to_pddl() for a in start.atoms if a.predicate == "on"}
    with pytest.raises(UserInputError, match="press Show the goal first"):
        cell.put_on("base1", "posm")
