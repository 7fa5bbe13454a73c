"""Depth image geometry: pixels to world points, the table plane, plane coordinates.

Plain numpy; no Drake types. Camera frame C is Drake's (and OpenCV's) optical frame:
+z along the optical axis, +x right in the image, +y down. Depth images hold the z
coordinate in C (metres); 0, NaN and ±inf mean "no return".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from iropro_drake.world import Intrinsics


@dataclass(frozen=True)
class Plane:
    """The plane n·p + offset = 0 with unit normal n pointing up (towards the camera)."""

    normal: np.ndarray
    offset: float

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of each point above the plane (last axis holds xyz)."""
        n = self.normal.astype(points.dtype)
        return points @ n + points.dtype.type(self.offset)

    def basis(self) -> np.ndarray:
        """Rows e1, e2, n: e1 is world x projected into the plane, e2 = n × e1.

        Read-only, computed once per plane (every box built on the plane asks for it).
        """
        cached = self.__dict__.get("_basis")
        if cached is None:
            n = self.normal
            e1 = np.array([1.0, 0.0, 0.0]) - n[0] * n
            e1 /= np.linalg.norm(e1)
            cached = np.stack([e1, np.cross(n, e1), n])
            cached.flags.writeable = False
            object.__setattr__(self, "_basis", cached)
        return cached

    def origin(self) -> np.ndarray:
        """The point of the plane nearest the world origin."""
        return -self.offset * self.normal


@dataclass(frozen=True)
class TableTop:
    """The table's top surface: a rectangle of ``size`` (x, y) in its own frame, centred
    at ``centre`` (world xy), turned ``yaw`` about world z, at world height ``z``."""

    centre: tuple[float, float]
    size: tuple[float, float]
    z: float
    yaw: float = 0.0

    def local_xy(self, xy: np.ndarray) -> np.ndarray:
        """World xy (last axis) in the table's frame (origin at its centre)."""
        return np.stack(self._local_x_and_y(xy[..., 0], xy[..., 1]), -1)

    def _local_x_and_y(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The two coordinates of ``local_xy``, apart, of world x and y given apart."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        dx = x - np.asarray(self.centre[0], dtype=x.dtype)
        dy = y - np.asarray(self.centre[1], dtype=y.dtype)
        return c * dx + s * dy, -s * dx + c * dy

    def inside(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether each world xy lies over the table grown by ``margin`` on every side
        (False for NaN)."""
        return self.inside_margins(xy[..., 0], xy[..., 1], (margin,))[0]

    def inside_margins(self, x: np.ndarray, y: np.ndarray,
                       margins: tuple[float, ...]) -> list[np.ndarray]:
        """``inside`` of the points with world coordinates ``x`` and ``y`` (given apart:
        no (N, 2) array to build, run on every pixel above the table), for each margin
        (the table's frame worked out once)."""
        local_x, local_y = self._local_x_and_y(x, y)
        along_x, along_y = np.abs(local_x), np.abs(local_y)
        halves = np.asarray(self.size, dtype=local_x.dtype) / 2.0
        with np.errstate(invalid="ignore"):
            return [(along_x <= halves[0] + local_x.dtype.type(margin))
                    & (along_y <= halves[1] + local_x.dtype.type(margin)) for margin in margins]

    def corners(self, margin: float = 0.0) -> np.ndarray:
        """The four corners (4, 2) in world xy of the table grown by ``margin``."""
        hx, hy = np.asarray(self.size) / 2.0 + margin
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        local = np.array([(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])
        return local @ np.array([[c, s], [-s, c]]) + np.asarray(self.centre)


def pixel_rays(intrinsics: Intrinsics) -> np.ndarray:
    """(H, W, 3) directions in C scaled so that their z component is 1."""
    u = (np.arange(intrinsics.width) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(intrinsics.height) - intrinsics.cy) / intrinsics.fy
    rays = np.empty((intrinsics.height, intrinsics.width, 3))
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    rays[..., 2] = 1.0
    return rays


def depth_to_world(
    depth: np.ndarray, rays_W: np.ndarray, X_WC: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Organised points: (H, W, 3) world coordinates and the (H, W) mask of valid pixels.

    ``rays_W`` are :func:`pixel_rays` of the same pixels rotated into the world
    (``pixel_rays(K) @ R_WC.T``); computed once per camera pose, they make this one
    multiply-add per pixel. Invalid pixels hold NaN.
    """
    valid = np.isfinite(depth) & (depth > 0.0)
    z = depth.astype(rays_W.dtype)  # a copy: the caller's image is left alone
    z[~valid] = np.nan
    points = np.multiply(rays_W, z[..., None])
    points += X_WC[:3, 3].astype(rays_W.dtype)
    return points, valid


def world_rays(intrinsics: Intrinsics, X_WC: np.ndarray) -> np.ndarray:
    """(H, W, 3) pixel rays (z component 1 in C) expressed in the world frame."""
    return pixel_rays(intrinsics) @ np.asarray(X_WC)[:3, :3].T


def fit_plane(
    points: np.ndarray,
    *,
    inlier_m: float,
    max_tilt: float,
    iterations: int = 64,
    sample_size: int = 3000,
    seed: int = 0,
) -> tuple[Plane, np.ndarray]:
    """Robust fit of the dominant near-horizontal plane to (N, 3) points.

    RANSAC on a random subsample (planes tilted more than ``max_tilt`` rad from
    horizontal are not candidates, so block sides and the arm cannot win), then least
    squares on all inliers. Returns the plane and the inlier mask over ``points``.
    """
    if len(points) < 3:
        raise ValueError("need at least 3 points to fit a plane")
    rng = np.random.default_rng(seed)
    # np.take: the rows of points[indices], several times faster than the fancy index.
    subset = np.take(points, rng.integers(0, len(points), size=min(sample_size, len(points))),
                     axis=0)
    triples = np.take(subset, rng.integers(0, len(subset), size=(iterations, 3)), axis=0)
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    usable = lengths > 1e-12
    normals = normals[usable] / lengths[usable, None]
    normals *= np.sign(normals[:, 2:3] + 1e-12)
    upright = normals[:, 2] >= np.cos(max_tilt)
    normals = normals[upright]
    if len(normals) == 0:
        raise ValueError("no near-horizontal plane candidate")
    offsets = -np.einsum("ij,ij->i", normals, triples[usable][upright][:, 0])
    best = int(np.argmax(_support(subset, normals, offsets, inlier_m)))
    plane = Plane(normals[best], float(offsets[best]))
    columns = points.T.astype(np.float64)  # one coordinate a row: what the fits sum over
    for _ in range(2):  # refit on the inliers, then once more on the refined inliers
        inliers = np.abs(plane.height(points)) < inlier_m
        plane = _least_squares_plane(np.compress(inliers, columns, axis=1))
    return plane, np.abs(plane.height(points)) < inlier_m


def _support(points: np.ndarray, normals: np.ndarray, offsets: np.ndarray,
             inlier_m: float) -> np.ndarray:
    """How many of the points lie within ``inlier_m`` of each candidate plane."""
    # One candidate a row, worked in place; counted as bytes summed along the rows
    # (count_nonzero along an axis is several times slower).
    distances = normals @ points.T
    distances += offsets[:, None]
    inside = np.abs(distances, out=distances) < inlier_m
    return inside.view(np.uint8).sum(axis=1, dtype=np.int32)


def _least_squares_plane(columns: np.ndarray) -> Plane:
    """The plane through (3, N) points (one coordinate a row, float64) nearest them."""
    # Sums along rows: several times faster than down the columns of (N, 3) points.
    centroid = columns.sum(axis=1) / columns.shape[1]
    centred = columns - centroid[:, None]
    _, vectors = np.linalg.eigh(centred @ centred.T)
    normal = vectors[:, 0] * np.sign(vectors[2, 0] + 1e-12)
    return Plane(normal, float(-normal @ centroid))
