"""Perception benchmark: 200 seeded random scenes rendered by the station's head camera.

Prints one JSON line: accuracy and latency of ``iropro_drake.perception`` (clean and
noisy depth), of a reference pipeline built on Open3D (plane RANSAC + DBSCAN + oriented
boxes, typed and described by the same type file and predicate code), and the cost of
the two clustering methods (connected components on the depth grid vs a KD-tree radius
graph). One core: thread pools are limited to one thread before numpy is imported.

Usage: .venv/bin/python bench/perception.py [--scenes N] [--seed S] [--no-open3d]
Open3D comes from the ``bench`` extra (``pip install -e '.[bench]'``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from pydrake.common.schema import Transform  # noqa: E402
from pydrake.math import RigidTransform, RollPitchYaw  # noqa: E402
from scipy import ndimage  # noqa: E402
from scipy.optimize import linear_sum_assignment  # noqa: E402
from scipy.sparse import coo_matrix  # noqa: E402
from scipy.sparse.csgraph import connected_components  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from iropro_drake.paths import DIAGRAMS_DIR  # noqa: E402
from iropro_drake.perception.geometry import depth_to_world, fit_plane  # noqa: E402
from iropro_drake.perception.naming import Detection, assign_names  # noqa: E402
from iropro_drake.perception.pipeline import add_depth_noise  # noqa: E402
from iropro_drake.perception.scene import perception_for, true_landmarks  # noqa: E402
from iropro_drake.perception.segmentation import (  # noqa: E402
    EIGHT_CONNECTED,
    clusters,
    object_mask,
)
from iropro_drake.station.blocks import OBJECT_DIMS  # noqa: E402
from iropro_drake.station.scenario import (  # noqa: E402
    PlacedObject,
    SceneObject,
    camera_pose,
    load_scenario,
    replace,
    table_top_z,
)
from iropro_drake.station.station import fix_default_inputs, make_station  # noqa: E402

TYPES = ("cube", "base", "roof")
POOL = 6  # objects of each type in the one station built for all scenes
PARKED = (-3.0, 0.0, 0.3)  # behind the robot, out of the camera's view
AREA = ((0.56, 0.86), (-0.42, 0.34))  # where blocks are dropped (inside the table region)
GAP = 0.02  # at least this between footprints of separate stacks
ON_BAND = (0.06, 0.08)  # centres this far from a position are ambiguous: not sampled
# Stacks allowed by the stackable rules: (bottom, top, ...).
STACK_KINDS = (("base", "cube"), ("cube", "roof"), ("base", "roof"), ("cube", "cube"),
               ("base", "base"), ("base", "cube", "roof"))


def in_view(xy, radius, top_z, X_WC, intrinsics) -> bool:
    """Whether a block's bounding cylinder lies wholly inside the camera image."""
    corners = np.array([(xy[0] + dx, xy[1] + dy, z) for dx in (-radius, radius)
                        for dy in (-radius, radius) for z in (top_z - 0.15, top_z)])
    p_C = (corners - X_WC[:3, 3]) @ X_WC[:3, :3]
    u = intrinsics.fx * p_C[:, 0] / p_C[:, 2] + intrinsics.cx
    v = intrinsics.fy * p_C[:, 1] / p_C[:, 2] + intrinsics.cy
    return bool(np.all((u >= 2) & (u < intrinsics.width - 2) & (v >= 2)
                       & (v < intrinsics.height - 2)))


def random_scene(rng: np.random.Generator, positions_xy: np.ndarray, table_z: float,
                 visible=lambda xy, radius: True):
    """Objects (type, X_WO) of one scene: 1-6 blocks, 0-2 stacks, on and off positions,
    each wholly in view (``visible``)."""
    n_blocks = int(rng.integers(1, 7))
    n_stacks = int(rng.integers(0, min(2, n_blocks // 2) + 1))
    columns = []
    left = n_blocks
    for _ in range(n_stacks):
        kinds = [k for k in STACK_KINDS if len(k) <= left - (n_stacks - len(columns) - 1) * 2]
        column = kinds[int(rng.integers(len(kinds)))]
        columns.append(column)
        left -= len(column)
    columns += [(TYPES[int(rng.integers(3))],) for _ in range(left)]
    placed, footprints = [], []
    free_positions = list(range(len(positions_xy)))
    for column in columns:
        radius = np.hypot(*OBJECT_DIMS[column[0]][:2]) / 2.0
        radius = max(radius, *(np.hypot(*OBJECT_DIMS[t][:2]) / 2.0 for t in column))
        for _ in range(200):
            if free_positions and rng.random() < 0.5:
                k = free_positions[int(rng.integers(len(free_positions)))]
                xy = positions_xy[k] + rng.uniform(-0.02, 0.02, 2)
            else:
                xy = np.array([rng.uniform(*AREA[0]), rng.uniform(*AREA[1])])
            nearest = np.min(np.linalg.norm(positions_xy - xy, axis=1))
            if ON_BAND[0] <= nearest <= ON_BAND[1] or not visible(xy, radius):
                continue
            if all(np.linalg.norm(xy - c) >= radius + r + GAP for c, r in footprints):
                break
        else:
            continue
        footprints.append((xy, radius))
        free_positions = [k for k in free_positions
                          if np.linalg.norm(positions_xy[k] - xy) > radius + 0.03]
        yaw = rng.uniform(0.0, np.pi)
        bottom = table_z
        for type_name in column:
            jitter = rng.uniform(-0.003, 0.003, 2) if bottom > table_z else np.zeros(2)
            height = OBJECT_DIMS[type_name][2]
            X = RigidTransform(RollPitchYaw(0, 0, yaw), [*(xy + jitter), bottom + height / 2])
            placed.append((type_name, X.GetAsMatrix4()))
            bottom += height
            yaw += rng.uniform(-0.15, 0.15)
    return placed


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

    def render(self, placed):
        used = {t: 0 for t in TYPES}
        for (t, k), body in self.bodies.items():
            X = RigidTransform([PARKED[0] - 0.2 * k, PARKED[1] + 0.3 * TYPES.index(t), PARKED[2]])
            self.plant.SetFreeBodyPose(self.plant_context, body, X)
        for type_name, X_WO in placed:
            body = self.bodies[(type_name, used[type_name])]
            used[type_name] += 1
            self.plant.SetFreeBodyPose(self.plant_context, body, RigidTransform(X_WO))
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

    def perceive(self, depth, X_WC, previous=()):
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
        objects = assign_names(detections, [lm for lm in previous if lm.type != "position"])
        table_z = -(offset + normal[:2] @ np.mean(
            [p.pose.xyz[:2] for p in self.perception.positions], axis=0)) / normal[2]
        return self.perception.state(objects, table_z=float(table_z))


def score(state, truth, truth_state):
    """Per scene: (types right, objects), pose and dims errors of matches, exact state."""
    seen = [lm for lm in state.landmarks if lm.type != "position"]
    cost = np.array([[np.linalg.norm(np.subtract(s.pose.xyz, t.pose.xyz)) for t in truth]
                     for s in seen]).reshape(len(seen), len(truth))
    right, pose_errors, dims_errors = 0, [], []
    if seen and truth:
        for i, j in zip(*linear_sum_assignment(cost), strict=True):
            if cost[i, j] > 0.03:
                continue
            right += seen[i].type == truth[j].type
            pose_errors.append(cost[i, j] * 1000)
            dims_errors.append(np.abs(np.subtract(seen[i].dims, truth[j].dims)).max() * 1000)
    exact = state.atom_set() == truth_state.atom_set()
    return right, len(truth), pose_errors, dims_errors, exact


def summary(rows, latencies):
    right = sum(r[0] for r in rows)
    total = sum(r[1] for r in rows)
    poses = [e for r in rows for e in r[2]]
    dims = [e for r in rows for e in r[3]]
    return {
        "type_accuracy": round(right / total, 4),
        "state_exact_match": round(float(np.mean([r[4] for r in rows])), 4),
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
        rows, cols, rays_W = perception._view(X_WC)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--no-open3d", action="store_true")
    args = parser.parse_args()
    scenario = load_scenario(DIAGRAMS_DIR / "task1.yaml")
    table_z = table_top_z(scenario)
    perception = perception_for(scenario)
    positions_xy = np.array([p.pose.xyz[:2] for p in perception.positions])
    renderer = PoolRenderer(scenario)
    X_WC = camera_pose(scenario)

    def visible(xy, radius):
        return in_view(xy, radius, table_z + 0.15, X_WC, perception.intrinsics)

    rng = np.random.default_rng(args.seed)
    noise_rng = np.random.default_rng(args.seed + 1)
    pipelines = {"ours": perception}
    if not args.no_open3d:
        pipelines["open3d"] = Open3dReference(perception)
    rows = {name: [] for name in (*pipelines, "ours_noisy")}
    latency = {name: [] for name in rows}
    cpu = {name: [] for name in rows}
    frames = []
    start = time.perf_counter()
    for _ in range(args.scenes):
        placed = random_scene(rng, positions_xy, table_z, visible)
        truth = true_landmarks([PlacedObject(f"o{i}", t, X, OBJECT_DIMS[t])
                                for i, (t, X) in enumerate(placed)])
        truth_state = perception.state(truth)
        depth, X_WC = renderer.render(placed)
        frames.append((depth, X_WC))
        inputs = {name: (pipe, depth) for name, pipe in pipelines.items()}
        inputs["ours_noisy"] = (perception, add_depth_noise(depth, noise_rng))
        for name, (pipe, frame_depth) in inputs.items():
            t0, c0 = time.perf_counter(), time.process_time()
            state = pipe.perceive(frame_depth, X_WC, previous=truth)
            latency[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
            rows[name].append(score(state, truth, truth_state))
    total_s = time.perf_counter() - start
    result = {"bench": "perception", "scenes": args.scenes, "seed": args.seed,
              "objects": sum(r[1] for r in rows["ours"])}
    for name in rows:
        result[name] = summary(rows[name], latency[name])
        result[name]["cpu_ms_median"] = round(float(np.median(cpu[name])) * 1000, 2)
    if "open3d" in pipelines:
        result["speedup_vs_open3d"] = round(
            result["open3d"]["latency_ms_median"] / result["ours"]["latency_ms_median"], 2)
    result["clustering"] = clustering_costs(perception, frames[:50])
    result["machine"] = f"{platform.machine()} {os.cpu_count()} cpu, {platform.python_version()}"
    result["load_average_1min"] = round(os.getloadavg()[0], 2)
    result["wall_s"] = round(total_s, 1)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
