"""Stable object names: ``<type><k>`` in a fixed order, kept across re-detections."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from iropro_drake.world import Landmark, Pose


@dataclass(frozen=True)
class Detection:
    """A typed box before it has a name (X_WB at the box centre, dims x <= y, z height;
    ``partly_out_of_view`` as in ``Landmark``)."""

    type: str
    confidence: float
    X_WB: np.ndarray
    dims: tuple[float, float, float]
    partly_out_of_view: bool = False
    reason: str = ""

    def landmark(self, name: str, pose: Pose | None = None) -> Landmark:
        """The landmark of this detection, named; ``pose``: X_WB's, if converted already."""
        return Landmark(
            name=name,
            type=self.type,
            pose=Pose.from_matrix(self.X_WB) if pose is None else pose,
            dims=tuple(float(v) for v in self.dims),
            type_confidence=min(max(float(self.confidence), 0.0), 1.0),
            partly_out_of_view=self.partly_out_of_view,
            reason=self.reason,
        )


def reading_order(detections: Sequence[Detection]) -> list[int]:
    """Indices left to right as the robot sees the table (world +y to -y), then near to
    far, then bottom up; positions rounded to millimetres."""
    # Rounded all at once (the same figures as one by one).
    centres = np.round([d.X_WB[:3, 3] for d in detections], 3).reshape(-1, 3).tolist()
    return sorted(range(len(detections)), key=lambda i: (-centres[i][1], centres[i][0],
                                                         centres[i][2]))


def assign_names(
    detections: Sequence[Detection],
    previous: Sequence[Landmark] = (),
    *,
    max_distance: float = 0.6,
    max_size_change: float = 0.02,
) -> list[Landmark]:
    """Landmarks for ``detections``, in reading order.

    A detection matching an object of ``previous`` (same type, sorted sizes within
    ``max_size_change``, centre within ``max_distance``; nearest overall by an optimal
    assignment) keeps its name. The others get ``<type><k>`` with the smallest k that
    neither ``previous`` nor this frame uses (``<type>_<k>`` for a type ending in a
    digit).
    """
    names: dict[int, str] = {}
    if previous:
        cost = np.full((len(detections), len(previous)), np.inf)
        for i, det in enumerate(detections):
            for j, old in enumerate(previous):
                size_change = np.abs(np.sort(det.dims) - np.sort(old.dims)).max()
                distance = float(np.linalg.norm(det.X_WB[:3, 3] - np.asarray(old.pose.xyz)))
                if (
                    old.type == det.type
                    and size_change <= max_size_change
                    and distance <= max_distance
                ):
                    cost[i, j] = distance + size_change
        feasible = np.where(np.isfinite(cost), cost, 1e6)
        for i, j in zip(*linear_sum_assignment(feasible), strict=True):
            if np.isfinite(cost[i, j]):
                names[int(i)] = previous[j].name
    taken = {lm.name for lm in previous} | set(names.values())
    order = reading_order(detections)
    for i in order:
        if i not in names:
            names[i] = _fresh_name(detections[i].type, taken)
            taken.add(names[i])
    poses = Pose.from_matrices([detections[i].X_WB for i in order])
    return [detections[i].landmark(names[i], pose) for i, pose in zip(order, poses, strict=True)]


def _fresh_name(type_name: str, taken: set[str]) -> str:
    """``<type><k>``; a type ending in a digit gets ``<type>_<k>`` (disc1_2, not disc12)."""
    prefix = f"{type_name}_" if type_name[-1:].isdigit() else type_name
    # The names that are the prefix and a number (decimal digits, as a regex's \d).
    used = {int(name[len(prefix):]) for name in taken
            if name.startswith(prefix) and name[len(prefix):].isdecimal()}
    k = 1
    while k in used:
        k += 1
    return f"{prefix}{k}"
