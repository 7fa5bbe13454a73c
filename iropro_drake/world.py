"""Plain world-description types shared by perception, teaching and planning.

No Drake types here: these are what the GUI, the planner and the tests exchange.

Frames: the world frame W lies on the floor under the robot; the torso frame keyframes
may be relative to is the robot's base frame (its scenario's ``base_frame``; a program
keeps its pose). For the first robot that is W translated up by ``BASE_HEIGHT_M`` with no
rotation, so its torso-frame xy equals world xy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from iropro_drake.vocabulary import NAME_MAX_LENGTH, NAME_PATTERN, POSITION_TYPE

BASE_HEIGHT_M = 0.93
# A name by the one rule (``vocabulary.NAME_PATTERN``), as a pydantic field type.
Name = Annotated[str, Field(min_length=1, max_length=NAME_MAX_LENGTH, pattern=NAME_PATTERN)]


def _rotation():
    # scipy costs ~0.5 s to import; the CLI should not pay it for commands without poses.
    from scipy.spatial.transform import Rotation

    return Rotation

Vec3 = tuple[float, float, float]


class Pose(BaseModel):
    """A rigid transform X_AB: position of B in A and orientation as a unit quaternion."""

    model_config = ConfigDict(frozen=True)

    xyz: Vec3 = (0.0, 0.0, 0.0)
    quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    @field_validator("quat_wxyz")
    @classmethod
    def _normalised(cls, q: tuple[float, float, float, float]):
        norm = float(np.linalg.norm(q))
        if not np.isfinite(norm) or norm < 1e-9:
            raise ValueError("quat_wxyz must be a non-zero quaternion")
        return tuple(float(v) / norm for v in q)

    @classmethod
    def from_matrix(cls, X: np.ndarray) -> Pose:
        return cls.from_matrices([X])[0]

    @classmethod
    def from_matrices(cls, Xs: Sequence[np.ndarray]) -> list[Pose]:
        """``from_matrix`` of each: one conversion for them all, as scipy's cost is
        mostly per call."""
        Xs = np.asarray(Xs, dtype=float).reshape(-1, 4, 4)
        quats = _rotation().from_matrix(Xs[:, :3, :3]).as_quat()
        return [cls(xyz=tuple(X[:3, 3].tolist()), quat_wxyz=(w, x, y, z))
                for X, (x, y, z, w) in zip(Xs, quats, strict=True)]

    @classmethod
    def from_xyz_rpy(cls, xyz, rpy=(0.0, 0.0, 0.0)) -> Pose:
        X = np.eye(4)
        X[:3, :3] = _rotation().from_euler("xyz", rpy).as_matrix()
        X[:3, 3] = xyz
        return cls.from_matrix(X)

    def rotation(self) -> np.ndarray:
        return Pose.rotations([self])[0]

    @staticmethod
    def rotations(poses: Sequence[Pose]) -> np.ndarray:
        """``rotation`` of each (n, 3, 3): one conversion for them all."""
        quats = np.array([(x, y, z, w) for w, x, y, z in (p.quat_wxyz for p in poses)],
                         dtype=float).reshape(-1, 4)
        return _rotation().from_quat(quats).as_matrix()

    def matrix(self) -> np.ndarray:
        X = np.eye(4)
        X[:3, :3] = self.rotation()
        X[:3, 3] = self.xyz
        return X

    def rpy(self) -> Vec3:
        return tuple(_rotation().from_matrix(self.rotation()).as_euler("xyz").tolist())

    def yaw(self) -> float:
        """Heading of the x axis about world z (rad)."""
        R = self.rotation()
        return float(np.arctan2(R[1, 0], R[0, 0]))

    def inverse(self) -> Pose:
        return Pose.from_matrix(np.linalg.inv(self.matrix()))

    def __matmul__(self, other: Pose) -> Pose:
        return Pose.from_matrix(self.matrix() @ other.matrix())


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of a camera (pixels), optical frame +z forward, +x right, +y down."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fov_y(cls, width: int, height: int, fov_y: float) -> Intrinsics:
        """Square pixels, principal point in the centre (Drake's CameraInfo convention)."""
        focal = height / 2.0 / np.tan(fov_y / 2.0)
        return cls(width, height, focal, focal, width / 2.0 - 0.5, height / 2.0 - 0.5)

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


class Landmark(BaseModel):
    """Something on the table the robot knows about: a detected block or a marked position.

    ``pose`` is X_WB (box centre for blocks, square centre on the table top for positions);
    ``dims`` is (x, y, z) with x <= y and z the height. ``partly_out_of_view``: the block
    runs past the edge of what the camera sees, so ``dims`` and ``pose`` describe only
    the part seen and the type is the generic one, with a low ``type_confidence``.
    ``reason``: why a block is reported as the generic type (OBJECT), in plain words
    (e.g. two explanations of what it is fit about as well); empty otherwise.
    """

    model_config = ConfigDict(frozen=True)

    name: Annotated[str, Field(min_length=1, max_length=64)]
    type: Annotated[str, Field(min_length=1, max_length=64)]
    pose: Pose
    dims: Vec3
    type_confidence: Annotated[float, Field(ge=0.0, le=1.0)] = 1.0
    partly_out_of_view: bool = False
    reason: Annotated[str, Field(max_length=200)] = ""

    @property
    def top_z(self) -> float:
        """World z of the surface a block is put on: a marked position's own z (the table
        top; the marker's thickness is not counted), a block's centre plus half its height."""
        z = self.pose.xyz[2]
        return z if self.type == POSITION_TYPE else z + self.dims[2] / 2.0


class Atom(BaseModel):
    """A ground predicate such as ``(on cube1 posa)``."""

    model_config = ConfigDict(frozen=True)

    predicate: Annotated[str, Field(min_length=1, max_length=64)]
    args: tuple[str, ...] = ()

    def to_pddl(self) -> str:
        return "(" + " ".join((self.predicate, *self.args)) + ")"

    def __str__(self) -> str:
        return self.to_pddl()


class WorldState(BaseModel):
    """One perception: the landmarks seen and the atoms true of them (sorted)."""

    model_config = ConfigDict(frozen=True)

    landmarks: tuple[Landmark, ...] = ()
    atoms: tuple[Atom, ...] = ()

    def atom_set(self) -> frozenset[Atom]:
        return frozenset(self.atoms)

    def landmark(self, name: str) -> Landmark:
        for lm in self.landmarks:
            if lm.name == name:
                return lm
        raise KeyError(name)

    def to_pddl(self) -> str:
        return "\n".join(a.to_pddl() for a in sorted(self.atoms, key=_atom_key))


def _atom_key(atom: Atom) -> tuple:
    return (atom.predicate, atom.args)
