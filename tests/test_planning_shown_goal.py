"""A goal shown, not typed, without Drake: the on relations of a shown arrangement that
changed from the start (or all), and the arrangements that cannot be a goal, in words."""

from __future__ import annotations

import pytest
from test_teaching_refine import seen

from iropro_drake.errors import UserInputError
from iropro_drake.planning.shown_goal import propose_goals

HOUSE_START = {"posb": ("base1",), "posa": ("cube1",), "posc": ("roof1",)}
HOUSE = {"posb": ("base1", "cube1", "roof1")}


def test_the_house_shown_proposes_what_changed_or_all():
    shown = propose_goals(seen(HOUSE_START), seen(HOUSE))
    assert shown.texts() == ("(on cube1 base1)", "(on roof1 cube1)")
    assert shown.words() == ("CUBE1 is on BASE1", "ROOF1 is on CUBE1")
    every = propose_goals(seen(HOUSE_START), seen(HOUSE), all_on=True)
    assert every.texts() == ("(on base1 posb)", "(on cube1 base1)", "(on roof1 cube1)")
    assert every.changed == shown.goals


def test_a_goal_that_changed_nothing_or_cannot_be_read_is_refused_in_words():
    with pytest.raises(UserInputError, match="no block is anywhere other than at the start"):
        propose_goals(seen(HOUSE_START), seen(HOUSE_START))
    cut = seen(HOUSE)
    cut = cut.model_copy(update={"landmarks": tuple(
        lm.model_copy(update={"partly_out_of_view": lm.name == "roof1"})
        for lm in cut.landmarks)})
    with pytest.raises(UserInputError, match="ROOF1 is partly out of the camera's view"):
        propose_goals(seen(HOUSE_START), cut)
    # Cut by the edge of the view, a block loses its type (perception names it OBJ1):
    # the words name the block the user set there.
    lost = seen({"posb": ("base1", "cube1")})
    edge = seen({"posm": ("roof1",)}).landmarks[-1].model_copy(
        update={"name": "obj1", "type": "obj", "partly_out_of_view": True})
    lost = lost.model_copy(update={"landmarks": (*lost.landmarks, edge)})
    with pytest.raises(UserInputError, match="goal: ROOF1 is partly out of the camera's view"):
        propose_goals(seen(HOUSE_START), lost)
    with pytest.raises(UserInputError, match="does not see ROOF1"):
        propose_goals(seen(HOUSE_START), seen({"posb": ("base1", "cube1")}))
    renamed = seen({"posb": ("base1", "cube2", "roof1")})
    with pytest.raises(UserInputError, match="cannot tell that CUBE2 is CUBE1 moved"):
        propose_goals(seen(HOUSE_START), renamed)
    with pytest.raises(UserInputError, match="CUBE2 was not on the table at the start"):
        propose_goals(seen(HOUSE_START), seen({**HOUSE, "posm": ("cube2",)}))
