"""Blocks that touch, off-centre stacks, crowded tables and the Kinect-like sensor, on
ray-cast synthetic frames and on numbers (no Drake): ``segmentation.explain`` and
``perception.sensor``. Expected types and ``on`` atoms are written out by hand."""

import dataclasses

import numpy as np
import pytest
from test_perception_math import SIZES, TABLE_Z, on, positions, synthetic_frame

from iropro_drake.perception import synthetic
from iropro_drake.perception.pipeline import Perception
from iropro_drake.perception.segmentation import (
    Box,
    Explanation,
    Placed,
    Rectangle,
    Refusal,
    Shape,
    explain_region,
)
from iropro_drake.perception.segmentation.explain import (
    _pruned,
    _pushed_off_hidden,
    _Region,
    _slots,
    _without_blocks_in_hidden_ones,
    height_grid,
    residual,
    with_hidden,
)
from iropro_drake.perception.sensor import KinectModel, depth_edges


@pytest.fixture(scope="module")
def perception():
    """Typing among the blocks these tables hold, as a workcell types among its scene's."""
    seen = Perception(intrinsics=synthetic.HEAD_CAMERA, table=synthetic.table_top(TABLE_Z),
                      positions=positions())
    seen.use_catalogue(("cube", "base", "roof"))
    return seen


def frame(blocks, sensor_seed=None):
    """blocks: (type, xy, bottom above the table, yaw); through the Kinect-like model
    when a seed is given."""
    depth, X_WC = synthetic_frame(blocks)
    if sensor_seed is not None:
        depth = KinectModel().apply(depth, np.random.default_rng(sensor_seed))
    return depth, X_WC


def beside(xy, yaw, distance):
    """A point ``distance`` from ``xy`` along the direction ``yaw``."""
    return (xy[0] + distance * np.cos(yaw), xy[1] + distance * np.sin(yaw))


def seen_as(perception, blocks, sensor_seed=None):
    """Each block's seen landmark (of its type, within 2.5 cm: a block under others is
    placed less surely) and the seen ``on`` atoms."""
    state = perception.perceive(*frame(blocks, sensor_seed))
    objects = [lm for lm in state.landmarks if lm.type != "position"]
    assert sorted(lm.type for lm in objects) == sorted(t for t, *_ in blocks), objects
    names = []
    for type_name, xy, bottom, _ in blocks:
        (match,) = [lm.name for lm in objects if lm.type == type_name
                    and np.hypot(*np.subtract(lm.pose.xyz[:2], xy)) < 0.025
                    and abs(lm.pose.xyz[2] - lm.dims[2] / 2 - TABLE_Z - bottom) < 0.01]
        names.append(match)
    return names, {a for a in state.atoms if a.predicate == "on"}


# --- family 1: blocks that touch or nearly touch --------------------------------------
# Two blocks side by side, their facing sides parallel, ``gap`` apart (x-sides of the
# first's frame: the second's centre lies along the first's x axis).
PAIRS = [
    ("cube", "cube", 0.0, 0.3),
    ("cube", "roof", 0.002, 1.1),
    ("base", "roof", 0.0, -0.4),
    ("base", "base", 0.005, 0.2),
    ("roof", "roof", 0.008, 2.0),
    ("base", "cube", 0.001, 0.9),
]


@pytest.mark.parametrize("sensor_seed", [None, 3])
@pytest.mark.parametrize(("first", "second", "gap", "yaw"), PAIRS)
def test_two_blocks_side_by_side_are_two_blocks(perception, first, second, gap, yaw,
                                                sensor_seed):
    xy = (0.86, 0.12)
    distance = (SIZES[first][0] + SIZES[second][0]) / 2.0 + gap
    blocks = [(first, xy, 0.0, yaw), (second, beside(xy, yaw, distance), 0.0, yaw)]
    _, ons = seen_as(perception, blocks, sensor_seed)
    assert ons == set()  # both on the table, away from the positions


# Pairs of the bench (family 1) under the Kinect model where the sensor blurred the seam
# between two touching cubes: their tops made one flat strip twice a cube long, the first
# cube window was laid across the seam, and a cube on each side of it made three.
TOUCHING_CUBES = {
    "end to end (dev seed 8642 scene 138)": ([("cube", (0.986, -0.493), 0.0, np.radians(1)),
                                              ("cube", (0.918, -0.495), 0.0, 0.0)], 0),
    "turned (dev seed 6151 scene 144)": ([("cube", (0.989, -0.28), 0.0, np.radians(154)),
                                          ("cube", (0.929, -0.245), 0.0, np.radians(62))], 4),
    "near the camera (dev seed 77 scene 66)": ([("cube", (0.532, 0.448), 0.0, np.radians(17)),
                                                ("cube", (0.552, 0.382), 0.0, np.radians(15))],
                                               4),
}


@pytest.mark.parametrize("case", TOUCHING_CUBES)
def test_two_cubes_whose_seam_the_sensor_blurs_are_two_cubes(perception, case):
    blocks, sensor_seed = TOUCHING_CUBES[case]
    names, ons = seen_as(perception, blocks, sensor_seed)  # two cubes, each where it is
    assert not any(a.args[1] in names for a in ons)  # both on the table


def test_a_cube_against_the_end_of_a_turned_base_is_a_cube_and_a_base(perception):
    """The issue's case: a base turned 71° on B whose end comes within 3 mm of a cube
    (which stands 4 cm from M)."""
    base_xy, yaw = (0.76, -0.01), np.radians(71)
    cube_xy = beside(base_xy, yaw + np.pi / 2, 0.055 + 0.033 + 0.003)
    names, ons = seen_as(perception, [("base", base_xy, 0.0, yaw), ("cube", cube_xy, 0.0, 0.0)])
    assert ons == {on(names[0], "posb"), on(names[1], "posm")}


# --- family 2: off-centre stacks -------------------------------------------------------
def _block(type_name, x, y, yaw_degrees, bottom=0.0):
    return (type_name, (x, y), bottom, np.radians(yaw_degrees))


# Camera at x ≈ 0.19 m looking along +x: "towards the camera" is -x.
STACKS = [
    [("cube", (0.76, 0.11), 0.0, 0.0), ("roof", (0.748, 0.11), 0.05, np.radians(18))],
    [("cube", (0.76, 0.11), 0.0, 0.0), ("roof", (0.774, 0.105), 0.05, np.radians(-20))],
    [("base", (0.86, -0.2), 0.0, 0.3), ("cube", (0.85, -0.19), 0.04, 0.55),
     ("roof", (0.845, -0.2), 0.09, 0.3)],
    [("cube", (0.9, 0.3), 0.0, 0.0), ("cube", (0.888, 0.306), 0.05, 0.3),
     ("roof", (0.884, 0.3), 0.1, 0.1)],
    # Dev seed 77 scene 195: the upper cube overhangs the lower towards the camera and
    # hides its side down to 2 cm: the stack above that, cut off at the depth jump, stood
    # on nothing seen (a gripper in the air) and was dropped.
    [_block("cube", 0.746, 0.384, 159), _block("cube", 0.734, 0.375, 157, 0.05),
     _block("roof", 0.733, 0.377, 173, 0.10)],
]


@pytest.mark.parametrize("sensor_seed", [None, 5])
@pytest.mark.parametrize("stack", STACKS,
                         ids=["roof-towards", "roof-away", "house", "tower", "overhang"])
def test_an_off_centre_stack_is_each_block_on_the_one_under_it(perception, stack, sensor_seed):
    names, ons = seen_as(perception, stack, sensor_seed)
    assert ons == {on(top, under) for under, top in zip(names, names[1:], strict=False)}


# Dev seed 77 scenes 181 and 79: a ROOF on a CUBE on a BASE, 7-12 mm off the cube's centre
# towards the camera and turned 10-13° from it, hides the cube's top but for slivers: no
# flat level at the cube's top, one box from the base's top to the ridge, 100 mm tall. It
# was typed as two CUBEs stacked (one top seen), though the top seen is a ridge.
HOUSES_ON_BASES = {
    "seed 77 scene 181": [_block("base", 0.763, -0.132, -173),
                          _block("cube", 0.763, -0.132, -180, 0.04),
                          _block("roof", 0.756, -0.132, -170, 0.09)],
    "seed 77 scene 79": [_block("base", 0.91, -0.178, -35),
                         _block("cube", 0.911, -0.178, -45, 0.04),
                         _block("roof", 0.899, -0.175, -58, 0.09)],
}


@pytest.mark.parametrize("case", HOUSES_ON_BASES)
def test_a_ridge_over_a_hidden_top_is_no_stack_of_cubes(perception, case):
    stack = HOUSES_ON_BASES[case]
    names, ons = seen_as(perception, stack)
    assert ons == {on(names[1], names[0]), on(names[2], names[1])}


# Dev seeds 8642 (scene 126) and 91 (scene 148): the upper block overhangs the lower,
# towards the camera, by 10-14 mm and hides all of it but a strip of its side by the
# table, too small to be an object and cut from the stack at the depth jump. Its near
# sides show the table beyond them: the stack stood on nothing seen and was dropped.
HIDDEN_SUPPORTS = {
    "cube on cube": [_block("cube", 0.549, 0.185, 116), _block("cube", 0.536, 0.179, 113, 0.05)],
    "base on base": [_block("base", 0.665, 0.193, -103), _block("base", 0.656, 0.188, -101, 0.04)],
}


@pytest.mark.parametrize("case", HIDDEN_SUPPORTS)
def test_a_block_over_a_support_hidden_but_its_foot_stands_on_it(perception, case):
    names, ons = seen_as(perception, HIDDEN_SUPPORTS[case])
    assert on(names[1], names[0]) in ons


# Seed 3301 stacks scene 143 (the eighth session's measure; a dev seed since): a cube on
# a base on a base, the upper base 13 mm off towards the camera. The lower base is hidden
# and the cube cuts the upper base's end from the rest. The end's foot is hidden; past
# the rest's near sides the camera sees the table: the rest, cube with it, was dropped
# as standing on nothing, and the end was left as an OBJECT.
A_STACK_CUT_IN_TWO_OVER_A_HIDDEN_BASE = [
    _block("base", 0.711, 0.098, 35), _block("base", 0.698, 0.092, 38, 0.04),
    _block("cube", 0.690, 0.099, 55, 0.08)]


def test_the_pieces_of_a_block_cut_apart_stand_on_the_same(perception):
    names, ons = seen_as(perception, A_STACK_CUT_IN_TWO_OVER_A_HIDDEN_BASE)
    assert {on(names[1], names[0]), on(names[2], names[1])} <= ons


# --- family 3: a crowded table ---------------------------------------------------------
CROWD = [
    ("cube", (0.62, 0.35), 0.0, 0.2), ("roof", (0.62 + 0.054, 0.35 + 0.011), 0.0, 0.2),
    ("base", (0.86, 0.05), 0.0, 1.2), ("cube", (0.86, 0.05), 0.04, 1.0),
    ("base", (0.95, 0.2), 0.0, 0.0), ("roof", (0.95 + 0.041, 0.2), 0.0, 0.0),
    ("cube", (0.9, -0.3), 0.0, -0.5), ("roof", (0.7, -0.25), 0.0, 2.5),
    ("cube", (1.0, -0.05), 0.0, 0.7),
]


def test_a_crowded_table_is_seen_block_by_block(perception):
    names, ons = seen_as(perception, CROWD)
    assert ons == {on(names[3], names[2])}


# Dev seed 8642 crowded scene 47: a roof behind a cube stack, seen only in a small piece
# beside it (its box too small to be a block, the rest of it hidden); it was dropped.
ROOF_BEHIND_A_CUBE_STACK = [_block("cube", 0.808, 0.09, -72),
                            _block("cube", 0.806, 0.09, -75, 0.05),
                            _block("roof", 0.868, 0.122, -171)]


@pytest.mark.parametrize("sensor_seed", [None, 2])
def test_a_roof_mostly_hidden_behind_a_stack_is_a_roof(perception, sensor_seed):
    names, ons = seen_as(perception, ROOF_BEHIND_A_CUBE_STACK, sensor_seed)
    assert ons == {on(names[1], names[0])}


# Crowded tables of the bench (family 3, seed 2026) once seen wrong, as placed there.
BESIDE_A_STACK = [  # scene 2: two bases touching a cube on a cube were lost in it
    _block("cube", 0.624, 0.156, -39), _block("roof", 0.622, 0.157, -42, 0.05),
    _block("cube", 0.808, 0.061, 32), _block("cube", 0.822, 0.058, 27, 0.05),
    _block("roof", 0.765, -0.279, -161), _block("base", 0.907, -0.484, 46),
    _block("base", 0.837, -0.124, -37), _block("base", 0.849, -0.372, -134),
    _block("base", 0.874, 0.02, 1), _block("base", 0.731, -0.001, -88),
]
TWO_STACKS_TOUCHING = [  # scene 1: a cube on a base got a second, hidden base
    _block("base", 0.755, -0.157, -6), _block("cube", 0.768, -0.164, 8, 0.04),
    _block("base", 0.832, -0.212, 80), _block("roof", 0.836, -0.212, 67, 0.04),
    _block("base", 0.719, -0.033, 119), _block("roof", 0.966, -0.502, 141),
    _block("base", 0.825, 0.07, -112), _block("cube", 0.814, -0.001, 124),
]
# Family 2 (seed 2026) scene 89: a cube on a base on a base, each turned off the one under
# it; the middle base shows only its rim (the cube's support could not be made out).
TWO_BASES_UNDER_A_CUBE = [_block("base", 0.819, 0.367, 110),
                          _block("base", 0.815, 0.377, 108, 0.04),
                          _block("cube", 0.809, 0.379, 126, 0.08)]


# Crowded tables of the bench (family 3, dev seed 77) where the explanation of a region
# stopped short: the peeling placed the blocks it found windows for and the rest of the
# region (a block turned unlike them, or half hidden) was lost.
ROOF_BESIDE_A_CUBE_STACK = [  # scene 103: the roof against the cube stack was lost
    _block("cube", 0.844, 0.147, 134), _block("cube", 0.843, 0.150, 149, 0.05),
    _block("cube", 0.827, -0.339, 178), _block("roof", 0.779, 0.182, -73),
    _block("cube", 0.805, -0.415, 70), _block("cube", 0.666, 0.270, -106),
    _block("roof", 0.681, 0.473, 121), _block("roof", 0.755, 0.478, 110),
    _block("base", 0.753, -0.257, 25),
]
HOUSE_BETWEEN_STACKS = [  # scene 151: a roof on a base between a cube stack and roofs, lost
    _block("cube", 0.554, -0.168, 134), _block("cube", 0.565, -0.173, 140, 0.05),
    _block("base", 0.655, -0.178, 79), _block("roof", 0.651, -0.174, 85, 0.04),
    _block("roof", 0.737, -0.162, -149), _block("roof", 0.531, -0.093, -152),
    _block("cube", 0.542, -0.262, 138), _block("base", 0.754, -0.248, -106),
    _block("base", 0.746, -0.100, -137), _block("base", 0.730, 0.443, -136),
]

# Dev seed 77 scene 7: a base on M touching a house, a cube stack and a cube, each turned
# its own way; the base on M is turned unlike every orientation the region's edges give.
TURNED_UNLIKE_ITS_NEIGHBOURS = [
    _block("base", 0.579, 0.084, 130), _block("roof", 0.574, 0.087, 133, 0.04),
    _block("cube", 0.671, 0.085, 175), _block("cube", 0.660, 0.078, -165, 0.05),
    _block("base", 0.608, 0.014, 172), _block("cube", 0.530, -0.011, -168),
]

# Dev seed 91 scene 21: a base beside two stacks, turned unlike both, its end against a
# base turned its own way; the peeling laid a base turned as the stacks across the two,
# and the points it left were explained as a third base.
TURNED_UNLIKE_THE_PEELING = [
    _block("base", 0.743, 0.380, 128), _block("base", 0.743, 0.384, 123, 0.04),
    _block("base", 0.787, 0.348, 120), _block("cube", 0.789, 0.337, 136, 0.04),
    _block("roof", 0.817, 0.449, -88), _block("cube", 0.881, 0.342, -137),
    _block("base", 0.834, 0.530, 10), _block("base", 0.751, 0.487, 101),
]
# Dev seed 91 scene 46: three bases touching, two of them side by side turned alike; the
# peeling laid one base turned as the third across the middle of the two, and their
# ends, left over, were too small to explain: the region is peeled again turned as what
# was left over.
TWO_BASES_UNDER_A_TURNED_ONE = [
    _block("base", 0.671, 0.119, 17), _block("base", 0.597, 0.123, -129),
    _block("base", 0.726, 0.081, -168), _block("roof", 0.586, 0.208, 104),
    _block("base", 0.691, 0.207, -83),
]

# Dev seed 6151 crowded scene 53: a base on a base 7 mm off it towards the camera,
# between a house and a base; the upper one's overhang hides the lower one's end but
# for slivers too small to be clusters, and halfway down to the table the ray past the
# upper one's near side meets that end a few mm above the table (as if it saw the
# table): the upper base stood on nothing seen and was dropped, the lower one with it.
BASE_ON_A_BASE_OFF_TOWARDS_THE_CAMERA = [
    _block("cube", 0.653, -0.045, -40), _block("roof", 0.652, -0.053, -45, 0.05),
    _block("base", 0.656, 0.026, 103), _block("base", 0.649, 0.033, 102, 0.04),
    _block("base", 0.562, -0.004, 57), _block("roof", 0.972, -0.53, -54),
    _block("base", 0.646, 0.104, -145), _block("roof", 0.7, 0.132, -54),
]

def blocks_on_blocks(names, ons):
    return {a for a in ons if a.args[1] in names}


# Dev seed 6151 crowded scene 103: a base on A against a house, a cube touching both.
# The base, explained alone, ran into the house's box: the house's cluster and the base's
# were explained together; the cluster of the house and the cube, explained after them,
# put its blocks in place of theirs, and the base was lost.
BASE_AGAINST_A_HOUSE_AND_A_CUBE = [
    _block("cube", 0.552, -0.245, 148), _block("roof", 0.558, -0.258, 152, 0.05),
    _block("base", 0.636, -0.292, 55), _block("cube", 0.606, -0.179, -73),
]


@pytest.mark.parametrize("sensor_seed", [None, 5])
def test_clusters_a_region_grows_into_are_explained_with_it(perception, sensor_seed):
    names, ons = seen_as(perception, BASE_AGAINST_A_HOUSE_AND_A_CUBE, sensor_seed)
    assert blocks_on_blocks(names, ons) == {on(names[1], names[0])}


@pytest.mark.parametrize("blocks", [BESIDE_A_STACK, TWO_STACKS_TOUCHING, TWO_BASES_UNDER_A_CUBE,
                                    ROOF_BESIDE_A_CUBE_STACK, HOUSE_BETWEEN_STACKS,
                                    TURNED_UNLIKE_ITS_NEIGHBOURS, TURNED_UNLIKE_THE_PEELING,
                                    TWO_BASES_UNDER_A_TURNED_ONE,
                                    BASE_ON_A_BASE_OFF_TOWARDS_THE_CAMERA],
                         ids=["beside-a-stack", "two-stacks", "two-bases", "roof-left-over",
                              "house-left-over", "turned-grid", "peeled-again",
                              "peeled-again-as-left", "foot-set-back"])
def test_the_bench_tables_once_seen_wrong_are_seen_block_by_block(perception, blocks):
    names, ons = seen_as(perception, blocks)
    expected = {on(names[k], names[j]) for k, (_, xy, bottom, _) in enumerate(blocks)
                for j, (_, under_xy, under_bottom, _) in enumerate(blocks)
                if bottom > 0 and under_bottom < bottom
                and np.hypot(*np.subtract(xy, under_xy)) < 0.02
                and abs(bottom - under_bottom - SIZES[blocks[j][0]][2]) < 1e-6}
    assert blocks_on_blocks(names, ons) == expected


# Dev seed 91 scene 116 under the Kinect model: a region of four stacks and blocks whose
# tops, blurred by the noise, make no flat level of the whole region; the house left
# over (a CUBE on a BASE) was explained without levels and lost. A patch left over is
# explained with its own levels too.
HOUSE_LEFT_OVER_UNDER_NOISE = [
    _block("base", 0.981, 0.364, 30), _block("base", 0.981, 0.365, 32, 0.04),
    _block("base", 0.931, 0.334, -163), _block("cube", 0.934, 0.329, -144, 0.04),
    _block("roof", 1.015, 0.270, 166), _block("base", 0.881, 0.411, 163),
    _block("cube", 0.906, 0.238, 49),
]


@pytest.mark.parametrize("sensor_seed", [0, 1])
def test_a_patch_left_over_is_explained_with_its_own_levels(perception, sensor_seed):
    names, ons = seen_as(perception, HOUSE_LEFT_OVER_UNDER_NOISE, sensor_seed)
    assert blocks_on_blocks(names, ons) == {on(names[1], names[0]), on(names[3], names[2])}


# Dev seed 91 scene 62 under the Kinect model: clusters joined into one region (a cube
# stack, a cube on a base, cubes and a base touching) whose tops, blurred by the noise,
# make no flat level of the whole; each cluster's own levels stand out.
CLUSTERS_JOINED_UNDER_NOISE = [
    _block("cube", 0.833, -0.271, 131), _block("cube", 0.834, -0.271, 137, 0.05),
    _block("base", 0.787, -0.217, -25), _block("cube", 0.781, -0.207, -27, 0.04),
    _block("cube", 0.737, -0.302, 158), _block("base", 0.706, -0.199, -90),
    _block("roof", 0.725, -0.372, 28), _block("cube", 0.788, -0.102, -44),
]


@pytest.mark.parametrize("sensor_seed", [0, 1])
def test_clusters_joined_are_explained_with_each_one_s_levels(perception, sensor_seed):
    names, ons = seen_as(perception, CLUSTERS_JOINED_UNDER_NOISE, sensor_seed)
    assert blocks_on_blocks(names, ons) == {on(names[1], names[0]), on(names[3], names[2])}


# --- the explanation on numbers --------------------------------------------------------
def flat_top(centre, size, height, cell=0.002):
    """Points (uv, h) of a flat top seen from above: a rectangle on a grid."""
    xs = np.arange(-size[0] / 2, size[0] / 2, cell) + cell / 2
    ys = np.arange(-size[1] / 2, size[1] / 2, cell) + cell / 2
    uv = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2) + centre
    return uv, np.full(len(uv), height)


TILE = Shape("tile", (0.04, 0.04), 0.03)
SLAB = Shape("slab", (0.04, 0.08), 0.03)


def test_a_region_two_tiles_long_is_explained_as_two_tiles():
    uv, h = flat_top((0.0, 0.0), (0.04, 0.08), 0.03)
    verdict = explain_region(uv, h, [TILE], [0.03])
    assert isinstance(verdict, Explanation)
    centres = sorted(tuple(np.round(b.rectangle.centre, 3)) for b in verdict.blocks)
    assert [b.shape.type for b in verdict.blocks] == ["tile", "tile"]
    assert np.allclose(centres, [(0.0, -0.02), (0.0, 0.02)], atol=0.005)


def test_two_explanations_as_good_are_refused_and_say_so():
    """A slab is as long as two tiles: which of the two it is cannot be told."""
    uv, h = flat_top((0.0, 0.0), (0.04, 0.08), 0.03)
    verdict = explain_region(uv, h, [TILE, SLAB], [0.03])
    assert isinstance(verdict, Refusal)
    assert verdict.reason == "it could be SLAB or TILE and TILE"


def test_a_region_no_known_block_fits_is_refused():
    uv, h = flat_top((0.0, 0.0), (0.15, 0.15), 0.012)
    verdict = explain_region(uv, h, [TILE, SLAB], [0.012])
    assert isinstance(verdict, Refusal) and verdict.reason


def test_a_block_something_stands_on_is_no_roof(perception):
    """A lower CUBE's rim seen past the cube on it is ROOF-sized (41 x 66 mm, seed 55
    scene 146 of the stacks bench); nothing may stand on a roof, so it is not typed one."""
    X_WB = np.eye(4)
    X_WB[:3, 3] = (0.915, 0.087, TABLE_Z + 0.025)
    rim = Box(X_WB=X_WB, dims=(0.041, 0.066, 0.05), bottom=0.0, top=0.05)
    p_WC = np.array([0.19, 0.0, 1.5])
    assert perception._typed(rim, p_WC)[0].type == "roof"  # alone, a roof by its size
    (covered,) = perception._typed(dataclasses.replace(rim, covered=True), p_WC)
    assert covered.type != "roof"


@pytest.mark.parametrize("peaked", [False, True])
def test_a_roof_sized_box_with_a_flat_top_is_explained_anew(perception, peaked):
    """Dev seed 91 crowded scene 126: a CUBE half hidden behind a stack, seen 47 x 66 mm,
    was a ROOF by its size alone; its top is flat (a roof's falls from its ridge to its
    eaves), so no ROOF explains it: its cluster is explained anew."""
    from iropro_drake.perception.geometry import Plane
    from iropro_drake.perception.pipeline import _Region

    X_WB = np.eye(4)
    X_WB[:3, 3] = (0.9, -0.48, TABLE_Z + 0.025)
    box = Box(X_WB=X_WB, dims=(0.047, 0.066, 0.05), bottom=0.0, top=0.05, clusters=frozenset([0]))
    across, along = (g.ravel() for g in np.meshgrid(np.arange(-0.0235, 0.0235, 0.002),
                                                    np.arange(-0.033, 0.033, 0.002)))
    h = 0.05 - 0.02 * np.abs(across) / 0.0235 * peaked  # a roof: 2 cm from ridge to eaves
    points = np.stack([X_WB[0, 3] + across, X_WB[1, 3] + along, TABLE_Z + h], axis=1)
    plane = Plane(normal=np.array([0.0, 0.0, 1.0]), offset=-TABLE_Z)
    region = _Region([np.arange(len(h))], lambda pixels: points[pixels] @ plane.basis()[:2].T,
                     h, plane, lambda uv, height: np.zeros(len(uv), dtype=bool))
    p_WC = np.array([0.19, 0.0, 1.5])
    assert perception._typed(box, p_WC)[0].type == "roof"  # by its size alone
    assert perception._explained(box, p_WC, region) == peaked


def test_a_refused_region_is_one_object_with_the_reason(perception, monkeypatch):
    import iropro_drake.perception.pipeline as pipeline

    monkeypatch.setattr(pipeline, "explain_region", lambda *a, **k: Refusal("it could be X"))
    state = perception.perceive(*frame([("cube", (0.86, 0.12), 0.0, 0.0),
                                        ("cube", (0.86, 0.12 + 0.067), 0.0, 0.0)]))
    (seen,) = [lm for lm in state.landmarks if lm.type != "position"]
    assert (seen.type, seen.reason) == ("obj", "it could be X")


@pytest.mark.parametrize("close", [False, True])
def test_a_refused_region_of_known_sizes_keeps_its_blocks_unless_a_toss_up(perception, close):
    """A house whose roof noise widened to 50 x 71 mm (the base bench's noisy scene 102,
    seed 55) is unsure but still a ROOF by size: a region nothing explains keeps it; a
    toss-up between explanations is refused."""
    X_WB = np.eye(4)
    X_WB[:3, 3] = (0.82, 0.26, TABLE_Z + 0.115)
    roof = Box(X_WB=X_WB, dims=(0.05, 0.071, 0.051), bottom=0.09, top=0.141)
    kept = perception._refused([roof], Refusal("what it stands on cannot be made out", close),
                               np.array([0.19, 0.0, 1.5]))
    assert [b.reason for b in kept] == (["what it stands on cannot be made out"] if close
                                         else [""])


# --- the sensor model ------------------------------------------------------------------
def test_kinect_depth_noise_grows_with_distance_as_measured():
    model = KinectModel()
    assert model.sigma(np.array([0.4]))[0] == pytest.approx(0.0012)
    assert model.sigma(np.array([1.4]))[0] == pytest.approx(0.0012 + 0.0019)
    rng = np.random.default_rng(0)
    for z in (0.8, 1.5):
        flat = np.full((200, 200), z, dtype=np.float32)
        noisy = model.apply(flat, rng)
        error = noisy[noisy > 0] - z
        step = model.disparity_step * z**2
        expected = np.hypot(model.sigma(np.array([z]))[0], step / np.sqrt(12))
        assert np.std(error) == pytest.approx(expected, rel=0.15)
        assert abs(np.mean(error)) < 0.001


def test_kinect_depth_comes_in_steps_that_grow_with_distance():
    model = KinectModel(sigma_at_near_m=0.0, sigma_growth_m=0.0, dropped=0.0)
    ramp = np.linspace(0.99, 1.01, 400, dtype=np.float32)[None, :]
    steps = np.diff(np.unique(model.apply(ramp, np.random.default_rng(0))))
    assert np.allclose(steps, model.disparity_step * 1.0**2, rtol=0.05)


def test_kinect_loses_and_mixes_depth_along_edges_only():
    model = KinectModel(sigma_at_near_m=0.0, sigma_growth_m=0.0, disparity_step=0.0,
                        dropped=0.0)
    depth = np.full((60, 60), 1.0, dtype=np.float32)
    depth[20:40, 20:40] = 0.8  # a block in front of the table
    noisy = model.apply(depth, np.random.default_rng(1))
    edge, _ = depth_edges(depth, model.edge_jump_m)
    assert not np.any(noisy[~edge] != depth[~edge])  # away from edges: as rendered
    assert 0.3 < np.mean(noisy[edge] == 0) < 0.7  # about half the edge is lost
    flying = (noisy > 0.8 + 1e-4) & (noisy < 1.0 - 1e-4)
    assert flying.any() and np.all(edge[flying])  # pixels floating between block and table


# --- blocks hidden under others ----------------------------------------------------------
BASE = Shape("base", (0.04, 0.11), 0.04, on_itself=True, stands_on=frozenset({"position"}))
CUBE = Shape("cube", (0.066, 0.066), 0.05, on_itself=True,
             stands_on=frozenset({"base", "position"}))
ROOF = Shape("roof", (0.04, 0.067), 0.05, flat=False, eave=0.03,
             stands_on=frozenset({"base", "cube", "position"}))
X_AXIS = np.array([1.0, 0.0])


def placed(shape, centre, bottom, axis=X_AXIS):
    return Placed(shape, Rectangle(np.asarray(centre), axis, shape.size), bottom)


def test_a_roof_over_a_seen_base_stands_on_a_cube_hidden_between_them():
    """A ROOF 2 cm off its CUBE's centre hides the cube's top: the roof seen at 89 mm over
    a BASE seen at 40 mm stands on one CUBE between them (not on a base and a cube
    hidden under the roof beside the base seen)."""
    base, roof = placed(BASE, (0.80, 0.0), 0.0), placed(ROOF, (0.78, 0.0), 0.089)
    found = with_hidden([roof, base], [BASE, CUBE, ROOF])
    added = found[2:]
    assert [(b.shape.type, round(b.bottom, 3)) for b in added] == [("cube", 0.04)]
    assert np.allclose(added[0].rectangle.centre, (0.78, 0.0))


def test_a_hidden_block_is_slid_to_its_sides_seen():
    """The cube hidden under that roof shows its front face (points at its height, 20 mm
    nearer than the roof's centre): it is slid there, its centre still under the roof."""
    base, roof = placed(BASE, (0.80, 0.0), 0.0), placed(ROOF, (0.78, 0.0), 0.089)
    ys = np.linspace(-0.03, 0.03, 31)
    zs = np.linspace(0.05, 0.08, 7)
    face = np.array([(0.80 - 0.033, y) for y in ys for _ in zs])
    h = np.array([z for _ in ys for z in zs])
    (cube,) = with_hidden([roof, base], [BASE, CUBE, ROOF], face, h)[2:]
    assert np.allclose(cube.rectangle.centre, (0.80, 0.0), atol=0.0015)
    (unslid,) = with_hidden([roof, base], [BASE, CUBE, ROOF], face[:5], h[:5])[2:]
    assert np.allclose(unslid.rectangle.centre, (0.78, 0.0))  # too few points to go by


def test_a_base_seen_across_by_its_end_is_the_base_hidden_under_the_roof():
    """Seed 77's crowded scene 181: the end of a BASE beside the ROOF on it was explained
    as a BASE turned across, its centre 5 mm off the roof's footprint, and a second BASE
    was then hidden under the roof. The base seen is the hidden one's end: one base. A
    BASE beside a CUBE on a hidden one (its centre 4 cm off the cube) stays."""
    roof = placed(ROOF, (0.798, 0.431), 0.04, np.array([0.5, np.sqrt(3) / 2]))
    across = placed(BASE, (0.778, 0.471), 0.0, np.array([-0.95, 0.31]))
    found = with_hidden([roof, across], [BASE, CUBE, ROOF])
    assert [(b.shape.type, round(b.bottom, 3)) for b in found] == [("roof", 0.04), ("base", 0.0)]
    assert np.allclose(found[1].rectangle.centre, roof.rectangle.centre)
    cube = placed(CUBE, (0.555, 0.133), 0.04)
    beside = placed(BASE, (0.553, 0.207), 0.0, np.array([0.0, 1.0]))
    kept = with_hidden([cube, beside], [BASE, CUBE, ROOF])
    assert [b.shape.type for b in kept] == ["cube", "base", "base"]
    assert kept[1] is beside


Y_AXIS = np.array([0.0, 1.0])


def test_a_base_seen_by_its_ends_is_pushed_off_the_base_hidden_beside_it():
    """Dev seed 91's crowded scene 13: two houses' BASEs end to end along x. What stands
    on the second hides its top but for its ends, and its window slid 4 cm onto the end
    of the BASE hidden under the block beside it: the two bases took the same space. The
    base seen is pushed off the hidden one along its length; what is on it stays on it."""
    roof = placed(ROOF, (0.0, 0.0), 0.04, Y_AXIS)  # on a base hidden along x
    seen = placed(BASE, (0.072, 0.0), 0.0, Y_AXIS)  # long along x too
    cube = placed(CUBE, (0.11, 0.0), 0.04, Y_AXIS)
    blocks = with_hidden([roof, seen, cube], [BASE, CUBE, ROOF])
    (hidden,) = blocks[3:]
    pushed = _pushed_off_hidden(blocks, [hidden])
    assert np.allclose(pushed[1].rectangle.centre, (0.110, 0.0), atol=1e-6)
    assert pushed[3] is hidden
    # A block beside it across (not end to end) is left where it was seen.
    across = placed(BASE, (0.05, 0.07), 0.0, X_AXIS)
    blocks = with_hidden([roof, across], [BASE, CUBE, ROOF])
    assert _pushed_off_hidden(blocks, blocks[2:])[1] is across


def test_a_base_hidden_under_a_cube_is_turned_off_the_blocks_beside_it():
    """A square CUBE says nothing of how the BASE hidden under it is turned: turned as the
    cube, it would run 2.4 cm into the BASE seen beside it; turned a quarter, it does not."""
    cube = placed(CUBE, (0.0, 0.0), 0.04, X_AXIS)  # a base turned so runs along y
    beside = placed(BASE, (0.0, -0.0855), 0.0, X_AXIS)  # ... into this one, end to end
    blocks = with_hidden([cube, beside], [BASE, CUBE, ROOF])
    (hidden,) = blocks[2:]
    turned = _pushed_off_hidden(blocks, [hidden])[2]
    assert abs(turned.rectangle.axis @ Y_AXIS) == pytest.approx(1.0)
    assert np.allclose(turned.rectangle.centre, (0.0, 0.0))


def test_a_block_that_explains_next_to_nothing_is_left_out():
    """Dev seed 77's stacks scene 133: an explanation held a block besides the ones seen,
    over cells nothing was seen in: the region fits as well without it, so it goes. The
    block seen stays: without it, its top is explained by nothing."""
    uv, h = flat_top((0.8, 0.0), (0.066, 0.066), 0.05)
    grid = height_grid(uv, h, 0.0)
    cube = placed(CUBE, (0.8, 0.0), 0.0)
    phantom = placed(BASE, (0.8, 0.12), 0.0)  # beside the cube, over nothing seen
    both = Explanation((cube, phantom), residual(grid, [cube, phantom], None))
    assert _pruned(both, grid, None).blocks == (cube,)
    alone = Explanation((cube,), residual(grid, [cube], None))
    assert _pruned(alone, grid, None) is alone


def test_a_block_seen_where_a_hidden_one_is_is_not_there():
    """Dev seed 77's crowded scene 55 under the Kinect model: a BASE was seen in the gap
    between a CUBE on a CUBE and a CUBE on a BASE, at the foot of both, where the lower
    cube hidden under the upper one is. What stands on a hidden block pins it down:
    nothing else is there. A block beside a hidden base only as it would be if turned
    (under a square cube, its turn is open) stays."""
    upper = placed(CUBE, (0.667, 0.453), 0.05)
    phantom = placed(BASE, (0.677, 0.425), 0.0, Y_AXIS)
    blocks = with_hidden([upper, phantom], [BASE, CUBE, ROOF])
    hidden = blocks[2:]
    assert [b.shape.type for b in hidden] == ["cube"]
    assert _without_blocks_in_hidden_ones(blocks, hidden) == [upper, hidden[0]]
    cube = placed(CUBE, (0.0, 0.0), 0.04, X_AXIS)  # on a base hidden along y, or along x
    beside = placed(BASE, (0.0, -0.0855), 0.0, X_AXIS)  # in it if along y, not along x
    blocks = with_hidden([cube, beside], [BASE, CUBE, ROOF])
    assert _without_blocks_in_hidden_ones(blocks, blocks[2:]) == blocks


def seen_from_above(blocks, cell=0.0015):
    """Points (uv, h) of placed blocks seen from straight above: each the highest top."""
    grid = np.arange(-0.1, 0.1, cell)
    uv = np.stack(np.meshgrid(grid, grid, indexing="ij"), -1).reshape(-1, 2)
    h = np.full(len(uv), -np.inf)
    for block in blocks:
        axis = block.rectangle.axis
        local = (uv - block.rectangle.centre) @ np.array([axis, (-axis[1], axis[0])]).T
        inside = np.all(np.abs(local) <= np.asarray(block.shape.size) / 2, axis=1)
        h[inside] = np.maximum(h[inside], block.bottom + block.shape.profile(local[inside]))
    return uv[np.isfinite(h)], h[np.isfinite(h)]


def test_an_explanation_whose_blocks_take_one_space_loses_to_one_whose_do_not(monkeypatch):
    """Dev seed 77's stacks scene 169 (Kinect): a BASE hidden under a CUBE 5 cm off the
    base seen, turned across it, fitted the points best; the region was refused as a
    toss-up with the house on one base. Two blocks cannot cross: it is the one base."""
    base = placed(BASE, (0.0, 0.0), 0.0, Y_AXIS)
    cube, roof = placed(CUBE, (0.01, 0.0), 0.04), placed(ROOF, (0.01, 0.0), 0.09)
    across = placed(BASE, (0.01, 0.02), 0.0)
    uv, h = seen_from_above([base, across, cube, roof])
    crossing, apart = [roof, cube, base, across], [roof, cube, base]
    monkeypatch.setattr(_Region, "explanations", lambda self, grids, leftovers: [crossing, apart])
    verdict = explain_region(uv, h, [BASE, CUBE, ROOF], [0.04, 0.09], leftovers=False)
    assert isinstance(verdict, Explanation) and list(verdict.blocks) == apart


def test_a_block_seen_in_the_space_of_a_hidden_one_gives_way_to_it():
    """Dev seed 91's stacks scenes 163 and 25 (Kinect): a CUBE's window, laid over the
    rim of a cube's top seen past the ROOF on it, came 5.5 cm off that cube, hidden under
    the roof, and crossed it by 1 cm (too little to be dropped as no block): two cubes in
    one space, the one seen on a BASE hidden under it. Without the block seen, the one
    hidden holds the roof: one cube."""
    base, roof = placed(BASE, (0.0, 0.0), 0.0, Y_AXIS), placed(ROOF, (0.0, 0.0), 0.09)
    uv, h = seen_from_above([base, placed(CUBE, (0.0, 0.0), 0.04), roof])
    order = np.argsort(h)
    unturned = height_grid(uv, h, 0.0, order=order)
    shapes, levels = [BASE, CUBE, ROOF], [0.04, 0.09]
    region = _Region(uv, h, order, unturned, shapes, levels, _slots(unturned, shapes, levels),
                     None)
    rim = placed(CUBE, (0.0, -0.055), 0.04)
    blocks = region._unclashed([roof, base, rim])
    assert [(b.shape.type, round(b.bottom, 2)) for b in blocks] == [
        ("roof", 0.09), ("base", 0.0), ("cube", 0.04)]
    assert not any(b is rim for b in blocks)
    # On the BASE seen (along y, its end under the window), the cube seen stays.
    along = placed(BASE, (0.0, 0.0), 0.0)
    assert any(b is rim for b in region._unclashed([roof, along, rim]))
