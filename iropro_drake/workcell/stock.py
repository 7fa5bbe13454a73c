"""The workcell's blocks: an inventory in the plant that every scene is set up from.

The plant holds, per block type, as many blocks as any scene in ``diagrams/`` uses at
once (model instances ``slot_<type>_<k>``). A scene puts the blocks it names on the table
(each scene name mapped to a slot of its type); the rest wait parked behind the robot,
out of the camera's view, their floating joints locked so they cost the solver nothing.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity

from iropro_drake.errors import UserInputError
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.scenario import SceneObject, replace
from iropro_drake.world import Pose

PARK_X, PARK_Z, PARK_SPACING = -0.8, 0.3, 0.15


def resolve_scene(scene: str | Path) -> Path:
    """A scene name (``task1``) or a YAML path."""
    path = Path(scene)
    if path.suffix != ".yaml":
        path = DIAGRAMS_DIR / f"{scene}.yaml"
    return path


def inventory(scenes: Sequence) -> Counter:
    """How many blocks of each type the scenes need at most at once."""
    needed: Counter = Counter()
    for scenario in scenes:
        for kind, count in Counter(o.type for o in scenario.objects).items():
            needed[kind] = max(needed[kind], count)
    return needed


class BlockStock:
    """The slots of the plant's block inventory and which scene block is in which."""

    def __init__(self, needed: Counter):
        self.slots = [(f"slot_{kind}_{k + 1}", kind)
                      for kind in sorted(needed) for k in range(needed[kind])]
        self._kind = dict(self.slots)
        self._names: dict[str, str] = {}
        self.plant = None

    def stocked(self, scenario):
        """``scenario`` with the whole inventory, parked, as its objects."""
        return replace(scenario, objects=[
            SceneObject(name=slot, type=kind, X_WO=Transform(self._park(slot)))
            for slot, kind in self.slots
        ])

    def check(self, scenario) -> None:
        stock = Counter(self._kind.values())
        for kind, count in Counter(o.type for o in scenario.objects).items():
            if count > stock[kind]:
                raise UserInputError(
                    f"objects: the workcell has {stock[kind]} block(s) of type {kind}, "
                    f"the scene asks for {count}"
                )

    def set_up(self, plant_context, scenario) -> None:
        """Each of the scene's blocks on its slot, at its pose; the other slots parked."""
        self.check(scenario)
        self._names = {}
        free = list(self.slots)
        for obj in scenario.objects:
            slot = next(s for s, kind in free if kind == obj.type)
            free = [(s, k) for s, k in free if s != slot]
            self._names[obj.name] = slot
            self._put(plant_context, slot, obj.X_WO.GetDeterministicValue(), locked=False)
        for slot, _ in free:
            self._put(plant_context, slot, self._park(slot), locked=True)

    def place(self, plant_context, name: str, pose: Pose) -> None:
        self._put(plant_context, self.slot_of(name), RigidTransform(pose.matrix()), locked=False)

    def remove(self, plant_context, name: str) -> None:
        slot = self.slot_of(name)
        self._put(plant_context, slot, self._park(slot), locked=True)
        del self._names[name]

    def pose(self, plant_context, name: str) -> Pose:
        X = self.plant.EvalBodyPoseInWorld(plant_context, self._body(self.slot_of(name)))
        return Pose.from_matrix(X.GetAsMatrix4())

    def names(self) -> list[str]:
        return sorted(self._names)

    def slot_of(self, name: str) -> str:
        if name not in self._names:
            raise UserInputError(f"block: no block {name!r} on the table "
                                 f"(blocks: {', '.join(sorted(self._names)) or 'none'})")
        return self._names[name]

    # ---- helpers ------------------------------------------------------------------------
    def _body(self, slot: str):
        return self.plant.GetBodyByName(self._kind[slot], self.plant.GetModelInstanceByName(slot))

    def _put(self, plant_context, slot: str, X_WO: RigidTransform, *, locked: bool) -> None:
        body = self._body(slot)
        joint = self.plant.get_joint(self.plant.GetJointIndices(body.model_instance())[0])
        joint.Unlock(plant_context)
        self.plant.SetFreeBodyPose(plant_context, body, X_WO)
        self.plant.SetFreeBodySpatialVelocity(
            plant_context, body, SpatialVelocity(np.zeros(3), np.zeros(3)))
        if locked:
            joint.Lock(plant_context)

    def _park(self, slot: str) -> RigidTransform:
        index = [s for s, _ in self.slots].index(slot)
        return RigidTransform([PARK_X, (index - 4) * PARK_SPACING, PARK_Z])
