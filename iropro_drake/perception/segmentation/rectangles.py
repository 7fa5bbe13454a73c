"""Oriented rectangles in table-plane coordinates: smallest-area fit, distances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

# The corners' signs along a rectangle's (or a box's) x and y sides, in the order
# ``corners`` (and ``boxes.footprint_corners``) give them.
CORNER_SIGNS = np.array([(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)])


@dataclass(frozen=True)
class Rectangle:
    """An oriented rectangle in plane coordinates; ``axis`` is the unit x (shorter) side."""

    centre: np.ndarray
    axis: np.ndarray
    size: tuple[float, float]


def distance_to_rectangle(points: np.ndarray, rectangle: Rectangle) -> np.ndarray:
    """Distance of each of (N, 2) points to a rectangle (0 inside it)."""
    ax, ay = rectangle.axis
    frame = np.array([[ax, -ay], [ay, ax]])  # columns: the axis and its normal
    local = (points - rectangle.centre) @ frame
    outside = np.abs(local)
    outside -= np.array(rectangle.size) / 2.0
    np.maximum(outside, 0.0, out=outside)
    # What np.linalg.norm(axis=1) computes, without its checks (called thousands of
    # times a frame on a few points); the two columns added as such: reducing rows of
    # two is many times slower on many points.
    outside *= outside
    return np.sqrt(outside[:, 0] + outside[:, 1])


def corners(rectangle: Rectangle) -> np.ndarray:
    """The four corners (4, 2) of a rectangle."""
    x = rectangle.axis * rectangle.size[0] / 2.0
    y = np.array([-rectangle.axis[1], rectangle.axis[0]]) * rectangle.size[1] / 2.0
    return rectangle.centre + CORNER_SIGNS[:, :1] * x + CORNER_SIGNS[:, 1:] * y


def crossing(a: Rectangle, b: Rectangle) -> float:
    """How far two rectangles cross: the least overlap of their extents along the axes
    of either (0 when one of those separates them)."""
    corners_a, corners_b = corners(a), corners(b)
    least = np.inf
    for r in (a, b):
        for axis in (r.axis, np.array([-r.axis[1], r.axis[0]])):
            pa, pb = corners_a @ axis, corners_b @ axis
            least = min(least, min(pa.max(), pb.max()) - max(pa.min(), pb.min()))
    return float(max(least, 0.0))


def trimmed_range(values: np.ndarray, share: float) -> tuple[float, float]:
    """The values' range without the lowest and highest ``share`` of them (a partial
    sort: several times cheaper than two quantiles)."""
    n = len(values)
    k = min(int(share * n), (n - 1) // 2)
    if k == 0:  # nothing to trim: the extremes, two passes cheaper than a partial sort
        return float(values.min()), float(values.max())
    low, high = np.partition(values, (k, n - 1 - k))[[k, n - 1 - k]]
    return float(low), float(high)


def min_area_rectangle(points: np.ndarray, edge_quantile: float = 0.0) -> Rectangle | None:
    """Smallest-area rectangle around (N, 2) points (rotating calipers over the hull).

    The hull gives the orientation; the extents along it are then taken between the
    ``edge_quantile`` and 1 - ``edge_quantile`` quantiles so that a few noisy points
    outside an edge do not widen the rectangle.
    """
    candidates = _hull_candidates(points)
    try:
        vertices = ConvexHull(candidates).vertices
    except (QhullError, ValueError):
        return None
    closed = candidates[np.append(vertices, vertices[0])]  # the first vertex again last
    hull = closed[:-1]
    edges = closed[1:] - hull
    angles = _distinct(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2))
    axes, normals = np.empty((len(angles), 2)), np.empty((len(angles), 2))
    axes[:, 0], axes[:, 1] = np.cos(angles), np.sin(angles)
    normals[:, 0], normals[:, 1] = -axes[:, 1], axes[:, 0]
    along = hull @ axes.T
    across = hull @ normals.T
    areas = (along.max(axis=0) - along.min(axis=0)) * (across.max(axis=0) - across.min(axis=0))
    best = int(np.argmin(areas))
    axis, normal = axes[best], normals[best]
    a_lo, a_hi = trimmed_range(points @ axis, edge_quantile)
    b_lo, b_hi = trimmed_range(points @ normal, edge_quantile)
    centre = (a_lo + a_hi) / 2.0 * axis + (b_lo + b_hi) / 2.0 * normal
    span_a, span_b = float(a_hi - a_lo), float(b_hi - b_lo)
    if span_a <= span_b:
        return Rectangle(centre, axis, (span_a, span_b))
    return Rectangle(centre, normal, (span_b, span_a))


def _distinct(values: np.ndarray) -> np.ndarray:
    """The sorted distinct values (np.unique without its overhead, for a few values)."""
    ordered = np.sort(values)
    keep = np.empty(len(ordered), dtype=bool)
    keep[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=keep[1:])
    return ordered[keep]


# The eight directions of ``_hull_candidates``, one a row.
_OCTANTS = np.array([(1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (-1.0, 1.0),
                     (-1.0, 0.0), (-1.0, -1.0), (0.0, -1.0), (1.0, -1.0)])


def _hull_candidates(points: np.ndarray) -> np.ndarray:
    """The points that may be hull vertices: those not strictly inside the polygon of
    the extreme points in eight directions (Akl-Toussaint); the same hull, from a
    fraction of a cluster's thousands of points."""
    if len(points) < 64:
        return points
    # Counter-clockwise: the extremes along +x, +x+y, +y, -x+y, -x, -x-y, -y, x-y (one
    # product: weights of ±1 and 0 make the same sums as adding the coordinates; each
    # direction's sums in a row, so that argmax runs along contiguous memory).
    order = np.argmax(_OCTANTS @ points.T, axis=1).tolist()
    corners = [k for n, k in enumerate(order) if k != order[n - 1]]
    if len(corners) < 3:
        return points
    a = points[corners]
    b = points[corners[1:] + corners[:1]]
    # Every point against every side of the polygon at once (on or right of it: outside):
    # (bx - ax) (y - ay) - (by - ay) (x - ax), worked out in place.
    side = points[:, 1] - a[:, 1:]
    side *= b[:, :1] - a[:, :1]
    other = points[:, 0] - a[:, :1]
    other *= b[:, 1:] - a[:, 1:]
    side -= other
    # np.compress: points[mask] (the rows a mask picks) in a fifth of the time.
    return np.compress(side.min(axis=0) <= 1e-12, points, axis=0)
