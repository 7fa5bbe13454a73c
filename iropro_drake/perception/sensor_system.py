"""A camera's depth errors as a Drake system: ideal depth in, the sensor's depth out.

Wraps ``perception.sensor`` (plain numpy) for a diagram: between the station's rendered
depth and the perception system. The noise of a frame is drawn from the system's seed
(a parameter) and the frame's simulated time alone, so the same run gives the same
frames on any worker and in a replay, and evaluating the port twice at one instant
gives one frame.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageDepth32F

from iropro_drake.perception.sensor import KinectModel


class DepthSensorNoise(LeafSystem):
    """The model's errors on each depth frame.

    Input port:
      ``depth_image`` (ImageDepth32F, metres) the ideal (rendered) frame.
    Output port:
      ``depth_image`` (ImageDepth32F, metres; 0 = no return) as the sensor returns it,
      computed only when evaluated.
    Parameter: the seed (``set_seed``); with the frame's time in milliseconds it seeds
    the frame's random numbers. No state, no periodic events.
    """

    def __init__(self, model: KinectModel, width: int, height: int):
        super().__init__()
        self._model = model
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(width, height)))
        self._seed = self.DeclareNumericParameter(BasicVector([0.0]))
        self.DeclareAbstractOutputPort(
            "depth_image", lambda: AbstractValue.Make(ImageDepth32F(width, height)),
            self._calc_depth)

    def set_seed(self, context, seed: int) -> None:
        """Seed the frames of ``context`` (its own context) from now on."""
        context.get_mutable_numeric_parameter(self._seed).SetAtIndex(0, float(seed))

    def _calc_depth(self, context, output) -> None:
        seed = int(context.get_numeric_parameter(self._seed).GetAtIndex(0))
        frame_ms = int(round(context.get_time() * 1000.0))
        rng = np.random.default_rng([seed, frame_ms])
        ideal = np.asarray(self._depth.Eval(context).data, dtype=np.float32)[..., 0]
        noisy = self._model.apply(ideal, rng)
        image = output.get_mutable_value()
        image.mutable_data[:, :, 0] = noisy
