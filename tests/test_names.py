"""One rule for names (``vocabulary.NAME_PATTERN``), the same wherever a name is checked."""

import pytest
from pydantic import TypeAdapter, ValidationError

from iropro_drake.errors import UserInputError
from iropro_drake.planning.model import ModelError, check_name
from iropro_drake.teaching.program import Program
from iropro_drake.vocabulary import NAME_MAX_LENGTH, is_name
from iropro_drake.web.store.schema import check_name as check_stored_name
from iropro_drake.workcell.taught import Parameter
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
