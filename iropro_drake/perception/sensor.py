"""A structured-light depth camera's errors, applied to an ideal (rendered) depth frame.

The model is the Kinect v1's, the camera of the iRoPro paper's robot:

- axial noise growing with distance, σ_z(z) = 1.2 mm + 1.9 mm·(z − 0.4 m)² for z in
  metres (Nguyen, Izadi & Lovell, "Modeling Kinect Sensor Noise for Improved 3D
  Reconstruction and Tracking", 3DIMPVT 2012, eq. 4 for surfaces facing the camera);
- quantisation: the camera measures disparity (∝ 1/z) in 1/8-pixel steps, so depth comes
  in steps that grow as z²: Δz ≈ 2.85e-3 m⁻¹ · z² (Khoshelham & Elberink, "Accuracy and
  Resolution of Kinect Depth Data for Indoor Mapping Applications", Sensors 2012: about
  7 cm at 5 m);
- missing depth along object edges (the projector's pattern is lost where depth jumps);
- "flying pixels": at a depth edge some pixels mix the near and far surface and return a
  depth between them, floating in the air between a block and the table.

Plain numpy: for the CLI (``iropro perceive --sensor kinect``), tests and benchmarks.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class SensorKind(StrEnum):
    """Which errors a rendered frame gets: none, or the Kinect-like model."""

    IDEAL = "ideal"
    KINECT = "kinect"


class KinectModel(BaseModel):
    """Parameters of the Kinect-like model (metres; see the module's sources)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    sigma_at_near_m: float = Field(0.0012, ge=0)
    sigma_growth_m: float = Field(0.0019, ge=0)  # per (z − near_m)², z in metres
    near_m: float = Field(0.4, gt=0)
    disparity_step: float = Field(2.85e-3, ge=0)  # Δ(1/z) in 1/m: Δz = step · z²
    edge_jump_m: float = Field(0.02, gt=0)  # a neighbour this much farther makes an edge
    edge_dropout: float = Field(0.5, ge=0, le=1)  # share of edge pixels with no return
    flying: float = Field(0.3, ge=0, le=1)  # share of the other edge pixels that mix
    dropped: float = Field(0.002, ge=0, le=1)  # share of all pixels with no return

    def sigma(self, z: np.ndarray) -> np.ndarray:
        """Axial σ (m) at depth z (m)."""
        return self.sigma_at_near_m + self.sigma_growth_m * (z - self.near_m) ** 2

    def apply(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The frame as this camera would return it (0 = no return); ``depth`` is kept."""
        depth = np.asarray(depth, dtype=np.float32)
        valid = np.isfinite(depth) & (depth > 0)
        z = np.where(valid, depth, 0.0).astype(np.float64)
        edge, far = depth_edges(np.where(valid, depth, np.inf), self.edge_jump_m)
        dropped = edge & (rng.random(z.shape) < self.edge_dropout)
        mixing = edge & ~dropped & (rng.random(z.shape) < self.flying)
        # A flying pixel lies anywhere between its surface and the far one beside it.
        share = rng.random(z.shape)
        z = np.where(mixing & np.isfinite(far), z + share * (far - z), z)
        z = z + rng.normal(0.0, 1.0, z.shape) * self.sigma(z)
        if self.disparity_step > 0:
            with np.errstate(divide="ignore"):
                steps = np.rint(1.0 / (z * self.disparity_step))
            z = np.where(steps > 0, 1.0 / (np.maximum(steps, 1.0) * self.disparity_step), 0.0)
        out = np.where(valid, z, depth).astype(np.float32)
        out[dropped | (valid & (rng.random(z.shape) < self.dropped))] = 0.0
        return out


def depth_edges(depth: np.ndarray, jump_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixels at a depth edge (a 4-neighbour farther by more than ``jump_m``, or with no
    return) and, for each, the farthest finite neighbour depth (+inf where none)."""
    padded = np.pad(depth, 1, mode="edge")
    rows, cols = depth.shape
    far = np.full(depth.shape, -np.inf)
    edge = np.zeros(depth.shape, dtype=bool)
    for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        neighbour = padded[1 + dr: 1 + dr + rows, 1 + dc: 1 + dc + cols]
        with np.errstate(invalid="ignore"):
            jump = neighbour > depth + jump_m
        edge |= jump & np.isfinite(depth)
        far = np.where(jump & np.isfinite(neighbour), np.maximum(far, neighbour), far)
    return edge, np.where(np.isfinite(far), far, np.inf)


def sensor_model(kind: SensorKind | str) -> KinectModel | None:
    """The model for a sensor kind (None: the ideal camera)."""
    kind = SensorKind(kind)
    return KinectModel() if kind is SensorKind.KINECT else None
