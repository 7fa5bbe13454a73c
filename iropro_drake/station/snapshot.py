"""Snapshots of a scene: the head camera's images and the ground-truth object poses."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraConfig, ConvertDepth32FTo16U, ImageDepth16U, ImageIo

from iropro_drake.knowledge.blocks import OBJECT_DIMS
from iropro_drake.station.scenario import camera_intrinsics
from iropro_drake.station.station import fix_default_inputs, make_station
from iropro_drake.world import Pose


def ground_truth(scenario, station, context) -> dict:
    """Object poses now (X_WO, bounding-box centre), dims, and the camera's pose and
    intrinsics, as plain JSON-ready data."""
    plant = station.GetSubsystemByName("plant")
    plant_context = plant.GetMyContextFromRoot(context)
    objects = []
    for obj in scenario.objects:
        body = plant.GetBodyByName(obj.type, plant.GetModelInstanceByName(obj.name))
        pose = Pose.from_matrix(plant.EvalBodyPoseInWorld(plant_context, body).GetAsMatrix4())
        objects.append(
            {
                "name": obj.name,
                "type": obj.type,
                "pose": pose.model_dump(),
                "dims": list(OBJECT_DIMS[obj.type]),
            }
        )
    X_WC = station.GetOutputPort("camera.X_WC").Eval(context)
    intrinsics = camera_intrinsics(scenario)
    return {
        "time": context.get_time(),
        "objects": objects,
        "camera": {
            "X_WC": Pose.from_matrix(X_WC.GetAsMatrix4()).model_dump(),
            "intrinsics": intrinsics.__dict__,
        },
    }


def _initial_state(scenario):
    """The station and a context of it at the scene's initial state, inputs at rest."""
    station = make_station(scenario=scenario)
    context = station.CreateDefaultContext()
    fix_default_inputs(station, context, scenario)
    return station, context


OVERVIEW_EYE = (2.3, -1.55, 2.0)
OVERVIEW_TARGET = (0.35, -0.05, 1.05)


def overview_camera(camera: CameraConfig) -> CameraConfig:
    """A copy of ``camera`` moved to look at robot and table from the front right."""
    eye, target = np.array(OVERVIEW_EYE), np.array(OVERVIEW_TARGET)
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    R_WC = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
    view = copy.deepcopy(camera)
    view.name, view.width, view.height = "overview", 1024, 768
    view.focal = CameraConfig.FovDegrees(y=40.0)
    view.X_PB = Transform(RigidTransform(R_WC, eye))
    view.z_far, view.clipping_far = 8.0, 10.0
    return view


def write_snapshot(scenario, out_dir: Path, *, overview: bool = False) -> list[Path]:
    """Writes rgb.png, depth.png (uint16 millimetres, 0 = no return) and objects.json for
    the scene's initial state, and with ``overview`` overview.png (a view of the whole
    station); returns the paths written."""
    paths = []
    if overview:
        view = dataclasses.replace(scenario, camera=overview_camera(scenario.camera))
        station, context = _initial_state(view)
        paths.append(out_dir / "overview.png")
        ImageIo().Save(station.GetOutputPort("camera.rgb_image").Eval(context), paths[-1])
    station, context = _initial_state(scenario)
    rgb = station.GetOutputPort("camera.rgb_image").Eval(context)
    depth = station.GetOutputPort("camera.depth_image").Eval(context)
    depth_mm = ImageDepth16U(depth.width(), depth.height())
    ConvertDepth32FTo16U(depth, depth_mm)
    rgb_path, depth_path, truth_path = (
        out_dir / "rgb.png",
        out_dir / "depth.png",
        out_dir / "objects.json",
    )
    ImageIo().Save(rgb, rgb_path)
    ImageIo().Save(depth_mm, depth_path)
    truth = ground_truth(scenario, station, context)
    truth_path.write_text(json.dumps(truth, indent=1, default=_plain) + "\n")
    return [*paths, rgb_path, depth_path, truth_path]


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(type(value).__name__)
