"""The perception as a Drake system: depth image and camera pose in, landmarks out."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageDepth32F

from iropro_drake.perception.pipeline import Perception
from iropro_drake.world import WorldState


class PerceptionSystem(LeafSystem):
    """Segments a depth frame into named, typed boxes.

    Input ports:
      ``depth_image`` (ImageDepth32F, metres along the optical axis) of a camera with the
      intrinsics ``perception.intrinsics``.
      ``X_WC`` (abstract RigidTransform) the camera's optical frame in the world.
      ``previous`` (abstract list of Landmark, optional) what was known before (e.g. a
      supervisor's mental model): a block matching one keeps its name.
    Output ports:
      ``landmarks`` (abstract list of iropro_drake.world.Landmark) the detected blocks,
      named ``<type><k>`` in reading order unless ``previous`` names them.
      ``world_state`` (abstract WorldState) positions, blocks and the atoms true of them.
    Both are computed only when evaluated (and cached until an input changes); the
    system has no state and no periodic events.
    """

    def __init__(self, perception: Perception):
        super().__init__()
        self._perception = perception
        K = perception.intrinsics
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(K.width, K.height))
        )
        self._X_WC = self.DeclareAbstractInputPort("X_WC", AbstractValue.Make(RigidTransform()))
        self._previous = self.DeclareAbstractInputPort("previous", AbstractValue.Make(list()))
        self.DeclareAbstractOutputPort(
            "landmarks", lambda: AbstractValue.Make(list()), self._calc_landmarks
        )
        self.DeclareAbstractOutputPort(
            "world_state", lambda: AbstractValue.Make(WorldState()), self._calc_world_state
        )

    @property
    def perception(self) -> Perception:
        return self._perception

    def _frame(self, context):
        image = self._depth.Eval(context)
        depth = np.asarray(image.data, dtype=np.float32)[..., 0]
        previous = self._previous.Eval(context) if self._previous.HasValue(context) else []
        return depth, self._X_WC.Eval(context).GetAsMatrix4(), list(previous)

    def _calc_landmarks(self, context, output) -> None:
        output.set_value(self._perception.landmarks(*self._frame(context)))

    def _calc_world_state(self, context, output) -> None:
        output.set_value(self._perception.perceive(*self._frame(context)))
