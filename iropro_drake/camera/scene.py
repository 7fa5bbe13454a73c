"""The station's scenes for perception: rendered frames, ground truth, a configured Perception.

Imports the station (and so pydrake) — for the CLI, tests and benchmarks, not for the
plain perception functions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.common.schema import Transform
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.blocks import OBJECT_DIMS
from iropro_drake.paths import PACKAGE_XML
from iropro_drake.perception.geometry import Intrinsics, TableTop
from iropro_drake.perception.naming import Detection, assign_names
from iropro_drake.perception.pipeline import Perception, PerceptionConfig
from iropro_drake.perception.sensor import SensorKind, sensor_model
from iropro_drake.station.scenario import (
    TABLE_TOP_FRAME,
    PlacedObject,
    SceneObject,
    camera_intrinsics,
    object_poses,
    position_landmarks,
    replace,
    table_top_z,
)
from iropro_drake.station.station import fix_default_inputs, make_station
from iropro_drake.world import Landmark


def intrinsics_of(scenario) -> Intrinsics:
    return camera_intrinsics(scenario)


def true_detection(obj: PlacedObject) -> Detection:
    """A placed object as perception would report it: frame x along the shorter side."""
    X_WB = np.array(obj.X_WO, dtype=float)
    dx, dy, dz = obj.dims
    if dx > dy:
        X_WB[:3, :2] = np.stack([X_WB[:3, 1], -X_WB[:3, 0]], axis=1)
        dx, dy = dy, dx
    return Detection(obj.type, 1.0, X_WB, (dx, dy, dz))


def true_landmarks(objects: list[PlacedObject]) -> list[Landmark]:
    """Ground-truth object landmarks, named as perception names them."""
    return assign_names([true_detection(o) for o in objects])


def scene_truth(scenario) -> list[Landmark]:
    return true_landmarks(object_poses(scenario))


def table_top(scenario) -> TableTop:
    """The table's top surface, read from the table's model and its weld in the scenario:
    the upper face of the highest box among the collision shapes of ``table::table_top``."""
    model, body_name = TABLE_TOP_FRAME.split("::")
    directives = [
        d for d in scenario.directives
        if (d.add_model is not None and d.add_model.name == model)
        or (d.add_weld is not None and d.add_weld.child == TABLE_TOP_FRAME)
    ]
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    ProcessModelDirectives(ModelDirectives(directives=directives), plant, parser)
    plant.Finalize()
    body = plant.GetBodyByName(body_name)
    X_WB = plant.EvalBodyPoseInWorld(plant.CreateDefaultContext(), body)
    inspector = scene_graph.model_inspector()
    tops = []
    for geometry in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(geometry)
        if isinstance(shape, Box):
            X_WG = X_WB @ inspector.GetPoseInFrame(geometry)
            centre = X_WG.multiply([0.0, 0.0, shape.height() / 2.0])
            tops.append((float(centre[2]), X_WG, centre, shape))
    if not tops:
        raise UserInputError(f"{TABLE_TOP_FRAME}: the table model has no box collision shape")
    z, X_WG, centre, shape = max(tops, key=lambda top: top[0])
    R = X_WG.rotation().matrix()
    return TableTop(
        centre=(float(centre[0]), float(centre[1])),
        size=(float(shape.width()), float(shape.depth())),
        z=z,
        yaw=float(np.arctan2(R[1, 0], R[0, 0])),
    )


def perception_for(scenario, config: PerceptionConfig | None = None) -> Perception:
    """Perception set up for a scene's camera, table top and marked positions, typing
    what it sees among the scene's block types (``scene_types``)."""
    perception = Perception(
        intrinsics=intrinsics_of(scenario),
        table=table_top(scenario),
        positions=position_landmarks(scenario),
        config=config,
    )
    perception.use_catalogue(scene_types(scenario))
    return perception


def scene_types(scenario) -> frozenset[str] | None:
    """The block types a scene holds (the blocks on its table can be nothing else);
    None for a scene without blocks (then any type may be seen)."""
    return frozenset(o.type for o in scenario.objects) or None


@dataclass(frozen=True)
class Frame:
    """One rendered head-camera frame: depth (H, W) float32 metres and X_WC (4x4)."""

    depth: np.ndarray
    X_WC: np.ndarray


def render_frame(
    scenario,
    *,
    arm_positions: Mapping[str, Sequence[float]] | None = None,
    sensor: SensorKind | str = SensorKind.IDEAL,
    seed: int = 0,
):
    """Builds the scene's station and renders the head camera once, objects at their
    initial poses; ``arm_positions`` ({arm: its joints}) poses the arms.
    ``sensor`` adds that camera's errors to the rendered depth (``perception.sensor``),
    drawn from ``seed``."""
    station = make_station(scenario=scenario)
    context = station.CreateDefaultContext()
    fix_default_inputs(station, context, scenario)
    if arm_positions:
        plant = station.GetSubsystemByName("plant")
        plant_context = plant.GetMyMutableContextFromRoot(context)
        for side, q in arm_positions.items():
            instance = plant.GetModelInstanceByName(f"{side}_arm")
            plant.SetPositions(plant_context, instance, np.asarray(q, dtype=float))
    image = station.GetOutputPort("camera.depth_image").Eval(context)
    X_WC = station.GetOutputPort("camera.X_WC").Eval(context).GetAsMatrix4()
    depth = np.array(image.data, dtype=np.float32)[..., 0]
    model = sensor_model(sensor)
    if model is not None:
        depth = model.apply(depth, np.random.default_rng(seed))
    return Frame(depth, X_WC)


def with_objects(scenario, objects: Sequence[tuple[str, str, Sequence[float], float]]):
    """A copy of ``scenario`` holding ``objects`` = (name, type, (x, y, bottom above the
    table), yaw) instead of its own; bottom 0 stands on the table."""
    table_z = table_top_z(scenario)
    placed = []
    for name, type_name, (x, y, bottom), yaw in objects:
        centre = (x, y, table_z + bottom + OBJECT_DIMS[type_name][2] / 2.0)
        X_WO = RigidTransform(RollPitchYaw(0.0, 0.0, yaw), centre)
        placed.append(SceneObject(name=name, type=type_name, X_WO=Transform(X_WO)))
    return replace(scenario, objects=placed)
