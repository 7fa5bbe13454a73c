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

from iropro_drake.station.blocks import OBJECT_DIMS
from iropro_drake.station.scenario import camera_intrinsics
from iropro_drake.station.scripted import StationRunner
from iropro_drake.world import Pose


def ground_truth(runner: StationRunner) -> dict:
    """Object poses now (X_WO, bounding-box centre), dims, and the camera's pose and
    intrinsics, as plain JSON-ready data."""
    objects = []
    for obj in runner.scenario.objects:
        pose = Pose.from_matrix(runner.object_pose(obj.name))
        objects.append(
            {
                "name": obj.name,
                "type": obj.type,
                "pose": pose.model_dump(),
                "dims": list(OBJECT_DIMS[obj.type]),
            }
        )
    X_WC = runner.station.GetOutputPort("camera.X_WC").Eval(runner.context)
    intrinsics = camera_intrinsics(runner.scenario)
    return {
        "time": runner.time,
        "objects": objects,
        "camera": {
            "X_WC": Pose.from_matrix(X_WC.GetAsMatrix4()).model_dump(),
            "intrinsics": intrinsics.__dict__,
        },
    }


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
        runner = StationRunner(view)
        image = runner.station.GetOutputPort("camera.rgb_image").Eval(runner.context)
        paths.append(out_dir / "overview.png")
        ImageIo().Save(image, paths[-1])
    runner = StationRunner(scenario)
    rgb = runner.station.GetOutputPort("camera.rgb_image").Eval(runner.context)
    depth = runner.station.GetOutputPort("camera.depth_image").Eval(runner.context)
    depth_mm = ImageDepth16U(depth.width(), depth.height())
    ConvertDepth32FTo16U(depth, depth_mm)
    rgb_path, depth_path, truth_path = (
        out_dir / "rgb.png",
        out_dir / "depth.png",
        out_dir / "objects.json",
    )
    ImageIo().Save(rgb, rgb_path)
    ImageIo().Save(depth_mm, depth_path)
    truth_path.write_text(json.dumps(ground_truth(runner), indent=1, default=_plain) + "\n")
    return [*paths, rgb_path, depth_path, truth_path]


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(type(value).__name__)
