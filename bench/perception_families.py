"""Scene families of issue 20 for ``bench/perception.py``: blocks that touch or nearly
touch, off-centre stacks, crowded tables. Each sampler returns the blocks of one scene
(``bench/perception.py``'s ``Block``), truth kept as built; None when no placement fit.
"""

from __future__ import annotations

from itertools import combinations_with_replacement

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from iropro_drake.perception.segmentation.rectangles import Rectangle, distance_to_rectangle

TYPES = ("cube", "base", "roof")
PAIRS = tuple(combinations_with_replacement(TYPES, 2))  # every type pair, 6
NEAR_GAP = (0.0, 0.010)  # touching to 10 mm apart
OFFSET_M = 0.015  # an upper block's centre within this of the one under it
TURN_RAD = np.radians(20.0)  # ... and turned up to this from it
STACKS_OF_TWO = (("base", "cube"), ("cube", "roof"), ("base", "roof"), ("cube", "cube"),
                 ("base", "base"))
STACKS_OF_THREE = (("base", "cube", "roof"), ("cube", "cube", "roof"), ("base", "base", "cube"))
CROWD = (8, 10)  # blocks on a crowded table
POOL_OF_EACH = 6  # the renderer's blocks of each type
FREE_GAP = 0.02  # a column placed freely stays this far from the others


def footprint(X_WO: np.ndarray, dims) -> Rectangle:
    """A block's footprint as a plane rectangle in world xy."""
    return Rectangle(np.asarray(X_WO[:2, 3]), np.asarray(X_WO[:2, 0]), tuple(dims[:2]))


def rectangle_corners(r: Rectangle) -> np.ndarray:
    x = r.axis * r.size[0] / 2.0
    y = np.array([-r.axis[1], r.axis[0]]) * r.size[1] / 2.0
    return np.array([r.centre + sx * x + sy * y for sx in (-1, 1) for sy in (-1, 1)])


def gap(a: Rectangle, b: Rectangle) -> float:
    """Distance between two rectangles (0 when they overlap: no side of either separates
    them)."""
    corners_a, corners_b = rectangle_corners(a), rectangle_corners(b)
    for r in (a, b):
        for axis in (r.axis, np.array([-r.axis[1], r.axis[0]])):
            pa, pb = corners_a @ axis, corners_b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                return float(min(distance_to_rectangle(corners_a, b).min(),
                                 distance_to_rectangle(corners_b, a).min()))
    return 0.0


def at_gap(fixed: Rectangle, size, yaw: float, direction: float, wanted: float) -> np.ndarray:
    """The centre of a rectangle of ``size`` turned ``yaw`` that lies ``wanted`` from
    ``fixed`` along ``direction`` (bisection: the gap grows with the distance)."""
    u = np.array([np.cos(direction), np.sin(direction)])
    axis = np.array([np.cos(yaw), np.sin(yaw)])
    lo, hi = 0.0, 0.5
    for _ in range(40):
        mid = (lo + hi) / 2.0
        if gap(fixed, Rectangle(fixed.centre + mid * u, axis, tuple(size[:2]))) < wanted:
            lo = mid
        else:
            hi = mid
    return fixed.centre + hi * u


class FamilySampler:
    """Places columns (a block or a stack) for the families, using the base sampler's
    checks: in view, on the table, not ambiguous between positions."""

    def __init__(self, sampler, sizes):
        self.sampler, self.sizes = sampler, sizes

    def column(self, rng, types, xy, yaw, first, offsets=True):
        """Blocks of a column at ``xy``; each upper one off the one under it by up to
        OFFSET_M and TURN_RAD (``offsets``)."""
        blocks, bottom, centre = [], self.sampler.table.z, np.asarray(xy, dtype=float)
        for k, type_name in enumerate(types):
            if k and offsets:
                radius, angle = rng.uniform(0, OFFSET_M), rng.uniform(0, 2 * np.pi)
                centre = centre + radius * np.array([np.cos(angle), np.sin(angle)])
                yaw += rng.uniform(-TURN_RAD, TURN_RAD)
            height = self.sizes[type_name][2]
            X = RigidTransform(RollPitchYaw(0, 0, yaw), [*centre, bottom + height / 2])
            blocks.append((type_name, X.GetAsMatrix4()))
            bottom += height
        return blocks

    def accept(self, blocks, others, first):
        """The column's ``Block``s if it fits (in view, on the table, apart from
        ``others``' blocks in 3D, its position unambiguous), else None."""
        from perception import Block  # the bench's own type

        if not self.sampler._fits("table", blocks):
            return None
        for type_name, X in blocks:
            lo, hi = X[2, 3] - self.sizes[type_name][2] / 2, X[2, 3] + self.sizes[type_name][2] / 2
            for other in others:
                o_dims = self.sizes[other.type]
                o_lo, o_hi = other.X_WO[2, 3] - o_dims[2] / 2, other.X_WO[2, 3] + o_dims[2] / 2
                if min(hi, o_hi) - max(lo, o_lo) > 1e-4 and gap(
                        footprint(X, self.sizes[type_name]), footprint(other.X_WO, o_dims)) <= 0:
                    return None
        ok, under = self.sampler.support(blocks[0][1][:2, 3])
        if not ok:
            return None
        names = [f"{t}_{first + k}" for k, (t, _) in enumerate(blocks)]
        supports = [under, *names[:-1]]
        return [Block(name, t, X, on)
                for name, (t, X), on in zip(names, blocks, supports, strict=True)]

    def free_xy(self, rng):
        return self.sampler.random_xy(rng)

    def near(self, rng, anchor, types, first, others, offsets=True):
        """A column next to ``anchor`` (a ``Block`` on the table), 0-10 mm from it."""
        for _ in range(100):
            yaw = rng.uniform(0, 2 * np.pi)
            xy = at_gap(footprint(anchor.X_WO, self.sizes[anchor.type]), self.sizes[types[0]],
                        yaw, rng.uniform(0, 2 * np.pi), rng.uniform(*NEAR_GAP))
            placed = self.accept(self.column(rng, types, xy, yaw, first, offsets), others,
                                 first)
            if placed is not None:
                return placed
        return None

    def free(self, rng, types, first, others, offsets=True):
        """A column anywhere, FREE_GAP from every other block."""
        for _ in range(300):
            yaw = rng.uniform(0, 2 * np.pi)
            column = self.column(rng, types, self.free_xy(rng), yaw, first, offsets)
            rects = [footprint(X, self.sizes[t]) for t, X in column]
            if any(gap(r, footprint(o.X_WO, self.sizes[o.type])) < FREE_GAP
                   for r in rects for o in others):
                continue
            placed = self.accept(column, others, first)
            if placed is not None:
                return placed
        return None

    def pair(self, rng, index):
        """Family 1: two blocks of the index's type pair, 0-10 mm apart, random yaw."""
        a, b = PAIRS[index % len(PAIRS)]
        for _ in range(20):
            first = self.free(rng, (a,), 0, [])
            if first is None:
                continue
            second = self.near(rng, first[0], (b,), 1, first)
            if second is not None:
                return first + second
        return None

    def stack(self, rng, index):
        """Family 2: one stack of two (even index) or three, off-centre."""
        kinds = STACKS_OF_TWO if index % 2 == 0 else STACKS_OF_THREE
        kind = kinds[(index // 2) % len(kinds)]
        return self.free(rng, kind, 0, [])

    def crowded(self, rng, index):
        """Family 3: 8-10 blocks, random yaw, about half next to another, 1-2 stacks."""
        count = int(rng.integers(CROWD[0], CROWD[1] + 1))
        stacks = [STACKS_OF_TWO[int(rng.integers(len(STACKS_OF_TWO)))]
                  for _ in range(int(rng.integers(1, 3)))]
        left = count - sum(len(s) for s in stacks)
        columns = stacks + [(TYPES[int(rng.integers(3))],) for _ in range(left)]
        blocks = []
        for column in columns:
            used = {t: sum(b.type == t for b in blocks) for t in TYPES}
            if any(used[t] + column.count(t) > POOL_OF_EACH for t in column):
                continue
            grounded = [b for b in blocks if b.on is None or not b.on.startswith(TYPES)]
            placed = None
            if grounded and rng.random() < 0.5:
                anchor = grounded[int(rng.integers(len(grounded)))]
                placed = self.near(rng, anchor, column, len(blocks), blocks)
            if placed is None:
                placed = self.free(rng, column, len(blocks), blocks)
            if placed is not None:
                blocks += placed
        return blocks if len(blocks) >= CROWD[0] else None


FAMILIES = {"pairs": FamilySampler.pair, "stacks": FamilySampler.stack,
            "crowded": FamilySampler.crowded}
