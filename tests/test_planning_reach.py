"""Reach in the symbolic core: conditional effects, with_reach, edits, hints, plan review."""

from __future__ import annotations

import dataclasses

import pytest
from pddl.logic.effects import When
from pddl.parser.domain import DomainParser
from planning_domains import stages, tasks

from iropro_drake.planning import compile as compile_module
from iropro_drake.planning import edits, planner
from iropro_drake.planning.compile import without_conditional_effects
from iropro_drake.planning.edits import EditRejected
from iropro_drake.planning.hints import review
from iropro_drake.planning.model import (
    ConditionalEffect,
    Literal,
    ModelError,
    Problem,
    TypedName,
    atom,
    lit,
)
from iropro_drake.planning.pddl_io import (
    parse_domain,
    read_domain,
    read_problem,
    write_domain,
    write_problem,
)
from iropro_drake.planning.plan_review import review_plan
from iropro_drake.planning.planner import Solved, solve
from iropro_drake.planning.plans import PlanStep, apply, unmet, validate_plan
from iropro_drake.planning.reach import (
    default_reach_predicates,
    reach_facts,
    with_reach,
    without_reach,
)
from iropro_drake.planning.words import say

ARMS = {"claw_move": "left", "suction_move": "right"}
ANCHORED = {"claw_move": ("from", "to"), "suction_move": ("?from", "?to")}
# Measured reach (measured-facts.md): the claw does not reach A, the suction does not reach C.
REACH = {"left": ("posb", "posc", "posm"), "right": ("posa", "posb", "posm")}


def steps(*texts: str) -> tuple[PlanStep, ...]:
    return tuple(PlanStep.parse(t) for t in texts)


@pytest.fixture(scope="module")
def taught():
    """Task 4's move, taught once per arm: the user's view, without reach."""
    domain = edits.rename_action(stages()["move_element"], "move", "suction_move")
    return edits.copy_action(domain, "suction_move", "claw_move")


@pytest.fixture(scope="module")
def reach_domain(taught):
    return with_reach(taught, ARMS, ANCHORED)


def scene(domain, stacks: dict[str, tuple[str, ...]], goals, reach=REACH) -> Problem:
    """Blocks stacked on positions; every block reaches what its position reaches."""
    positions = ("posa", "posb", "posc", "posm")
    objects = [TypedName(p, "position") for p in positions]
    init = set()
    by_arm = {arm: set(names) for arm, names in reach.items()}
    for position in positions:
        column = (position, *stacks.get(position, ()))
        for below, top in zip(column, column[1:], strict=False):
            init.add(atom("on", top, below))
            objects.append(TypedName(top, "cube"))
            for names in by_arm.values():
                if position in names:
                    names.add(top)
        init.add(atom("clear", column[-1]))
    init |= reach_facts(by_arm)
    return Problem("reach", domain.name, tuple(objects), frozenset(init), tuple(goals))


# ------------------------------------------------------------------ the model and PDDL


def test_conditional_effects_are_checked_and_sorted(taught):
    a = ConditionalEffect(lit("clear", "?to"), lit("clear", "?obj"))
    b = ConditionalEffect(lit("clear", "?to", positive=False), lit("flat", "?obj", positive=False))
    move = taught.action("claw_move")
    one = dataclasses.replace(move, conditional_effects=(a, b, a))
    two = dataclasses.replace(move, conditional_effects=(b, a))
    assert one == two and one.conditional_effects == two.conditional_effects
    assert len(one.conditional_effects) == 2
    with pytest.raises(ModelError, match="effect condition.*unknown predicate"):
        taught.check_action(
            dataclasses.replace(
                move, conditional_effects=(ConditionalEffect(lit("near", "?to"), a.effect),)
            )
        )
    with pytest.raises(ModelError, match="conditional effect.*unknown variable"):
        taught.check_action(
            dataclasses.replace(
                move, conditional_effects=(ConditionalEffect(a.condition, lit("clear", "?q")),)
            )
        )


def test_with_reach_adds_preconditions_and_passes_reach_on(reach_domain, taught):
    claw = reach_domain.action("claw_move")
    assert lit("reaches_left", "?from") in claw.preconditions
    assert lit("reaches_left", "?to") in claw.preconditions
    assert not any(p.atom.predicate == "reaches_right" for p in claw.preconditions)
    for predicate in default_reach_predicates().values():
        assert ConditionalEffect(lit(predicate, "?to"), lit(predicate, "?obj")) in (
            claw.conditional_effects
        )
        assert (
            ConditionalEffect(
                lit(predicate, "?to", positive=False), lit(predicate, "?obj", positive=False)
            )
            in claw.conditional_effects
        )
    assert len(claw.conditional_effects) == 4
    assert with_reach(reach_domain, ARMS, ANCHORED) == reach_domain  # idempotent
    assert without_reach(reach_domain) == taught
    with pytest.raises(ModelError):
        with_reach(taught, {"claw_move": "middle"}, {})
    with pytest.raises(ModelError):
        with_reach(taught, {"claw_move": "left"}, {"claw_move": ("?nowhere",)})


def test_reach_facts_name_each_arm_and_landmark():
    assert reach_facts({"left": ["posB"], "right": ("posa", "cube1")}) == {
        atom("reaches_left", "posb"),
        atom("reaches_right", "posa"),
        atom("reaches_right", "cube1"),
    }


def test_conditional_effects_round_trip_through_the_writer_and_the_pddl_parser(
    reach_domain, taught
):
    text = write_domain(reach_domain)
    assert ":conditional-effects" in text
    assert "(when (reaches_left ?to) (reaches_left ?obj))" in text
    assert "(when (not (reaches_right ?to)) (not (reaches_right ?obj)))" in text
    assert ":conditional-effects" not in write_domain(taught)
    assert parse_domain(text) == reach_domain
    parsed = DomainParser()(text)  # the library itself, not our reader
    claw = next(a for a in parsed.actions if a.name == "claw_move")
    assert sum(isinstance(op, When) for op in claw.effect.operands) == 4


def test_a_when_with_a_compound_condition_is_refused_with_its_line():
    text = write_domain(
        with_reach(stages()["move_element"], {"move": "left"}, {"move": ("to",)})
    ).replace(
        "(when (reaches_left ?to) (reaches_left ?obj))",
        "(when (and (reaches_left ?to) (clear ?to))\n (reaches_left ?obj))",
    )
    with pytest.raises(Exception, match=r"d\.pddl:\d+: .*one literal"):
        parse_domain(text, "d.pddl")


# ------------------------------------------------------------------ applying and planning


def test_apply_reads_conditions_in_the_state_before_the_step(reach_domain):
    problem = scene(reach_domain, {"posb": ("cube1",)}, ())
    claw = reach_domain.action("claw_move")
    binding = {"?obj": "cube1", "?from": "posb", "?to": "posc"}
    after = apply(claw, binding, problem.init)
    assert atom("reaches_left", "cube1") in after  # C is reached by the claw ...
    assert atom("reaches_right", "cube1") not in after  # ... and not by the suction
    suction = reach_domain.action("suction_move")
    back = apply(suction, {"?obj": "cube1", "?from": "posb", "?to": "posa"}, problem.init)
    assert atom("reaches_right", "cube1") in back and atom("reaches_left", "cube1") not in back


def test_the_arm_that_reaches_is_chosen_and_a_moved_block_takes_its_supports_reach(
    reach_domain,
):
    # cube1 on A (only the suction reaches it) must go to C (only the claw reaches it):
    # the suction puts it on B, after which the claw reaches it.
    problem = scene(reach_domain, {"posa": ("cube1",)}, (lit("on", "cube1", "posc"),))
    outcome = solve(reach_domain, problem)
    assert isinstance(outcome, Solved) and outcome.optimal
    assert [s.action for s in outcome.plan] == ["suction_move", "claw_move"]
    assert outcome.plan[0].args[2] in {"posb", "posm"}
    assert validate_plan(reach_domain, problem, outcome.plan).valid
    wrong_arm = steps("claw_move cube1 posa posb", "claw_move cube1 posb posc")
    check = validate_plan(reach_domain, problem, wrong_arm)
    assert check.step == 1 and check.failed == (lit("reaches_left", "posa"),)


def test_a_block_put_on_a_block_takes_that_blocks_reach(reach_domain):
    # cube2 on C: only the claw reaches it. cube1 is put on it by the claw, then the
    # suction cannot pick cube1 up again.
    problem = scene(
        reach_domain,
        {"posb": ("cube1",), "posc": ("cube2",)},
        (lit("on", "cube1", "posa"),),
    )
    on_cube2 = steps("claw_move cube1 posb cube2", "suction_move cube1 cube2 posa")
    check = validate_plan(reach_domain, problem, on_cube2)
    assert check.step == 2 and check.failed == (lit("reaches_right", "cube2"),)
    state = validate_plan(reach_domain, problem, on_cube2[:1]).final_state
    assert atom("reaches_left", "cube1") in state and atom("reaches_right", "cube1") not in state
    outcome = solve(reach_domain, problem)
    assert isinstance(outcome, Solved)
    assert [s.action for s in outcome.plan] == ["suction_move"]


def test_fast_downward_accepts_the_written_files(reach_domain, tmp_path):
    problem = scene(reach_domain, {"posa": ("cube1",)}, (lit("on", "cube1", "posc"),))
    (tmp_path / "d.pddl").write_text(write_domain(reach_domain))
    (tmp_path / "p.pddl").write_text(write_problem(problem))
    domain = read_domain(tmp_path / "d.pddl")
    outcome = solve(domain, read_problem(tmp_path / "p.pddl", domain), fast=True)
    assert isinstance(outcome, Solved) and outcome.length == 2


# ------------------------------------------------------------------ edits and hints


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: edits.add_precondition(d, "claw_move", "(reaches_left ?obj)"),
        lambda d: edits.remove_precondition(d, "claw_move", "(reaches_left ?to)"),
        lambda d: edits.add_precondition(d, "claw_move", lit("reaches_right", "?to")),
        lambda d: edits.add_effect(d, "claw_move", "(reaches_right ?obj)"),
        lambda d: edits.remove_effect(d, "suction_move", atom("reaches_right", "?obj")),
    ],
)
def test_user_edits_of_reach_are_rejected(reach_domain, edit):
    with pytest.raises(EditRejected) as error:
        edit(reach_domain)
    assert error.value.code == "system-fact"
    assert "worked out by the robot" in str(error.value)


def test_an_out_of_reach_goal_names_the_arm_and_the_landmark(taught):
    claw_only = with_reach(
        edits.remove_action(taught, "suction_move"), {"claw_move": "left"}, ANCHORED
    )
    problem = scene(claw_only, {"posa": ("cube1",)}, (lit("on", "cube1", "posb"),))
    hints = review(claw_only, problem)
    reach = [h for h in hints if h.code == "out-of-reach"]
    assert len(reach) == 1, hints
    hint = reach[0]
    assert hint.action == "claw_move" and hint.object == "posa"
    assert "left arm (claw_move)" in hint.message
    assert "cannot reach position A" in hint.message
    assert "only the right arm reaches it" in hint.message
    assert not any(h.code == "unreachable-goal" for h in hints)


def test_a_goal_no_arm_reaches_says_so(taught, reach_domain):
    problem = scene(
        reach_domain,
        {"posa": ("cube1",)},
        (lit("on", "cube1", "posb"),),
        reach={"left": ("posb",), "right": ("posb",)},
    )
    hint = next(h for h in review(reach_domain, problem) if h.code == "out-of-reach")
    assert hint.object == "posa" and "no arm reaches it" in hint.message


def test_the_relaxation_counts_a_conditional_add_whose_condition_is_reachable(reach_domain):
    # Solvable only because cube1 gains reaches_left on B: no hint may say otherwise.
    problem = scene(reach_domain, {"posa": ("cube1",)}, (lit("on", "cube1", "posc"),))
    assert review(reach_domain, problem) == ()


# ------------------------------------------------------------------ reviewing a plan


def test_a_plan_putting_two_things_on_one_support_is_wrong_and_the_hint_says_why():
    task = tasks()[2]  # swap two BASEs through the free position M
    careless = edits.remove_precondition(task.domain, "move", "(clear ?to)")
    careless = edits.remove_effect(careless, "move", "(clear ?to)", positive=False)
    shortcut = solve(careless, task.problem)
    assert isinstance(shortcut, Solved)
    assert validate_plan(careless, task.problem, shortcut.plan).valid  # the model allows it
    hints = review_plan(careless, task.problem, shortcut.plan)
    assert [h.code for h in hints] == ["support-not-clear"]
    hint = hints[0]
    first = shortcut.plan[0]
    assert hint.step == 1 and hint.action == "move" and hint.object == first.args[0]
    assert hint.fact == "(clear ?to)" and hint.edits[-1]["literal"] == "(clear ?to)"
    assert "step 1" in hint.message and "two things cannot be on one support" in hint.message
    assert "(clear ?to)" in hint.message
    assert review_plan(task.domain, task.problem, task.plan) == ()


def test_plan_review_reports_a_failing_precondition_and_missing_goals():
    task = tasks()[2]
    bad = review_plan(task.domain, task.problem, steps("move base1 posa posb"))
    assert bad[0].code == "precondition-fails" and bad[0].step == 1
    assert "nothing is on position B" in bad[0].message
    short = review_plan(task.domain, task.problem, task.plan[:1])
    assert [h.code for h in short] == ["goals-not-reached"]
    unknown = review_plan(task.domain, task.problem, steps("jump base1"))
    assert unknown[0].code == "bad-step"


def test_reach_facts_read_in_words():
    assert say(Literal(atom("reaches_left", "posa"))) == "the left arm reaches position A"
    assert say(lit("reaches_right", "cube1", positive=False)) == (
        "the right arm does not reach CUBE1"
    )


# ------------------------------------------------------------------ compiling for the planner


def test_conditional_effects_compile_to_one_plain_variant_per_condition_case(reach_domain):
    plain, original = without_conditional_effects(reach_domain)
    assert not any(a.conditional_effects for a in plain.actions)
    # 2 atoms (reaches_left/right ?to) give 4 cases; the arm's own reach of ?to is a
    # precondition, so the 2 cases where it is false are dropped
    assert sorted(original.values()) == ["claw_move"] * 2 + ["suction_move"] * 2
    # the variants together behave as the action: same successor in every state tried
    problem = scene(reach_domain, {"posa": ("cube1",), "posb": ("cube2",)}, ())
    claw = reach_domain.action("claw_move")
    for to in ("posc", "posm", "cube2"):
        binding = {"?obj": "cube1", "?from": "posa", "?to": to}
        for state in (problem.init, problem.init | reach_facts({"left": ["posa"]})):
            expected = apply(claw, binding, state)
            applicable = [
                v
                for v in plain.actions
                if original.get(v.name) == "claw_move"
                and not unmet(v.preconditions, state, binding)
            ]
            if unmet(claw.preconditions, state, binding):
                assert applicable == []
                continue
            assert len(applicable) == 1
            assert apply(applicable[0], binding, state) == expected


def test_the_planner_gets_plain_actions_and_the_plan_names_the_taught_ones(
    reach_domain, monkeypatch
):
    problem = scene(reach_domain, {"posa": ("cube1",)}, (lit("on", "cube1", "posc"),))
    written = []
    real = planner.run_fast_downward

    def recording(domain_pddl, *args, **kwargs):
        written.append(domain_pddl)
        return real(domain_pddl, *args, **kwargs)

    monkeypatch.setattr(planner, "run_fast_downward", recording)
    outcome = solve(reach_domain, problem)
    assert "(when" not in written[-1] and "claw_move--" in written[-1]
    assert "astar(ipdb())" in " ".join(planner.OPTIMAL_SEARCH)
    assert [s.action for s in outcome.plan] == ["suction_move", "claw_move"]
    # past the compile limit the conditional effects go to the planner as they are
    monkeypatch.setattr(compile_module, "MAX_CONDITION_ATOMS", 1)
    native = solve(reach_domain, problem)
    assert "(when" in written[-1]
    assert isinstance(native, Solved) and native.plan == outcome.plan
