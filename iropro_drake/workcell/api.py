"""``WorkcellAPI``: what the GUI (and any other client) may ask of a workcell.

``workcell.Workcell`` (the simulation) implements it, and so does the web tests'
symbolic double (``tests/web_fake.py``); ``tests/test_workcell_contract.py`` runs the
same cases against both. Plain types only (no Drake): poses, worlds, taught actions,
outcomes and events. One thread calls a workcell; ``advance`` lets time pass.

Errors a user can fix are ``UserInputError`` (its message starts with the field it is
about); ``ReachError`` for a pose the arm cannot reach.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol

from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.shown_goal import ShownGoal
from iropro_drake.teaching.demo import DemoRecorder, DemoStep, SavedPose
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.teaching.refine import Refinement
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.workcell.progress import ExecutionState, Subscriber
from iropro_drake.workcell.results import Outcome, PlanResult
from iropro_drake.world import Pose, WorldState


class WorkcellAPI(Protocol):
    # ---- state --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the workcell was made."""
        ...

    @property
    def scene(self) -> str:
        """The scene set up last (a name in ``diagrams/`` or a file)."""
        ...

    @property
    def meshcat_url(self) -> str | None:
        """Where the 3D view is served (None without one)."""
        ...

    @property
    def robot_name(self) -> str:
        """What the user calls the robot: its scenario's ``robot.name``."""
        ...

    @property
    def arm_grippers(self) -> dict[str, str]:
        """The robot's arms (in its scenario's order) -> the gripper each carries."""
        ...

    @property
    def busy(self) -> bool:
        """An execution or a replay is running."""
        ...

    @property
    def world(self) -> WorldState:
        """The latest perception."""
        ...

    @property
    def showing_goal(self) -> bool:
        """A goal is being shown by hand (``start_showing_goal`` until it is used or
        cancelled, or the table is set up anew): blocks may be dragged meanwhile."""
        ...

    @property
    def demo(self) -> DemoRecorder | None:
        """The demonstration being recorded, if any."""
        ...

    @property
    def execution(self) -> ExecutionState | None:
        """Where the latest execution (or replay) stands."""
        ...

    # ---- time and events ------------------------------------------------------------
    def advance(self, seconds: float) -> None: ...

    def subscribe(self, callback: Subscriber) -> None: ...

    def unsubscribe(self, callback: Subscriber) -> None: ...

    # ---- the table ------------------------------------------------------------------
    def reset(self, scene: str | Path | None = None) -> WorldState:
        """Set the table up as a scene describes it (the current one by default)."""
        ...

    def perceive(self) -> WorldState:
        """What the camera shows now (during an execution: its latest look)."""
        ...

    def place(self, name: str, pose: Pose) -> None:
        """Move a block by hand (X_WO of its centre)."""
        ...

    def remove(self, name: str) -> None: ...

    # ---- demonstration ------------------------------------------------------------
    def start_demo(self, arm: str, name: str = "action") -> WorldState:
        """Perceive (the world before) and relax ``arm``."""
        ...

    def relax(self) -> None: ...

    def hold(self) -> None: ...

    def jog(self, axis: str, step: float) -> Pose: ...

    def move_to(self, pose: Pose) -> Pose: ...

    def move_above(self, landmark: str, height: float) -> Pose:
        """The tool pointing down, ``height`` m above the top of a perceived landmark."""
        ...

    def gripper(self, action: str) -> str | None:
        """open/close (claw) or on/off (suction); another verb is a UserInputError. A grasp
        that holds nothing is marked on its step: its words are returned (else None)."""
        ...

    def save_pose(self) -> SavedPose: ...

    def demo_steps(self) -> tuple[DemoStep, ...]: ...

    def edit_demo(self, op: str, index: int, to: int | None,
                  anchor: str | None) -> tuple[DemoStep, ...]:
        """Delete, move or re-anchor a step of the running demonstration."""
        ...

    def finish_demo(self) -> TaughtAction:
        """Perceive again (the world after) and infer the taught action."""
        ...

    def finish_refinement(self, library: ActionLibrary,
                          action: str) -> tuple[ActionLibrary, Refinement]:
        """Finish the running demonstration as another showing of ``action``: the
        refined library and what changed (``teaching.refine``); DemonstrationMismatch in
        words when it is another kind of move."""
        ...

    def cancel_demo(self) -> None: ...

    # ---- a goal shown by hand ---------------------------------------------------------
    def start_showing_goal(self) -> WorldState:
        """Perceive the start and remember where each block stands."""
        ...

    def put_on(self, block: str, support: str) -> WorldState:
        """Set ``block`` down on ``support`` by hand (not by the robot)."""
        ...

    def arrange(self, scene: str | Path) -> WorldState:
        """Set the blocks a scene file names where it puts them, by hand."""
        ...

    def use_as_goal(self, *, all_on: bool = False) -> ShownGoal:
        """The shown arrangement's goal rows (``planning.shown_goal``); the table goes
        back to the start."""
        ...

    def cancel_showing_goal(self) -> WorldState:
        """Every block back where it stood at the start."""
        ...

    # ---- replay, planning, execution ----------------------------------------------
    def replay(self, library: ActionLibrary, action: str,
               binding: Mapping[str, str] | None = None) -> Outcome:
        """Run ``action`` of ``library`` once (its parameters on the landmarks named, by
        default those it was taught on); ok only when the camera sees it done."""
        ...

    def plan(self, library: ActionLibrary, goals: Sequence[str], *,
             world: WorldState | None = None) -> PlanResult: ...

    def start_execution(self, library: ActionLibrary, steps: Sequence[PlanStep | str],
                        goals: Sequence[str], *, max_replans: int | None = None) -> None:
        """Begin executing (refused while one runs); ``advance`` carries it out."""
        ...

    def execute(self, library: ActionLibrary, steps: Sequence[PlanStep | str],
                goals: Sequence[str], *, max_replans: int | None = None) -> Outcome:
        """Execute and wait until it is done, failed or stopped."""
        ...

    def outcome(self) -> Outcome | None:
        """How the latest execution ended (None while it runs, or before any)."""
        ...

    def stop(self) -> None:
        """Halt the arms where they are; an execution ends ``stopped``."""
        ...
