"""The workcell: one simulated robot for teaching, replay and executing whole plans.

``Workcell`` owns ONE diagram (station -> perception -> task-planning supervisor ->
keyframe trajectory sources -> station) and ONE Simulator; it teaches, replays and
executes the taught actions of ``iropro_drake.teaching``. ``WorkcellAPI`` (``api``) is
what a client may ask of a workcell; ``states`` holds the vocabulary (supervisor mode,
event kind, step status, failure kind and its exit code). Importing this package does not
import Drake; ``Workcell`` does.
"""

from __future__ import annotations

from iropro_drake.workcell.api import WorkcellAPI
from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.results import Outcome, PlanResult, ReachError
from iropro_drake.workcell.states import EventKind, FailureKind, OutcomeStatus

__all__ = ["Event", "EventKind", "FailureKind", "Outcome", "OutcomeStatus", "PlanResult",
           "ReachError", "Workcell", "WorkcellAPI"]


def __getattr__(name: str):
    if name == "Workcell":
        from iropro_drake.workcell.workcell import Workcell

        return Workcell
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
