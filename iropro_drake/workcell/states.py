"""The workcell's vocabulary of states (plain enums, no Drake): what the supervisor is
doing, what an event reports, how a plan step stands, how an execution ended and why it
failed, and the exit code each failure gives on the command line (``EXIT_CODES``, the
table README.md prints).

Each is a ``StrEnum``: its members compare equal to, and serialise as, their strings, so
JSON, logs and the page read them as before. Add a member here (and, for a failure kind,
its exit code) rather than a string elsewhere.
"""

from __future__ import annotations

from enum import StrEnum


class Mode(StrEnum):
    """The task-planning supervisor's mode (``SupervisorState.mode``)."""

    IDLE = "idle"
    MOVING = "moving"  # an arm runs a program or a joint move
    SETTLING = "settling"  # the program ended; the camera looks after SETTLE_S
    NEXT = "next"  # bind and start the next plan step
    LOOKING = "looking"  # a surprise is looked at once more
    DONE = "done"
    FAILED = "failed"
    STOPPED = "stopped"

    @property
    def busy(self) -> bool:
        return self in (Mode.MOVING, Mode.SETTLING, Mode.NEXT, Mode.LOOKING)


class EventKind(StrEnum):
    """What an ``Event`` reports."""

    PERCEIVED = "perceived"
    STARTED = "started"  # an execution (or a replay) began: data["steps"]
    STEP_STARTED = "step_started"
    STEP_DONE = "step_done"
    VERIFIED = "verified"
    RELOOK = "relook"
    MISMATCH = "mismatch"
    COLLATERAL = "collateral"  # a block the step should not have touched moved
    PLANNED = "planned"
    REPLANNED = "replanned"
    FAILED = "failed"
    DONE = "done"
    STOPPED = "stopped"
    MOVED = "moved"
    POSE_SAVED = "pose_saved"
    POSE_COLLIDES = "pose_collides"  # a demo's keyframe puts the gripper into a block
    GRASP_MISSED = "grasp_missed"  # a demo's close/on held nothing
    WORLD_CHANGED = "world_changed"


class StepStatus(StrEnum):
    """How one step of the plan being executed stands."""

    RUNNING = "running"
    DONE = "done"  # the arm finished its motion; not yet looked at
    VERIFIED = "verified"
    NOT_AS_EXPECTED = "not as expected"
    FAILED = "failed"


class OutcomeStatus(StrEnum):
    """How a replay or an execution ended (``Outcome.status``)."""

    DONE = "done"
    FAILED = "failed"
    STOPPED = "stopped"


class FailureKind(StrEnum):
    """Why a replay, an execution or a plan did not reach its goal."""

    UNSOLVABLE = "unsolvable"  # no plan from what the camera sees, before anything moved
    UNREACHABLE = "unreachable"  # the arm cannot reach a pose or landmark (no motion found)
    GRASP_MISSED = "grasp_missed"  # a grasp held nothing (the block was not where seen)
    CANNOT_RUN = "cannot_run"  # a step's conditions do not hold (types, preconditions)
    NOT_AS_EXPECTED = "not_as_expected"  # the camera saw another outcome; replanning gave up
    NO_REPLAN = "no_replan"  # replanning during an execution found no plan
    TIMEOUT = "timeout"
    STOPPED = "stopped"  # the user pressed Stop


EXECUTION_FAILED_EXIT = 6
EXIT_CODES: dict[FailureKind, int] = {
    FailureKind.UNSOLVABLE: 3,
    FailureKind.UNREACHABLE: 7,
    FailureKind.GRASP_MISSED: EXECUTION_FAILED_EXIT,
    FailureKind.CANNOT_RUN: EXECUTION_FAILED_EXIT,
    FailureKind.NOT_AS_EXPECTED: EXECUTION_FAILED_EXIT,
    FailureKind.NO_REPLAN: EXECUTION_FAILED_EXIT,
    FailureKind.TIMEOUT: EXECUTION_FAILED_EXIT,
    FailureKind.STOPPED: EXECUTION_FAILED_EXIT,
}


def exit_code(failure: FailureKind | None) -> int:
    """The command line's exit status for an outcome that failed so (0: it did not)."""
    return 0 if failure is None else EXIT_CODES[failure]
