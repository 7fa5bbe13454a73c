"""A second demonstration refines a taught action (SAM-style), without Drake.

Each showing is recorded from tool poses and two worlds written by hand (what a camera
would report), taught on its own, then merged: matched by role, preconditions kept only
where every showing had them, effects compared, types widened to the least common
supertype; hand edits kept, and asked about where a showing contradicts them.
"""

from __future__ import annotations

import pytest
from workcell_scenes import POSITIONS, TABLE_Z, Q, base_on, down, position, teach_move

from iropro_drake.planning import edits
from iropro_drake.planning.model import Domain
from iropro_drake.planning.planner import Solved, solve
from iropro_drake.planning.plans import PlanStep, validate_plan
from iropro_drake.planning.study import (
    scene,
    scene_problem,
    static_facts,
    study_planning_domain,
    study_tasks,
)
from iropro_drake.planning.words import say
from iropro_drake.teaching.demo import DemoRecorder
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.refine import DemonstrationMismatch, least_common_supertype
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.world import Landmark, Pose, WorldState

DIMS = {"cube": (0.04, 0.04, 0.04), "roof": (0.04, 0.11, 0.04), "base": (0.04, 0.11, 0.04)}


def block(name: str, where: str, level: int = 0) -> Landmark:
    """``name`` (typed by its name) standing ``level`` blocks up on position ``where``."""
    if name.startswith("base"):
        return base_on(name, where, TABLE_Z + 0.04 * level)
    x, y = POSITIONS[where]
    type_name = name.rstrip("0123456789")
    return Landmark(name=name, type=type_name, pose=Pose(xyz=(x, y, TABLE_Z + 0.04 * level + 0.02)),
                    dims=DIMS[type_name])


def seen(stacks: dict[str, tuple[str, ...]]) -> WorldState:
    blocks = [block(b, p, k) for p, column in stacks.items() for k, b in enumerate(column)]
    atoms = scene(stacks) | static_facts(sorted(b.name for b in blocks))
    return WorldState(landmarks=(*(position(p) for p in POSITIONS), *blocks),
                      atoms=tuple(sorted(atoms, key=lambda a: (a.predicate, a.args))))


def show(before: dict, after: dict, moved: str, onto: str, arm: str = "right") -> TaughtAction:
    """A showing: the tool over ``moved``, grip, over ``onto``, release."""
    o1, o2 = seen(before), seen(after)
    grip, release = ("on", "off") if arm == "right" else ("close", "open")
    demo = DemoRecorder(arm=arm, name="move", before=o1)
    start, goal = o1.landmark(moved).pose.xyz, o1.landmark(onto).pose.xyz
    demo.add_keyframe(down(start[0], start[1], start[2] + 0.02), Q)
    demo.add_gripper(grip)
    demo.add_keyframe(down(goal[0], goal[1], goal[2] + 0.06), Q)
    demo.add_gripper(release)
    return demo.finish(o2)


THIN_TO = edits.parse_literal("(thin ?to)")  # a hand-made condition
CUBE_ONTO_BASE = ({"posc": ("cube1",), "posm": ("base1",)}, {"posm": ("base1", "cube1")},
                  "cube1", "base1")


@pytest.fixture(scope="module")
def library() -> ActionLibrary:
    return ActionLibrary(actions=(teach_move(),))


def types_of(taught: TaughtAction) -> dict[str, str]:
    return {p.name: p.type for p in taught.model.parameters}


def test_least_common_supertype_in_the_hierarchy(library):
    hierarchy = library.domain().types
    assert least_common_supertype(hierarchy, "cube", "base") == "obj"
    assert least_common_supertype(hierarchy, "base", "position") == "element"
    assert least_common_supertype(hierarchy, "cube", "cube") == "cube"
    assert least_common_supertype(hierarchy, "cube", "obj") == "obj"


def test_the_first_showing_is_kept_with_the_action():
    taught = teach_move()
    (first,) = taught.demonstrations
    assert first.binding == {"?obj": "base1", "?from": "posc", "?to": "posb"}
    assert "(clear posb)" in first.before and "(on base1 posb)" in first.after
    assert first.program == taught.program and first.roles == taught.roles
    assert TaughtAction.from_json(taught.to_json()) == taught


def test_a_cube_put_on_a_base_widens_obj_and_to_and_keeps_the_preconditions(library):
    refined, refinement = library.refined("move", show(*CUBE_ONTO_BASE))
    move = refined.action("move")
    assert types_of(move) == {"?obj": "obj", "?from": "position", "?to": "element"}
    assert set(move.model.preconditions) == {"(on ?obj ?from)", "(clear ?to)"}
    assert set(move.model.add_effects) == {"(on ?obj ?to)", "(clear ?from)"}
    assert refinement.questions == ()
    assert refinement.changes == (
        "?obj may now be a CUBE as well as a BASE (it is OBJECT now) — you put CUBE1 on "
        "BASE1, from position C",
        "?to may now be a BASE as well as a POSITION (it is ELEMENT now) — you put CUBE1 on "
        "BASE1, from position C",
    )
    # The keyframe program stays the first one; both are kept and the second can be chosen.
    assert len(move.demonstrations) == 2 and move.program == library.action("move").program
    assert move.demonstrations[1].binding == {"?obj": "cube1", "?from": "posc", "?to": "base1"}
    second = refined.choose_demonstration("move", 1).action("move")
    assert second.chosen == 1 and second.program.name == "move"
    assert second.taught_binding() == {"?obj": "cube1", "?from": "posc", "?to": "base1"}
    assert refined.choose_demonstration("move", 1).choose_demonstration("move", 0) == refined
    with pytest.raises(Exception, match="3 is not one of the 2"):
        refined.choose_demonstration("move", 2)


def test_study_task_4_by_showing_move_once_more(library):
    refined, _ = library.refined("move", show(*CUBE_ONTO_BASE))
    task4 = study_tasks()[3]
    outcome = solve(study_planning_domain(refined.domain()), task4.problem, timeout_s=30)
    assert isinstance(outcome, Solved)
    assert outcome.plan == (PlanStep("move", ("cube1", "posc", "base1")),)
    # Without the second showing there is no plan (the edit path widens the types by hand).
    before = solve(study_planning_domain(library.domain()), task4.problem, timeout_s=30)
    assert not isinstance(before, Solved)


def test_a_refinement_never_allows_what_the_showings_contradict(library):
    """Both showings had the target clear: (clear ?to) stays, so no plan may put a block on
    a covered one; every kept precondition held in every showing's before-state."""
    refined, _ = library.refined("move", show(*CUBE_ONTO_BASE))
    move = refined.action("move")
    assert "(clear ?to)" in move.model.preconditions
    covered = scene_problem("covered", {"posc": ("cube1",), "posm": ("base1", "cube2")}, ())
    domain: Domain = study_planning_domain(refined.domain())
    onto_covered = [PlanStep("move", ("cube1", "posc", "base1"))]
    check = validate_plan(domain, covered, onto_covered)
    assert not check.valid and "(clear base1)" in check.message
    # What the condition guards: without it the same step would be allowed.
    unguarded = refined.remove_precondition("move", "(clear ?to)")
    assert validate_plan(study_planning_domain(unguarded.domain()), covered, onto_covered).valid
    for shown in move.demonstrations:
        before = shown.before_atoms()
        for text in move.model.preconditions:
            literal = edits.parse_literal(text)
            grounded = literal.atom.model_copy(
                update={"args": tuple(shown.binding[a] for a in literal.atom.args)})
            assert (grounded in before) == literal.positive


def test_a_third_showing_widens_again_and_the_same_showing_changes_nothing(library):
    refined, _ = library.refined("move", show(*CUBE_ONTO_BASE))
    again, refinement = refined.refined("move", show(*CUBE_ONTO_BASE))
    assert types_of(again.action("move")) == types_of(refined.action("move"))
    assert refinement.changes[0].startswith("nothing changed: this demonstration agrees")
    base_on_base = show({"posc": ("base2",), "posb": ("base1",)}, {"posb": ("base1", "base2")},
                        "base2", "base1")
    third, _ = library.refined("move", base_on_base)
    assert types_of(third.action("move"))["?to"] == "element"
    assert types_of(third.action("move"))["?obj"] == "base"


def test_a_renamed_parameter_still_matches_by_role(library):
    renamed = library.rename_parameter("move", "to", "onto")
    refined, refinement = renamed.refined("move", show(*CUBE_ONTO_BASE))
    assert types_of(refined.action("move"))["?onto"] == "element"
    assert refined.action("move").demonstrations[1].binding["?onto"] == "base1"
    assert "?onto may now be" in refinement.changes[1]


def test_hand_edits_are_kept_and_asked_about_when_contradicted(library):
    edited = library.generalise_parameter("move", "?obj", "obj")  # covers the cube: kept
    edited = edited.add_precondition("move", "(thin ?to)")  # posb was not thin: hand-made
    refined, refinement = edited.refined("move", show(*CUBE_ONTO_BASE))
    move = refined.action("move")
    assert types_of(move)["?obj"] == "obj" and "(thin ?to)" in move.model.preconditions
    (question,) = refinement.questions
    assert question.text.startswith(f"you added \"{say(THIN_TO)}\" by hand, but it did not hold")
    answered = refined.answered("move", question)
    assert "(thin ?to)" not in answered.action("move").model.preconditions
    narrowed = library.set_parameter_type("move", "?obj", "base")
    narrowed = narrowed.set_parameter_type("move", "?to", "position")
    _, refinement = narrowed.refined("move", show(*CUBE_ONTO_BASE))
    assert [q.edit for q in refinement.questions] == []  # still what was learned: no question
    cube_only = library.set_parameter_type("move", "?obj", "cube")
    refined, refinement = cube_only.refined(
        "move", show({"posc": ("base2",), "posb": ("base1",)},
                     {"posb": ("base1", "base2")}, "base2", "base1"))
    (question,) = refinement.questions
    assert question.edit == "set_parameter_type" and question.args == ("?obj", "obj")
    assert "you made ?obj CUBE by hand, but this time it was BASE2, a BASE" in question.text
    assert types_of(refined.action("move"))["?obj"] == "cube"
    assert types_of(refined.answered("move", question).action("move"))["?obj"] == "obj"


def test_an_action_without_its_showings_counts_its_model_as_learned(library):
    legacy = library.action("move").model_copy(update={"demonstrations": ()})
    legacy_library = ActionLibrary(actions=(legacy,)).add_precondition("move", "(thin ?to)")
    refined, refinement = legacy_library.refined("move", show(*CUBE_ONTO_BASE))
    assert "(thin ?to)" not in refined.action("move").model.preconditions
    assert f"no longer needed: {say(THIN_TO)}" in refinement.changes[-1]


def test_another_gripper_or_another_kind_of_move_is_refused_in_words(library):
    roof = show({"posc": ("roof1",)}, {"posm": ("roof1",)}, "roof1", "posm", arm="left")
    with pytest.raises(DemonstrationMismatch, match="you moved ROOF1 with the claw; move "
                       "uses the suction cup"):
        library.refined("move", roof)
    # Two blocks moved (one knocked over): the effects differ, nothing merged.
    o1 = {"posc": ("cube1",), "posm": ("base1", "cube2")}
    knocked = show(o1, {"posm": ("base1", "cube1"), "posa": ("cube2",)}, "cube1", "base1")
    with pytest.raises(DemonstrationMismatch, match="not the same kind of move, so it was "
                       "not merged: CUBE1 and CUBE2 moved; this action moves one block"):
        library.refined("move", knocked)
    # One block moved, and another one went out of view.
    gone = show({"posc": ("cube1",), "posm": ("base1",), "posa": ("cube2",)},
                   {"posm": ("base1", "cube1")}, "cube1", "base1")
    with pytest.raises(DemonstrationMismatch, match='this time "nothing is on position A" '
                       'came about too'):
        library.refined("move", gone)
    assert len(library.action("move").demonstrations) == 1


def test_program_edits_follow_the_chosen_demonstration(library):
    refined, _ = library.refined("move", show(*CUBE_ONTO_BASE))
    edited = refined.edit_program("move", "delete", 0)
    move = edited.action("move")
    assert move.demonstrations[0].program == move.program
    assert move.demonstrations[1].program == refined.action("move").demonstrations[1].program
    assert len(move.program.steps) == len(refined.action("move").program.steps) - 1


def test_study_task_7_by_showing_claw_move_once_more():
    claw = show({"posc": ("roof1",), "posb": ("base1",)}, {"posm": ("roof1",), "posb": ("base1",)},
                "roof1", "posm", arm="left").renamed("claw_move")
    library = ActionLibrary(actions=(claw,))
    refined, _ = library.refined("claw_move", show(
        {"posc": ("roof1",), "posm": ("cube1",)}, {"posm": ("cube1", "roof1")}, "roof1", "cube1",
        arm="left"))
    assert types_of(refined.action("claw_move")) == {
        "?obj": "roof", "?from": "position", "?to": "element"}
    task7 = study_tasks()[6]
    outcome = solve(study_planning_domain(refined.domain()), task7.problem, timeout_s=30)
    assert isinstance(outcome, Solved)
    assert outcome.plan == (PlanStep("claw_move", ("roof1", "posc", "cube1")),)
