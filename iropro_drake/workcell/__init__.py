"""The workcell: one simulated Baxter for teaching, replay and executing whole plans.

``Workcell`` owns ONE diagram (station -> perception -> task-planning supervisor ->
keyframe trajectory sources -> station) and ONE Simulator; it teaches, replays and
executes the taught actions of ``iropro_drake.teaching``. Importing this package does not
import Drake; ``Workcell`` does.
"""

from __future__ import annotations

from iropro_drake.workcell.execution import Event
from iropro_drake.workcell.results import Outcome, PlanResult, ReachError

__all__ = ["Event", "Outcome", "PlanResult", "ReachError", "Workcell"]


def __getattr__(name: str):
    if name == "Workcell":
        from iropro_drake.workcell.workcell import Workcell

        return Workcell
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
