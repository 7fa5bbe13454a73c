"""Perception end to end: a depth frame and the camera pose in, a ``WorldState`` out.

``Perception`` holds what does not change between frames (intrinsics, the table top,
the marked positions, types and thresholds, the image region that can see the table) and
runs the plain functions of ``geometry``, ``segmentation``, ``knowledge``, ``naming`` and
``predicates`` on each frame. The caller gives the table top (``scene.perception_for``
reads it from the scenario): every block resting on it is searched for, wherever it is.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, replace
from itertools import permutations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from iropro_drake.knowledge.rules import TypeKnowledge, load_types
from iropro_drake.perception.geometry import (
    Intrinsics,
    Plane,
    TableTop,
    fit_plane,
    pixel_rays,
)
from iropro_drake.perception.naming import Detection, assign_names
from iropro_drake.perception.predicates import state_atoms
from iropro_drake.perception.segmentation import (
    Box,
    CameraView,
    Explanation,
    Rectangle,
    Refusal,
    SegmentationConfig,
    Shape,
    box_from_rectangle,
    box_gap,
    boxes_of_clusters,
    clusters,
    completed_under,
    distance_to_rectangle,
    explain_region,
    footprint_overlap,
    grounded,
    merge_fragments,
    object_mask,
    region_levels,
    with_levels,
    without_overlapped,
)
from iropro_drake.perception.segmentation.numerics import median, quantile
from iropro_drake.vocabulary import OBJECT_TYPE
from iropro_drake.world import Landmark, WorldState

# A block can stand this much above the table at most (a three-high stack is ~0.15 m).
REGION_HEIGHT_M = 0.25
# Pixels this close to the image border are its edge: a block seen there is cut by it.
IMAGE_EDGE_PX = 2
# A box typed with less confidence than this, under others, has its hidden side refitted.
UNSURE = 0.5
# ... and its type, inferred from a size partly hidden, at most this confidence.
INFERRED_CONFIDENCE = 0.7
# A top that is not flat (a ROOF) rises this much from its eaves to its ridge.
ROOF_RISE_M = 0.02
# A point is hidden from the camera when its pixel sees this much nearer than it.
OCCLUDED_BY_M = 0.01
# A pixel sees the table where its ray meets it when it sees no nearer than this.
TABLE_SEEN_M = 0.01


class PerceptionConfig(BaseModel):
    """Thresholds beyond the segmentation's (metres)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    segmentation: SegmentationConfig = SegmentationConfig()
    # The region searched: the table top grown by this much on every side (a block resting
    # on the table can overhang its edge by up to half its length).
    region_margin_m: float = Field(0.06, ge=0)
    # Points this close to the region's rim are its edge: a block seen there is cut by it.
    region_edge_m: float = Field(0.01, ge=0)
    # (on o p) when o's centre is within this of p's in xy.
    on_distance_m: float = Field(0.07, gt=0)
    # Heights that meet within this count as touching (on the table, on a block).
    contact_tolerance_m: float = Field(0.015, gt=0)
    # A side hidden under others and completed may be refitted by this much at most.
    hidden_change_m: float = Field(0.02, ge=0)
    # A stack of identical blocks shows one top only; split a box this many times at most.
    max_identical_stack: int = Field(3, ge=1)
    # Narrower boxes are slivers of a block cut apart by occlusion, not objects.
    min_object_side_m: float = Field(0.02, ge=0)
    # A cluster's boxes do not explain it while this many of its pixels lie farther than
    # left_out_m outside all of them (a block beside a stack, lost in the stack's cluster).
    left_out_pixels: int = Field(150, ge=1)
    left_out_m: float = Field(0.008, gt=0)
    # Blocks of two clusters explained apart are one block's pieces (or stacked) when
    # their footprints cross by more than this (a hidden end placed a few mm off is not).
    apart_overlap_m: float = Field(0.006, ge=0)
    # A re-detection keeps an earlier object's name within this distance and size change.
    reidentify_distance_m: float = Field(0.6, gt=0)
    reidentify_size_m: float = Field(0.02, gt=0)
    # The table plane is fitted to every plane_stride-th pixel in each direction.
    plane_stride: int = Field(4, ge=1)


def add_depth_noise(
    depth: np.ndarray, rng: np.random.Generator, sigma: float = 0.002, dropped: float = 0.01
) -> np.ndarray:
    """Gaussian depth noise (σ metres) and a fraction of pixels with no return (0)."""
    noisy = depth + rng.normal(0.0, sigma, depth.shape).astype(depth.dtype)
    noisy[rng.random(depth.shape) < dropped] = 0.0
    return noisy


class Perception:
    """Depth frames to landmarks and world states for one camera, table and positions.

    ``table`` is the table top searched (the part the camera sees of it); ``positions``
    are the marked squares (type ``position``, pose on the table top), possibly none.
    A block cut by the image's edge or the region's is reported ``partly_out_of_view``:
    the generic type with a low confidence and the size of the part seen.
    """

    def __init__(
        self,
        *,
        intrinsics: Intrinsics,
        table: TableTop,
        positions: Sequence[Landmark] = (),
        knowledge: TypeKnowledge | None = None,
        config: PerceptionConfig | None = None,
    ):
        self.intrinsics = intrinsics
        self.table = table
        self.positions = tuple(positions)
        self._known = knowledge or load_types()
        self.knowledge = self._known
        self.config = config or PerceptionConfig()
        self.table_z_prior = float(table.z)
        self._rays = pixel_rays(intrinsics)
        self._view_cache: _PoseView | None = None  # the last camera pose's (see _view)
        self._shape_cache: list[Shape] | None = None
        self._holder_cache: list[str] | None = None

    def use_catalogue(self, types: Collection[str] | None) -> None:
        """Type what is seen among ``types`` alone (the block types the table's scene
        holds: a BASE's end is then no SMALL_DISC where there are no discs); None: every
        type with a size. The rules (flat, thin, stackable) stay whole."""
        self.knowledge = self._known if types is None else self._known.sized_only(types)
        self._shape_cache = None
        self._holder_cache = None

    def detect(self, depth: np.ndarray, X_WC: np.ndarray) -> tuple[list[Detection], Plane]:
        """Typed boxes seen in one frame (unnamed) and the fitted table plane."""
        depth = np.asarray(depth, dtype=np.float32).reshape(
            self.intrinsics.height, self.intrinsics.width
        )
        pose = self._view(X_WC)
        sub_depth = depth[pose.rows, pose.cols]
        valid = np.isfinite(sub_depth) & (sub_depth > 0)
        seg = self.config.segmentation
        margin = self.config.region_margin_m
        sample = self._plane_sample(pose, sub_depth, valid, X_WC, margin)
        plane, _ = fit_plane(sample, inlier_m=seg.plane_inlier_m, max_tilt=seg.plane_max_tilt_rad)
        heights = _heights(sub_depth, valid, pose.rays_by_axis, plane, X_WC)
        flat_z = sub_depth.ravel()  # the pixels asked for are valid
        p_WC = X_WC[:3, 3].astype(np.float32)

        def points_at(pixels: np.ndarray) -> np.ndarray:
            # Worked as (3, N), axis by axis: (N, 3) rows times (N, 1) are several times
            # slower. Handed back in rows (what the plane coordinates' product was given).
            points = np.take(pose.rays_by_axis, pixels, axis=1)
            points *= flat_z[pixels]
            points += p_WC[:, None]
            return np.ascontiguousarray(points.T)

        # Only pixels above the table can be objects: the region test runs on those alone.
        with np.errstate(invalid="ignore"):
            above = np.flatnonzero(heights > seg.above_plane_m)
        z_above = flat_z[above]
        x_above, y_above = (pose.rays_by_axis[k, above] * z_above + p_WC[k] for k in (0, 1))
        in_table, in_rim = self.table.inside_margins(
            x_above, y_above, (margin, margin - self.config.region_edge_m))
        # Set through flat views: ``.flat[indices]`` is several times slower.
        in_region = np.zeros(valid.shape, dtype=bool)
        in_region.ravel()[above] = in_table
        mask = object_mask(heights, sub_depth, in_region, seg)
        at_edge = pose.image_edge.copy()
        at_edge.ravel()[above[~in_rim]] = True
        basis = plane.basis()

        def uv(pixels: np.ndarray) -> np.ndarray:
            return points_at(pixels) @ basis[:2].T

        occluded = _occlusion_test(depth, self.intrinsics, X_WC, plane)
        view = _camera_view(depth, self.intrinsics, X_WC, plane)

        groups = clusters(mask, heights, uv, seg, at_edge, view)
        boxes = boxes_of_clusters(groups, uv, heights, plane, seg, occluded, at_edge)
        raw = boxes
        boxes = merge_fragments(
            boxes, plane, join_gap=seg.join_gap_m, tolerance=self.config.contact_tolerance_m,
            whole=self._whole,
        )
        boxes = [box for box in boxes if box.dims[0] >= self.config.min_object_side_m]
        boxes = without_overlapped(boxes, self.config.contact_tolerance_m, self._whole)
        boxes = completed_under(boxes, plane, self.config.contact_tolerance_m)
        boxes = grounded(boxes, self.config.contact_tolerance_m)
        region = _Region(groups, uv, heights.ravel(), plane, occluded)
        boxes = self._split_merged(boxes, raw, region, X_WC[:3, 3])
        return [d for box in boxes for d in self._typed(box, X_WC[:3, 3])], plane

    def _whole(self, box: Box) -> bool:
        """Whether a box is the size of a known block, sure of it (not a fragment)."""
        verdict = self.knowledge.classify(box.dims, upright=True)
        return verdict.type != OBJECT_TYPE and verdict.confidence >= UNSURE

    def _explained(self, box: Box, p_WC: np.ndarray, region: _Region) -> bool:
        """Whether one known block (or a stack of identical ones) explains the box, sure
        of its type (a block under others may be less sure: part of it is hidden), and
        its top as that type's is (a CUBE half hidden behind a stack is a ROOF's size,
        but its top is flat)."""
        if box.cut or box.reason:
            return True
        typed = self._typed(box, p_WC)
        if typed[0].type == OBJECT_TYPE:
            return False
        if not self.knowledge.is_flat(typed[0].type) and _flat_top(box, region):
            return False
        # Blocks of one kind stacked must fit it surely: a CUBE on a BASE turned under it
        # (90 mm, the base's top hidden) is no two 45 mm cubes.
        return typed[0].confidence >= UNSURE or (box.covered and len(typed) == 1)

    def _split_merged(self, boxes, raw, region: _Region, p_WC) -> list[Box]:
        """The clusters of each box that one known block (or a stack of identical ones)
        cannot explain, with the clusters joined to them by other boxes, explained by
        several known blocks (``segmentation.explain``), or left as OBJECTs with the
        reason. Clusters joined by a box are first explained apart (each by its own
        boxes where those are known blocks): blocks near each other, not one block.
        Clusters cut by the edge of the view are left as they are."""
        out = list(boxes)
        unexplained = [b.clusters for b in boxes if not self._explained(b, p_WC, region)]
        unexplained += [frozenset([k]) for k in self._left_out(boxes, raw, region)]
        pending = _joined(unexplained, [b.clusters for b in boxes])
        while pending:
            group = pending.pop(0)
            own = [b for b in out if b.clusters & group]
            if any(b.cut for b in own):
                continue
            found = self._apart(group, raw, region, p_WC) if len(group) > 1 else None
            if found is None:
                verdict = self._explain(sorted(group), region)
                found = verdict if isinstance(verdict, list) else self._refused(
                    own, verdict, p_WC)
            rest = [b for b in out if not b.clusters & group]
            # A block found here that runs into a box of other clusters (the end of a BASE
            # seen apart from the rest of it under a CUBE): those clusters are one region,
            # with every group still to explain that shares one of them (explained apart
            # later, it would put its blocks in place of this region's, and lose those of
            # the clusters it does not hold).
            into = [b for b in rest if not b.cut and any(
                _overlapping(f, b, self.config.contact_tolerance_m) for f in found)]
            if into:
                group = group.union(*(b.clusters for b in into))
                group = group.union(*(g for g in pending if g & group))
                pending = [group, *(g for g in pending if not g <= group)]
                continue
            pending = [g for g in pending if not g <= group]
            out = rest + found
        return _without_pieces(out, self.config.segmentation.join_gap_m)

    def _left_out(self, boxes: list[Box], raw: list[Box], region: _Region) -> list[int]:
        """The clusters with pixels that none of their boxes holds (``left_out_*``),
        or with that many pixels and no box left (each too small: a block seen in part,
        the rest of it hidden behind a stack); none cut by the edge of the view."""
        left = []
        for k, pixels in enumerate(region.groups):
            own = [b for b in boxes if k in b.clusters]
            if any(b.cut for b in (*own, *(b for b in raw if k in b.clusters))):
                continue
            if not own:
                if len(pixels) >= self.config.left_out_pixels:
                    left.append(k)
                continue
            uv = region.uv(pixels)
            outside = np.ones(len(uv), dtype=bool)
            for box in own:
                outside &= distance_to_rectangle(uv, _footprint(box, region.plane)) > (
                    self.config.left_out_m)
            if np.count_nonzero(outside) >= self.config.left_out_pixels:
                left.append(k)
        return left

    def _refused(self, own: list[Box], refusal: Refusal, p_WC) -> list[Box]:
        """The boxes of a region no set of known blocks explains: as they were if each
        is typed a known block by its size alone (a block seen a few mm too wide by
        noise, not blocks merged), else one OBJECT with the reason. A toss-up between
        two explanations is always refused."""
        if not refusal.close and all(self._typed(b, p_WC)[0].type != OBJECT_TYPE
                                     for b in own):
            return own
        return [replace(b, reason=refusal.reason) for b in own]

    def _apart(self, group, raw, region: _Region, p_WC) -> list[Box] | None:
        """Each cluster of the group by itself: its own boxes if each is explained, else
        explained from its points; None if one cannot be, or two clusters' blocks
        overlap by more than ``apart_overlap_m`` (then they are one block's pieces, or
        blocks on blocks)."""
        found: list[Box] = []
        for k in sorted(group):
            own = [b for b in raw if b.clusters == {k}]
            if own and all(self._explained(b, p_WC, region) and not b.reason for b in own):
                here = own
            else:
                here = self._explain([k], region)
                if not isinstance(here, list):
                    return None
            if any(footprint_overlap(a, b) > self.config.apart_overlap_m
                   and min(a.top, b.top) > max(a.bottom, b.bottom)
                   for a in here for b in found):
                return None
            found += here
        return found

    def _explain(self, clusters: list[int], region: _Region) -> list[Box] | Refusal:
        """The boxes of the blocks that explain these clusters' points, or the refusal.
        The flat levels are the region's and each cluster's (under a noisy sensor, the
        tops of many blocks blur into no level of the whole region)."""
        tol = self.config.contact_tolerance_m
        pixels = np.concatenate([region.groups[k] for k in clusters])
        uv_k, h_k = region.uv(pixels), region.heights[pixels]
        seg = self.config.segmentation
        levels = region_levels(uv_k, h_k, seg)
        for k in clusters if len(clusters) > 1 else ():
            own = region.groups[k]
            levels = with_levels(levels, region_levels(region.uv(own), region.heights[own], seg))
        verdict = explain_region(uv_k, h_k, self._shapes(), levels, region.occluded,
                                 levels_of=lambda uv, h: region_levels(uv, h, seg))
        if not isinstance(verdict, Explanation):
            return verdict
        found = [replace(box_from_rectangle(p.rectangle, p.bottom, p.top, region.plane),
                         clusters=frozenset(clusters)) for p in verdict.blocks]
        return [replace(b, bottom=0.0) if b.bottom <= tol else b for b in found]

    def _shapes(self) -> list[Shape]:
        """The catalogue as seen from above: each sized type's footprint, height, top."""
        if self._shape_cache is None:
            shapes = []
            for name, dims in sorted(self.knowledge.sizes.items()):
                x, y = sorted(dims[:2])
                flat = self.knowledge.is_flat(name)
                eave = dims[2] if flat else dims[2] - ROOF_RISE_M
                on_itself = self.knowledge.can_stack(name, name)
                stands_on = frozenset(other for other in self.knowledge.sizes if other != name
                                      and self.knowledge.can_stack(name, other))
                shapes.append(Shape(name, (x, y), dims[2], flat, eave, on_itself, stands_on))
            self._shape_cache = shapes
        return self._shape_cache

    def _image_edge(self, rows: slice, cols: slice) -> np.ndarray:
        """Pixels of the searched window near the image border (where a block seen may
        run on past the edge of the image)."""
        K = self.intrinsics
        v = np.arange(rows.start, rows.stop)
        u = np.arange(cols.start, cols.stop)
        near_v = (v < IMAGE_EDGE_PX) | (v >= K.height - IMAGE_EDGE_PX)
        near_u = (u < IMAGE_EDGE_PX) | (u >= K.width - IMAGE_EDGE_PX)
        return near_v[:, None] | near_u[None, :]

    def landmarks(
        self, depth: np.ndarray, X_WC: np.ndarray, previous: Sequence[Landmark] = ()
    ) -> list[Landmark]:
        """Named object landmarks (names kept from ``previous`` where they match)."""
        detections, _ = self.detect(depth, X_WC)
        return self._named(detections, previous)

    def perceive(
        self, depth: np.ndarray, X_WC: np.ndarray, previous: Sequence[Landmark] = ()
    ) -> WorldState:
        """The world state seen in one frame: positions, objects and atoms."""
        detections, plane = self.detect(depth, X_WC)
        return self.state(self._named(detections, previous), table_z=self._table_z(plane))

    def state(self, objects: Sequence[Landmark], *, table_z: float | None = None) -> WorldState:
        """The world state of these objects on this table (also for ground truth)."""
        atoms = state_atoms(
            objects,
            self.positions,
            table_z=self.table_z_prior if table_z is None else table_z,
            knowledge=self.knowledge,
            on_distance=self.config.on_distance_m,
            tolerance=self.config.contact_tolerance_m,
        )
        return WorldState(landmarks=(*self.positions, *objects), atoms=atoms)

    def _named(self, detections, previous) -> list[Landmark]:
        objects = [lm for lm in previous if lm.type != "position"]
        return assign_names(
            detections,
            objects,
            max_distance=self.config.reidentify_distance_m,
            max_size_change=self.config.reidentify_size_m,
        )

    def _typed(self, box: Box, p_WC: np.ndarray) -> list[Detection]:
        """The box typed; a tall box of unknown type that is a stack of identical blocks
        (one top visible, e.g. a cube on a cube) is split into them, for types that may
        stand on their own kind. A cut box is the generic type: what is seen of it may
        match another type's size."""
        if box.cut or box.reason:
            confidence = self.knowledge.typing.object_confidence
            return [Detection(OBJECT_TYPE, confidence, box.X_WB, box.dims, box.cut, box.reason)]
        verdict = self.knowledge.classify(box.dims, upright=True)
        holds = self._holds_something(verdict.type)
        if box.covered and (verdict.confidence < UNSURE or not holds):
            refit = self._refit_hidden_side(box, p_WC)
            if refit is not None:
                return [refit]
            if not holds:  # a ROOF something stands on: not known (an upper CUBE's rim)
                confidence = self.knowledge.typing.object_confidence
                return [Detection(OBJECT_TYPE, confidence, box.X_WB, box.dims)]
        pieces = 1
        if verdict.type == OBJECT_TYPE:
            for n in range(2, self.config.max_identical_stack + 1):
                split = self.knowledge.classify((*box.dims[:2], box.dims[2] / n), upright=True)
                # The one top seen is the highest block's: a ridge is no flat block's (a
                # ROOF on a CUBE whose top it hides is no two CUBEs).
                if split.type != OBJECT_TYPE and self.knowledge.can_stack(split.type, split.type) \
                        and self.knowledge.is_flat(split.type) != box.peaked:
                    verdict, pieces = split, n
                    break
        if pieces == 1:  # the box itself (its centre moved by nothing)
            return [Detection(verdict.type, verdict.confidence, box.X_WB.copy(), tuple(box.dims))]
        height = box.dims[2] / pieces
        detections = []
        for k in range(pieces):
            X_WB = box.X_WB.copy()
            X_WB[:3, 3] += X_WB[:3, 2] * (height * (k + 0.5) - box.dims[2] / 2.0)
            dims = (box.dims[0], box.dims[1], height)
            detections.append(Detection(verdict.type, verdict.confidence, X_WB, dims))
        return detections

    def _holds_something(self, type_name: str) -> bool:
        """Whether a block of this type (a sized one, or OBJECT) may have another
        standing on it (the rules)."""
        return type_name == OBJECT_TYPE or type_name in self._holders()

    def _holders(self) -> list[str]:
        """The sized types another may stand on, in the catalogue's order (asked of
        every box typed: worked out once)."""
        if self._holder_cache is None:
            sizes = self.knowledge.sizes
            self._holder_cache = [name for name in sizes
                                  if any(self.knowledge.can_stack(top, name) for top in sizes)]
        return self._holder_cache

    def _refit_hidden_side(self, box: Box, p_WC: np.ndarray) -> Detection | None:
        """A box under others is unsure on its sides away from the camera (at ``p_WC``),
        which what stands on it hides (and which were completed by mirroring, if at
        all). Each known type that something may stand on is tried with its own sizes
        along one of the box's axes, else along both (each changed by at most
        ``hidden_change_m``); the nearest fit, if within half the typing cutoff, wins,
        the box resized on its sides away from the camera."""
        holders = self._holders()
        best = None
        for changed in ((0,), (1,), (0, 1)):
            if best is not None and changed == (0, 1):
                break  # one axis sufficed
            for name in holders:
                for sizes in permutations(self.knowledge.sizes[name], len(changed)):
                    if any(abs(s - box.dims[k]) > self.config.hidden_change_m
                           for s, k in zip(sizes, changed, strict=True)):
                        continue
                    dims = list(box.dims)
                    for s, k in zip(sizes, changed, strict=True):
                        dims[k] = s
                    verdict = self.knowledge.classify(dims, upright=True)
                    if verdict.distance_m > self.knowledge.typing.cutoff_m / 2.0:
                        continue
                    if verdict.type == name and (best is None or verdict.distance_m < best[0]):
                        best = (verdict.distance_m, verdict, dims)
        if best is None:
            return None
        _, verdict, dims = best
        axes = box.X_WB[:3, :2]
        away = axes.T @ (box.X_WB[:3, 3] - p_WC)
        X_WB = box.X_WB.copy()
        X_WB[:3, 3] += axes @ (np.sign(away) * (np.asarray(dims[:2]) - box.dims[:2]) / 2.0)
        if dims[0] > dims[1]:  # keep x along the shorter side
            X_WB[:3, :2] = np.stack([X_WB[:3, 1], -X_WB[:3, 0]], axis=1)
            dims[0], dims[1] = dims[1], dims[0]
        confidence = min(verdict.confidence, INFERRED_CONFIDENCE)
        return Detection(verdict.type, confidence, X_WB, tuple(dims))

    def _table_z(self, plane: Plane) -> float:
        """Table height under the positions (the table's centre if none), from the
        fitted plane."""
        if self.positions:
            xy = np.mean([p.pose.xyz[:2] for p in self.positions], axis=0)
        else:
            xy = np.asarray(self.table.centre)
        n = plane.normal
        return float(-(plane.offset + n[0] * xy[0] + n[1] * xy[1]) / n[2])

    def _view(self, X_WC: np.ndarray) -> _PoseView:
        """Image rows and columns that can see the table region, their rays in the world
        frame and what else depends on the camera pose alone (cached per pose)."""
        key = np.asarray(X_WC, dtype=float).tobytes()
        if self._view_cache is None or self._view_cache.key != key:
            rows, cols = self._compute_roi(X_WC)
            rays_W = (self._rays[rows, cols] @ X_WC[:3, :3].T).astype(np.float32)
            stride = self.config.plane_stride
            self._view_cache = _PoseView(
                key, rows, cols, np.ascontiguousarray(rays_W.reshape(-1, 3).T),
                np.ascontiguousarray(rays_W[::stride, ::stride].reshape(-1, 3).T),
                self._image_edge(rows, cols))
        return self._view_cache

    def _plane_sample(self, pose: _PoseView, sub_depth: np.ndarray, valid: np.ndarray,
                      X_WC: np.ndarray, margin: float) -> np.ndarray:
        """The world points of every plane_stride-th valid pixel of the searched window
        over the table grown by ``margin``, in raster order (``depth_to_world``'s
        figures, for those pixels alone)."""
        stride = self.config.plane_stride
        sampled = np.flatnonzero(valid[::stride, ::stride])
        z = sub_depth[::stride, ::stride].ravel()[sampled]
        p_WC = X_WC[:3, 3].astype(np.float32)
        # Coordinate by coordinate: (N, 3) arithmetic, a ray per row, is several times
        # slower; the table test needs x and y alone.
        x, y = (pose.sample_rays[k, sampled] * z + p_WC[k] for k in (0, 1))
        on_table, = self.table.inside_margins(x, y, (margin,))
        kept = sampled[on_table]
        z = z[on_table]
        return np.stack([x[on_table], y[on_table], pose.sample_rays[2, kept] * z + p_WC[2]],
                        axis=1)

    def _compute_roi(self, X_WC: np.ndarray) -> tuple[slice, slice]:
        z0 = self.table_z_prior - 0.05
        corners = np.array([
            (x, y, z)
            for x, y in self.table.corners(self.config.region_margin_m)
            for z in (z0, z0 + REGION_HEIGHT_M)
        ])
        p_C = (corners - X_WC[:3, 3]) @ X_WC[:3, :3]
        K = self.intrinsics
        if np.any(p_C[:, 2] <= 1e-6):
            return slice(0, K.height), slice(0, K.width)
        u = K.fx * p_C[:, 0] / p_C[:, 2] + K.cx
        v = K.fy * p_C[:, 1] / p_C[:, 2] + K.cy
        cols = slice(int(np.clip(np.floor(u.min()), 0, K.width)),
                     int(np.clip(np.ceil(u.max()) + 1, 0, K.width)))
        rows = slice(int(np.clip(np.floor(v.min()), 0, K.height)),
                     int(np.clip(np.ceil(v.max()) + 1, 0, K.height)))
        return rows, cols


@dataclass(frozen=True)
class _PoseView:
    """What one camera pose fixes: the searched window (rows, cols), its pixels' world
    rays (flat by axis: (3, N), their x, y and z), the plane sample's rays (by axis) and
    the window's pixels at the image edge."""

    key: bytes
    rows: slice
    cols: slice
    rays_by_axis: np.ndarray
    sample_rays: np.ndarray
    image_edge: np.ndarray

    @property
    def rays_W(self) -> np.ndarray:
        """The window's rays as an image (H, W, 3)."""
        return self.rays_by_axis.T.reshape(*self.image_edge.shape, 3)


@dataclass(frozen=True)
class _Region:
    """One frame's clusters (pixel indices), their plane coordinates and heights, the
    fitted plane and the occlusion test: what explaining clusters needs."""

    groups: list[np.ndarray]
    uv: Callable[[np.ndarray], np.ndarray]
    heights: np.ndarray  # per pixel of the searched window, flat
    plane: Plane
    occluded: Callable


def _heights(depth: np.ndarray, valid: np.ndarray, rays_by_axis: np.ndarray, plane: Plane,
             X_WC: np.ndarray) -> np.ndarray:
    """Each pixel's height above the plane straight from its depth, (p_WC + z r)·n +
    offset, without its point; NaN where there is no return."""
    n = plane.normal.astype(np.float32)
    # r·n axis by axis: rays_W @ n's figures, several times faster than the (N, 3) product.
    heights = rays_by_axis[0] * n[0]
    heights += rays_by_axis[1] * n[1]
    heights += rays_by_axis[2] * n[2]
    heights *= depth.ravel()
    heights += np.float32(X_WC[:3, 3] @ plane.normal + plane.offset)
    heights = heights.reshape(depth.shape)
    np.copyto(heights, np.float32(np.nan), where=~valid)
    return heights


def _footprint(box: Box, plane: Plane) -> Rectangle:
    """The box's footprint in the plane's coordinates."""
    to_plane = plane.basis()[:2].T
    axis = box.X_WB[:3, 0] @ to_plane
    return Rectangle(box.X_WB[:3, 3] @ to_plane, axis / np.linalg.norm(axis), box.dims[:2])


def _flat_top(box: Box, region: _Region) -> bool:
    """Whether the points of the box's clusters over its footprint show a flat top: those
    near its top (ROOF_RISE_M) lie at its highest but for under a quarter of that rise
    (a peaked top's slopes fall from its ridge to its eaves)."""
    pixels = np.concatenate([region.groups[k] for k in box.clusters])
    h = region.heights[pixels]
    near_top = np.flatnonzero((h >= box.top - ROOF_RISE_M) & (h <= box.top + ROOF_RISE_M))
    footprint = _footprint(box, region.plane)
    inside = near_top[distance_to_rectangle(region.uv(pixels[near_top]), footprint) <= 0.0]
    if len(inside) == 0:
        return False
    top = h[inside]
    return quantile(top, 0.97) - median(top) < ROOF_RISE_M / 4.0


def _without_pieces(boxes: list[Box], join_gap: float) -> list[Box]:
    """Without the refused boxes that are pieces of a block explained beside them
    (smaller than it, at its height, within the join gap: its end seen apart)."""
    explained = [b for b in boxes if not b.reason]
    return [
        box for box in boxes
        if not box.reason or not any(
            box_gap(box, other) <= join_gap and abs(box.bottom - other.bottom) <= join_gap
            and box.dims[0] * box.dims[1] < other.dims[0] * other.dims[1]
            for other in explained)
    ]


def _overlapping(a: Box, b: Box, tolerance: float) -> bool:
    """Whether two boxes take the same space (footprints overlapping, and heights by
    more than ``tolerance``: a block on another only touches it)."""
    return box_gap(a, b) <= 0.0 and min(a.top, b.top) - max(a.bottom, b.bottom) > tolerance


def _joined(unexplained: list[frozenset[int]], every: list[frozenset[int]]):
    """The sets of clusters to explain together: each unexplained box's clusters, with
    those any box shares with them (transitively)."""
    groups: list[frozenset[int]] = []
    for seed in unexplained:
        group = set(seed)
        grown = True
        while grown:
            grown = False
            for members in every:
                if members & group and not members <= group:
                    group |= members
                    grown = True
        if not any(group <= g for g in groups):
            groups = [g for g in groups if not g <= group] + [frozenset(group)]
    return groups


def _occlusion_test(depth: np.ndarray, K: Intrinsics, X_WC: np.ndarray, plane: Plane):
    """occluded(uv, h): the pixel of each plane point sees something nearer than it."""
    depth_gap = _depth_gap(depth, K, X_WC, plane)

    def occluded(uv: np.ndarray, h: np.ndarray) -> np.ndarray:
        return depth_gap(uv, h) < -OCCLUDED_BY_M

    return occluded


def _camera_view(depth: np.ndarray, K: Intrinsics, X_WC: np.ndarray, plane: Plane):
    """The camera's foot (in the plane coordinates of uv) and sees_table(uv, h): the
    pixel of each plane point sees the table where its ray meets it (within
    TABLE_SEEN_M: nothing stands between the point and the table)."""
    depth_gap = _depth_gap(depth, K, X_WC, plane)
    foot = X_WC[:3, 3] @ plane.basis()[:2].T
    above = float(X_WC[:3, 3] @ plane.normal + plane.offset)  # the camera's height

    def sees_table(uv: np.ndarray, h: np.ndarray) -> np.ndarray:
        on_table = foot + (uv - foot) * (above / (above - h))[:, None]
        with np.errstate(invalid="ignore"):
            return depth_gap(on_table, np.zeros(len(uv))) > -TABLE_SEEN_M

    return CameraView(sees_table, foot)


def _depth_gap(depth: np.ndarray, K: Intrinsics, X_WC: np.ndarray, plane: Plane):
    """gap(uv, h): the depth seen at each plane point's pixel minus the point's own depth
    (NaN where its pixel is out of the image or has no return)."""
    basis, R_WC = plane.basis(), X_WC[:3, :3]
    # Plane coordinates (u, v, h) straight to the camera's: p_C = c + u a + v b + h n_C.
    c = (plane.origin() - X_WC[:3, 3]) @ R_WC
    (a, b), n_C = basis[:2] @ R_WC, basis[2] @ R_WC
    flat = depth.ravel()

    def gap(uv: np.ndarray, h: np.ndarray) -> np.ndarray:
        # Coordinate by coordinate: (N, 3) arithmetic is several times slower.
        u_, v_ = uv[:, 0], uv[:, 1]
        x, y, z = (c[k] + u_ * a[k] + v_ * b[k] + h * n_C[k] for k in range(3))
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.rint(K.fx * x / z + K.cx)
            v = np.rint(K.fy * y / z + K.cy)
        inside = (z > 0) & (u >= 0) & (u < K.width) & (v >= 0) & (v < K.height)
        seen = np.full(len(z), np.nan)
        pixels = v[inside].astype(np.int64) * K.width + u[inside].astype(np.int64)
        seen[inside] = np.take(flat, pixels)
        seen[~(seen > 0)] = np.nan  # no return
        return seen - z

    return gap
