"""Perception's plain functions, on numbers and on ray-cast synthetic depth frames."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge.rules import load_types
from iropro_drake.perception import synthetic
from iropro_drake.perception.geometry import TableTop, depth_to_world, fit_plane, world_rays
from iropro_drake.perception.naming import Detection, assign_names
from iropro_drake.perception.pipeline import Perception, add_depth_noise
from iropro_drake.perception.predicates import state_atoms
from iropro_drake.perception.segmentation import (
    SegmentationConfig,
    min_area_rectangle,
    object_mask,
    split_stack,
)
from iropro_drake.perception.segmentation.numerics import (
    histogram,
    histogram_bins,
    median,
    quantile,
)
from iropro_drake.perception.segmentation.rectangles import _hull_candidates
from iropro_drake.world import Atom, Landmark, Pose

TABLE_Z = 0.78
POSITIONS_XY = {"posa": (0.656, -0.33), "posb": (0.76, -0.01), "posc": (0.656, 0.25),
                "posm": (0.656, -0.02)}
SIZES = {"cube": (0.066, 0.066, 0.05), "base": (0.04, 0.11, 0.04), "roof": (0.04, 0.067, 0.05)}


@pytest.fixture(scope="module")
def knowledge():
    return load_types()


def positions():
    return [
        Landmark(name=n, type="position", pose=Pose(xyz=(x, y, TABLE_Z)), dims=(0.05, 0.05, 0.001))
        for n, (x, y) in POSITIONS_XY.items()
    ]


def block(name, type_name, xy, bottom=0.0, yaw=0.0):
    dx, dy, dz = SIZES[type_name]
    return Landmark(
        name=name,
        type=type_name,
        pose=Pose.from_xyz_rpy((xy[0], xy[1], TABLE_Z + bottom + dz / 2), (0, 0, yaw)),
        dims=(dx, dy, dz),
    )


def atoms(objects, knowledge):
    return set(state_atoms(objects, positions(), table_z=TABLE_Z, knowledge=knowledge,
                           on_distance=0.07, tolerance=0.015))


def on(a, b):
    return Atom(predicate="on", args=(a, b))


# --- geometry ---------------------------------------------------------------------------

def test_depth_to_world_inverts_a_projection():
    K = synthetic.HEAD_CAMERA
    X_WC = synthetic.head_camera_pose()
    depth = np.full((K.height, K.width), 1.25, dtype=np.float32)
    depth[0, 0] = np.inf
    depth[1, 1] = 0.0
    points, valid = depth_to_world(depth, world_rays(K, X_WC), X_WC)
    assert not valid[0, 0] and not valid[1, 1] and valid.sum() == K.width * K.height - 2
    p_C = (points[100, 200] - X_WC[:3, 3]) @ X_WC[:3, :3]
    assert p_C[2] == pytest.approx(1.25, abs=1e-5)
    assert K.fx * p_C[0] / p_C[2] + K.cx == pytest.approx(200, abs=1e-3)
    assert K.fy * p_C[1] / p_C[2] + K.cy == pytest.approx(100, abs=1e-3)


def test_plane_fit_ignores_outliers_and_walls():
    rng = np.random.default_rng(3)
    table = np.column_stack([rng.uniform(0.4, 1.0, 3000), rng.uniform(-0.5, 0.5, 3000),
                             np.full(3000, TABLE_Z) + rng.normal(0, 0.001, 3000)])
    wall = np.column_stack([np.full(2500, 0.7), rng.uniform(-0.5, 0.5, 2500),
                            rng.uniform(TABLE_Z, TABLE_Z + 0.5, 2500)])
    junk = rng.uniform([0.4, -0.5, 0.0], [1.0, 0.5, 1.5], (1500, 3))
    plane, inliers = fit_plane(np.vstack([table, wall, junk]), inlier_m=0.005, max_tilt=0.25)
    assert plane.normal[2] > 0.9999
    assert -plane.offset == pytest.approx(TABLE_Z, abs=0.001)
    assert inliers[:3000].mean() > 0.99 and inliers[3000:5500].mean() < 0.05


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, np.pi / 2])
def test_min_area_rectangle_of_a_rotated_rectangle(yaw):
    rng = np.random.default_rng(1)
    local = rng.uniform([-0.02, -0.055], [0.02, 0.055], (800, 2))
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    rect = min_area_rectangle(local @ R.T + (0.7, 0.1))
    assert rect.size == pytest.approx((0.04, 0.11), abs=0.002)
    assert rect.centre == pytest.approx((0.7, 0.1), abs=0.002)
    assert abs(rect.axis @ R[:, 0]) == pytest.approx(1.0, abs=1e-3)  # x along the short side


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hull_candidates_keep_every_hull_vertex(seed):
    """The points left before the hull (Akl-Toussaint) give the same hull, also for
    points on a grid (many on one line), as a cluster's rounded coordinates are."""
    rng = np.random.default_rng(seed)
    yaw = rng.uniform(0, np.pi)
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    points = np.round(rng.uniform([-0.02, -0.055], [0.02, 0.055], (5000, 2)) @ R.T, 3)
    kept = _hull_candidates(points)
    assert len(kept) < len(points) / 4
    assert set(map(tuple, kept[ConvexHull(kept).vertices])) == set(
        map(tuple, points[ConvexHull(points).vertices]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_numerics_give_numpys_figures(seed):
    """The partial-sort quantile and median and the histogram from bins are numpy's own
    figures, bit for bit, also with values on the bin edges (angles mod 90°, heights on
    the cells' levels), with weights, and on float32 (the pixels' heights)."""
    rng = np.random.default_rng(seed)
    edges = np.linspace(0.0, np.pi / 2, 91)
    for n in (1, 2, 7, 1000, 4001):
        values = np.mod(rng.normal(0.0, 2.0, n), np.pi / 2)
        values[: n // 3] = edges[rng.integers(0, 91, n // 3)]
        weights = rng.random(n)
        for array in (values, values.astype(np.float32)):
            for q in (0.0, 0.5, 0.97, 0.98, 0.99, 1.0):
                assert quantile(array, q) == float(np.quantile(array, q))
            assert median(array) == float(np.median(array))
        bins = histogram_bins(values, edges)
        assert np.array_equal(histogram(bins, 90), np.histogram(values, bins=edges)[0])
        assert np.array_equal(histogram(bins, 90, weights=weights),
                              np.histogram(values, bins=90, range=(0, np.pi / 2),
                                           weights=weights)[0])



# --- types ------------------------------------------------------------------------------

def test_types_are_data_with_hierarchy(knowledge):
    assert knowledge.sizes["cube"] == (0.066, 0.066, 0.05)
    assert knowledge.ancestors("roof") == ["roof", "obj", "element"]
    assert knowledge.is_a("position", "element") and not knowledge.is_a("position", "obj")


@pytest.mark.parametrize("measured, expected", [
    ((0.11, 0.04, 0.04), "base"),   # a BASE seen long side first: the seed's bug made it ROOF
    ((0.04, 0.11, 0.04), "base"),
    ((0.067, 0.05, 0.04), "roof"),
    ((0.05, 0.066, 0.066), "cube"),
    ((0.064, 0.069, 0.052), "cube"),
])
def test_classify_compares_sorted_sizes(knowledge, measured, expected):
    verdict = knowledge.classify(measured)
    assert verdict.type == expected
    assert verdict.confidence > 0.5


def test_classify_upright_compares_footprints_and_heights_apart(knowledge):
    """A BASE's end seen apart (25 x 40 mm, 40 mm high) is a SMALL_DISC on its side by
    sorted sizes (42 x 42 x 20); standing upright, it is no known block."""
    end = (0.025, 0.04, 0.04)
    assert knowledge.classify(end).type == "small_disc"
    assert knowledge.classify(end, upright=True).type == "obj"
    assert knowledge.classify((0.11, 0.04, 0.04), upright=True).type == "base"
    assert knowledge.classify((0.05, 0.066, 0.066), upright=True).type == "obj"  # on its side


def test_a_catalogue_of_the_scene_types_only_among_its_blocks(knowledge):
    """A block measured 60 x 60 x 21 mm is a MEDIUM_DISC among every type; on a table of
    CUBEs, BASEs and ROOFs it is none of them (the rules stay whole)."""
    assert knowledge.classify((0.06, 0.06, 0.021), upright=True).type == "medium_disc"
    blocks = knowledge.sized_only(("cube", "base", "roof"))
    assert sorted(blocks.sizes) == ["base", "cube", "roof"]
    assert blocks.classify((0.06, 0.06, 0.021), upright=True).type == "obj"
    assert blocks.can_stack("small_disc", "medium_disc") and blocks.is_flat("large_disc")


def test_a_block_on_two_supports_as_high_is_on_the_one_under_its_centre(knowledge):
    """A cube on a base whose centre also lies within the contact tolerance of another
    base's end (two bases side by side): on the base under it, whichever is listed first."""
    under = block("base1", "base", (0.80, 0.10))
    beside = block("base2", "base", (0.80 + 0.068, 0.10), yaw=np.pi / 2)  # its end 13 mm off
    cube = block("cube1", "cube", (0.80, 0.10), bottom=0.04)
    for objects in ([beside, under, cube], [under, beside, cube]):
        assert on("cube1", "base1") in atoms(objects, knowledge)
        assert on("cube1", "base2") not in atoms(objects, knowledge)


def test_classify_unknown_size_is_object_with_low_confidence(knowledge):
    verdict = knowledge.classify((0.03, 0.03, 0.12))
    assert verdict.type == "obj"
    assert verdict.confidence < knowledge.classify((0.066, 0.066, 0.05)).confidence
    assert verdict.confidence <= 0.5


def test_confidence_falls_towards_the_cutoff(knowledge):
    exact = knowledge.classify((0.066, 0.066, 0.05)).confidence
    off = knowledge.classify((0.066, 0.074, 0.05)).confidence
    assert exact > off > 0.0


def test_bad_types_file_names_file_and_field(tmp_path):
    bad = tmp_path / "types.yaml"
    text = (load_types.__defaults__[0]).read_text().replace("thin: [cube, roof]", "thin: [cub]")
    bad.write_text(text)
    with pytest.raises(UserInputError, match="types.yaml.*cub"):
        load_types(bad)
    with pytest.raises(UserInputError, match="cannot read"):
        load_types(tmp_path / "missing.yaml")


# --- predicates -------------------------------------------------------------------------

def test_state_of_a_house_and_a_loose_block(knowledge):
    objects = [
        block("base1", "base", POSITIONS_XY["posb"]),
        block("cube1", "cube", (0.762, -0.012), bottom=0.04),
        block("roof1", "roof", (0.761, -0.011), bottom=0.09, yaw=0.2),
        block("cube2", "cube", (0.656 + 0.03, 0.25 - 0.02), yaw=0.7),
    ]
    state = atoms(objects, knowledge)
    assert {a for a in state if a.predicate == "on"} == {
        on("base1", "posb"), on("cube1", "base1"), on("roof1", "cube1"), on("cube2", "posc")
    }
    clear = {a.args[0] for a in state if a.predicate == "clear"}
    assert clear == {"roof1", "cube2", "posa", "posm"}
    assert {a.args[0] for a in state if a.predicate == "flat"} == {
        "base1", "cube1", "cube2", *POSITIONS_XY
    }
    assert {a.args[0] for a in state if a.predicate == "thin"} == {"cube1", "cube2", "roof1"}
    stackable = {a.args for a in state if a.predicate == "stackable"}
    assert ("cube1", "base1") in stackable and ("roof1", "cube2") in stackable
    assert ("cube1", "roof1") not in stackable  # nothing on a roof
    assert ("base1", "cube1") not in stackable and ("base1", "posa") in stackable
    assert not any(a == b for a, b in stackable)


def test_on_position_needs_the_distance(knowledge):
    near = atoms([block("cube1", "cube", (0.656, 0.25 - 0.069))], knowledge)
    far = atoms([block("cube1", "cube", (0.656, 0.25 - 0.08))], knowledge)
    assert on("cube1", "posc") in near
    assert not any(a.predicate == "on" for a in far)
    assert Atom(predicate="clear", args=("posc",)) in far


def test_stackable_rules_are_data(knowledge):
    assert knowledge.can_stack("cube", "roof") is False
    assert knowledge.can_stack("roof", "base") and knowledge.can_stack("base", "base")
    assert knowledge.can_stack("obj", "position") and not knowledge.can_stack("obj", "cube")


# --- naming -----------------------------------------------------------------------------

def detection(type_name, xyz, dims=None):
    X = np.eye(4)
    X[:3, 3] = xyz
    return Detection(type_name, 0.9, X, dims or SIZES[type_name])


def test_names_are_type_and_index_in_reading_order():
    named = assign_names([
        detection("cube", (0.66, -0.33, 0.805)),
        detection("cube", (0.66, 0.25, 0.805)),
        detection("base", (0.76, -0.01, 0.80)),
    ])
    assert [(lm.name, lm.pose.xyz[1]) for lm in named] == [
        ("cube1", 0.25), ("base1", -0.01), ("cube2", -0.33)
    ]


def test_redetection_keeps_names_when_objects_move():
    before = assign_names([detection("cube", (0.66, 0.25, 0.805)),
                           detection("cube", (0.66, -0.33, 0.805))])
    assert [lm.name for lm in before] == ["cube1", "cube2"]
    # cube1 (at C) was carried to M; the other stayed; a base appeared.
    after = assign_names([detection("cube", (0.661, -0.331, 0.805)),
                          detection("cube", (0.656, -0.02, 0.805)),
                          detection("base", (0.76, -0.01, 0.80))], before)
    names = {lm.name: lm.pose.xyz[:2] for lm in after}
    assert names["cube2"] == pytest.approx((0.661, -0.331))
    assert names["cube1"] == pytest.approx((0.656, -0.02))
    assert names["base1"] == pytest.approx((0.76, -0.01))


def test_a_new_object_never_takes_a_vanished_ones_name():
    before = assign_names([detection("cube", (0.66, 0.25, 0.805))])
    after = assign_names([detection("roof", (0.66, 0.25, 0.805))], before)
    assert [lm.name for lm in after] == ["roof1"]
    again = assign_names([detection("cube", (0.9, 0.4, 0.805), (0.03, 0.03, 0.03))], before)
    assert [lm.name for lm in again] == ["cube2"]  # too different in size to be cube1


# --- the pipeline on synthetic frames ---------------------------------------------------

def synthetic_frame(blocks, *, extra=(), noise_seed=None):
    """blocks: (type, xy, bottom, yaw)."""
    solids = []
    for type_name, xy, bottom, yaw in blocks:
        size = SIZES[type_name]
        X = synthetic.block_pose(xy, yaw, TABLE_Z + bottom, size[2])
        prism = synthetic.ROOF_PRISM_HEIGHT if type_name == "roof" else 0.0
        solids.append(synthetic.box_solid(X, size, prism))
    X_WC = synthetic.head_camera_pose()
    depth = synthetic.render_depth([*solids, *extra], X_WC, table_z=TABLE_Z)
    if noise_seed is not None:
        depth = add_depth_noise(depth, np.random.default_rng(noise_seed))
    return depth, X_WC


@pytest.fixture(scope="module")
def perception():
    return Perception(intrinsics=synthetic.HEAD_CAMERA, table=synthetic.table_top(TABLE_Z),
                      positions=positions())


STACKS = [
    ("base", (0.656, -0.02), 0.0, 0.0),
    ("cube", (0.656, -0.02), 0.04, 0.0),
    ("cube", (0.76, 0.11), 0.0, 0.2),
    ("roof", (0.76, 0.11), 0.05, 0.2),
    ("cube", (0.76, -0.25), 0.0, -0.3),
    ("cube", (0.76, -0.25), 0.05, -0.3),
    ("roof", (0.656, 0.25), 0.0, 0.5),
]


@pytest.fixture(scope="module")
def stack_frame():
    return synthetic_frame(STACKS)


@pytest.mark.parametrize("noise_seed", [None, 7])
def test_synthetic_stacks_give_the_on_chain(perception, stack_frame, noise_seed):
    depth, X_WC = stack_frame
    if noise_seed is not None:
        depth = add_depth_noise(depth, np.random.default_rng(noise_seed))
    state = perception.perceive(depth, X_WC)
    objects = [lm for lm in state.landmarks if lm.type != "position"]
    assert sorted(lm.type for lm in objects) == sorted(t for t, *_ in STACKS)

    def find(type_name, xy, bottom):
        (match,) = [lm.name for lm in objects if lm.type == type_name
                    and np.hypot(*np.subtract(lm.pose.xyz[:2], xy)) < 0.01
                    and abs(lm.pose.xyz[2] - lm.dims[2] / 2 - TABLE_Z - bottom) < 0.01]
        return match

    names = [find(t, xy, bottom) for t, xy, bottom, _ in STACKS]
    base, cube_on_base, lower, roof, bottom, top, loose_roof = names
    ons = {a for a in state.atoms if a.predicate == "on"}
    assert ons == {
        on(base, "posm"), on(cube_on_base, base), on(roof, lower),  # lower: 0.12 m from B
        on(top, bottom), on(loose_roof, "posc"),
    }


def test_empty_synthetic_table(perception):
    state = perception.perceive(*synthetic_frame([]))
    assert [lm.type for lm in state.landmarks] == ["position"] * 4
    assert {a for a in state.atoms if a.predicate == "clear"} == {
        Atom(predicate="clear", args=(n,)) for n in POSITIONS_XY
    }


@pytest.mark.parametrize("gripper_up", [0.06, 0.03])
def test_a_hanging_link_over_the_table_is_no_object(perception, gripper_up):
    """A tall box hanging over the table (an arm link) and a low floating one (a gripper,
    ``gripper_up`` over the table: the camera sees the table past its near side)."""
    link = synthetic.box_solid(synthetic.block_pose((0.70, 0.1), 0.4, TABLE_Z + 0.05, 0.5),
                               (0.06, 0.06, 0.5))
    gripper = synthetic.box_solid(
        synthetic.block_pose((0.75, -0.2), 0.0, TABLE_Z + gripper_up, 0.05), (0.05, 0.08, 0.05))
    depth, X_WC = synthetic_frame([("cube", (0.656, -0.02), 0.0, 0.3)], extra=(link, gripper))
    objects = [lm for lm in perception.perceive(depth, X_WC).landmarks if lm.type != "position"]
    assert [(lm.type, lm.pose.xyz[:2]) for lm in objects] == [
        ("cube", pytest.approx((0.656, -0.02), abs=0.003))
    ]


def test_a_block_behind_a_taller_one_is_seen_from_its_top_alone(perception):
    """A CUBE behind a stack of two BASEs (a crowded table of the bench, seed 77): the
    camera sees only its top and the upper 12 mm of a side. It stands on the table out of
    sight: no gripper in the air (that test above), whose near side leaves the table seen."""
    front, behind = (0.903, 0.427), (0.963, 0.451)
    blocks = [("base", front, 0.0, np.radians(20)), ("base", front, 0.04, np.radians(17)),
              ("cube", behind, 0.0, np.radians(-140))]
    objects = [lm for lm in perception.perceive(*synthetic_frame(blocks)).landmarks
               if lm.type != "position"]
    assert sorted((lm.type, round(lm.pose.xyz[2] - TABLE_Z, 2)) for lm in objects) == [
        ("base", 0.02), ("base", 0.06), ("cube", 0.03)]
    (cube,) = [lm for lm in objects if lm.type == "cube"]
    assert cube.pose.xyz[:2] == pytest.approx(behind, abs=0.005)


def test_the_camera_sees_the_table_through_empty_space_not_past_a_side_set_back(perception):
    """Dev seed 91's crowded scene 86: a CUBE on a CUBE 6 mm off it, away from the
    camera, its lower half hidden by a house before it. Points 6 mm before the lower
    cube's side, half-way up, are empty space the camera sees through, but the ray meets
    that side, not the table: something stands there (the foot test keeps the upper
    cube). Over bare table, it meets the table."""
    from iropro_drake.perception.pipeline import _camera_view

    depth, X_WC = synthetic_frame([("cube", (0.80, 0.0), 0.0, 0.0)])
    _, plane = perception.detect(depth, X_WC)
    sees_table = _camera_view(depth, perception.intrinsics, X_WC, plane).sees_table
    basis = plane.basis()
    points = np.array([[0.80 - 0.033 - 0.006, y, TABLE_Z + 0.025] for y in (-0.02, 0.0, 0.02)]
                      + [[0.65, 0.10, TABLE_Z + 0.025]])
    seen = sees_table(points @ basis[:2].T, np.full(len(points), 0.025))
    assert seen.tolist() == [False, False, False, True]


@pytest.mark.parametrize("shift", [(0.0, 0.0), (-0.3, -0.1), (-0.2, -0.8)])
def test_a_cube_beside_a_house_is_not_lost_in_its_cluster(perception, shift):
    """A CUBE 1 cm from a house (CUBE + ROOF; a crowded table of the bench, seed 77) is
    in the house's cluster, whose stack's boxes hold the house alone: the pixels they
    leave out make the cluster explained again, as three blocks."""
    house = np.add((0.991, 0.476), shift)
    beside = np.add((0.914, 0.481), shift)
    blocks = [("cube", house, 0.0, np.radians(-92)), ("roof", house, 0.05, np.radians(-91)),
              ("cube", beside, 0.0, np.radians(97))]
    state = perception.perceive(*synthetic_frame(blocks))
    objects = {lm.name: lm for lm in state.landmarks if lm.type != "position"}
    assert len(objects) == 3 and all(any(
        lm.type == t and np.hypot(*(lm.pose.xyz[:2] - xy)) < 0.006 for lm in objects.values())
        for t, xy, *_ in blocks)
    ons = {a.args for a in state.atoms if a.predicate == "on"}
    (roof,) = [n for n, lm in objects.items() if lm.type == "roof"]
    (under,) = [n for n, lm in objects.items()
                if lm.type == "cube" and np.hypot(*(lm.pose.xyz[:2] - house)) < 0.01]
    assert (roof, under) in ons


def roof_along_a_base_top(yaw, phase, spacing=0.0015, plane_offset=0.0003):
    """Plane points (uv, heights) of the top of a BASE under a ROOF along it, on a square
    lattice (``phase`` of a step off the block's centre), heights measured from a plane
    fitted ``plane_offset`` low. Along the height map's grid both of the roof's slopes
    give cell heights in steps of one cell's rise, in the same phase."""
    steps = (np.arange(-45, 45) + phase) * spacing
    local = np.stack(np.meshgrid(steps, steps, indexing="ij"), axis=-1).reshape(-1, 2)
    base_x, base_y, base_z = SIZES["base"]
    roof_x, roof_y, _ = SIZES["roof"]
    local = local[(np.abs(local[:, 0]) <= base_x / 2) & (np.abs(local[:, 1]) <= base_y / 2)]
    on_roof = np.abs(local[:, 1]) <= roof_y / 2
    ridge = base_z + 0.03 + synthetic.ROOF_PRISM_HEIGHT
    slope = synthetic.ROOF_PRISM_HEIGHT / (roof_x / 2)
    h = np.where(on_roof, ridge - slope * np.abs(local[:, 0]), base_z) + plane_offset
    c, s = np.cos(yaw), np.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]), h


@pytest.mark.parametrize("phase", [0.0, 0.2])
@pytest.mark.parametrize("yaw", [0.0, np.pi / 2, np.pi, 0.3])
def test_a_roof_slope_along_the_grid_is_no_flat_level(yaw, phase):
    """None of a slope's steps may end an object: a BASE, and a ROOF up to its ridge."""
    uv, h = roof_along_a_base_top(yaw, phase)
    parts = split_stack(uv, h, SegmentationConfig())
    assert [(p.bottom, p.top) for p in parts] == [
        (pytest.approx(0.0), pytest.approx(0.04, abs=0.001)),
        (pytest.approx(0.04, abs=0.001), pytest.approx(0.09, abs=0.002)),
    ]
    assert parts[1].rectangle.size == pytest.approx(SIZES["roof"][:2], abs=0.006)


@pytest.mark.parametrize("noise_seed", [None, 3])
@pytest.mark.parametrize("yaw", [0.0, 0.15, np.pi / 2, np.pi])
def test_synthetic_roof_along_a_base_on_m_and_c(perception, yaw, noise_seed):
    stacks = [(xy, yaw) for xy in (POSITIONS_XY["posm"], POSITIONS_XY["posc"])]
    blocks = [b for xy, z in stacks for b in (("base", xy, 0.0, z), ("roof", xy, 0.04, z))]
    state = perception.perceive(*synthetic_frame(blocks, noise_seed=noise_seed))
    objects = {lm.name: lm for lm in state.landmarks if lm.type != "position"}
    assert sorted(lm.type for lm in objects.values()) == ["base", "base", "roof", "roof"]
    for roof in (lm for lm in objects.values() if lm.type == "roof"):
        assert roof.dims == pytest.approx(SIZES["roof"], abs=0.005)
        assert roof.pose.xyz[2] == pytest.approx(TABLE_Z + 0.04 + 0.025, abs=0.003)
    bases = {lm.name: lm.pose.xyz for lm in objects.values() if lm.type == "base"}
    position_of = {b: min(POSITIONS_XY, key=lambda n: np.hypot(*np.subtract(
        POSITIONS_XY[n], xyz[:2]))) for b, xyz in bases.items()}
    ons = {a for a in state.atoms if a.predicate == "on"}
    roofs_on = {a.args[1] for a in ons if a.args[0].startswith("roof")}
    assert roofs_on == set(bases)
    assert {on(b, p) for b, p in position_of.items()} <= ons
    assert sorted(position_of.values()) == ["posc", "posm"]


# --- the region searched: the whole table top, and what is only partly seen ----------

def test_table_top_frame_inside_and_corners():
    table = TableTop(centre=(1.0, 0.5), size=(0.4, 0.2), z=0.7, yaw=np.pi / 2)
    # Turned 90°: its 0.4 m side runs along world y.
    assert table.inside(np.array([(1.05, 0.68), (1.11, 0.5), (np.nan, 0.5)])).tolist() == [
        True, False, False
    ]
    assert table.inside(np.array([(1.11, 0.5)]), margin=0.02).tolist() == [True]
    corners = table.corners()
    assert sorted(map(tuple, np.round(corners, 6))) == [
        (0.9, 0.3), (0.9, 0.7), (1.1, 0.3), (1.1, 0.7)
    ]


def table_point_at_pixel(u, v, X_WC, K=synthetic.HEAD_CAMERA):
    """Where the ray of pixel (u, v) meets the table top."""
    ray = X_WC[:3, :3] @ np.array([(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0])
    t = (TABLE_Z - X_WC[2, 3]) / ray[2]
    return X_WC[:3, 3] + t * ray


def test_blocks_anywhere_on_the_table_are_found(perception):
    """Far from every position (the region is the table top, not the positions')."""
    blocks = [("base", (1.1, 0.55), 0.0, 1.2), ("cube", (0.55, -0.25), 0.0, 0.4),
              ("roof", (1.0, -0.5), 0.0, 2.0)]
    state = perception.perceive(*synthetic_frame(blocks))
    objects = [lm for lm in state.landmarks if lm.type != "position"]
    assert sorted((lm.type, tuple(np.round(lm.pose.xyz[:2], 2))) for lm in objects) == sorted(
        (t, xy) for t, xy, _, _ in blocks
    )
    assert not any(lm.partly_out_of_view for lm in objects)
    for lm in objects:
        assert np.sort(lm.dims) == pytest.approx(np.sort(SIZES[lm.type]), abs=0.006)
    assert not [a for a in state.atoms if a.predicate == "on"]


def test_a_block_cut_by_the_image_edge_is_partly_out_of_view(perception):
    X_WC = synthetic.head_camera_pose()
    K = synthetic.HEAD_CAMERA
    cut = table_point_at_pixel(0, K.height / 2, X_WC)[:2]  # on the left border
    whole = table_point_at_pixel(K.width - 60, K.height / 2, X_WC)[:2]  # well inside
    state = perception.perceive(*synthetic_frame([("base", cut, 0.0, 0.0),
                                                  ("base", whole, 0.0, 0.0)]))
    objects = {lm.partly_out_of_view: lm for lm in state.landmarks if lm.type != "position"}
    assert sorted(objects) == [False, True]
    seen_whole, seen_cut = objects[False], objects[True]
    assert seen_whole.type == "base" and seen_whole.type_confidence > 0.5
    assert seen_cut.type == "obj" and seen_cut.type_confidence <= 0.25
    assert seen_cut.dims[1] < SIZES["base"][1] - 0.02  # only the part in view


def test_a_block_cut_by_the_regions_edge_is_partly_out_of_view():
    """A region smaller than the table: a block across its rim is flagged, one inside
    is not."""
    region = TableTop(centre=(0.75, 0.0), size=(0.3, 0.5), z=TABLE_Z)
    narrow = Perception(intrinsics=synthetic.HEAD_CAMERA, table=region, positions=positions())
    rim_y = 0.25 + narrow.config.region_margin_m
    state = narrow.perceive(*synthetic_frame([("base", (0.7, rim_y), 0.0, 0.0),
                                              ("cube", (0.7, 0.0), 0.0, 0.0)]))
    objects = sorted((lm.type, lm.partly_out_of_view) for lm in state.landmarks
                     if lm.type != "position")
    assert objects == [("cube", False), ("obj", True)]


def test_a_far_roof_seen_from_one_side_keeps_its_width(perception):
    """Far off, its ridge across the line of sight: the far slope is hidden behind the
    ridge, and completed by mirroring through it."""
    state = perception.perceive(*synthetic_frame([("roof", (1.0, 0.1), 0.0, 0.0),
                                                  ("roof", (0.95, -0.3), 0.0, 0.2)]))
    roofs = [lm for lm in state.landmarks if lm.type != "position"]
    assert [lm.type for lm in roofs] == ["roof", "roof"]
    for roof in roofs:
        assert roof.dims[:2] == pytest.approx(SIZES["roof"][:2], abs=0.005)


def test_a_dropped_pixel_is_no_depth_jump():
    """A pixel with no return keeps its neighbours; a neighbour nearer by more than the
    jump drops the farther pixel."""
    config = SegmentationConfig()
    heights = np.full((7, 7), 0.03, dtype=np.float32)
    depth = np.full((7, 7), 1.0, dtype=np.float32)
    depth[2, 2], heights[2, 2] = 0.0, np.nan  # no return
    depth[6, 6] = 1.0 - 2 * config.depth_jump_m  # something nearer in the corner
    mask = object_mask(heights, depth, np.ones((7, 7), dtype=bool), config)
    assert mask[1:4, 1:4].sum() == 8  # every neighbour of the dropped pixel kept
    assert mask[6, 6] and not (mask[5, 5] or mask[5, 6] or mask[6, 5])
    assert mask.sum() == 49 - 1 - 3


@pytest.mark.parametrize("xy, base_yaw, cube_yaw, noise_seed", [
    ((0.642, 0.265), -2.897, -2.827, 0),
    ((0.642, 0.265), 0.0, 0.0, 0),
    ((0.676, 0.256), -2.461, -2.478, 1),
])
def test_a_base_seen_at_both_ends_of_a_cube_on_it_is_one_base(
    perception, xy, base_yaw, cube_yaw, noise_seed
):
    """Across the line of sight under a CUBE, a BASE shows only its two ends; one is cut
    off as a separate piece, which joins the base along its own axis."""
    blocks = [("base", xy, 0.0, base_yaw),
              ("cube", (xy[0] + 0.002, xy[1] - 0.002), 0.04, cube_yaw)]
    state = perception.perceive(*synthetic_frame(blocks, noise_seed=noise_seed))
    objects = sorted((lm for lm in state.landmarks if lm.type != "position"),
                     key=lambda lm: lm.pose.xyz[2])
    assert [lm.type for lm in objects] == ["base", "cube"]
    assert objects[0].dims == pytest.approx(SIZES["base"], abs=0.007)



def test_a_low_box_inside_a_taller_one_is_a_sliver_of_it():
    from iropro_drake.perception.segmentation import Box, without_overlapped

    def box(xy, dims, top):
        X = np.eye(4)
        X[:2, 3] = xy
        return Box(X_WB=X, dims=dims, bottom=0.0, top=top)

    base = box((0.76, -0.27), (0.043, 0.115, 0.041), 0.041)
    sliver = box((0.75, -0.28), (0.026, 0.095, 0.012), 0.012)  # its centre inside the base
    disc = box((0.76, -0.18), (0.042, 0.042, 0.02), 0.02)  # beside it
    stacked = Box(X_WB=base.X_WB, dims=(0.066, 0.066, 0.05), bottom=0.041, top=0.091)
    kept = without_overlapped([base, sliver, disc, stacked], tolerance=0.015)
    assert [b.top for b in kept] == [base.top, disc.top, stacked.top]


def test_footprint_overlap_is_how_far_two_footprints_cross():
    """What tells a hidden BASE's end placed a few mm into a CUBE beside it (two blocks,
    each cluster explained apart; seed 91 of the bench's crowded tables) from two pieces
    of one block (``PerceptionConfig.apart_overlap_m``)."""
    from iropro_drake.perception.segmentation import Box, footprint_overlap

    def box(xy, dims, yaw=0.0):
        return Box(X_WB=synthetic.block_pose(xy, yaw, 0.0, dims[2]), dims=dims,
                   bottom=0.0, top=dims[2])

    cube = box((0.0, 0.0), (0.066, 0.066, 0.05))
    assert footprint_overlap(cube, box((0.033 + 0.02 - 0.004, 0.0), (0.04, 0.11, 0.04))) == (
        pytest.approx(0.004))
    assert footprint_overlap(cube, box((0.06, 0.0), (0.04, 0.11, 0.04))) == 0.0
    # turned 45°: its corner reaches 20·√2 mm past its centre's line
    turned = box((0.033 + 0.02 * np.sqrt(2) - 0.003, 0.0), (0.04, 0.04, 0.04), np.pi / 4)
    assert footprint_overlap(cube, turned) == pytest.approx(0.003, abs=1e-6)
    assert footprint_overlap(cube, cube) == pytest.approx(0.066)


def test_a_whole_block_inside_a_taller_region_of_several_is_kept():
    """A CUBE beside a house whose box (and a ROOF's beside it) took in the cube's corner
    (a crowded table of the bench, seed 77, where the cube was lost): the cube is no
    sliver of a box that no known block explains. A sliver still is."""
    from iropro_drake.perception.segmentation import Box, without_overlapped

    def box(xy, dims):
        X = np.eye(4)
        X[:2, 3] = xy
        return Box(X_WB=X, dims=dims, bottom=0.0, top=dims[2])

    region = box((0.993, 0.212), (0.135, 0.177, 0.089))
    cube = box((0.965, 0.137), (0.066, 0.066, 0.05))
    sliver = box((0.99, 0.21), (0.026, 0.095, 0.012))
    sized = {(0.066, 0.066, 0.05)}

    def whole(b):
        return b.dims in sized

    kept = without_overlapped([region, cube, sliver], tolerance=0.015, whole=whole)
    assert kept == [region, cube]
    assert without_overlapped([region, cube, sliver], tolerance=0.015) == [region]
