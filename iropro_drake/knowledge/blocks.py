"""Block types as their model files define them: ``models/blocks/<type>.sdf``.

The one source of each block type's size, mass and the flat top the suction cup can seal
on, read from the SDF and its collision shape (a convex mesh in OBJ). Station,
perception and planning read sizes here. Plain Python (ElementTree, numpy): no Drake.

Block frame: at the centre of the collision shape's bounding box, z up.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from iropro_drake.paths import MODELS_DIR

BLOCKS_DIR = MODELS_DIR / "blocks"
# A face is the top when its outward normal is within this of +z (cos of ~0.08 degrees).
TOP_NORMAL_MIN_Z = 1.0 - 1e-6


@dataclass(frozen=True)
class TopFace:
    """A flat face of the collision shape whose outward normal is +z in the block frame:
    its plane's height and its outline (convex, counter-clockwise xy vertices)."""

    height: float
    outline: tuple[tuple[float, float], ...]

    def contains(self, x: float, y: float) -> bool:
        """True if (x, y) lies inside the outline or on its edge."""
        corners = np.asarray(self.outline)
        edges = np.roll(corners, -1, axis=0) - corners
        to_point = np.array([x, y]) - corners
        return bool(np.all(edges[:, 0] * to_point[:, 1] - edges[:, 1] * to_point[:, 0] >= -1e-12))


@dataclass(frozen=True)
class BlockModel:
    """One block type: bounding-box dims (x, y, z), mass (kg), and its flat top (None when
    the shape has no face pointing straight up, e.g. the ROOF's ridge)."""

    type: str
    dims: tuple[float, float, float]
    mass: float
    top: TopFace | None


def block_types() -> tuple[str, ...]:
    """Every block type there is a model file for, sorted."""
    return tuple(sorted(p.stem for p in BLOCKS_DIR.glob("*.sdf")))


@cache
def block_model(block_type: str) -> BlockModel:
    """The block type's geometry and mass from its model file; KeyError if there is none."""
    path = BLOCKS_DIR / f"{block_type}.sdf"
    if not path.is_file():
        raise KeyError(block_type)
    link = ET.parse(path).getroot().find("model/link")
    if link is None:
        raise ValueError(f"{path}: no model/link")
    collisions = link.findall("collision")
    if len(collisions) != 1 or collisions[0].find("pose") is not None:
        raise ValueError(f"{path}: need one collision shape at the link frame")
    vertices, faces = _collision_shape(path, collisions[0].find("geometry"))
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    if not np.allclose(low, -high, atol=1e-9):
        raise ValueError(f"{path}: the link frame is not at the collision shape's centre")
    return BlockModel(
        type=block_type,
        dims=tuple(float(d) for d in high - low),
        mass=float(link.findtext("inertial/mass")),
        top=_top_face(vertices, faces),
    )


def block_dims(block_type: str) -> tuple[float, float, float]:
    """Bounding-box dims (x, y, z) of a block type; KeyError for an unknown type."""
    return block_model(block_type).dims


class _BlockDims(Mapping):
    """Read-only {type: dims} over the model files (for callers indexing by type)."""

    def __getitem__(self, block_type: str) -> tuple[float, float, float]:
        return block_dims(block_type)

    def __iter__(self) -> Iterator[str]:
        return iter(block_types())

    def __len__(self) -> int:
        return len(block_types())


OBJECT_DIMS: Mapping[str, tuple[float, float, float]] = _BlockDims()


def box_overlap(X_WA: np.ndarray, dims_a, X_WB: np.ndarray, dims_b) -> float:
    """How deep two boxes (centre poses 4x4, full dims) interpenetrate (m): the least
    overlap of their projections over the separating axes; <= 0 when apart or touching."""
    R_a, R_b = X_WA[:3, :3], X_WB[:3, :3]
    half_a, half_b = np.asarray(dims_a) / 2, np.asarray(dims_b) / 2
    offset = X_WB[:3, 3] - X_WA[:3, 3]
    axes = [*R_a.T, *R_b.T]
    axes += [np.cross(a, b) for a in R_a.T for b in R_b.T]
    depth = np.inf
    for axis in axes:
        norm = np.linalg.norm(axis)
        if norm < 1e-9:  # parallel edges: covered by the face axes
            continue
        axis = axis / norm
        reach = np.abs(R_a.T @ axis) @ half_a + np.abs(R_b.T @ axis) @ half_b
        depth = min(depth, float(reach - abs(offset @ axis)))
    return depth


def _collision_shape(path: Path, geometry) -> tuple[np.ndarray, list[list[int]]]:
    """Vertices (n x 3) and faces (vertex indices, outward winding) of the collision mesh."""
    uri = geometry.findtext("mesh/uri")
    if uri is None:
        raise ValueError(f"{path}: the collision geometry must be a mesh (OBJ)")
    return _read_obj(path.parent / uri.strip())


def _read_obj(path: Path) -> tuple[np.ndarray, list[list[int]]]:
    vertices, faces = [], []
    for line in path.read_text().splitlines():
        fields = line.split()
        if fields and fields[0] == "v":
            vertices.append([float(v) for v in fields[1:4]])
        elif fields and fields[0] == "f":
            faces.append([int(f.split("/")[0]) - 1 for f in fields[1:]])
    return np.array(vertices), faces


def _top_face(vertices: np.ndarray, faces: list[list[int]]) -> TopFace | None:
    """The union of the faces whose outward normal is +z (coplanar on a convex shape)."""
    corners = []
    for face in faces:
        normal = _newell_normal(vertices[face])
        if normal[2] >= TOP_NORMAL_MIN_Z:
            corners.extend(vertices[face])
    if not corners:
        return None
    corners = np.array(corners)
    return TopFace(height=float(corners[:, 2].max()), outline=_convex_hull_2d(corners[:, :2]))


def _newell_normal(polygon: np.ndarray) -> np.ndarray:
    following = np.roll(polygon, -1, axis=0)
    normal = np.cross(polygon, following).sum(axis=0)
    return normal / np.linalg.norm(normal)


def _convex_hull_2d(points: np.ndarray) -> tuple[tuple[float, float], ...]:
    """Counter-clockwise convex hull (Andrew's monotone chain)."""
    unique = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in points})

    def half(sequence):
        chain = []
        for p in sequence:
            while len(chain) >= 2 and _turn(chain[-2], chain[-1], p) <= 0:
                chain.pop()
            chain.append(p)
        return chain[:-1]

    return tuple(half(unique) + half(reversed(unique)))


def _turn(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
