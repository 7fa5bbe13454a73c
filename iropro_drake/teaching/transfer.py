"""Free-space transfers that keep clear of what the camera sees (plain numpy, no Drake).

Between the user's keyframes near the blocks (approach, grasp, lift, place: replayed as
taught), the transfer is a joint-space move. Sampled along it, the tool and the block it
holds sweep a column: ``radius`` around the tool axis, from ``held_below`` under the tool
tip up. A perceived box, grown by ``OBSTACLE_MARGIN_M``, that the column enters is a hit;
then the transfer goes up, over and down at a safe height above the tallest thing on the
way (``safe_height``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from iropro_drake.world import Landmark

OBSTACLE_MARGIN_M = 0.015  # perceived boxes are grown by this (perception's error, sag)
TRANSFER_CLEARANCE_M = 0.04  # the lowest point of tool or load this far over the tallest
TOOL_RADIUS_M = 0.04  # the claw's fingers / the cup, around the tool axis, in xy
SAMPLES = 17


@dataclass(frozen=True)
class Sweep:
    """What moves with the tool: how far a held block reaches below the tool tip and the
    radius (xy) of tool and load around the tool axis."""

    held_below: float = 0.0
    radius: float = TOOL_RADIUS_M

    @classmethod
    def holding(cls, block: Landmark | None) -> Sweep:
        if block is None:
            return cls()
        half_diagonal = math.hypot(block.dims[0], block.dims[1]) / 2.0
        return cls(held_below=float(block.dims[2]), radius=max(TOOL_RADIUS_M, half_diagonal))


def _inside(point: Sequence[float], box: Landmark, sweep: Sweep) -> bool:
    R = box.pose.rotation()
    offset = R.T @ np.subtract(point, box.pose.xyz)
    half = np.asarray(box.dims) / 2.0 + OBSTACLE_MARGIN_M
    if np.any(np.abs(offset[:2]) > half[:2] + sweep.radius):
        return False
    return bool(offset[2] - sweep.held_below <= half[2])  # the column's foot is below its top


def first_hit(points: Iterable[Sequence[float]], obstacles: Sequence[Landmark],
              sweep: Sweep) -> Landmark | None:
    """The first perceived box the column swept through ``points`` enters, or None."""
    for point in points:
        for box in obstacles:
            if _inside(point, box, sweep):
                return box
    return None


def safe_height(p0: Sequence[float], p1: Sequence[float], obstacles: Sequence[Landmark],
                sweep: Sweep) -> float:
    """Tool height for a transfer from p0 to p1 (xy) that clears every box near the way
    by TRANSFER_CLEARANCE_M (and is no lower than either end)."""
    tallest = -math.inf
    for box in obstacles:
        reach = math.hypot(box.dims[0], box.dims[1]) / 2.0 + OBSTACLE_MARGIN_M + sweep.radius
        if _distance_to_segment(box.pose.xyz[:2], p0[:2], p1[:2]) <= reach:
            tallest = max(tallest, box.pose.xyz[2] + box.dims[2] / 2.0)
    clear = tallest + OBSTACLE_MARGIN_M + TRANSFER_CLEARANCE_M + sweep.held_below
    return float(max(p0[2], p1[2], clear))


def _distance_to_segment(p, a, b) -> float:
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    ab = b - a
    length2 = float(ab @ ab)
    t = 0.0 if length2 < 1e-12 else float(np.clip((p - a) @ ab / length2, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))
