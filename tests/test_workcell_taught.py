"""Taught actions, the demo recorder and the supervisor's decisions, without Drake.

A demonstration is recorded from tool poses and two perceived worlds written by hand
(what a camera would report), so the rules are checked on their own: the nearest
landmark anchors a keyframe, inference gives the model, each parameter is linked to the
role taught on the same landmark, and library edits keep the motion.
"""

from __future__ import annotations

import pytest
from workcell_scenes import POSITIONS, TABLE_Z, base_on, down, teach_move, world

from iropro_drake.errors import UserInputError
from iropro_drake.planning.edits import EditRejected
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.study import scene
from iropro_drake.teaching.demo import jogged
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.workcell import execution
from iropro_drake.workcell.execution import replay_step


@pytest.fixture(scope="module")
def taught() -> TaughtAction:
    return teach_move()


def test_demo_infers_the_model_and_links_parameters_to_roles(taught):
    assert taught.name == "move" and taught.arm == "right"
    assert taught.signature() == "move(BASE, POSITION, POSITION)"
    assert set(taught.model.preconditions) == {"(on ?obj ?from)", "(clear ?to)"}
    assert set(taught.model.add_effects) == {"(on ?obj ?to)", "(clear ?from)"}
    assert set(taught.model.del_effects) == {"(on ?obj ?from)", "(clear ?to)"}
    taught_on = {p: taught.program.role(r).taught_on for p, r in taught.roles.items()}
    assert taught_on == {"?obj": "base1", "?from": "posc", "?to": "posb"}
    # Nearest landmark rule: the grasp keyframes are relative to the block (its centre is
    # nearer the cup than posc's), the place keyframes to posb.
    anchors = [taught.program.role(s.anchor).taught_on for s in taught.program.steps
               if s.kind == "keyframe"]
    assert anchors == ["base1", "base1", "base1", "posb", "posb", "posb"]
    assert taught.anchored_parameters() == ("?obj", "?to")


def test_taught_action_round_trips_through_json(taught):
    text = taught.to_json()
    again = TaughtAction.from_json(text)
    assert again == taught and again.to_json() == text
    library = ActionLibrary(actions=(taught,))
    assert ActionLibrary.from_json(library.to_json()) == library


def test_editing_the_model_keeps_the_motion(taught):
    library = ActionLibrary(actions=(taught,))
    edited = library.generalise_parameter("move", "?obj", "OBJECT")
    edited = edited.add_precondition("move", "(clear ?obj)")
    after = edited.action("move")
    assert after.program == taught.program and after.roles == taught.roles
    assert "(clear ?obj)" in after.model.preconditions
    assert after.model.parameters[0].type == "obj"
    assert library.action("move") == taught  # the original library is unchanged


def test_copy_copies_both_levels_and_edits_stay_apart(taught):
    library = ActionLibrary(actions=(taught,)).copy_action("move", "carry")
    copy = library.action("carry")
    assert copy.model == taught.model and copy.roles == taught.roles
    assert copy.program.steps == taught.program.steps and copy.program.name == "carry"
    edited = library.add_precondition("carry", "(flat ?obj)")
    assert "(flat ?obj)" in edited.action("carry").model.preconditions
    assert "(flat ?obj)" not in edited.action("move").model.preconditions


def test_renaming_a_parameter_keeps_its_role(taught):
    library = ActionLibrary(actions=(taught,)).rename_parameter("move", "to", "target")
    renamed = library.action("move")
    assert renamed.roles["?target"] == taught.roles["?to"] and "?to" not in renamed.roles
    assert "(clear ?target)" in renamed.model.preconditions
    assert "(on ?obj ?target)" in renamed.model.add_effects
    with pytest.raises(EditRejected):
        library.rename_parameter("move", "obj", "target")


def test_bad_edits_are_refused_with_the_rule(taught):
    library = ActionLibrary(actions=(taught,))
    with pytest.raises(EditRejected) as error:
        library.add_precondition("move", "(reaches_right ?to)")
    assert error.value.code == "system-fact"
    with pytest.raises(EditRejected):
        library.generalise_parameter("move", "?obj", "CUBE")
    with pytest.raises(UserInputError):
        library.action("fly")
    with pytest.raises(ValueError):
        taught.model_copy(update={"roles": {"?nothing": "obj1"}}).model_validate(
            {**taught.model_dump(), "roles": {"?nothing": "obj1"}})


def test_replay_binding_checks_parameters_and_landmarks(taught):
    seen = world({"posa": ("base1",)}, [base_on("base1", "posa")])
    step = replay_step(taught, {"from": "posa", "to": "posm"}, seen)
    assert step == PlanStep("move", ("base1", "posa", "posm"))
    with pytest.raises(UserInputError, match="no parameter 'dest'"):
        replay_step(taught, {"dest": "posm"}, seen)
    with pytest.raises(UserInputError, match="posz"):
        replay_step(taught, {"to": "posz"}, seen)


def test_differences_say_which_block_is_where(taught):
    expected = scene({"posb": ("base1",)})
    seen = world({"posm": ("base1",)}, [base_on("base1", "posm")])
    assert execution.differences(expected, seen) == [
        "base1 is on posm, but it should be on posb"]
    gone = world({}, [])
    assert execution.differences(expected, gone) == [
        "base1 is not seen on the table (it should be on posb)"]
    assert execution.differences(expected, world({"posb": ("base1",)},
                                                 [base_on("base1", "posb")])) == []


def test_bound_step_and_mental_model_follow_the_effects(taught):
    library = ActionLibrary(actions=(taught,))
    seen = world({"posc": ("base1",)}, [base_on("base1", "posc")])
    reach = {"right": ["posa", "posb", "posc", "posm", "base1"], "left": []}
    domain, problem = execution.planning_problem(
        library, seen, execution.parse_goals(["(on base1 posm)"]), reach)
    bound = execution.bind_step(library, domain, problem, seen,
                                PlanStep("move", ("base1", "posc", "posm")))
    assert {r: lm.name for r, lm in bound.roles.items()} == {
        taught.roles["?obj"]: "base1", taught.roles["?from"]: "posc",
        taught.roles["?to"]: "posm"}
    model = execution.predicted_model(seen, bound)
    (moved,) = model
    assert moved.pose.xyz == pytest.approx((*POSITIONS["posm"], TABLE_Z + 0.02))
    with pytest.raises(execution.StepError, match="clear posc"):
        execution.bind_step(library, domain, problem, seen,
                            PlanStep("move", ("base1", "posc", "posc")))
    left_only = {"right": [], "left": reach["right"]}
    domain, problem = execution.planning_problem(
        library, seen, execution.parse_goals(["(on base1 posm)"]), left_only)
    with pytest.raises(execution.StepError, match="the right arm cannot reach base1, posm"):
        execution.bind_step(library, domain, problem, seen,
                            PlanStep("move", ("base1", "posc", "posm")))


def test_jog_moves_along_an_axis_or_turns_about_the_vertical():
    start = down(0.7, 0.1, 0.9)
    assert jogged(start, "z", -0.01).xyz == pytest.approx((0.7, 0.1, 0.89))
    turned = jogged(start, "yaw", 0.5)
    assert turned.xyz == pytest.approx(start.xyz)
    assert turned.yaw() == pytest.approx(start.yaw() + 0.5)
    with pytest.raises(UserInputError, match="jog axis"):
        jogged(start, "w", 0.01)
    with pytest.raises(UserInputError, match="jog step"):
        jogged(start, "x", 2.0)
