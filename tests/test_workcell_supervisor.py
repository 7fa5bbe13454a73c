"""The task-planning supervisor alone: fixed inputs, fake planner, no plant.

The camera's world, the arms' statuses and the requests are fixed by the test; the
planner is a plain function. The state machine must go perceive -> bind -> move -> park
-> verify -> next | replan -> done | failed, and say so in its events.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from workcell_scenes import base_on, teach_move, world

from iropro_drake.planning.plans import PlanStep
from iropro_drake.station.drivers import ArmMode
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.source import (
    ArmFailure,
    ArmState,
    ArmStatus,
    HaltCommand,
    JointMoveCommand,
    KeyframeCommand,
)
from iropro_drake.workcell.execution import parse_goals
from iropro_drake.workcell.results import PlanResult
from iropro_drake.workcell.states import EventKind, FailureKind, Mode
from iropro_drake.workcell.supervisor import (
    ExecuteRequest,
    ModeRequest,
    MotionRequest,
    PerceiveRequest,
    StopRequest,
    TaskSupervisor,
)

STEP = PlanStep("move", ("base1", "posc", "posm"))
BEFORE = world({"posc": ("base1",)}, [base_on("base1", "posc")])
AFTER = world({"posm": ("base1",)}, [base_on("base1", "posm")])
ELSEWHERE = world({"posb": ("base1",)}, [base_on("base1", "posb")])


GOALS = parse_goals(["(on base1 posm)"])


PARK = {"left": (0.1,) * 7, "right": (-0.1,) * 7}


class Rig:
    def __init__(self, taught, plans=()):
        self.plans = list(plans)
        self.planned = []
        self.expected = []
        self.system = TaskSupervisor(
            planner=self._plan, reach=lambda landmarks: {
                "left": [], "right": [lm.name for lm in landmarks]},
            park=PARK)
        self.context = self.system.CreateDefaultContext()
        self.library = ActionLibrary(actions=(taught,))
        self.sequence = 0
        self.set_world(BEFORE)
        self.set_status(ArmStatus(ArmState.IDLE))
        self.simulator = Simulator(self.system, self.context)

    def _plan(self, domain, problem, expected):
        self.planned.append(problem)
        self.expected.append(expected)
        if not self.plans:
            return PlanResult(False, reason="because the test says so")
        return PlanResult(True, self.plans.pop(0))

    def set_world(self, state):
        self.system.GetInputPort("world_state").FixValue(self.context, AbstractValue.Make(state))

    def set_status(self, status: ArmStatus, arm="right"):
        for side in ("left", "right"):
            self.system.GetInputPort(f"{side}.status").FixValue(
                self.context, AbstractValue.Make(status if side == arm else ArmStatus()))

    def request(self, make):
        self.sequence += 1
        self.system.GetInputPort("request").FixValue(
            self.context, AbstractValue.Make(make(self.sequence)))

    def run(self, seconds=0.06):
        self.simulator.AdvanceTo(self.context.get_time() + seconds)
        return self.state

    @property
    def state(self):
        return self.system.GetOutputPort("state").Eval(self.context)

    def command(self, arm="right"):
        return self.system.GetOutputPort(f"{arm}.command").Eval(self.context)

    def kinds(self):
        return [e.kind for e in self.state.events]

    def step_done_seeing(self, seen):
        """Execute STEP; the arm finishes it and the camera then sees ``seen``."""
        self.request(lambda s: ExecuteRequest(s, self.library, (STEP,), GOALS))
        self.run(0.11)
        self.set_status(ArmStatus(ArmState.DONE))
        self.set_world(seen)
        return self.run(0.6)


@pytest.fixture(scope="module")
def taught():
    return teach_move()


@pytest.fixture()
def rig(taught):
    return Rig(taught)


def test_perceive_stores_the_world_as_the_mental_model(rig):
    rig.request(PerceiveRequest)
    state = rig.run()
    assert state.world == BEFORE and rig.kinds() == ["perceived"]
    model = rig.system.GetOutputPort("mental_model").Eval(rig.context)
    assert [lm.name for lm in model] == ["base1"]


def test_mode_request_relaxes_one_arm(rig):
    rig.request(lambda s: ModeRequest(s, "right", True))
    rig.run()
    assert rig.system.GetOutputPort("right.mode").Eval(rig.context)[0] == ArmMode.RELAXED
    assert rig.system.GetOutputPort("left.mode").Eval(rig.context)[0] == ArmMode.HOLD


def test_a_step_is_bound_moved_parked_verified_and_done(rig):
    rig.request(lambda s: ExecuteRequest(s, rig.library, (STEP,), GOALS))
    rig.run(0.11)
    command = rig.command()
    assert isinstance(command, KeyframeCommand) and command.program.name == "move"
    bound = {role: lm.name for role, lm in command.binding.items()}
    assert sorted(bound.values()) == ["base1", "posc", "posm"]
    assert rig.state.mode is Mode.MOVING and EventKind.STEP_STARTED in rig.kinds()
    rig.set_status(ArmStatus(ArmState.RUNNING, 3, 10))
    assert rig.run(0.2).mode is Mode.MOVING
    rig.set_status(ArmStatus(ArmState.DONE))
    rig.run(0.06)
    assert rig.command() == JointMoveCommand(q=PARK["right"], arm="right",
                                             sequence=rig.command().sequence)
    assert rig.state.parking
    rig.set_world(AFTER)
    rig.run(0.6)
    assert rig.state.mode is Mode.DONE, rig.kinds()
    assert rig.kinds()[0] is EventKind.STARTED
    assert rig.kinds()[-3:] == [EventKind.STEP_DONE, EventKind.VERIFIED, EventKind.DONE]
    assert rig.state.failure is None


def test_a_mismatch_is_replanned_from_what_is_seen(rig):
    second = PlanStep("move", ("base1", "posb", "posm"))
    rig.plans = [(second,)]
    state = rig.step_done_seeing(ELSEWHERE)  # the block fell on B instead
    mismatch = next(e for e in state.events if e.kind == "mismatch")
    assert "base1 is on posb, but it should be on posm" in mismatch.text
    assert "replanned" in rig.kinds() and state.replans == 1
    assert state.steps == (second,)
    (problem,) = rig.planned
    assert any(a.predicate == "on" and a.args == ("base1", "posb") for a in problem.init)


def test_replans_are_bounded_and_failure_says_why(rig):
    rig.plans = []  # the planner finds nothing from there
    state = rig.step_done_seeing(ELSEWHERE)
    assert state.mode is Mode.FAILED and state.failure is FailureKind.NO_REPLAN
    assert "because the test says so" in state.reason
    assert state.events[-1].data["failure"] is FailureKind.NO_REPLAN


def test_a_failure_after_a_surprise_names_what_the_camera_sees_first(rig):
    from iropro_drake.workcell.execution import planning_problem
    from iropro_drake.workcell.plan_once import plan_and_explain

    assert rig.step_done_seeing(ELSEWHERE).mode is Mode.FAILED
    (expected,) = rig.expected  # what the step should have left, given to the planner
    assert any(a.predicate == "on" and a.args == ("base1", "posm") for a in expected)
    reach = {"left": [], "right": [lm.name for lm in ELSEWHERE.landmarks]}
    apart = parse_goals(["(on base1 posa)", "(on base1 posc)"])  # no plan: explained
    result = plan_and_explain(*planning_problem(rig.library, ELSEWHERE, apart, reach), expected)
    assert result.reason.startswith("The camera sees something other than what was expected: "
                                    "BASE1 is on position B, but it should be on position M.")


def test_a_world_no_problem_can_be_made_of_fails_the_execution_saying_why(rig):
    """A replan from what the camera sees that cannot be made a problem (a type neither
    the domain nor the world knowledge knows) ends the execution as failed, with the
    reason, instead of breaking the simulation mid-step (it left an evaluation's worker
    busy for good)."""
    cup = base_on("cup1", "posa").model_copy(update={"type": "cup"})
    odd = ELSEWHERE.model_copy(update={"landmarks": (*ELSEWHERE.landmarks, cup)})
    state = rig.step_done_seeing(odd)
    assert state.mode is Mode.FAILED and state.failure is FailureKind.NO_REPLAN
    assert "unknown type CUP" in state.reason
    assert rig.planned == []


def test_a_goal_naming_a_block_no_longer_seen_fails_with_its_name(rig):
    rig.set_world(world({}, []))
    rig.request(lambda s: ExecuteRequest(s, rig.library, (), GOALS))
    state = rig.run(0.06)
    assert state.mode is Mode.FAILED and state.failure is FailureKind.NO_REPLAN
    assert state.reason.startswith("goal (on base1 posm): base1 is not on the table")


def test_unreachable_step_arm_failure_is_reported(rig):
    rig.request(lambda s: ExecuteRequest(s, rig.library, (STEP,), GOALS, max_replans=0))
    rig.run(0.11)
    rig.set_status(ArmStatus(ArmState.FAILED, failure="keyframe 4 relative to posm: "
                             "no IK solution within joint limits"))
    state = rig.run(0.06)
    assert state.mode is Mode.FAILED and state.failure is FailureKind.UNREACHABLE
    assert "the right arm cannot do it: keyframe 4 relative to posm" in state.reason


def test_a_grasp_on_nothing_is_said_then_the_arm_parks_and_the_step_is_replanned(rig):
    """The block was not where the camera saw it (nudged as the arm came down): the arm has
    let go and backed out; it parks, the camera looks, and the plan is made again from
    where the block is now, instead of the execution failing as "cannot reach"."""
    second = PlanStep("move", ("base1", "posb", "posm"))
    rig.plans = [(second,)]
    rig.request(lambda s: ExecuteRequest(s, rig.library, (STEP,), GOALS))
    rig.run(0.11)
    said = "the suction cup sealed on nothing: BASE1 is 3 cm to the left of the cup"
    rig.set_status(ArmStatus(ArmState.FAILED, failure=said,
                             failure_kind=ArmFailure.GRASP_MISSED))
    rig.run(0.06)
    assert isinstance(rig.command(), JointMoveCommand) and rig.state.parking
    missed = next(e for e in rig.state.events if e.kind == "grasp_missed")
    assert missed.step == 0 and said in missed.text
    rig.set_status(ArmStatus(ArmState.DONE))
    rig.set_world(ELSEWHERE)
    state = rig.run(0.6)
    assert "replanned" in rig.kinds() and state.steps == (second,), rig.kinds()
    assert state.mode is not Mode.FAILED and state.failure is None
    assert rig.kinds()[:6] == [EventKind.STARTED, EventKind.STEP_STARTED, EventKind.GRASP_MISSED,
                               EventKind.RELOOK, EventKind.MISMATCH, EventKind.REPLANNED]


def test_a_replayed_grasp_on_nothing_fails_as_a_missed_grasp_not_out_of_reach(rig):
    rig.request(lambda s: MotionRequest(s, rig.library.action("move").program))
    rig.run(0.06)
    rig.set_status(ArmStatus(ArmState.FAILED, failure="the suction cup sealed on nothing",
                             failure_kind=ArmFailure.GRASP_MISSED))
    state = rig.run(0.06)
    assert state.mode is Mode.FAILED and state.failure is FailureKind.GRASP_MISSED


def test_stop_halts_both_arms(rig):
    rig.request(lambda s: ExecuteRequest(s, rig.library, (STEP,), GOALS))
    rig.run(0.11)
    rig.request(StopRequest)
    state = rig.run(0.06)
    assert state.mode is Mode.STOPPED and rig.kinds()[-1] is EventKind.STOPPED
    assert all(isinstance(rig.command(arm), HaltCommand) for arm in ("left", "right"))
    assert np.isfinite(state.settle_until)


# Task 5 as a user saw it: the step's own effect holds, but it knocked another block over.
CROWDED = world({"posc": ("base1",), "posa": ("base2",)},
                [base_on("base1", "posc"), base_on("base2", "posa")])
KNOCKED = world({"posm": ("base1",)},
                [base_on("base1", "posm"), base_on("base2", "posa", bottom=0.70)])


def _run_step_that_knocks(rig, goals):
    rig.set_world(CROWDED)
    rig.request(lambda s: ExecuteRequest(s, rig.library, (STEP,), goals))
    rig.run(0.11)
    rig.set_status(ArmStatus(ArmState.DONE))
    rig.set_world(KNOCKED)  # base2 fell off position A (below the table top: on nothing)
    return rig.run(0.8)


def test_collateral_damage_is_reported_and_done_says_what_else_changed(rig):
    state = _run_step_that_knocks(rig, GOALS)
    assert state.mode == "done", rig.kinds()
    (event,) = [e for e in state.events if e.kind == "collateral"]
    said = "while moving BASE1, BASE2 was knocked off position A"
    assert said in event.text and event.data["disturbances"][0]["block"] == "base2"
    assert state.collateral == (event.data["disturbances"][0]["text"],)
    assert state.events[-1].text.startswith("done: the goal is seen to hold; but also: " + said)
    assert rig.planned == []  # the goal holds: nothing to replan


def test_collateral_damage_the_goal_still_needs_is_replanned(rig):
    fix = PlanStep("move", ("base2", "posm", "posa"))
    rig.plans = [(fix,)]
    state = _run_step_that_knocks(rig, parse_goals(["(on base1 posm)", "(on base2 posa)"]))
    replanned = next(e for e in state.events if e.kind == "replanned")
    assert "BASE2 was knocked off position A" in replanned.data["why"]
    assert state.steps == (fix,) and state.replans == 1
