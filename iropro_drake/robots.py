"""The robots the scenario files describe, as plain data (no Drake).

Each folder ``diagrams/<robot>/robot.yaml`` is a robot; ``diagrams/_robots.yaml`` names the
default one. The station reads the full description with Drake's loader
(``station.scenario.Robot``); the layers that need only names -- planning's reach facts,
taught actions' arms, the GUI's choices -- read them here. An arm's name means the same
gripper on every robot (a taught action records its arm), which ``gripper_of_arm``
checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from iropro_drake.knowledge.grippers import CLAW, ClawGeometry
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.positions import load_plain_yaml

ROBOT_FILE = "robot.yaml"
DEFAULTS_FILE = DIAGRAMS_DIR / "_robots.yaml"


@dataclass(frozen=True)
class RobotNames:
    """A robot's folder name, what the user calls it, its arms -> grippers (in the
    scenario's order) and its claw's pads (what the claw can hold)."""

    folder: str
    name: str
    arms: tuple[tuple[str, str], ...]
    reach: tuple[tuple[str, tuple[str, ...]], ...] = ()  # arm -> positions it reaches
    claw: ClawGeometry = CLAW

    @property
    def arm_names(self) -> tuple[str, ...]:
        return tuple(arm for arm, _ in self.arms)

    def arm_with(self, gripper: str) -> str | None:
        """The first arm carrying ``gripper``, or None."""
        return next((arm for arm, carried in self.arms if carried == gripper), None)


def robot_names() -> tuple[str, ...]:
    """The robots a scene can be loaded with (folders holding robot.yaml), sorted."""
    return tuple(sorted(p.parent.name for p in DIAGRAMS_DIR.glob(f"*/{ROBOT_FILE}")))


@cache
def default_robot() -> str:
    return str(load_plain_yaml(DEFAULTS_FILE)["default"])


@cache
def robot(folder: str | None = None) -> RobotNames:
    """The names of ``folder``'s robot (None: the default robot). KeyError if unknown."""
    folder = default_robot() if folder is None else folder
    if folder not in robot_names():
        raise KeyError(folder)
    section = load_plain_yaml(DIAGRAMS_DIR / folder / ROBOT_FILE)["robot"]
    arms = tuple((str(a["name"]), str(a["gripper"])) for a in section["arms"])
    reach = tuple((str(arm), tuple(str(p) for p in names))
                  for arm, names in section.get("reach", {}).items())
    return RobotNames(folder, str(section["name"]), arms, reach,
                      _claw_geometry(section.get("grippers", ())))


def _claw_geometry(grippers) -> ClawGeometry:
    """The scenario's claw (its pads' closed opening and each finger's travel), or the
    default claw when the robot has none."""
    claw = next((g for g in grippers if g.get("name") == "claw"), None)
    if claw is None:
        return CLAW
    return ClawGeometry(float(claw.get("closed_opening", 0.0)),
                        float(claw.get("finger_travel", 0.0)))


@cache
def gripper_of_arm() -> dict[str, str]:
    """Every robot's arm -> the gripper it carries; ValueError if two robots give one arm
    name different grippers."""
    found: dict[str, str] = {}
    for folder in robot_names():
        for arm, gripper in robot(folder).arms:
            if found.setdefault(arm, gripper) != gripper:
                raise ValueError(f"arm {arm!r} carries {found[arm]} and {gripper}")
    return dict(sorted(found.items()))


def add_robot_argument(parser) -> None:
    """``--robot NAME`` on a command: the robot's scenario folder (default: the default)."""
    parser.add_argument("--robot", choices=robot_names(), default=None,
                        help=f"the robot (its scenario folder in diagrams/; default "
                        f"{default_robot()})")


def all_arms() -> tuple[str, ...]:
    """Every robot's arm names, sorted (what a taught action may record)."""
    return tuple(gripper_of_arm())


ARMS = all_arms()


def arm_words(arm: str) -> str:
    """How the user reads an arm: "the left arm"."""
    return f"the {arm} arm"
