"""The shared vocabulary, one definition each: the rule for names
(``vocabulary.NAME_PATTERN``), the same wherever a name is checked, and the gripper verbs."""

import pytest
from pydantic import TypeAdapter, ValidationError

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import ModelError, check_name
from iropro_drake.robots import gripper_of_arm
from iropro_drake.teaching.program import Program
from iropro_drake.teaching.taught import Parameter
from iropro_drake.vocabulary import (
    GRIP_AND_RELEASE,
    GRIPPER_VERBS,
    GRIPPING_VERBS,
    NAME_MAX_LENGTH,
    is_name,
)
from iropro_drake.web.store.schema import check_name as check_stored_name
from iropro_drake.world import Name

GOOD = ("move", "claw_move", "pick-up", "cube1", "small_disc_1", "a" * NAME_MAX_LENGTH)
BAD = ("", "Move", "1cube", "_x", "-x", "cube 1", "cube\n", "cubé", "?obj", "a" * 65)


def accepted_by_each(name: str) -> dict[str, bool]:
    """Whether each place that checks a name takes ``name``."""
    verdicts = {"is_name": is_name(name) and len(name) <= NAME_MAX_LENGTH}
    try:
        TypeAdapter(Name).validate_python(name)
        verdicts["pydantic Name"] = True
    except ValidationError:
        verdicts["pydantic Name"] = False
    try:
        check_stored_name(name)
        verdicts["store"] = True
    except UserInputError:
        verdicts["store"] = False
    try:
        Program(name=name, arm="left")
        verdicts["program"] = True
    except ValidationError:
        verdicts["program"] = False
    try:
        Parameter(name="?" + name, type="obj")
        verdicts["parameter"] = True
    except ValidationError:
        verdicts["parameter"] = False
    return verdicts


@pytest.mark.parametrize("name", GOOD)
def test_every_checker_takes_a_good_name(name):
    assert set(accepted_by_each(name).values()) == {True}
    assert check_name(name, "type") == name


@pytest.mark.parametrize("name", BAD)
def test_every_checker_refuses_a_bad_name(name):
    assert set(accepted_by_each(name).values()) == {False}, accepted_by_each(name)
    if len(name) <= NAME_MAX_LENGTH:  # PDDL read from files has no length limit
        with pytest.raises(ModelError):
            check_name(name, "type")


def test_each_gripper_has_a_grip_and_a_release_verb_and_every_place_takes_them():
    from iropro_drake.teaching.program import GripperStep
    from iropro_drake.teaching.replay import GRIPPER_COMMANDS
    from iropro_drake.web.schemas import GripperIn

    assert set(GRIP_AND_RELEASE) == set(gripper_of_arm().values())
    assert set(GRIPPING_VERBS) == {"close", "on"}
    assert sorted(GRIPPER_VERBS) == sorted(v for pair in GRIP_AND_RELEASE.values() for v in pair)
    assert set(GRIPPER_COMMANDS) == set(GRIPPER_VERBS)  # the drivers command each verb
    for model in (GripperStep, GripperIn):
        assert model.model_json_schema()["properties"]["action"]["enum"] == list(GRIPPER_VERBS)
    for arm, gripper in gripper_of_arm().items():
        grip, release = GRIP_AND_RELEASE[gripper]
        Program(name="p", arm=arm, steps=(GripperStep(action=grip), GripperStep(action=release)))
        other = next(g for g in GRIP_AND_RELEASE if g != gripper)
        with pytest.raises(ValidationError, match="not a"):
            Program(name="p", arm=arm, steps=(GripperStep(action=GRIP_AND_RELEASE[other][0]),))
