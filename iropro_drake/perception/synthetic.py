"""Synthetic depth frames by ray casting (numpy): blocks on a table seen by a pinhole.

For tests of the pure perception math without Drake's renderer. Blocks
are convex polytopes (a box; a ROOF is a box topped by a triangular prism with its ridge
along the long side), so one ray/half-space routine renders everything.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from iropro_drake.perception.geometry import Intrinsics, TableTop, pixel_rays

BASE_Z = 0.93
# The seed system's head camera: base→camera translation, pitched down about 0.876 rad.
HEAD_CAMERA_IN_BASE = (0.189, 0.04, 0.775)
HEAD_CAMERA_PITCH = 0.876
HEAD_CAMERA = Intrinsics.from_fov_y(640, 480, 2 * np.arctan(np.tan(np.radians(57) / 2) * 0.75))
ROOF_PRISM_HEIGHT = 0.02
# The table top's extent (xmin, xmax, ymin, ymax) in world xy.
TABLE_XY = (0.3, 1.2, -0.8, 0.8)


def table_top(table_z: float, table_xy=TABLE_XY) -> TableTop:
    """The table top that ``render_depth`` draws, as perception is told it."""
    x0, x1, y0, y1 = table_xy
    return TableTop(centre=((x0 + x1) / 2.0, (y0 + y1) / 2.0), size=(x1 - x0, y1 - y0), z=table_z)


def head_camera_pose(
    translation=HEAD_CAMERA_IN_BASE, pitch: float = HEAD_CAMERA_PITCH
) -> np.ndarray:
    """X_WC of an optical frame (z forward, x right, y down) looking along world +x,
    tilted down by ``pitch``."""
    c, s = np.cos(pitch), np.sin(pitch)
    X_WC = np.eye(4)
    X_WC[:3, 0] = (0.0, -1.0, 0.0)
    X_WC[:3, 1] = (-s, 0.0, -c)
    X_WC[:3, 2] = (c, 0.0, -s)
    X_WC[:3, 3] = np.add(translation, (0.0, 0.0, BASE_Z))
    return X_WC


@dataclass(frozen=True)
class Solid:
    """A convex solid: half-spaces n·p <= c in world coordinates (rows of ``normals``)."""

    normals: np.ndarray
    limits: np.ndarray


def box_solid(X_WB: np.ndarray, size, prism_height: float = 0.0) -> Solid:
    """A box of ``size`` centred at X_WB; with ``prism_height`` > 0 its top ``prism_height``
    is a triangular prism whose ridge runs along the box's y axis (a ROOF)."""
    hx, hy, hz = np.asarray(size, dtype=float) / 2.0
    normals = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    limits = [hx, hx, hy, hy, hz, hz]
    if prism_height > 0.0:
        for side in (1.0, -1.0):  # plane through the ridge (0, ·, hz) and eave (±hx, ·, hz - ph)
            n = np.array([side * prism_height, 0.0, hx])
            n /= np.linalg.norm(n)
            normals.append(tuple(n))
            limits.append(float(n[2] * hz))
    normals_B = np.asarray(normals, dtype=float)
    normals_W = normals_B @ X_WB[:3, :3].T
    limits_W = np.asarray(limits) + normals_W @ X_WB[:3, 3]
    return Solid(normals_W, limits_W)


def render_depth(
    solids: list[Solid],
    X_WC: np.ndarray,
    intrinsics: Intrinsics = HEAD_CAMERA,
    *,
    table_z: float,
    table_xy: tuple[float, float, float, float] = TABLE_XY,
) -> np.ndarray:
    """(H, W) float32 depth (z in C) of the solids on a table top at ``table_z`` (xy box
    xmin, xmax, ymin, ymax) over a floor at z = 0; +inf where a ray hits nothing."""
    rays_W = pixel_rays(intrinsics).reshape(-1, 3) @ X_WC[:3, :3].T
    origin = X_WC[:3, 3]
    depth = np.full(len(rays_W), np.inf)
    for z, bounded in ((table_z, True), (0.0, False)):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (z - origin[2]) / rays_W[:, 2]
        hit = np.isfinite(t) & (t > 0)
        if bounded:
            p = origin + rays_W * np.where(hit, t, 0.0)[:, None]
            x0, x1, y0, y1 = table_xy
            hit &= (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
        depth = np.where(hit & (t < depth), t, depth)
    for solid in solids:
        depth = np.minimum(depth, _ray_solid(rays_W, origin, solid))
    return depth.reshape(intrinsics.height, intrinsics.width).astype(np.float32)


def _ray_solid(rays: np.ndarray, origin: np.ndarray, solid: Solid) -> np.ndarray:
    denom = rays @ solid.normals.T
    numer = solid.limits - solid.normals @ origin
    with np.errstate(divide="ignore", invalid="ignore"):
        t = numer / denom
    enter = np.where(denom < 0, t, -np.inf).max(axis=1)
    leave = np.where(denom > 0, t, np.inf).min(axis=1)
    outside_parallel = ((denom == 0) & (numer < 0)).any(axis=1)
    hit = (enter <= leave) & (enter > 0) & ~outside_parallel
    return np.where(hit, enter, np.inf)


def block_pose(xy, yaw: float, bottom_z: float, height: float) -> np.ndarray:
    """X_WB of a block standing upright with its bottom at ``bottom_z``."""
    X = np.eye(4)
    X[:3, :3] = Rotation.from_euler("z", yaw).as_matrix()
    X[:3, 3] = (xy[0], xy[1], bottom_z + height / 2.0)
    return X
