"""The state as atoms: on, clear, flat, thin, stackable — from landmarks' geometry alone.

The same function describes a perception and a scene's ground truth, so the two can be
compared atom for atom. Blocks stand upright: a landmark's bottom is its centre z minus
half its height.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from iropro_drake.knowledge.rules import TypeKnowledge, static_atoms
from iropro_drake.world import Atom, Landmark, Pose


def bottom_z(landmark: Landmark) -> float:
    return landmark.pose.xyz[2] - landmark.dims[2] / 2.0


def support_of(obj: Landmark, others: Sequence[Landmark], tolerance: float) -> Landmark | None:
    """The object ``obj`` stands on: its top meets obj's bottom (within ``tolerance``)
    and obj's centre lies over its footprint (grown by ``tolerance``); the highest such,
    and of those as high the one whose footprint the centre is least outside of (a cube
    on a base beside another base's end is on the base under it)."""
    return _support_of(obj, others, tolerance, Pose.rotations([o.pose for o in others]),
                       [o.top_z for o in others])


def _support_of(
    obj: Landmark, others: Sequence[Landmark], tolerance: float, rotations: np.ndarray,
    tops: Sequence[float],
) -> Landmark | None:
    """``support_of``, with the rotation and the top of each of ``others`` (worked out
    once for all)."""
    found = []  # (under, its top, how far the centre is outside its footprint)
    bottom = bottom_z(obj)
    for under, rotation, top in zip(others, rotations, tops, strict=True):
        if under is obj or abs(top - bottom) > tolerance:
            continue
        offset = rotation.T @ (np.subtract(obj.pose.xyz, under.pose.xyz))
        beyond = np.abs(offset[:2]) - np.asarray(under.dims[:2]) / 2.0
        if (beyond <= tolerance).all():
            found.append((under, top, float(np.linalg.norm(np.maximum(beyond, 0.0)))))
    if not found:
        return None
    highest = max(top for _, top, _ in found)
    return min((f for f in found if f[1] >= highest - tolerance), key=lambda f: f[2])[0]


def nearest_position(
    obj: Landmark, positions: Sequence[Landmark], max_distance: float
) -> Landmark | None:
    """The position whose centre is nearest obj's in xy, if within ``max_distance``."""
    best, best_distance = None, max_distance
    x, y = obj.pose.xyz[:2]
    for position in positions:
        distance = float(np.hypot(x - position.pose.xyz[0], y - position.pose.xyz[1]))
        if distance <= best_distance:
            best, best_distance = position, distance
    return best


def state_atoms(
    objects: Sequence[Landmark],
    positions: Sequence[Landmark],
    *,
    table_z: float,
    knowledge: TypeKnowledge,
    on_distance: float,
    tolerance: float,
) -> tuple[Atom, ...]:
    """Every true atom, sorted. ``(on o p)`` needs o resting on the table (bottom within
    ``tolerance`` of ``table_z``, nothing under it) within ``on_distance`` of p."""
    atoms: set[Atom] = set()
    rotations = Pose.rotations([obj.pose for obj in objects])
    tops = [obj.top_z for obj in objects]
    for obj in objects:
        under = _support_of(obj, objects, tolerance, rotations, tops)
        if under is None and abs(bottom_z(obj) - table_z) <= tolerance:
            under = nearest_position(obj, positions, on_distance)
        if under is not None:
            atoms.add(Atom(predicate="on", args=(obj.name, under.name)))
    covered = {atom.args[1] for atom in atoms}
    elements = [*objects, *positions]
    atoms |= {Atom(predicate="clear", args=(e.name,)) for e in elements if e.name not in covered}
    atoms |= static_atoms({e.name: e.type for e in elements}, knowledge)
    return tuple(sorted(atoms, key=lambda a: (a.predicate, a.args)))
