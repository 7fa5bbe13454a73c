"""What hangs from a gripper: the mass its contacts carry (the plant's contact results).

A block is carried when everything it touches is the gripper or another carried block:
nothing under it (the table, a block left behind) bears its weight, so the gripper does.
The carried mass is the sum of those blocks' masses: the weight a wrist load cell would
read, from the contact results alone (point pairs and hydroelastic surfaces alike).
"""

from __future__ import annotations

from collections.abc import Iterable

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import BasicVector, LeafSystem


def carried(touching: Iterable[tuple[int, int]], gripper: set[int],
            free: dict[int, float]) -> float:
    """The mass (kg) of the ``free`` bodies (index -> mass) carried by the ``gripper``'s
    bodies, given the pairs of body indices in contact."""
    neighbours: dict[int, set[int]] = {}
    for a, b in touching:
        neighbours.setdefault(a, set()).add(b)
        neighbours.setdefault(b, set()).add(a)
    # Blocks that touch nothing but the gripper and other such blocks (a held stack).
    hanging = {body for body in free if body in neighbours}
    changed = True
    while changed:
        changed = False
        for body in list(hanging):
            if any(n not in gripper and n not in hanging for n in neighbours[body]):
                hanging.discard(body)
                changed = True
    # Of those, the ones joined to the gripper through contacts.
    reached, frontier = set(), [b for b in hanging if neighbours[b] & gripper]
    while frontier:
        body = frontier.pop()
        if body not in reached:
            reached.add(body)
            frontier += [n for n in neighbours[body] if n in hanging]
    return float(sum(free[b] for b in reached))


class CarriedMass(LeafSystem):
    """The mass hanging from one gripper.

    Input ports:
      contact_results (abstract ContactResults): the plant's.
    Output ports:
      mass (1): kg carried by the gripper's bodies now.
    """

    def __init__(self, plant, gripper_instance, free_bodies):
        super().__init__()
        self._body_of = {}  # collision geometry -> body index (hydroelastic surfaces)
        for index in range(plant.num_bodies()):
            body = plant.get_body(BodyIndex(index))
            for geometry in plant.GetCollisionGeometriesForBody(body):
                self._body_of[geometry] = index
        self._gripper = {int(i) for i in plant.GetBodyIndices(gripper_instance)}
        self._free = {int(b.index()): float(b.default_mass()) for b in free_bodies}
        self._contacts = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self.DeclareVectorOutputPort("mass", 1, self._calc_mass)

    def _pairs(self, results: ContactResults):
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            yield int(info.bodyA_index()), int(info.bodyB_index())
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            yield self._body_of[surface.id_M()], self._body_of[surface.id_N()]

    def _calc_mass(self, context, output: BasicVector):
        results = self._contacts.Eval(context)
        output.SetAtIndex(0, carried(self._pairs(results), self._gripper, self._free))
