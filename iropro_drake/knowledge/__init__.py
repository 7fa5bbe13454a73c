"""World knowledge, as data on the ground floor: what kinds of things there are.

``types.yaml`` holds the type hierarchy, the typing rule and the rules for the static
predicates flat, thin and stackable, read by ``rules`` (``load_types``, ``TypeKnowledge``,
``static_atoms``); ``blocks`` reads each block type's size, mass and flat top from its
model file. Plain Python and numpy (no Drake): perception, planning, the station and the
workcell all read them here; the names they share are in ``iropro_drake.vocabulary`` and
the marked positions in ``iropro_drake.positions``.
"""

from iropro_drake.knowledge.rules import TypeKnowledge, default_types, load_types, static_atoms

__all__ = ["TypeKnowledge", "default_types", "load_types", "static_atoms"]
