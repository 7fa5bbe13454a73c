"""From world points above the table to boxes: clusters, stacks, oriented rectangles.

Plain numpy/scipy, in four steps: ``clusters`` (pixels above the table to connected
clusters that can be resting objects), ``stacks`` (one cluster to the objects stacked in
it, by their flat tops and ridges), ``rectangles`` (oriented rectangles around plane
points) and ``boxes`` (parts placed in the world as boxes, fragments joined);
``config`` holds the thresholds.
"""

from iropro_drake.perception.segmentation.boxes import (
    Box,
    box_from_rectangle,
    box_gap,
    boxes_of_clusters,
    completed_under,
    footprint_corners,
    footprint_overlap,
    grounded,
    holds_centre,
    merge_fragments,
    merged_box,
    without_overlapped,
)
from iropro_drake.perception.segmentation.clusters import clusters, object_mask
from iropro_drake.perception.segmentation.config import (
    EIGHT_CONNECTED,
    CameraView,
    SegmentationConfig,
)
from iropro_drake.perception.segmentation.explain import (
    Explanation,
    Placed,
    Refusal,
    Shape,
    explain_region,
    with_levels,
)
from iropro_drake.perception.segmentation.rectangles import (
    Rectangle,
    distance_to_rectangle,
    min_area_rectangle,
)
from iropro_drake.perception.segmentation.stacks import Part, region_levels, split_stack

__all__ = [
    "EIGHT_CONNECTED",
    "Box",
    "CameraView",
    "Explanation",
    "Part",
    "Placed",
    "Rectangle",
    "Refusal",
    "SegmentationConfig",
    "Shape",
    "box_from_rectangle",
    "box_gap",
    "boxes_of_clusters",
    "clusters",
    "completed_under",
    "distance_to_rectangle",
    "explain_region",
    "footprint_corners",
    "footprint_overlap",
    "grounded",
    "holds_centre",
    "merge_fragments",
    "merged_box",
    "min_area_rectangle",
    "object_mask",
    "region_levels",
    "split_stack",
    "with_levels",
    "without_overlapped",
]
