"""A taught action, its library and the demo recorder, without Drake.

A demonstration is recorded from tool poses and two perceived worlds written by hand
(what a camera would report), so the rules are checked on their own: the nearest
landmark anchors a keyframe, inference gives the model, each parameter is linked to the
role taught on the same landmark, and library edits keep the motion.
"""

from __future__ import annotations

import dataclasses

import pytest
from workcell_scenes import down, teach_move

from iropro_drake.errors import UserInputError
from iropro_drake.paths import PLANNERS_DIR
from iropro_drake.planning import edits
from iropro_drake.planning.edits import EditRejected
from iropro_drake.planning.pddl_io import read_domain
from iropro_drake.planning.problems import load_partial_domain
from iropro_drake.teaching.demo import jogged
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction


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


def test_negate_and_set_type_are_library_edits_with_their_rules(taught):
    library = ActionLibrary(actions=(taught,))
    negated = library.negate_precondition("move", "(clear ?to)").action("move").model
    assert "(not (clear ?to))" in negated.preconditions
    assert "(clear ?to)" not in negated.preconditions
    back = library.negate_precondition("move", "(clear ?to)").negate_precondition(
        "move", "(not (clear ?to))")
    assert set(back.action("move").model.preconditions) == set(taught.model.preconditions)
    with pytest.raises(EditRejected, match="is not a precondition"):
        library.negate_precondition("move", "(flat ?obj)")
    wider = library.set_parameter_type("move", "?obj", "OBJECT")
    assert wider.action("move").model.parameters[0].type == "obj"
    narrower = wider.set_parameter_type("move", "?obj", "base")  # back, conditions still fit
    assert narrower.action("move").model == taught.model
    assert narrower.action("move").program == taught.program
    with pytest.raises(EditRejected, match="unknown type PYRAMID"):
        library.set_parameter_type("move", "?obj", "pyramid")
    with pytest.raises(EditRejected, match="parameter"):
        library.set_parameter_type("move", "?nothing", "cube")


def test_a_renamed_action_keeps_its_program_named_after_it(taught):
    library = ActionLibrary(actions=(taught,)).rename_action("move", "carry")
    renamed = library.action("carry")
    assert renamed.program.name == "carry" and renamed.program.steps == taught.program.steps
    assert taught.renamed("place").program.name == "place"
    with pytest.raises(ValueError, match="not after its action"):
        TaughtAction.model_validate({**taught.model_dump(), "name": "other"})
    with pytest.raises(UserInputError, match="name"):
        taught.renamed("Not A Name")


def test_program_edits_go_through_the_library_and_keep_the_roles_bound(taught):
    library = ActionLibrary(actions=(taught,))
    steps = taught.program.steps
    deleted = library.edit_program("move", "delete", 0).action("move").program
    assert deleted.steps == steps[1:]
    moved = library.edit_program("move", "move", 0, to=2).action("move").program
    assert moved.steps[2] == steps[0]
    torso = library.edit_program("move", "reanchor", 0, anchor="torso").action("move").program
    assert torso.steps[0].anchor == "torso"
    X_WG = taught.program.taught_world_pose(0)
    assert torso.taught_world_pose(0).xyz == pytest.approx(X_WG.xyz)
    with pytest.raises(UserInputError, match="index: there is no step 99"):
        library.edit_program("move", "delete", 98)
    with pytest.raises(UserInputError, match="to: choose a place from 1 to"):
        library.edit_program("move", "move", 0, to=None)
    with pytest.raises(UserInputError, match="index: step 3 is a gripper step"):
        library.edit_program("move", "reanchor", 2, anchor="torso")
    with pytest.raises(UserInputError, match="anchor: 'pos9' is not one of obj1, pos"):
        library.edit_program("move", "reanchor", 0, anchor="pos9")
    with pytest.raises(UserInputError, match="op: 'swap' is not one of"):
        library.edit_program("move", "swap", 0)
    on_start = library.edit_program("move", "reanchor", 0, anchor=taught.roles["?from"])
    assert on_start.action("move").program.steps[0].anchor == taught.roles["?from"]


def test_an_imported_action_plans_but_has_no_motion(taught):
    imported = TaughtAction(name="push", arm="left", model=taught.model, program=None)
    library = ActionLibrary(actions=(taught, imported))
    assert [a.name for a in library.domain().actions] == ["move", "push"]
    assert not imported.executable and imported.anchored_parameters() == ()
    with pytest.raises(UserInputError, match="push has no taught motion"):
        imported.taught_binding()
    with pytest.raises(UserInputError, match="push has no taught motion"):
        library.edit_program("push", "delete", 0)
    with pytest.raises(ValueError, match="has no roles"):
        TaughtAction(name="push", arm="left", model=taught.model, program=None,
                     roles={"?obj": "obj1"})


def test_a_library_over_a_stored_base_keeps_its_types_and_refuses_other_predicates(taught):
    base = edits.add_types(load_partial_domain(), {"small_disc": "obj"})
    base = dataclasses.replace(base, name="hanoi")
    library = ActionLibrary.over(base, (taught,))
    assert library.name == "hanoi" and library.extra_types == {"small_disc": "obj"}
    assert library.domain().types == base.types
    assert library.set_parameter_type("move", "?obj", "small_disc").action("move").model \
        .parameters[0].type == "small_disc"
    hanoi = read_domain(PLANNERS_DIR / "hanoi" / "domain.pddl")
    with pytest.raises(UserInputError, match=r"perceives \(smaller is not one of them\)"):
        ActionLibrary.over(hanoi, ())


def test_a_base_stored_before_the_hold_facts_is_still_read(taught):
    """Domains saved before the grippers' hold facts lack only their declarations."""
    partial = load_partial_domain()
    old = dataclasses.replace(partial, predicates=tuple(
        p for p in partial.predicates if not p.name.endswith("_can_hold")))
    assert len(old.predicates) == len(partial.predicates) - 2
    assert ActionLibrary.over(old, (taught,)).action("move").name == "move"
    without_on = dataclasses.replace(partial, predicates=tuple(
        p for p in partial.predicates if p.name != "on"))
    with pytest.raises(UserInputError, match="not the ones the robot perceives"):
        ActionLibrary.over(without_on, (taught,))
