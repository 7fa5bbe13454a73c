"""Boxes in the world: from a cluster's parts, and the joins between boxes."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from iropro_drake.perception.geometry import Plane
from iropro_drake.perception.segmentation.config import (
    Occlusion,
    PlaneCoordinates,
    SegmentationConfig,
)
from iropro_drake.perception.segmentation.rectangles import (
    CORNER_SIGNS,
    Rectangle,
    crossing,
    distance_to_rectangle,
    min_area_rectangle,
)
from iropro_drake.perception.segmentation.stacks import split_stack

# A box is a fragment of a neighbour when the box around both is at most this much
# larger (in area) than the neighbour.
FRAGMENT_GROWTH = 1.3
# ... or this much when a box standing on both spans the space between them (the block
# under it is seen only at its ends).
BRIDGED_GROWTH = 2.0


@dataclass(frozen=True)
class Box:
    """A box resting on the table or on another box.

    ``X_WB`` has its origin at the box centre, x along the shorter side, z along the table
    normal; ``dims`` = (x, y, z) with x <= y. ``bottom``/``top`` are heights above the
    table plane. ``cut``: part of it may lie beyond what the camera sees (its cluster
    reaches the image's or the table region's edge), so ``dims`` are only what is seen.
    ``covered``: something stands on it, hiding part of it (see ``stacks.Part``).
    ``clusters``: the indices of the clusters it was seen in (several once joined).
    ``reason``: why it is left as one unknown object (empty when it is not).
    ``peaked``: its top is a ridge, not a flat level (see ``stacks.Part``).
    """

    X_WB: np.ndarray
    dims: tuple[float, float, float]
    bottom: float
    top: float
    cut: bool = False
    covered: bool = False
    clusters: frozenset[int] = frozenset()
    reason: str = ""
    peaked: bool = False


def boxes_of_clusters(
    groups: list[np.ndarray],
    uv: PlaneCoordinates,
    heights: np.ndarray,
    plane: Plane,
    config: SegmentationConfig,
    occluded: Occlusion | None = None,
    at_edge: np.ndarray | None = None,
) -> list[Box]:
    """The boxes of each cluster (flat pixel indices), each knowing its cluster's index."""
    flat_heights = heights.ravel()
    boxes: list[Box] = []
    edge = None if at_edge is None else at_edge.ravel()
    for index, pixels in enumerate(groups):
        cut = edge is not None and bool(edge[pixels].any())
        for part in split_stack(uv(pixels), flat_heights[pixels], config, occluded):
            box = box_from_rectangle(part.rectangle, part.bottom, part.top, plane)
            boxes.append(replace(box, cut=cut, covered=part.covered, peaked=part.peaked,
                                 clusters=frozenset([index])))
    return boxes


def box_from_rectangle(rectangle: Rectangle, bottom: float, top: float, plane: Plane) -> Box:
    """The box over a plane rectangle between two heights above the plane."""
    basis, origin = plane.basis(), plane.origin()
    x_axis = rectangle.axis[0] * basis[0] + rectangle.axis[1] * basis[1]
    normal = basis[2]
    X_WB = np.eye(4)
    X_WB[:3, 0], X_WB[:3, 1], X_WB[:3, 2] = x_axis, _cross(normal, x_axis), normal
    centre_in_plane = rectangle.centre[0] * basis[0] + rectangle.centre[1] * basis[1]
    X_WB[:3, 3] = origin + centre_in_plane + normal * (bottom + top) / 2.0
    dims = (rectangle.size[0], rectangle.size[1], top - bottom)
    return Box(X_WB=X_WB, dims=dims, bottom=bottom, top=top)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of two 3-vectors (the same products and differences, without its
    overhead)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def box_gap(a: Box, b: Box) -> float:
    """Distance between two boxes' footprints (0 when they overlap), via their corners."""
    a_to_b = distance_to_rectangle(_footprint_corners_xy(b), _footprint(a)).min()
    b_to_a = distance_to_rectangle(_footprint_corners_xy(a), _footprint(b)).min()
    return float(min(a_to_b, b_to_a))


def footprint_overlap(a: Box, b: Box) -> float:
    """How far two boxes' footprints cross (``rectangles.crossing``, in world xy)."""
    return crossing(_footprint(a), _footprint(b))


def holds_centre(outer: Box, inner: Box) -> bool:
    """Whether the footprint of ``outer`` holds the centre of ``inner`` (in world xy)."""
    return bool(distance_to_rectangle(inner.X_WB[None, :2, 3], _footprint(outer))[0] == 0.0)


def _footprint(box: Box) -> Rectangle:
    """A box's footprint as a rectangle in world xy."""
    return Rectangle(box.X_WB[:2, 3], box.X_WB[:2, 0], box.dims[:2])


def footprint_corners(box: Box) -> np.ndarray:
    """The four bottom corners of a box in the world (4, 3)."""
    return _corners_of(box, 3)


def _footprint_corners_xy(box: Box) -> np.ndarray:
    """The world xy (4, 2) of ``footprint_corners`` (the same figures, without z)."""
    return _corners_of(box, 2)


def _corners_of(box: Box, coordinates: int) -> np.ndarray:
    """The first ``coordinates`` world coordinates of a box's four bottom corners."""
    half_x = box.X_WB[:coordinates, 0] * box.dims[0] / 2.0
    half_y = box.X_WB[:coordinates, 1] * box.dims[1] / 2.0
    centre = box.X_WB[:coordinates, 3]
    return centre + CORNER_SIGNS[:, :1] * half_x + CORNER_SIGNS[:, 1:] * half_y


def merged_box(a: Box, b: Box, plane: Plane) -> Box:
    """One box around two boxes of the same height band (the smallest rectangle)."""
    basis = plane.basis()
    corners = np.vstack([footprint_corners(a), footprint_corners(b)]) @ basis[:2].T
    rectangle = min_area_rectangle(corners)
    box = box_from_rectangle(rectangle, min(a.bottom, b.bottom), max(a.top, b.top), plane)
    return replace(box, cut=a.cut or b.cut, clusters=a.clusters | b.clusters)


def extended_box(larger: Box, piece: Box) -> Box | None:
    """``larger`` lengthened along one of its own axes to take in ``piece`` lying beyond
    one of its ends or sides (its centre within the larger's extent across that axis);
    None for a piece off a corner. The piece is taken as aligned with the larger (a piece
    of one block; the few points of a piece orient it poorly): it adds its side nearest
    that axis, centred on its centre. The larger's width is kept."""
    R = larger.X_WB[:3, :2]
    centre = (piece.X_WB[:3, 3] - larger.X_WB[:3, 3]) @ R
    half = np.asarray(larger.dims[:2]) / 2.0
    beyond = np.abs(centre) > half
    if beyond.all():
        return None
    axis = int(np.argmax(beyond))
    alignment = np.abs(piece.X_WB[:3, :2].T @ R[:, axis])
    reach = piece.dims[int(np.argmax(alignment))] / 2.0
    lo, hi = -half.copy(), half.copy()
    lo[axis] = min(lo[axis], centre[axis] - reach)
    hi[axis] = max(hi[axis], centre[axis] + reach)
    X_WB = larger.X_WB.copy()
    X_WB[:3, 3] += R @ ((lo + hi) / 2.0)
    size = hi - lo
    if size[0] > size[1]:  # keep x along the shorter side
        X_WB[:3, :2] = np.stack([X_WB[:3, 1], -X_WB[:3, 0]], axis=1)
        size = size[::-1]
    dims = (float(size[0]), float(size[1]), larger.dims[2])
    return replace(larger, X_WB=X_WB, dims=dims, cut=larger.cut or piece.cut)


def merge_fragments(boxes: list[Box], plane: Plane, *, join_gap: float, tolerance: float,
                    whole: Callable[[Box], bool] | None = None):
    """Joins pieces of one block that an object on it cut apart in the image.

    Two boxes spanning the same heights (within ``tolerance``), less than ``join_gap``
    apart, become one when the larger box lengthened to take in the other (see
    ``extended_box``), or else the box around both, is at most FRAGMENT_GROWTH times the
    larger's area: a fragment lies along its block, while two blocks side by side need
    far more. When a box stands over the space between them, they may lie as far apart
    as that box is long, and grow by BRIDGED_GROWTH or to their areas and its together
    (both ends of a block seen, its middle hidden). A fragment
    whose centre lies inside the larger box is absorbed by it unchanged. Two boxes of
    different clusters that are each a whole known block (``whole``) stay apart unless
    the box joining them is one too.
    """
    boxes = list(boxes)
    disc = _Discs()
    merged = True
    while merged:
        merged = False
        for i in range(len(boxes)):
            for j in range(i + 1, len(boxes)):
                a, b = boxes[i], boxes[j]
                if abs(a.bottom - b.bottom) > tolerance or abs(a.top - b.top) > tolerance:
                    continue
                larger, smaller = sorted((a, b), key=lambda x: x.dims[0] * x.dims[1])[::-1]
                bridges = [
                    c for c in boxes if c is not a and c is not b
                    and abs(c.bottom - larger.top) <= tolerance
                    and disc(c).may_hold_midpoint(disc(a), disc(b)) and over(c, larger, smaller)
                ]
                reach = max([join_gap, *(c.dims[1] for c in bridges)])
                if disc(a).apart(disc(b), reach) or box_gap(a, b) > reach:
                    continue
                # A piece whose centre is inside the other adds nothing to it: its
                # corners would only widen the box around both.
                if holds_centre(larger, smaller):
                    unions = [replace(larger, cut=a.cut or b.cut)]
                else:
                    unions = [extended_box(larger, smaller), merged_box(a, b, plane)]
                area = FRAGMENT_GROWTH * larger.dims[0] * larger.dims[1]
                if bridges:
                    # Both ends seen, the middle hidden under what stands on them.
                    hidden = max(c.dims[0] * c.dims[1] for c in bridges)
                    area = max(BRIDGED_GROWTH * larger.dims[0] * larger.dims[1],
                               a.dims[0] * a.dims[1] + b.dims[0] * b.dims[1] + hidden)
                fits = [u for u in unions if u is not None and u.dims[0] * u.dims[1] <= area]
                if fits and _apart(a, b, fits[0], whole):
                    continue
                if fits:
                    boxes[i] = replace(fits[0], clusters=a.clusters | b.clusters)
                    del boxes[j]
                    merged = True
                    break
            if merged:
                break
    return boxes


# Slack for the rounding of the exact tests that the disc tests stand in for.
_DISC_SLACK = 1e-9


@dataclass(frozen=True)
class _Disc:
    """The disc around a box's footprint (world xy): cheap tests that spare the exact
    ones (``box_gap``, ``over``) for boxes far apart, most pairs of a crowded table.

    The footprint's corners lie within ``radius`` of its centre. Its rectangle's x axis
    is the box's projected (``scale`` <= 1 long: the table is tilted), so distances to
    that rectangle come out ``scale`` times those to one ``1 / scale`` times as large.
    """

    x: float
    y: float
    radius: float
    scale: float

    def apart(self, other: _Disc, reach: float) -> bool:
        """Whether ``box_gap`` of the two boxes surely exceeds ``reach``: every corner of
        one lies at least ``between - its radius`` from the other's centre."""
        between = math.hypot(self.x - other.x, self.y - other.y)
        least = min(other.scale * (between - self.radius) - other.radius,
                    self.scale * (between - other.radius) - self.radius)
        return least > reach + _DISC_SLACK

    def may_hold_midpoint(self, a: _Disc, b: _Disc) -> bool:
        """Whether the footprint may hold the midpoint of a's and b's centres (``over``:
        it cannot when the midpoint lies outside the disc)."""
        away = math.hypot((a.x + b.x) / 2.0 - self.x, (a.y + b.y) / 2.0 - self.y)
        return self.scale * away <= self.radius + _DISC_SLACK


class _Discs:
    """Each box's ``_Disc``, made once. Keyed by identity: the boxes are kept."""

    def __init__(self):
        self.discs: dict[int, tuple[Box, _Disc]] = {}

    def __call__(self, box: Box) -> _Disc:
        kept = self.discs.get(id(box))
        if kept is None:
            x, y = box.X_WB[:2, 3].tolist()
            radius = math.hypot(box.dims[0], box.dims[1]) / 2.0
            scale = math.hypot(*box.X_WB[:2, 0].tolist())
            kept = self.discs[id(box)] = (box, _Disc(x, y, radius, scale))
        return kept[1]


def _apart(a: Box, b: Box, union: Box, whole: Callable[[Box], bool] | None) -> bool:
    """Whether two boxes of different clusters are each a whole known block while the
    box joining them is none: two blocks side by side, not two pieces of one."""
    return (whole is not None and not a.clusters & b.clusters
            and whole(a) and whole(b) and not whole(union))


def over(upper: Box, a: Box, b: Box) -> bool:
    """Whether ``upper``'s footprint holds the midpoint of ``a``'s and ``b``'s centres."""
    midpoint = (a.X_WB[None, :2, 3] + b.X_WB[None, :2, 3]) / 2.0
    return bool(distance_to_rectangle(midpoint, _footprint(upper))[0] == 0.0)


def grounded(boxes: list[Box], tolerance: float) -> list[Box]:
    """Boxes standing on nothing seen (no box whose top meets their bottom holds their
    centre, has its centre under them or touches them) reach down to the table: what stands under
    such a box is hidden by it (a BASE on a BASE of the same footprint shows one top and
    one side). Typing may then split the taller box into identical blocks."""
    out = []
    for box in boxes:
        supported = box.bottom <= tolerance or any(
            abs(other.top - box.bottom) <= tolerance
            and (holds_centre(other, box) or holds_centre(box, other)
                 or box_gap(other, box) <= tolerance)
            for other in boxes if other is not box
        )
        if supported:
            out.append(box)
            continue
        X_WB = box.X_WB.copy()
        X_WB[:3, 3] -= X_WB[:3, 2] * box.bottom / 2.0
        dims = (box.dims[0], box.dims[1], box.top)
        out.append(replace(box, X_WB=X_WB, dims=dims, bottom=0.0))
    return out


def without_overlapped(boxes: list[Box], tolerance: float,
                       whole: Callable[[Box], bool] | None = None) -> list[Box]:
    """Without the boxes whose centre lies inside a taller box standing at the same
    height: two blocks cannot share that space, so such a box is a sliver of the taller
    one (its side seen apart by noise). With ``whole`` (a box the size of a known block),
    a whole box is no sliver of a taller one that is not whole (blocks near each other
    seen as one box, to be explained apart)."""

    def sliver_of(box: Box, other: Box) -> bool:
        return (other is not box and abs(other.bottom - box.bottom) <= tolerance
                and other.top > box.top + tolerance and holds_centre(other, box)
                and (whole is None or not whole(box) or whole(other)))

    return [box for box in boxes if not any(sliver_of(box, other) for other in boxes)]


def completed_under(boxes: list[Box], plane: Plane, tolerance: float) -> list[Box]:
    """A piece whose top meets the bottom of a raised box, touching it but off its middle
    (centres more than a quarter of the raised box's length apart), is the end of a block
    hidden under that box: it becomes that block, the raised box's footprint lengthened
    to take in the piece (``extended_box``, else the box around both), and ``covered``."""
    out = list(boxes)
    for k, piece in enumerate(boxes):
        for upper in boxes:
            if (upper is piece or upper.bottom <= tolerance
                    or abs(piece.top - upper.bottom) > tolerance
                    or box_gap(piece, upper) > tolerance
                    or np.linalg.norm(piece.X_WB[:2, 3] - upper.X_WB[:2, 3])
                    <= upper.dims[1] / 4.0):
                continue
            X_WB = upper.X_WB.copy()
            drop = (upper.bottom + upper.top - piece.bottom - piece.top) / 2.0
            X_WB[:3, 3] -= X_WB[:3, 2] * drop
            hidden = replace(upper, X_WB=X_WB, dims=(*upper.dims[:2], piece.top - piece.bottom),
                             bottom=piece.bottom, top=piece.top, cut=False)
            whole = extended_box(hidden, piece) or merged_box(hidden, piece, plane)
            # Both clusters: if no known block explains the whole, the piece's own
            # points are explained again with the raised box's (a block beside it).
            out[k] = replace(whole, covered=True, cut=piece.cut,
                             clusters=upper.clusters | piece.clusters)
            break
    return out
