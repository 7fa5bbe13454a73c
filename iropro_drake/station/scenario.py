"""Scenes as data: the ``Scenario`` schema, its loader and plain read-outs of a scene.

A scene file in ``diagrams/`` holds only what differs from ``diagrams/_station.yaml`` (the
robot, table, camera, positions and simulation settings shared by every scene): usually a
``description`` and the ``objects``. Both are loaded with Drake's ``yaml_load_typed``, the
scene on top of the shared defaults, as in Drake's ``examples/hardware_sim``.

Plain read-outs for perception, teaching and planning (no Drake types needed by callers
beyond numpy arrays):

- ``scenario.positions``: ``Position(name, xy, size)``, xy in the world (= base) frame.
- ``object_poses(scenario)``: ``PlacedObject(name, type, X_WO (4x4), dims)`` with O at the
  centre of the object's bounding box; ``scenario.objects`` holds the same as loaded.
- ``table_top_z(scenario)``: world z of the table surface; ``table_extent(scenario)``
  the table top's outline too (from the table's model file).
- ``camera_pose(scenario)`` (4x4 X_WC, Drake camera frame: +z out of the lens, +x right,
  +y down) and ``camera_intrinsics(scenario)``.
"""

import dataclasses
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump, yaml_load_file, yaml_load_typed
from pydrake.math import RollPitchYaw
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.sensors import CameraConfig
from pydrake.visualization import VisualizationConfig

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.blocks import block_dims, block_types, box_overlap
from iropro_drake.paths import DIAGRAMS_DIR, MODELS_DIR
from iropro_drake.robots import default_robot, robot_names
from iropro_drake.world import Intrinsics, Landmark, Pose

STATION_DEFAULTS = DIAGRAMS_DIR / "_station.yaml"
ROBOT_FILE = "robot.yaml"  # diagrams/<robot>/robot.yaml
TABLE_TOP_FRAME = "table::table_top"

# Two objects overlap when their boxes interpenetrate deeper than this (m); touching
# (stacked, side by side) is fine.
OVERLAP_TOLERANCE = 0.001
# An object's bottom may sink this far (m) into the table top, no further.
TABLE_TOLERANCE = 0.001


@dataclass
class Position:
    """A marked square on the table (scene name A, B, C or M; landmark ``pos<name>``)."""

    name: str = ""
    xy: list[float] = field(default_factory=lambda: [0.0, 0.0])
    size: float = 0.05
    rgba: list[float] = field(default_factory=lambda: [0.2, 0.2, 0.2, 1.0])


@dataclass(frozen=True)
class PlacedObject:
    """An object's name, type, initial pose X_WO (4x4, O at the bounding-box centre) and
    bounding-box dims (x, y, z)."""

    name: str
    type: str
    X_WO: np.ndarray
    dims: tuple[float, float, float]


@dataclass
class SceneObject:
    """One movable object: ``type`` names a model ``models/blocks/<type>.sdf``
    (``blocks.block_types()``); ``X_WO`` its initial pose (bounding-box centre)."""

    name: str = ""
    type: str = "cube"
    X_WO: Transform = field(default_factory=Transform)


@dataclass
class Gripper:
    """One end effector. ``name`` is its kind, the word taught actions and the planner's
    facts use: ``claw`` (two prismatic fingers, friction grasp) or ``suction``. ``model``
    is its model instance, ``tool_frame`` the frame at the tool tip (z out of the tool;
    a claw closes along its y). A claw's opening between its pads is
    ``closed_opening + q_1 + q_2`` over ``finger_joints``, each travelling
    0..``finger_travel`` (m); ``coupled`` fingers move as one (q_1 = q_2)."""

    name: str = ""
    model: str = ""
    tool_frame: str = ""
    finger_joints: list[str] = field(default_factory=list)
    closed_opening: float = 0.0
    finger_travel: float = 0.0
    coupled: bool = True
    finger_kp: float = 2000.0
    finger_kd: float = 20.0


@dataclass
class Arm:
    """One arm: its ``name`` (ports ``<name>_arm.*``, scenario poses keyed by it), its
    model instance, its 7 joints from the base out (actuators ``<joint>_motor``), PD gains
    per joint, the gripper it carries (a ``Gripper.name``), the hand frame kept clear of
    the table by IK, and the joint that turns the tool about its axis (IK seeds for wrist
    turns). The user reads it as "the <name> arm"."""

    name: str = ""
    model: str = ""
    joints: list[str] = field(default_factory=list)
    kp: list[float] = field(default_factory=list)
    kd: list[float] = field(default_factory=list)
    gripper: str = ""
    hand_frame: str = ""
    wrist_joint: int = 6


@dataclass
class Robot:
    """The robot of a scenario (``diagrams/<robot>/robot.yaml``): its name for the user,
    the frame keyframes call the torso (``base_frame``, welded to the world), its arms and
    its grippers."""

    name: str = ""
    base_frame: str = ""
    arms: list[Arm] = field(default_factory=list)
    # arm -> the marked positions (landmarks) it reaches pointing down, as IK finds them
    reach: dict[str, list[str]] = field(default_factory=dict)
    grippers: list[Gripper] = field(default_factory=list)

    def arm(self, name: str) -> Arm:
        for arm in self.arms:
            if arm.name == name:
                return arm
        known = ", ".join(a.name for a in self.arms)
        raise UserInputError(f"arm: {name!r} is not an arm of {self.name} (arms: {known})")

    def gripper(self, name: str) -> Gripper:
        for gripper in self.grippers:
            if gripper.name == name:
                return gripper
        raise UserInputError(f"gripper: {name!r} is not a gripper of {self.name}")

    def arm_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.arms)

    def gripper_of_arm(self) -> dict[str, str]:
        return {a.name: a.gripper for a in self.arms}


@dataclass
class Scenario:
    """Everything needed to build the station for one scene (see module docstring)."""

    description: str = ""
    robot: Robot = field(default_factory=Robot)
    simulation_duration: float = 5.0
    plant_config: MultibodyPlantConfig = field(default_factory=MultibodyPlantConfig)
    directives: list[ModelDirective] = field(default_factory=list)
    camera: CameraConfig = field(default_factory=CameraConfig)
    positions: list[Position] = field(default_factory=list)
    objects: list[SceneObject] = field(default_factory=list)
    # Joint positions (the arm's ``joints``) at the start, per arm name.
    initial_arm_positions: dict[str, list[float]] = field(default_factory=dict)
    # Joint positions where an arm waits out of the head camera's view between steps.
    clear_view_arm_positions: dict[str, list[float]] = field(default_factory=dict)
    # Joint positions of an arm working at the table: one more IK seed (beside the arm's
    # own and the demonstration's) where the waiting pose is in another configuration
    # than the work, so a move from there does not carry that configuration to the table.
    working_arm_positions: dict[str, list[float]] = field(default_factory=dict)
    # Initial opening between a claw's finger pads (m).
    initial_claw_opening: float = 0.07
    visualization: VisualizationConfig = field(default_factory=VisualizationConfig)


def robot_file(robot: str | None) -> Path:
    """``diagrams/<robot>/robot.yaml`` (None: the default robot); UserInputError naming
    the robots there are."""
    robot = default_robot() if robot is None else robot
    if robot not in robot_names():
        raise UserInputError(f"robot: {robot!r} is unknown (robots: {', '.join(robot_names())})")
    return DIAGRAMS_DIR / robot / ROBOT_FILE


def load_scenario(path: str | Path, robot: str | None = None):
    """Loads a scene file on top of ``diagrams/<robot>/robot.yaml`` (the robot, its
    camera and poses, the table) on top of ``diagrams/_station.yaml`` (positions and
    simulation settings every robot shares); returns a ``Scenario``.

    Raises UserInputError (naming the file and field) for a missing file, malformed YAML,
    an unknown field, an unknown object type or model file, a bad value, or an
    impossible scene (an object off the table or in it, two objects in one place).
    """
    path = Path(path)
    if not path.is_file():
        raise UserInputError(f"{path}: no such scene file")
    defaults = _load_yaml(robot_file(robot), _load_yaml(STATION_DEFAULTS, None))
    scenario = _load_yaml(path, defaults)
    _validate(scenario, path)
    return scenario


def _load_yaml(path: Path, defaults: Scenario | None) -> Scenario:
    try:
        if defaults is None:
            return yaml_load_typed(schema=Scenario, filename=str(path))
        return yaml_load_typed(schema=Scenario, filename=str(path), defaults=defaults)
    except Exception as error:  # yaml, schema and value errors all mean a bad file
        field_name = _bad_field(path)
        where = f"{path}: {field_name}" if field_name else f"{path}"
        raise UserInputError(f"{where}: {_one_line(error)}") from error


def _bad_field(path: Path) -> str:
    """The deepest field whose value alone fails to load (e.g. ``objects[1].X_WO``), or ''
    when the file is not even YAML."""
    try:
        document = yaml_load_file(str(path))
    except Exception:
        return ""
    if not isinstance(document, dict):
        return ""
    return _deepest_failure(document, lambda sub: sub, "")


def _loads(document: dict) -> bool:
    try:
        yaml_load_typed(schema=Scenario, data=yaml_dump(document))
    except Exception:
        return False
    return True


def _deepest_failure(node, wrap, where: str) -> str:
    """Descends into the first child of ``node`` that fails to load on its own; ``wrap``
    rebuilds a whole document around a replacement of ``node``."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key == "_tag":
                continue
            keep = {"_tag": node["_tag"]} if "_tag" in node else {}

            def rewrap(sub, key=key, keep=keep):
                return wrap({**keep, key: sub})

            if not _loads(rewrap(value)):
                return _deepest_failure(value, rewrap, f"{where}.{key}" if where else key)
    elif isinstance(node, list) and all(isinstance(item, dict) for item in node):
        for i, item in enumerate(node):

            def rewrap(sub):
                return wrap([sub])

            if not _loads(rewrap(item)):
                return _deepest_failure(item, rewrap, f"{where}[{i}]")
    return where


def _one_line(error: Exception) -> str:
    text = " ".join(str(error).split())
    if "incompatible function arguments" in text:
        return "wrong type or number of values"
    return text[:300] or type(error).__name__


def _validate(scenario, path: Path) -> None:
    names = set()
    for i, obj in enumerate(scenario.objects):
        where = f"{path}: objects[{i}]"
        if not re.fullmatch(r"[a-z][a-z0-9_]*", obj.name or ""):
            raise UserInputError(f"{where}.name: {obj.name!r} is not a lower-case identifier")
        if obj.name in names:
            raise UserInputError(f"{where}.name: {obj.name!r} is used twice")
        names.add(obj.name)
        if obj.type not in block_types():
            raise UserInputError(
                f"{where}.type: unknown object type {obj.type!r} "
                f"(known: {', '.join(block_types())})"
            )
        if not obj.X_WO.IsDeterministic():
            raise UserInputError(f"{where}.X_WO: must be a fixed transform")
    for i, pos in enumerate(scenario.positions):
        if len(pos.xy) != 2 or not all(np.isfinite(pos.xy)):
            raise UserInputError(f"{path}: positions[{i}].xy: need two finite numbers")
    arms = {arm.name: len(arm.joints) for arm in scenario.robot.arms}
    for name in ("initial_arm_positions", "clear_view_arm_positions",
                 "working_arm_positions"):
        for arm, q in getattr(scenario, name).items():
            if len(q) != arms.get(arm, -1):
                raise UserInputError(
                    f"{path}: {name}.{arm}: need an arm of the robot "
                    f"({', '.join(arms)}) with one value per joint"
                )
    for i, directive in enumerate(scenario.directives):
        model = directive.add_model
        if model is not None and not _model_file(model.file).is_file():
            raise UserInputError(
                f"{path}: directives[{i}].add_model.file: unknown model {model.file!r}"
            )
    if scenario.plant_config.time_step <= 0:
        raise UserInputError(f"{path}: plant_config.time_step: must be > 0 (discrete plant)")
    _check_placements(scenario, path)


def _check_placements(scenario, path: Path) -> None:
    """Each object stands over the table, not sunk into it, and no two share space."""
    table = table_extent(scenario)
    placed = object_poses(scenario)
    for i, obj in enumerate(placed):
        where = f"{path}: objects[{i}].X_WO"
        x, y, z = obj.X_WO[:3, 3]
        if not table.covers(x, y):
            raise UserInputError(
                f"{where}: {obj.name!r} at ({x:.3f}, {y:.3f}) is off the table "
                f"(its top spans x {table.x_range[0]:.3f}..{table.x_range[1]:.3f}, "
                f"y {table.y_range[0]:.3f}..{table.y_range[1]:.3f})"
            )
        bottom = z - _half_height(obj)
        if bottom < table.z - TABLE_TOLERANCE:
            raise UserInputError(
                f"{where}: {obj.name!r} reaches {table.z - bottom:.3f} m into the table "
                f"(its top is at z = {table.z:.3f})"
            )
        for j, other in enumerate(placed[:i]):
            if box_overlap(obj.X_WO, obj.dims, other.X_WO, other.dims) > OVERLAP_TOLERANCE:
                raise UserInputError(
                    f"{where}: {obj.name!r} overlaps {other.name!r} (objects[{j}])"
                )


def _half_height(obj) -> float:
    """Half the object's extent along world z (its box may be turned)."""
    return float(np.abs(obj.X_WO[2, :3]) @ np.asarray(obj.dims) / 2)


def _model_file(url: str) -> Path:
    prefix = "package://iropro_drake/models/"
    if url.startswith(prefix):
        return MODELS_DIR / url[len(prefix) :]
    return Path(url.removeprefix("file://"))


def scene_files() -> list[Path]:
    """Every scene in ``diagrams/`` (files starting with '_' are shared parts, not scenes)."""
    return sorted(p for p in DIAGRAMS_DIR.glob("*.yaml") if not p.name.startswith("_"))


def object_poses(scenario) -> list[PlacedObject]:
    """The scene's objects with their initial poses, as plain numpy data."""
    return [
        PlacedObject(
            name=obj.name,
            type=obj.type,
            X_WO=obj.X_WO.GetDeterministicValue().GetAsMatrix4(),
            dims=block_dims(obj.type),
        )
        for obj in scenario.objects
    ]


def position_xy(scenario, name: str) -> np.ndarray:
    for pos in scenario.positions:
        if pos.name == name:
            return np.array(pos.xy, dtype=float)
    raise KeyError(name)


def table_top_z(scenario) -> float:
    """World z of the table surface (from the weld of ``table::table_top``)."""
    for directive in scenario.directives:
        weld = directive.add_weld
        if weld is not None and weld.child == TABLE_TOP_FRAME:
            if weld.parent != "world":
                raise UserInputError(f"{TABLE_TOP_FRAME} must be welded to the world")
            return float(weld.X_PC.GetDeterministicValue().translation()[2])
    raise UserInputError(f"directives: no add_weld of {TABLE_TOP_FRAME}")


@dataclass(frozen=True)
class TableExtent:
    """The table's top surface in the world: centre (x, y), size along the table's own
    x and y, its yaw and its height z."""

    centre: tuple[float, float]
    size: tuple[float, float]
    yaw: float
    z: float

    def covers(self, x: float, y: float) -> bool:
        """True if the world point (x, y) is over the table top."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        dx, dy = x - self.centre[0], y - self.centre[1]
        along, across = c * dx + s * dy, -s * dx + c * dy
        return abs(along) <= self.size[0] / 2 and abs(across) <= self.size[1] / 2

    @property
    def x_range(self) -> tuple[float, float]:
        half = self._world_half_extent()[0]
        return self.centre[0] - half, self.centre[0] + half

    @property
    def y_range(self) -> tuple[float, float]:
        half = self._world_half_extent()[1]
        return self.centre[1] - half, self.centre[1] + half

    def _world_half_extent(self) -> np.ndarray:
        c, s = abs(np.cos(self.yaw)), abs(np.sin(self.yaw))
        return np.array([[c, s], [s, c]]) @ np.asarray(self.size) / 2


def table_extent(scenario) -> TableExtent:
    """The table top from the table's model file (the highest upper face of the box
    collision shapes of ``table::table_top``) and its weld in the scenario."""
    model, link_name = TABLE_TOP_FRAME.split("::")
    files = [d.add_model.file for d in scenario.directives
             if d.add_model is not None and d.add_model.name == model]
    welds = [d.add_weld for d in scenario.directives
             if d.add_weld is not None and d.add_weld.child == TABLE_TOP_FRAME]
    if len(files) != 1 or len(welds) != 1:
        raise UserInputError(f"directives: need one add_model {model!r} and one weld of "
                             f"{TABLE_TOP_FRAME}")
    X_WT = welds[0].X_PC.GetDeterministicValue().GetAsMatrix4()
    link = ET.parse(_model_file(files[0])).getroot().find(f"model/link[@name='{link_name}']")
    tops = []
    for collision in [] if link is None else link.findall("collision"):
        size = collision.findtext("geometry/box/size")
        if size is None:
            continue
        sx, sy, sz = (float(v) for v in size.split())
        x, y, z, roll, pitch, yaw = (float(v) for v in
                                     (collision.findtext("pose") or "0 0 0 0 0 0").split())
        X_TG = np.eye(4)
        X_TG[:3, :3] = RollPitchYaw(roll, pitch, yaw).ToRotationMatrix().matrix()
        X_TG[:3, 3] = x, y, z
        X_WG = X_WT @ X_TG
        if abs(X_WG[2, 2]) < 1 - 1e-9:
            raise UserInputError(f"{files[0]}: the table top's box must lie flat")
        centre = X_WG @ [0.0, 0.0, sz / 2, 1.0]
        heading = float(np.arctan2(X_WG[1, 0], X_WG[0, 0]))
        tops.append(TableExtent((float(centre[0]), float(centre[1])), (sx, sy), heading,
                                float(centre[2])))
    if not tops:
        raise UserInputError(f"{files[0]}: {link_name} has no box collision shape")
    return max(tops, key=lambda top: top.z)


def camera_intrinsics(scenario) -> Intrinsics:
    c = scenario.camera
    cx, cy = c.principal_point()
    return Intrinsics(c.width, c.height, c.focal_x(), c.focal_y(), float(cx), float(cy))


def welded_pose(scenario, frame: str) -> np.ndarray:
    """X_WF (4x4) of a frame welded to the world by the scenario's ``add_weld``s (directly
    or through other welds); UserInputError if it is not."""
    X_WF = np.eye(4)
    while frame != "world":
        welds = [d.add_weld for d in scenario.directives
                 if d.add_weld is not None and d.add_weld.child == frame]
        if len(welds) != 1:
            raise UserInputError(f"{frame}: not welded to the world by the directives")
        X_WF = welds[0].X_PC.GetDeterministicValue().GetAsMatrix4() @ X_WF
        frame = welds[0].parent
    return X_WF


def robot_base_pose(scenario) -> np.ndarray:
    """X_WB (4x4) of the robot's base frame (the torso anchor of keyframes)."""
    return welded_pose(scenario, scenario.robot.base_frame)


def camera_pose(scenario) -> np.ndarray:
    """X_WC (4x4) of the camera's colour/depth frame (both share one pose here)."""
    X_PB = scenario.camera.X_PB
    X_WP = welded_pose(scenario, X_PB.base_frame or "world")
    return (
        X_WP
        @ X_PB.GetDeterministicValue().GetAsMatrix4()
        @ scenario.camera.X_BC.GetDeterministicValue().GetAsMatrix4()
    )


def replace(scenario, **changes):
    """A copy of ``scenario`` with some fields changed (dataclasses.replace)."""
    return dataclasses.replace(scenario, **changes)


POSITION_MARKER_THICKNESS = 0.001  # the coloured squares drawn on the table top


def position_landmarks(scenario) -> list[Landmark]:
    """The marked positions A, B, C, M as landmarks ``posa`` ... on the table top."""
    z = table_top_z(scenario)
    return [
        Landmark(
            name=f"pos{p.name.lower()}",
            type="position",
            pose=Pose(xyz=(float(p.xy[0]), float(p.xy[1]), z)),
            dims=(p.size, p.size, POSITION_MARKER_THICKNESS),
        )
        for p in scenario.positions
    ]
