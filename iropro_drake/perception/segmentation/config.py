"""The segmentation's thresholds and the callables it is given (no Drake)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)
# occluded(uv (N, 2), heights (N,)) -> (N,) bool: the camera's view of these plane points
# is blocked by something nearer.
Occlusion = Callable[[np.ndarray, np.ndarray], np.ndarray]
# sees_table(uv (N, 2), heights (N,)) -> (N,) bool: the camera sees the table through
# these plane points (they are empty space, and so is its ray beyond them).
SeesTable = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class CameraView:
    """Where the camera sees the table through (``sees_table``) and where it stands
    over the table (``foot``: the plane coordinates of the point under it)."""

    sees_table: SeesTable
    foot: np.ndarray


# uv(flat pixel indices (N,)) -> (N, 2) plane coordinates of those pixels.
PlaneCoordinates = Callable[[np.ndarray], np.ndarray]


class SegmentationConfig(BaseModel):
    """Thresholds of the segmentation (metres unless named otherwise)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    plane_inlier_m: float = Field(0.006, gt=0)
    plane_max_tilt_rad: float = Field(0.25, gt=0)
    above_plane_m: float = Field(0.008, gt=0)
    depth_jump_m: float = Field(0.015, gt=0)
    min_cluster_pixels: int = Field(60, ge=1)
    max_object_height_m: float = Field(0.2, gt=0)
    resting_max_m: float = Field(0.02, gt=0)
    cell_m: float = Field(0.004, gt=0)
    level_tolerance_m: float = Field(0.004, gt=0)
    min_level_cells: int = Field(20, ge=1)
    level_concentration: float = Field(2.0, gt=0)
    min_peaked_top_m: float = Field(0.012, gt=0)
    min_object_cells: int = Field(12, ge=1)
    band_step_m: float = Field(0.012, gt=0)
    join_gap_m: float = Field(0.025, gt=0)
    join_height_m: float = Field(0.012, gt=0)
    # A part not reaching the table joins one whose top is seen this much lower under it
    # (a block overhanging the one it stands on hides that one's side).
    overhang_gap_m: float = Field(0.04, ge=0)
    edge_quantile: float = Field(0.003, ge=0, lt=0.5)

