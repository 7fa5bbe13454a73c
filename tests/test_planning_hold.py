"""What each gripper can hold: facts from the grippers' geometry and the block models,
added by the system to every taught action and problem (study task 6 needs no edit)."""

from __future__ import annotations

from iropro_drake.knowledge.grippers import block_reason, holdable, holders
from iropro_drake.planning import edits
from iropro_drake.planning.hints import review
from iropro_drake.planning.hold import hold_facts, with_hold, without_hold
from iropro_drake.planning.model import atom, lit
from iropro_drake.planning.pddl_io import parse_domain, write_domain
from iropro_drake.planning.planner import Solved, Unsolvable, solve
from iropro_drake.planning.plans import PlanStep, validate_plan
from iropro_drake.planning.study import study_tasks

TASK6 = study_tasks()[5]


def test_the_cup_cannot_hold_a_roof_and_the_claw_holds_every_block():
    assert holders("roof") == ["claw"]
    assert holders("cube") == holders("base") == holders("small_disc") == ["claw", "suction"]
    assert block_reason("suction", "roof").startswith("its top has a ridge")
    assert block_reason("claw", "large_disc") is None  # 7 cm: 3 mm to spare each side
    assert holdable(["suction"], {"roof1": "roof", "cube1": "cube", "x": "unknown"}) == {
        "suction": ["cube1", "x"]}


def test_each_taught_action_needs_its_gripper_to_hold_what_it_moves():
    domain = with_hold(TASK6.domain, {"move": "right", "claw_move": "left"})
    assert lit("suction_can_hold", "?obj") in domain.action("move").preconditions
    assert lit("claw_can_hold", "?obj") in domain.action("claw_move").preconditions
    assert with_hold(domain, {"move": "right"}) == domain
    assert without_hold(domain).action("move") == TASK6.domain.action("move")
    text = write_domain(domain)
    assert "(suction_can_hold ?obj)" in text and write_domain(parse_domain(text)) == text
    assert hold_facts({"claw": ["ROOF1"]}) == {atom("claw_can_hold", "roof1")}


def test_task6_needs_no_flat_edit_the_cup_is_never_sent_to_a_roof():
    assert not any(e.args[1:] == ("(flat ?obj)",) for e in TASK6.edits)
    assert "(flat ?obj)" not in [str(p) for p in TASK6.domain.action("move").preconditions]
    domain = TASK6.planning_domain()
    by_suction = (PlanStep("move", ("roof1", "posc", "posm")),)
    check = validate_plan(domain, TASK6.problem, by_suction)
    assert check.failed == (lit("suction_can_hold", "roof1"),)
    outcome = solve(domain, TASK6.problem)
    assert isinstance(outcome, Solved) and outcome.plan == TASK6.plan


def test_the_hint_names_the_gripper_that_cannot_hold_the_block_and_the_one_that_can():
    suction_only = edits.remove_action(TASK6.domain, "claw_move")
    domain = with_hold(suction_only, {"move": "right"})
    assert isinstance(solve(domain, TASK6.problem), Unsolvable)
    messages = [h.message for h in review(domain, TASK6.problem) if h.code == "cannot-hold"]
    assert messages == [
        "'ROOF1 is on position M' cannot be reached: the suction cup cannot hold ROOF1: its "
        "top has a ridge, no flat face for the cup to seal on; only the claw can."]


def test_hold_facts_read_as_sentences():
    from iropro_drake.planning.words import say

    assert say(lit("suction_can_hold", "roof1", positive=False)) == (
        "the suction cup cannot hold ROOF1")
    assert say(atom("claw_can_hold", "roof1")) == "the claw can hold ROOF1"
