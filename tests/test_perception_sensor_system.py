"""The Kinect-like depth errors as a Drake system (what ``iropro eval --sensor kinect``
puts between the camera and the perception): a synthetic frame fixed on its input, the
noisy frame evaluated (no station, no rendering)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.sensors import ImageDepth32F

from iropro_drake.perception.sensor import KinectModel
from iropro_drake.perception.sensor_system import DepthSensorNoise

W, H = 80, 60
TABLE_M, BLOCK_M = 1.0, 0.8


def frame(system, *, seed: int, t: float) -> np.ndarray:
    context = system.CreateDefaultContext()
    image = ImageDepth32F(W, H)
    depth = np.full((H, W), TABLE_M, dtype=np.float32)
    depth[20:40, 30:50] = BLOCK_M  # a block in front of the table
    image.mutable_data[:, :, 0] = depth
    system.GetInputPort("depth_image").FixValue(context, AbstractValue.Make(image))
    system.set_seed(context, seed)
    context.SetTime(t)
    out = system.GetOutputPort("depth_image").Eval(context)
    return np.array(out.data, copy=True)[..., 0]


def test_the_frame_has_the_models_errors_and_follows_from_seed_and_time_alone():
    model = KinectModel()
    system = DepthSensorNoise(model, W, H)
    first = frame(system, seed=7, t=1.25)
    assert np.array_equal(first, frame(DepthSensorNoise(model, W, H), seed=7, t=1.25))
    assert not np.array_equal(first, frame(system, seed=7, t=1.3))
    assert not np.array_equal(first, frame(system, seed=8, t=1.25))
    table = first[:10, :]
    returned = table[table > 0]
    step = model.disparity_step * TABLE_M**2
    expected = np.hypot(model.sigma(np.array([TABLE_M]))[0], step / np.sqrt(12))
    assert np.std(returned - TABLE_M) == pytest.approx(expected, rel=0.25)
    assert np.any(first[19:21, 30:50] == 0)  # depth lost along the block's edge

