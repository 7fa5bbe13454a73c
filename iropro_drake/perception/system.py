"""The perception as a Drake system: depth image and camera pose in, landmarks out."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F

from iropro_drake.perception.pipeline import Perception


class PerceptionSystem(LeafSystem):
    """Segments a depth frame into named, typed boxes.

    Input ports:
      ``depth_image`` (ImageDepth32F, metres along the optical axis) of a camera with the
      intrinsics ``perception.intrinsics``.
      ``X_WC`` (abstract RigidTransform) the camera's optical frame in the world.
    Output port:
      ``landmarks`` (abstract list of iropro_drake.world.Landmark) the detected blocks,
      named ``<type><k>`` in reading order. Computed only when evaluated (and cached
      until an input changes); the system has no state and no periodic events.
    """

    def __init__(self, perception: Perception):
        super().__init__()
        self._perception = perception
        K = perception.intrinsics
        self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(K.width, K.height))
        )
        self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        self.DeclareAbstractOutputPort(
            "landmarks", lambda: AbstractValue.Make(list()), self._calc_landmarks
        )

    @property
    def perception(self) -> Perception:
        return self._perception

    def _calc_landmarks(self, context, output) -> None:
        image = self.get_input_port(0).Eval(context)
        X_WC = self.get_input_port(1).Eval(context)
        depth = np.asarray(image.data, dtype=np.float32)[..., 0]
        output.set_value(self._perception.landmarks(depth, X_WC.GetAsMatrix4()))
