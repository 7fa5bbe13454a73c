"""Perception benchmark: 200 seeded random scenes rendered by the station's head camera.

Scenes cover the whole table top in view (see ``SceneSampler``); their truth is kept as
built, and seen objects take the names of the blocks they match. Prints one JSON line:
accuracy and latency of ``iropro_drake.perception`` (clean and noisy depth), of a
reference pipeline built on Open3D (plane RANSAC + DBSCAN + oriented boxes, typed and
described by the same type file and predicate code), and the cost of the two clustering
methods (connected components on the depth grid vs a KD-tree radius graph). One core:
thread pools are limited to one thread before numpy is imported.

Usage: .venv/bin/python bench/perception.py [--scenes N] [--seed S] [--no-open3d]
       [--only K ...] [--show-failures]
Open3D comes from the ``bench`` extra (``make bench``); without it the reference is
skipped with one line on stderr.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import logging  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402
from perception_families import FAMILIES, FamilySampler  # noqa: E402
from pydrake.common.schema import Transform  # noqa: E402
from pydrake.math import RigidTransform, RollPitchYaw  # noqa: E402
from scipy import ndimage  # noqa: E402
from scipy.optimize import linear_sum_assignment  # noqa: E402
from scipy.sparse import coo_matrix  # noqa: E402
from scipy.sparse.csgraph import connected_components  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from iropro_drake.camera.scene import perception_for  # noqa: E402
from iropro_drake.knowledge.rules import load_types, static_atoms  # noqa: E402
from iropro_drake.paths import DIAGRAMS_DIR  # noqa: E402
from iropro_drake.perception.geometry import depth_to_world, fit_plane  # noqa: E402
from iropro_drake.perception.naming import Detection, assign_names  # noqa: E402
from iropro_drake.perception.pipeline import add_depth_noise  # noqa: E402
from iropro_drake.perception.segmentation import (  # noqa: E402
    EIGHT_CONNECTED,
    clusters,
    object_mask,
)
from iropro_drake.perception.sensor import KinectModel  # noqa: E402
from iropro_drake.station.scenario import (  # noqa: E402
    SceneObject,
    camera_pose,
    load_scenario,
    replace,
)
from iropro_drake.station.station import fix_default_inputs, make_station  # noqa: E402
from iropro_drake.world import Atom  # noqa: E402

TYPES = ("cube", "base", "roof")
SIZES = load_types().sizes  # (x, y, z) of each type, from the one type file
POOL = 6  # objects of each type in the one station built for all scenes
PARKED = (-3.0, 0.0, 0.3)  # behind the robot, out of the camera's view
GAP = 0.02  # at least this between footprints of separate stacks
ON_BAND = (0.06, 0.08)  # centres this far from a position are ambiguous: not sampled
TIE_M = 0.01  # ... and so are centres near two positions within this of each other
# Stacks allowed by the stackable rules: (bottom, top, ...).
STACK_KINDS = (("base", "cube"), ("cube", "roof"), ("base", "roof"), ("cube", "cube"),
               ("base", "base"), ("base", "cube", "roof"))
# Where a column is dropped, with its odds: on a marked position (±2 cm), anywhere on the
# visible table, next to the image's edge (4-25 px inside it), next to the table's edge
# (from 1 cm over it to 2 cm inside); a single block may instead be cut by the image's
# edge (its centre in view, a top corner at least 6 px out).
PLACES = {"position": 0.25, "table": 0.4, "image_edge": 0.15, "table_edge": 0.12, "cut": 0.08}
IN_VIEW_PX = 4  # a block counts as wholly in view with every corner this far inside
CUT_PX = 6  # ... and as cut with a top corner this far outside


@dataclass(frozen=True)
class Block:
    """One placed block; ``on`` names what it stands on (a block, a position or None)."""

    name: str
    type: str
    X_WO: np.ndarray
    on: str | None
    cut: bool = False


def block_corners(X_WO: np.ndarray, dims) -> np.ndarray:
    """The 8 corners (8, 3) of a block's bounding box in the world."""
    half = np.asarray(dims) / 2.0
    local = np.array([(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return (local * half) @ X_WO[:3, :3].T + X_WO[:3, 3]


def pixel_margin(points: np.ndarray, X_WC: np.ndarray, K) -> float:
    """The smallest distance in pixels from the points' projections to the image border
    (negative when one is outside)."""
    p_C = (points - X_WC[:3, 3]) @ X_WC[:3, :3]
    if np.any(p_C[:, 2] <= 0):
        return -np.inf
    u = K.fx * p_C[:, 0] / p_C[:, 2] + K.cx
    v = K.fy * p_C[:, 1] / p_C[:, 2] + K.cy
    return float(np.min([u + 0.5, K.width - 0.5 - u, v + 0.5, K.height - 0.5 - v]))


class SceneSampler:
    """Random scenes over the visible table: 1-6 blocks, 0-2 stacks, any yaw, placed as
    PLACES says; truth kept as built (what stands on what), not computed back."""

    def __init__(self, perception, X_WC, sizes):
        self.table = perception.table
        self.positions = [(p.name, np.asarray(p.pose.xyz[:2])) for p in perception.positions]
        self.on_distance = perception.config.on_distance_m
        self.X_WC, self.K, self.sizes = X_WC, perception.intrinsics, sizes

    def scene(self, rng: np.random.Generator) -> list[Block]:
        n_blocks = int(rng.integers(1, 7))
        n_stacks = int(rng.integers(0, min(2, n_blocks // 2) + 1))
        columns, left = [], n_blocks
        for _ in range(n_stacks):
            kinds = [k for k in STACK_KINDS
                     if len(k) <= left - (n_stacks - len(columns) - 1) * 2]
            columns.append(kinds[int(rng.integers(len(kinds)))])
            left -= len(columns[-1])
        columns += [(TYPES[int(rng.integers(3))],) for _ in range(left)]
        blocks, footprints, taken = [], [], set()
        for column in columns:
            placed = self._column(rng, column, footprints, taken, len(blocks))
            if placed is not None:
                blocks += placed
        return blocks

    def _column(self, rng, column, footprints, taken, first):
        radius = max(np.hypot(*self.sizes[t][:2]) / 2.0 for t in column)
        names, weights = zip(*PLACES.items(), strict=True)
        weights = np.array(weights) * [len(column) == 1 or n != "cut" for n in names]
        for _ in range(300):
            place = names[rng.choice(len(names), p=weights / weights.sum())]
            free = [k for k, (name, _) in enumerate(self.positions) if name not in taken]
            if place == "position" and free:
                name, xy = self.positions[free[int(rng.integers(len(free)))]]
                xy = xy + rng.uniform(-0.02, 0.02, 2)
            else:
                xy = self.random_xy(rng)
            ok, under = self.support(xy)
            if not ok:
                continue
            if any(np.linalg.norm(xy - c) < radius + r + GAP for c, r in footprints):
                continue
            blocks = self._stack(rng, column, xy, first)
            if not self._fits(place, blocks):
                continue
            footprints.append((xy, radius))
            if under is not None:
                taken.add(under)
            names = [f"{t}_{first + k}" for k, (t, _) in enumerate(blocks)]
            supports = [under, *names[:-1]]
            return [Block(name, t, X, on, place == "cut")
                    for name, (t, X), on in zip(names, blocks, supports, strict=True)]
        return None

    def random_xy(self, rng) -> np.ndarray:
        """A point anywhere over the table top (up to 1 cm past its edges)."""
        local = rng.uniform(-0.5, 0.5, 2) * (np.asarray(self.table.size) + 0.02)
        return self.table.corners().mean(axis=0) + self._to_world(local)

    def support(self, xy) -> tuple[bool, str | None]:
        """Whether a column's foot at ``xy`` is unambiguous, and the position it stands
        on (None: the table): not 0.06-0.08 m from a position (the ``on``
        threshold makes it a toss-up), not as near two positions (within TIE_M)."""
        distances = sorted((float(np.linalg.norm(p - xy)), n) for n, p in self.positions)
        nearest = distances[0] if distances else (np.inf, None)
        if ON_BAND[0] <= nearest[0] <= ON_BAND[1]:
            return False, None
        if (len(distances) > 1 and nearest[0] <= ON_BAND[1]
                and distances[1][0] - nearest[0] < TIE_M):
            return False, None
        return True, (nearest[1] if nearest[0] <= self.on_distance else None)

    def _to_world(self, local):
        c, s = np.cos(self.table.yaw), np.sin(self.table.yaw)
        return np.array([c * local[0] - s * local[1], s * local[0] + c * local[1]])

    def _stack(self, rng, column, xy, first):
        yaw = rng.uniform(0.0, 2 * np.pi)
        bottom = self.table.z
        blocks = []
        for k, type_name in enumerate(column):
            jitter = rng.uniform(-0.003, 0.003, 2) if k else np.zeros(2)
            height = self.sizes[type_name][2]
            X = RigidTransform(RollPitchYaw(0, 0, yaw), [*(xy + jitter), bottom + height / 2])
            blocks.append((type_name, X.GetAsMatrix4()))
            bottom += height
            yaw += rng.uniform(-0.15, 0.15)
        return blocks

    def _fits(self, place, blocks) -> bool:
        corners = np.vstack([block_corners(X, self.sizes[t]) for t, X in blocks])
        margin = pixel_margin(corners, self.X_WC, self.K)
        local = np.abs(self.table.local_xy(corners[:, :2]))
        inside = float(np.min(np.asarray(self.table.size) / 2.0 - local))  # < 0: overhang
        if place == "cut":
            (t, X), = blocks
            tops = corners[corners[:, 2] > X[2, 3]]
            return (inside >= 0 and pixel_margin(X[None, :3, 3], self.X_WC, self.K) >= 0
                    and pixel_margin(tops, self.X_WC, self.K) <= -CUT_PX)
        if margin < IN_VIEW_PX:
            return False
        if place == "image_edge":
            return margin <= 25 and inside >= 0
        if place == "table_edge":
            return -0.01 <= inside <= 0.02
        return inside >= 0


def truth_atoms(blocks: list[Block], position_names, knowledge) -> frozenset[Atom]:
    """The state as built: ``on`` as stacked, ``clear`` where nothing was put, the type
    facts from the type file (a cut block is seen as the generic type)."""
    types = {b.name: seen_type(b) for b in blocks} | {n: "position" for n in position_names}
    atoms = {Atom(predicate="on", args=(b.name, b.on)) for b in blocks if b.on is not None}
    under = {b.on for b in blocks}
    atoms |= {Atom(predicate="clear", args=(name,)) for name in types if name not in under}
    return frozenset(atoms | static_atoms(types, knowledge))


def seen_type(block: Block) -> str:
    return "obj" if block.cut else block.type


class PoolRenderer:
    """One station holding POOL blocks of each type; a scene moves some into view."""

    def __init__(self, scenario):
        pool = [SceneObject(name=f"{t}_{k}", type=t, X_WO=Transform(RigidTransform(
            [PARKED[0] - 0.2 * k, PARKED[1] + 0.3 * TYPES.index(t), PARKED[2]])))
            for t in TYPES for k in range(POOL)]
        self.scenario = replace(scenario, objects=pool)
        self.station = make_station(scenario=self.scenario)
        self.context = self.station.CreateDefaultContext()
        fix_default_inputs(self.station, self.context, self.scenario)
        self.plant = self.station.GetSubsystemByName("plant")
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        self.bodies = {(t, k): self.plant.GetBodyByName(t, self.plant.GetModelInstanceByName(
            f"{t}_{k}")) for t in TYPES for k in range(POOL)}

    def render(self, blocks: list[Block]):
        used = {t: 0 for t in TYPES}
        for (t, k), body in self.bodies.items():
            X = RigidTransform([PARKED[0] - 0.2 * k, PARKED[1] + 0.3 * TYPES.index(t), PARKED[2]])
            self.plant.SetFreeBodyPose(self.plant_context, body, X)
        for block in blocks:
            body = self.bodies[(block.type, used[block.type])]
            used[block.type] += 1
            self.plant.SetFreeBodyPose(self.plant_context, body, RigidTransform(block.X_WO))
        image = self.station.GetOutputPort("camera.depth_image").Eval(self.context)
        X_WC = self.station.GetOutputPort("camera.X_WC").Eval(self.context).GetAsMatrix4()
        return np.array(image.data, dtype=np.float32)[..., 0], X_WC


class Open3dReference:
    """Reference pipeline on Open3D: depth → cloud, crop, voxel down-sampling, plane
    RANSAC, DBSCAN, one oriented box per cluster (no stack splitting); typed and named
    like ours, atoms by the same predicate code."""

    def __init__(self, perception, voxel=0.004, eps=0.012, min_points=8):
        import open3d as o3d

        self.o3d = o3d
        o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
        o3d.utility.random.seed(0)  # its plane RANSAC draws from this generator
        self.perception = perception
        K = perception.intrinsics
        self.intrinsic = o3d.camera.PinholeCameraIntrinsic(K.width, K.height, K.fx, K.fy,
                                                           K.cx, K.cy)
        corners = perception.table.corners(perception.config.region_margin_m)
        (x0, y0), (x1, y1) = corners.min(axis=0), corners.max(axis=0)
        z = perception.table_z_prior
        self.crop = o3d.geometry.AxisAlignedBoundingBox([x0, y0, z - 0.05], [x1, y1, z + 0.25])
        self.voxel, self.eps, self.min_points = voxel, eps, min_points

    def perceive(self, depth, X_WC):
        o3d = self.o3d
        seg = self.perception.config.segmentation
        image = o3d.geometry.Image(np.ascontiguousarray(np.nan_to_num(depth, posinf=0.0)))
        cloud = o3d.geometry.PointCloud.create_from_depth_image(
            image, self.intrinsic, np.linalg.inv(X_WC), depth_scale=1.0, depth_trunc=4.0)
        cloud = cloud.crop(self.crop).voxel_down_sample(self.voxel)
        (a, b, c, d), inliers = cloud.segment_plane(seg.plane_inlier_m, 3, 200)
        normal = np.array([a, b, c]) * np.sign(c)
        offset = d * np.sign(c)
        points = np.asarray(cloud.points)
        heights = points @ normal + offset
        above = cloud.select_by_index(np.flatnonzero((heights > seg.above_plane_m)
                                                     & (heights < seg.max_object_height_m)))
        labels = np.asarray(above.cluster_dbscan(self.eps, self.min_points))
        above_points = np.asarray(above.points)
        detections = []
        for label in range(labels.max() + 1 if len(labels) else 0):
            cluster = above_points[labels == label]
            h = cluster @ normal + offset
            if len(cluster) < 20 or h.min() > seg.resting_max_m:
                continue
            box = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cluster))
            obb = box.get_minimal_oriented_bounding_box()
            R, extent = np.asarray(obb.R), np.asarray(obb.extent)
            vertical = int(np.argmax(np.abs(R.T @ normal)))
            flat_axes = [k for k in range(3) if k != vertical]
            flat_axes.sort(key=lambda k: extent[k])
            height = float(np.quantile(h, 0.99))
            x_axis = R[:, flat_axes[0]] - (R[:, flat_axes[0]] @ normal) * normal
            x_axis /= np.linalg.norm(x_axis)
            X_WB = np.eye(4)
            X_WB[:3, :3] = np.stack([x_axis, np.cross(normal, x_axis), normal], axis=1)
            centre = np.asarray(obb.center)
            X_WB[:3, 3] = centre - (centre @ normal + offset - height / 2) * normal
            dims = (float(extent[flat_axes[0]]), float(extent[flat_axes[1]]), height)
            verdict = self.perception.knowledge.classify(dims)
            detections.append(Detection(verdict.type, verdict.confidence, X_WB, dims))
        objects = assign_names(detections)
        table_z = -(offset + normal[:2] @ np.mean(
            [p.pose.xyz[:2] for p in self.perception.positions], axis=0)) / normal[2]
        return self.perception.state(objects, table_z=float(table_z))


def score(state, blocks: list[Block], truth: frozenset[Atom]):
    """Per scene: the blocks whose type (and cut flag) is right, the blocks, pose and dims
    errors of the wholly seen ones matched, objects seen that match none, and whether the
    state is exactly the truth once each seen object takes the name of the block it
    matches (one to one, nearest centres; names come from the camera alone), and the seen
    atoms so renamed."""
    seen = [lm for lm in state.landmarks if lm.type != "position"]
    cost = np.array([[np.linalg.norm(np.subtract(s.pose.xyz, b.X_WO[:3, 3])) for b in blocks]
                     for s in seen]).reshape(len(seen), len(blocks))
    right, pose_errors, dims_errors, rename = 0, [], [], {}
    if seen and blocks:
        for i, j in zip(*linear_sum_assignment(cost), strict=True):
            block = blocks[j]
            if cost[i, j] > (0.06 if block.cut else 0.03):
                continue
            rename[seen[i].name] = block.name
            right += seen[i].type == seen_type(block) and seen[i].partly_out_of_view == block.cut
            if not block.cut:
                pose_errors.append(cost[i, j] * 1000)
                dims = np.abs(np.sort(seen[i].dims[:2]) - np.sort(SIZES[block.type][:2]))
                dz = abs(seen[i].dims[2] - SIZES[block.type][2])
                dims_errors.append(max(float(dims.max()), dz) * 1000)
    renamed = frozenset(
        Atom(predicate=a.predicate, args=tuple(rename.get(x, x) for x in a.args))
        for a in state.atoms
    )
    return (right, len(blocks), pose_errors, dims_errors, len(seen) - len(rename),
            renamed == truth, renamed)


def summary(rows, latencies):
    right = sum(r[0] for r in rows)
    total = sum(r[1] for r in rows)
    poses = [e for r in rows for e in r[2]]
    dims = [e for r in rows for e in r[3]]
    return {
        "type_accuracy": round(right / total, 4),
        "state_exact_match": round(float(np.mean([r[5] for r in rows])), 4),
        "extra_objects": int(sum(r[4] for r in rows)),
        "pose_error_mm_p95": round(float(np.percentile(poses, 95)), 2),
        "dims_error_mm_p95": round(float(np.percentile(dims, 95)), 2),
        "latency_ms_median": round(float(np.median(latencies)) * 1000, 2),
    }


def kd_tree_clusters(points, mask, radius=0.01):
    """The alternative clustering: a radius graph over the masked points (KD-tree)."""
    flat = np.flatnonzero(mask.ravel())
    xyz = points.reshape(-1, 3)[flat]
    pairs = cKDTree(xyz).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                       shape=(len(flat), len(flat)))
    count, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels, minlength=count)
    return int(np.sum(sizes >= 60))


def grid_components(mask, min_pixels=60):
    """The chosen clustering's core: 8-connected components of the organised grid."""
    labels, count = ndimage.label(mask, structure=EIGHT_CONNECTED)
    sizes = np.bincount(labels.ravel(), minlength=count + 1)[1:]
    return int(np.sum(sizes >= min_pixels))


def clustering_costs(perception, frames):
    """Median ms: grid components vs KD-tree radius graph (1 cm) on the same masks, how
    often they find as many clusters, and the whole cluster step (joins, filters)."""
    seg = perception.config.segmentation
    grid, tree, full, same = [], [], [], []
    for depth, X_WC in frames:
        view = perception._view(X_WC)
        rows, cols, rays_W = view.rows, view.cols, view.rays_W
        sub = depth[rows, cols]
        points, valid = depth_to_world(sub, rays_W, X_WC)
        plane, _ = fit_plane(points[valid][::9], inlier_m=seg.plane_inlier_m,
                             max_tilt=seg.plane_max_tilt_rad)
        heights = plane.height(points)
        mask = object_mask(heights, sub, valid, seg)
        basis, flat_points = plane.basis(), points.reshape(-1, 3)

        def uv(pixels, basis=basis, flat_points=flat_points):
            return flat_points[pixels] @ basis[:2].T

        start = time.perf_counter()
        count_grid = grid_components(mask)
        grid.append(time.perf_counter() - start)
        start = time.perf_counter()
        count_tree = kd_tree_clusters(points, mask)
        tree.append(time.perf_counter() - start)
        start = time.perf_counter()
        clusters(mask, heights, uv, seg)
        full.append(time.perf_counter() - start)
        same.append(count_grid == count_tree)
    return {
        "grid_components_ms_median": round(float(np.median(grid)) * 1000, 2),
        "kd_tree_radius_graph_ms_median": round(float(np.median(tree)) * 1000, 2),
        "same_cluster_count_fraction": round(float(np.mean(same)), 3),
        "cluster_step_ms_median": round(float(np.median(full)) * 1000, 2),
    }


def open3d_reference(perception):
    """The reference pipeline, or None (saying why in one line) without Open3D."""
    try:
        return Open3dReference(perception)
    except ImportError:
        logging.warning("Open3D reference skipped: it needs `make bench` (the bench extra)")
        return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--no-open3d", action="store_true")
    parser.add_argument("--only", type=int, nargs="*", help="run these scene indices only")
    parser.add_argument("--show-failures", action="store_true",
                        help="print each scene not seen exactly to stderr")
    parser.add_argument("--families", nargs="*", default=[*FAMILIES], choices=[*FAMILIES],
                        help="issue 20's scene families to run after the random scenes")
    parser.add_argument("--family-scenes", type=int, default=200, help="scenes per family")
    parser.add_argument("--no-random", action="store_true", help="skip the random scenes")
    parser.add_argument("--worst", type=str, help="write each family's worst frame here (.npz)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    scenario = load_scenario(DIAGRAMS_DIR / "task1.yaml")
    renderer = PoolRenderer(scenario)
    # Typed among the pool's block types (CUBE, BASE, ROOF), as a workcell types among
    # its scene's.
    perception = perception_for(renderer.scenario)
    sampler = SceneSampler(perception, camera_pose(scenario), SIZES)
    pipelines = {"ours": perception}
    reference = None if args.no_open3d else open3d_reference(perception)
    if reference is not None:
        pipelines["open3d"] = reference
    result = {"bench": "perception"}
    start = time.perf_counter()
    if not args.no_random:
        rng = np.random.default_rng(args.seed)
        scenes = (sampler.scene(rng) for _ in range(args.scenes))
        result |= run_scenes("random", scenes, args, perception, pipelines, renderer)
    families = FamilySampler(sampler, SIZES)
    worst = {}
    for family in args.families:
        # Family k of FAMILIES draws from [seed, k + 1], whichever families are run.
        rng = np.random.default_rng([args.seed, list(FAMILIES).index(family) + 1])
        scenes = (FAMILIES[family](families, rng, i) for i in range(args.family_scenes))
        result[family] = run_scenes(family, scenes, args, perception, pipelines, renderer,
                                    worst=worst)
    if args.worst and worst:
        np.savez_compressed(args.worst, **{f"{name}_{key}": value for name, frame in
                                           worst.items() for key, value in frame.items()})
    result["machine"] = f"{platform.machine()} {os.cpu_count()} cpu, {platform.python_version()}"
    result["load_average_1min"] = round(os.getloadavg()[0], 2)
    result["wall_s"] = round(time.perf_counter() - start, 1)
    print(json.dumps(result))


def run_scenes(family, scenes, args, perception, pipelines, renderer, worst=None):
    """Renders each scene once and runs every pipeline on it, on clean depth and on the
    noisy frames: ``add_depth_noise`` for the random scenes (``ours_noisy``), the
    Kinect-like model for the families (``*_kinect``). The summary of each pipeline."""
    position_names = [p.name for p in perception.positions]
    noisy = "ours_noisy" if family == "random" else "kinect"
    kinect = KinectModel()
    names = [*pipelines, "ours_noisy"] if family == "random" else [
        *pipelines, *(f"{name}_kinect" for name in pipelines)]
    rows = {name: [] for name in names}
    latency = {name: [] for name in names}
    cpu = {name: [] for name in names}
    frames, cut = [], 0
    for index, blocks in enumerate(scenes):
        if blocks is None or (args.only is not None and index not in args.only):
            continue
        cut += sum(b.cut for b in blocks)
        truth = truth_atoms(blocks, position_names, perception.knowledge)
        depth, X_WC = renderer.render(blocks)
        frames.append((depth, X_WC))
        noise_rng = np.random.default_rng([args.seed + 1, index])
        if noisy == "ours_noisy":
            inputs = {name: (pipe, depth) for name, pipe in pipelines.items()}
            inputs["ours_noisy"] = (perception, add_depth_noise(depth, noise_rng))
        else:
            noisy_depth = kinect.apply(depth, noise_rng)
            inputs = {name: (pipe, depth) for name, pipe in pipelines.items()}
            inputs |= {f"{name}_kinect": (pipe, noisy_depth) for name, pipe in pipelines.items()}
        for name, (pipe, frame_depth) in inputs.items():
            t0, c0 = time.perf_counter(), time.process_time()
            state = pipe.perceive(frame_depth, X_WC)
            latency[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
            rows[name].append(score(state, blocks, truth))
            failed = not rows[name][-1][5]
            if args.show_failures and not name.startswith("open3d") and failed:
                show_failure(index, name, blocks, state, truth, rows[name][-1][6])
            if worst is not None and not name.startswith("open3d"):
                keep_worst(worst, f"{family}_{name}", rows[name][-1], frame_depth, X_WC,
                           blocks, state)
    result = {"scenes": len(frames), "seed": args.seed,
              "objects": sum(r[1] for r in rows["ours"]), "cut_objects": int(cut)}
    for name in rows:
        result[name] = summary(rows[name], latency[name])
        result[name]["cpu_ms_median"] = round(float(np.median(cpu[name])) * 1000, 2)
    for suffix in ("", "_kinect"):
        if f"open3d{suffix}" in rows and f"ours{suffix}" in rows:
            result[f"speedup_vs_open3d{suffix}"] = round(
                result[f"open3d{suffix}"]["latency_ms_median"]
                / result[f"ours{suffix}"]["latency_ms_median"], 2)
    if family == "random":
        result["clustering"] = clustering_costs(perception, frames[:50])
    return result


def keep_worst(worst, key, row, depth, X_WC, blocks, state):
    """Keeps the frame with the most blocks typed wrong (then: state wrong) per run."""
    badness = (row[1] - row[0], not row[5])
    if key in worst and tuple(worst[key]["badness"]) >= badness:
        return
    seen = [lm for lm in state.landmarks if lm.type != "position"]
    worst[key] = {
        "badness": np.array(badness, dtype=int), "depth": depth, "X_WC": X_WC,
        "true": np.array([[*b.X_WO[:2, 3], np.arctan2(b.X_WO[1, 0], b.X_WO[0, 0])]
                          for b in blocks]),
        "true_types": np.array([b.type for b in blocks]),
        "seen_types": np.array([lm.type for lm in seen]),
        "seen_poses": np.array([lm.pose.matrix() for lm in seen]).reshape(-1, 4, 4),
        "seen_dims": np.array([lm.dims for lm in seen]).reshape(-1, 3),
    }


def show_failure(index, name, blocks, state, truth, renamed=None):
    seen = [lm for lm in state.landmarks if lm.type != "position"]
    lines = [f"scene {index} ({name}) not seen exactly:"]
    lines += [f"  true {b.name} {b.type}{' cut' if b.cut else ''} on {b.on} at "
              f"{np.round(b.X_WO[:3, 3], 3).tolist()} yaw "
              f"{np.degrees(np.arctan2(b.X_WO[1, 0], b.X_WO[0, 0])):.0f}" for b in blocks]
    lines += [f"  seen {lm.name} {lm.type} {lm.type_confidence:.2f}"
              f"{' cut' if lm.partly_out_of_view else ''} at {np.round(lm.pose.xyz, 3).tolist()}"
              f" dims {np.round(np.multiply(lm.dims, 1000)).tolist()}"
              f"{' (' + lm.reason + ')' if lm.reason else ''}" for lm in seen]
    lines += [f"  on seen: {sorted(a.to_pddl() for a in state.atoms if a.predicate == 'on')}",
              f"  on true: {sorted(a.to_pddl() for a in truth if a.predicate == 'on')}"]
    if renamed is not None:  # the atoms that differ, seen objects named as matched
        lines += [f"  missing: {sorted(a.to_pddl() for a in truth - renamed)}",
                  f"  extra: {sorted(a.to_pddl() for a in renamed - truth)}"]
    print("\n".join(lines), file=sys.stderr)


if __name__ == "__main__":
    main()
