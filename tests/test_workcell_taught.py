"""The supervisor's decisions about a taught action, without Drake: binding a replay or
a plan step on a perceived world, what differs from the expected one, and the state a
step should leave (the action itself is tested in ``test_teaching_taught.py``)."""

from __future__ import annotations

import pytest
from workcell_scenes import POSITIONS, TABLE_Z, base_on, teach_move, world

from iropro_drake.errors import UserInputError
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.study import scene
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.workcell import execution
from iropro_drake.workcell.execution import replay_step


@pytest.fixture(scope="module")
def taught() -> TaughtAction:
    return teach_move()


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
