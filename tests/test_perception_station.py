"""Perception on the station's rendered head camera: scene files, stacks, edge cases.

Expectations never come from perception's own code: ``expected_state`` below derives the
atoms from a scene's object poses in plain geometry with the type rules of ``types.yaml``
written out by hand, and ``expected_names`` names the blocks by the reading-order rule;
some scenes built here also spell out their ``on`` atoms by hand. Names always come from
the camera alone (no ``previous``). Scene files are read, not restated, so they may
change. Every frame is rendered once per module.
"""

import json

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.sensors import ImageDepth32F
from test_perception_explain import CROWD

from iropro_drake.camera.scene import perception_for, render_frame, with_objects
from iropro_drake.cli import main
from iropro_drake.perception.pipeline import add_depth_noise
from iropro_drake.perception.sensor import KinectModel
from iropro_drake.perception.system import PerceptionSystem
from iropro_drake.station.kinematics import arm_kinematics_for, to_pose, tool_down_rotation
from iropro_drake.station.scenario import (
    load_scenario,
    object_poses,
    position_xy,
    scene_files,
    table_top_z,
)
from iropro_drake.world import Atom

SCENES = scene_files()
TASKS = [p for p in SCENES if p.stem.startswith("task")]

# --- the expectations, written without perception's code --------------------------------

# types.yaml's rules spelled out: which types are flat and thin, what may stand on what.
FLAT = {"cube", "base", "position", "small_disc", "medium_disc", "large_disc"}
THIN = {"cube", "roof"}
ON_DISTANCE = 0.07  # (on o p) when o's centre is this near p's (PerceptionConfig default)
CONTACT = 0.005  # a block stands on what its bottom meets within this


def can_stack(top: str, under: str) -> bool:
    if top in ("cube", "roof"):
        return under != "roof"
    if top == "base":
        return under in ("position", "base")
    if top == "small_disc":
        return under in ("position", "medium_disc", "large_disc")
    if top == "medium_disc":
        return under in ("position", "large_disc")
    return under == "position"


def atom(predicate, *args):
    return Atom(predicate=predicate, args=args)


def expected_names(objects) -> dict[str, str]:
    """Scene name -> the name perception gives it: per type, ``<type><k>`` from the
    robot's left (+y) to its right, then near to far, then bottom up."""
    names = {}
    for type_name in sorted({o.type for o in objects}):
        of_type = [o for o in objects if o.type == type_name]
        of_type.sort(key=lambda o: (-round(o.X_WO[1, 3], 3), round(o.X_WO[0, 3], 3),
                                    round(o.X_WO[2, 3], 3)))
        prefix = f"{type_name}_" if type_name[-1].isdigit() else type_name
        names |= {o.name: f"{prefix}{k}" for k, o in enumerate(of_type, start=1)}
    return names


def footprint_holds(under, xy) -> bool:
    offset = under.X_WO[:2, :2].T @ (np.asarray(xy) - under.X_WO[:2, 3])
    return bool(np.all(np.abs(offset) <= np.asarray(under.dims[:2]) / 2.0))


def expected_state(scenario) -> frozenset[Atom]:
    """The atoms true of a scene's objects as placed, named as ``expected_names`` says."""
    objects = object_poses(scenario)
    name = expected_names(objects)
    table_z = table_top_z(scenario)
    positions = {f"pos{p.name.lower()}": np.asarray(p.xy) for p in scenario.positions}
    atoms, covered = set(), set()
    for o in objects:
        bottom, xy = o.X_WO[2, 3] - o.dims[2] / 2.0, o.X_WO[:2, 3]
        under = [u for u in objects if u is not o
                 and abs(u.X_WO[2, 3] + u.dims[2] / 2.0 - bottom) <= CONTACT
                 and footprint_holds(u, xy)]
        if under:
            support = name[under[0].name]
        elif abs(bottom - table_z) <= CONTACT:
            distance, support = min((np.linalg.norm(p - xy), n) for n, p in positions.items())
            support = support if distance <= ON_DISTANCE else None
        else:
            support = None
        if support is not None:
            atoms.add(atom("on", name[o.name], support))
            covered.add(support)
    kinds = {name[o.name]: o.type for o in objects} | dict.fromkeys(positions, "position")
    for element, kind in kinds.items():
        if element not in covered:
            atoms.add(atom("clear", element))
        if kind in FLAT:
            atoms.add(atom("flat", element))
        if kind in THIN:
            atoms.add(atom("thin", element))
    for o in objects:
        for other, kind in kinds.items():
            if other != name[o.name] and can_stack(o.type, kind):
                atoms.add(atom("stackable", name[o.name], other))
    return frozenset(atoms)


def objects_of(state):
    return [lm for lm in state.landmarks if lm.type != "position"]


def assert_seen_as_placed(scenario, seen, *, pose_mm=6, dims_mm=7):
    """Each block seen once, named from the camera as expected, with its type, pose and
    size; and the state exactly the expected one."""
    objects = object_poses(scenario)
    name = expected_names(objects)
    by_name = {lm.name: lm for lm in objects_of(seen)}
    assert sorted(by_name) == sorted(name.values())
    for o in objects:
        lm = by_name[name[o.name]]
        assert lm.type == o.type and not lm.partly_out_of_view, o.name
        assert lm.pose.xyz == pytest.approx(o.X_WO[:3, 3], abs=pose_mm / 1000), o.name
        assert np.sort(lm.dims[:2]) == pytest.approx(np.sort(o.dims[:2]), abs=dims_mm / 1000)
        assert lm.dims[2] == pytest.approx(o.dims[2], abs=dims_mm / 1000), o.name
    assert seen.atom_set() == expected_state(scenario)


def depth_of(frame, noise, seed):
    return add_depth_noise(frame.depth, np.random.default_rng(seed)) if noise else frame.depth


# --- scene files -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def base_scenario():
    return load_scenario(TASKS[0])


@pytest.fixture(scope="module")
def places(base_scenario):
    return {n: tuple(position_xy(base_scenario, n)) for n in "ABCM"}


@pytest.fixture(scope="module")
def scene_frames():
    frames = {}
    for path in SCENES:
        scenario = load_scenario(path)
        frames[path.stem] = (scenario, render_frame(scenario))
    return frames


def test_there_are_eight_task_scenes():
    assert [p.stem for p in TASKS] == [f"task{k}" for k in range(1, 9)]


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("stem", [p.stem for p in SCENES])
def test_every_scene_file_is_seen_as_placed(scene_frames, stem, noise):
    scenario, frame = scene_frames[stem]
    seen = perception_for(scenario).perceive(depth_of(frame, noise, 11), frame.X_WC)
    assert_seen_as_placed(scenario, seen)


def test_expected_state_of_a_hand_built_house(base_scenario, places):
    """The test's own truth function against atoms written out by hand."""
    scenario = with_objects(base_scenario, [
        ("b", "base", (*places["B"], 0.0), 0.0), ("c", "cube", (*places["B"], 0.04), 0.0),
        ("r", "roof", (*places["B"], 0.09), 0.0), ("k", "cube", (*places["C"], 0.0), 0.0),
    ])
    state = expected_state(scenario)
    assert {a for a in state if a.predicate == "on"} == {
        atom("on", "base1", "posb"), atom("on", "cube2", "base1"), atom("on", "roof1", "cube2"),
        atom("on", "cube1", "posc"),
    }
    assert {a.args[0] for a in state if a.predicate == "clear"} == {
        "roof1", "cube1", "posa", "posm"
    }
    assert {a.args for a in state if a.predicate == "stackable" and a.args[0] == "base1"} == {
        ("base1", p) for p in ("posa", "posb", "posc", "posm")
    }


# --- stacks --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def stacked(base_scenario, places):
    A, B, C = places["A"], places["B"], places["C"]
    scenario = with_objects(base_scenario, [
        ("b1", "base", (*C, 0.0), 0.0),
        ("c1", "cube", (*C, 0.04), 0.0),                    # cube on base
        ("c2", "cube", (*A, 0.0), 0.1),
        ("r1", "roof", (*A, 0.05), 0.1),                    # roof on cube
        ("b2", "base", (*B, 0.0), 0.0),
        ("c3", "cube", (B[0], B[1] + 0.004, 0.04), 0.05),
        ("r2", "roof", (B[0], B[1] + 0.004, 0.09), 0.05),  # three-high house
    ])
    return scenario, render_frame(scenario)


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
def test_stacks_give_the_on_chain(stacked, noise):
    scenario, frame = stacked
    seen = perception_for(scenario).perceive(depth_of(frame, noise, 5), frame.X_WC)
    # By hand, in reading order (C is leftmost, then B, then A).
    assert {a for a in seen.atoms if a.predicate == "on"} == {
        atom("on", "base1", "posc"), atom("on", "cube1", "base1"),
        atom("on", "base2", "posb"), atom("on", "cube2", "base2"), atom("on", "roof1", "cube2"),
        atom("on", "cube3", "posa"), atom("on", "roof2", "cube3"),
    }
    assert_seen_as_placed(scenario, seen)


ROOF_ALONG_YAWS = [0.0, 0.15, np.pi]


@pytest.fixture(scope="module")
def roofs_along_bases(base_scenario, places):
    """Per yaw: a ROOF along a BASE (the same yaw: its ridge along the base's long side)
    on each of A, B, C and M; at yaw 0 the roof's walls are flush with the base's sides
    and its ridge runs along the height grid."""
    frames = {}
    for yaw in ROOF_ALONG_YAWS:
        objects = []
        for n in "ABCM":
            objects += [(f"b{n}", "base", (*places[n], 0.0), yaw),
                        (f"r{n}", "roof", (*places[n], 0.04), yaw)]
        scenario = with_objects(base_scenario, objects)
        frames[yaw] = (scenario, render_frame(scenario))
    return frames


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("yaw", ROOF_ALONG_YAWS)
def test_a_roof_along_a_base_is_a_roof_on_it_at_every_position(
    roofs_along_bases, places, yaw, noise
):
    scenario, frame = roofs_along_bases[yaw]
    seen = perception_for(scenario).perceive(depth_of(frame, noise, 9), frame.X_WC)
    objects = objects_of(seen)
    for n, xy in places.items():
        here = sorted((lm for lm in objects if np.hypot(*np.subtract(lm.pose.xyz[:2], xy)) < 0.02),
                      key=lambda lm: lm.pose.xyz[2])
        assert [lm.type for lm in here] == ["base", "roof"], n
        base, roof = here
        assert roof.dims == pytest.approx((0.04, 0.067, 0.05), abs=0.006), n
        assert roof.pose.xyz[2] == pytest.approx(table_top_z(scenario) + 0.065, abs=0.003), n
        assert atom("on", roof.name, base.name) in seen.atom_set(), n
        assert atom("on", base.name, f"pos{n.lower()}") in seen.atom_set(), n
    assert_seen_as_placed(scenario, seen)


# From the bench (seed 31, scene 31, to the micrometre): a ROOF along a BASE on M turned
# 7° off it; a few low cells of the base's sides once drew its level to 32 mm.
ROOF_TURNED_ON_A_BASE = [
    ("base", (0.782571, -0.447171), 0.0, 1.077052), ("cube", (0.780716, -0.444207), 0.04, 1.105752),
    ("roof", (0.78276, -0.444391), 0.09, 1.206756), ("base", (0.645544, -0.012226), 0.0, -1.57236),
    ("roof", (0.643356, -0.009386), 0.04, -1.690102), ("roof", (0.92249, -0.257296), 0.0, 2.976607),
]


def test_a_roof_along_a_base_turned_off_it(base_scenario):
    scenario = with_objects(base_scenario, [
        (f"{kind}{k}", kind, (*xy, bottom), yaw)
        for k, (kind, xy, bottom, yaw) in enumerate(ROOF_TURNED_ON_A_BASE)
    ])
    frame = render_frame(scenario)
    assert_seen_as_placed(scenario, perception_for(scenario).perceive(frame.depth, frame.X_WC))


# Stacks from the perception bench (type, xy, bottom, yaw) whose base points its long
# axis towards the camera: its far end is hidden behind the cube on it.
BASES_UNDER_CUBES = [
    [("base", (0.6609, -0.0307), 0.0, 1.9791), ("cube", (0.6587, -0.0316), 0.04, 1.8816)],
    [("base", (0.6288, 0.0693), 0.0, 1.0605), ("cube", (0.6282, 0.0664), 0.04, 1.0623)],
    [("base", (0.5896, 0.0994), 0.0, 1.299), ("cube", (0.588, 0.0997), 0.04, 1.1596)],
    [("base", (0.6532, -0.0292), 0.0, 1.9036), ("cube", (0.6547, -0.0276), 0.04, 1.8679)],
    [("base", (0.6674, -0.0206), 0.0, 2.5757), ("cube", (0.6689, -0.0226), 0.04, 2.5048),
     ("roof", (0.6669, -0.0227), 0.09, 2.4427)],
]


@pytest.fixture(scope="module")
def bases_under_cubes(base_scenario):
    frames = []
    for blocks in BASES_UNDER_CUBES:
        scenario = with_objects(base_scenario, [
            (f"{kind}1", kind, (*xy, bottom), yaw) for kind, xy, bottom, yaw in blocks
        ])
        frames.append((scenario, render_frame(scenario)))
    return frames


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("stack", range(len(BASES_UNDER_CUBES)))
def test_a_base_under_a_cube_pointing_at_the_camera_keeps_its_size(
    bases_under_cubes, stack, noise
):
    """The hidden far end is completed by mirroring; neither the foot of the cube's
    sides, seen level with the base's top, nor a piece of the base cut off beside the
    cube may widen it (under noise, the base's length is within 8 mm)."""
    scenario, frame = bases_under_cubes[stack]
    seen = perception_for(scenario).perceive(depth_of(frame, noise, 13), frame.X_WC)
    assert_seen_as_placed(scenario, seen, dims_mm=8 if noise else 7)


# From the bench, to the micrometre: a BASE on a BASE of the same footprint, the lower's
# top hidden (seed 5, scene 179), and one turned 8° off it, of which the lower shows only
# an end beside the upper (seed 123, scene 158).
BASES_ON_BASES = [
    [("base", (0.6642, 0.2576), 0.0, 0.403), ("base", (0.6671, 0.2585), 0.04, 0.4107)],
    [("base", (0.753332, 0.175764), 0.0, -1.263624),
     ("base", (0.754821, 0.178126), 0.04, -1.395497),
     ("base", (0.761837, -0.001542), 0.0, 1.985681),
     ("cube", (0.653578, -0.31172), 0.0, 0.68819)],
]


def rendered_scenes(base_scenario, scenes) -> list:
    """(scenario, frame) for each list of (type, xy, bottom, yaw) blocks."""
    frames = []
    for blocks in scenes:
        scenario = with_objects(base_scenario, [
            (f"{kind}{k}", kind, (*xy, bottom), yaw)
            for k, (kind, xy, bottom, yaw) in enumerate(blocks)
        ])
        frames.append((scenario, render_frame(scenario)))
    return frames


@pytest.fixture(scope="module")
def bases_on_bases(base_scenario):
    return rendered_scenes(base_scenario, BASES_ON_BASES)


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("scene", range(len(BASES_ON_BASES)))
def test_a_base_on_a_base_hiding_it_is_two_bases(bases_on_bases, scene, noise):
    """The upper, standing on nothing seen, reaches down and splits in two; or the end of
    the lower seen beside it becomes the whole lower base."""
    scenario, frame = bases_on_bases[scene]
    seen = perception_for(scenario).perceive(depth_of(frame, noise, 17), frame.X_WC)
    assert_seen_as_placed(scenario, seen)


# Whole scenes from the bench (type, xy, bottom, yaw; to the micrometre, as the bench
# placed them) and their noise seeds: a CUBE under a ROOF far off, of whose top only a
# narrow strip is in view (seed 5, scene 162, clean: typed OBJECT without the refit), and
# a house on C whose BASE, seen only at both ends of the CUBE on it, was completed 56 mm
# wide (seed 2026, scene 140, noisy); a house on M whose BASE was seen 49 × 117 mm, off
# on both axes (seed 11, scene 88, noisy).
COVERED = [
    ([("cube", (0.884606, 0.131732), 0.0, 0.333972), ("roof", (0.883417, 0.1299), 0.05, 0.333139),
      ("base", (0.719846, -0.148597), 0.0, -1.606526),
      ("cube", (0.71745, -0.146143), 0.04, -1.581038),
      ("roof", (0.722554, -0.146953), 0.09, -1.541871)], [6, 162]),
    ([("cube", (0.662504, -0.339495), 0.0, -3.028174),
      ("roof", (0.661096, -0.339963), 0.05, -2.999389),
      ("base", (0.67594, 0.255678), 0.0, -0.012549), ("cube", (0.67756, 0.257677), 0.04, 0.002703),
      ("roof", (0.678408, 0.253363), 0.09, -0.057338)], [2027, 140]),
    ([("base", (0.659334, -0.033099), 0.0, 2.719152),
      ("cube", (0.658816, -0.032948), 0.04, 2.598013),
      ("roof", (0.658584, -0.035147), 0.09, 2.716403),
      ("base", (0.608485, 0.503244), 0.0, -1.181209),
      ("cube", (0.65207, 0.235211), 0.0, 0.658596)], [12, 88]),
]

@pytest.fixture(scope="module")
def covered(base_scenario):
    return rendered_scenes(base_scenario, [blocks for blocks, _ in COVERED])


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
@pytest.mark.parametrize("scene", range(len(COVERED)))
def test_a_block_under_others_is_refitted_on_its_hidden_side(covered, scene, noise):
    """Its side away from the camera, hidden by what stands on it, is refitted to a known
    type that something may stand on."""
    scenario, frame = covered[scene]
    noise_seed = COVERED[scene][1]
    seen = perception_for(scenario).perceive(depth_of(frame, noise, noise_seed), frame.X_WC)
    assert_seen_as_placed(scenario, seen, dims_mm=8)


# --- anywhere on the table, and what is only partly in view ------------------------------

@pytest.fixture(scope="module")
def off_the_positions(base_scenario, places):
    """The issue's cases: a BASE 0.1 m nearer the robot than M turned 70°, one turned 90°
    beside it; blocks at the table's far corners; a yawed BASE on A; a CUBE 8 cm from C."""
    M, A, C = places["M"], places["A"], places["C"]
    scenario = with_objects(base_scenario, [
        ("near70", "base", (M[0] - 0.1, M[1] - 0.1, 0.0), np.radians(70)),
        ("near90", "base", (M[0] - 0.1, M[1] + 0.1, 0.0), np.radians(90)),
        ("far_left", "cube", (1.0, 0.5, 0.0), 0.3),
        ("far_right", "roof", (1.0, -0.5, 0.0), 1.0),
        ("on_a", "base", (*A, 0.0), 0.6),
        ("off_c", "cube", (C[0], C[1] - 0.08, 0.0), 0.0),
    ])
    return scenario, render_frame(scenario)


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
def test_blocks_anywhere_on_the_table_are_seen_as_placed(off_the_positions, noise):
    scenario, frame = off_the_positions
    seen = perception_for(scenario).perceive(depth_of(frame, noise, 3), frame.X_WC)
    assert_seen_as_placed(scenario, seen)
    on = {a.args for a in seen.atoms if a.predicate == "on"}
    assert on == {("base3", "posa")}  # by hand: only the base on A is on a position


def test_a_yawed_base_keeps_its_heading(off_the_positions, places):
    scenario, frame = off_the_positions
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    (base,) = [lm for lm in objects_of(seen)
               if np.hypot(*np.subtract(lm.pose.xyz[:2], places["A"])) < 0.01]
    # x is the short side: the base's own x axis, yawed 0.6 rad (mod pi).
    yaw_error = np.mod(base.pose.yaw() - 0.6 + np.pi / 2, np.pi) - np.pi / 2
    assert yaw_error == pytest.approx(0, abs=0.03)


def test_a_block_cut_by_the_image_edge_is_partly_out_of_view(base_scenario, places):
    """A BASE across the bottom edge of the image (the table's near part is out of view)
    is reported partly out of view, never as a smaller block of another type; a CUBE
    wholly in view beside it is not."""
    X_WC = render_frame(with_objects(base_scenario, [])).X_WC
    K = perception_for(base_scenario).intrinsics
    ray = X_WC[:3, :3] @ np.array([0.0, (K.height - 1 - K.cy) / K.fy, 1.0])
    bottom_edge = X_WC[:3, 3] + ray * (table_top_z(base_scenario) - X_WC[2, 3]) / ray[2]
    scenario = with_objects(base_scenario, [
        ("cut", "base", (bottom_edge[0], bottom_edge[1], 0.0), np.pi / 2),
        ("whole", "cube", (bottom_edge[0] + 0.12, bottom_edge[1] + 0.15, 0.0), 0.0),
    ])
    frame = render_frame(scenario)
    seen = objects_of(perception_for(scenario).perceive(frame.depth, frame.X_WC))
    assert sorted((lm.type, lm.partly_out_of_view) for lm in seen) == [
        ("cube", False), ("obj", True)
    ]
    cut = next(lm for lm in seen if lm.partly_out_of_view)
    assert cut.type_confidence <= 0.25
    assert cut.dims[1] < 0.11 - 0.02  # the part in view, not a whole block


def test_empty_table_has_no_objects_and_clear_positions(base_scenario):
    scenario = with_objects(base_scenario, [])
    frame = render_frame(scenario)
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    assert objects_of(seen) == []
    assert {a.args[0] for a in seen.atoms if a.predicate == "clear"} == {
        "posa", "posb", "posc", "posm"
    }
    assert not [a for a in seen.atoms if a.predicate == "on"]


def test_the_arm_over_the_table_is_no_phantom_object(base_scenario, places):
    M, A, C = places["M"], places["A"], places["C"]
    scenario = with_objects(base_scenario, [
        ("cube1", "cube", (*M, 0.0), 0.0), ("roof1", "roof", (*C, 0.0), 0.3),
    ])
    table_z = table_top_z(scenario)
    # claw 6 cm above the cube on M; suction cup 4 cm above the table beside A
    tool_at = {"left": [*M, table_z + 0.11], "right": [A[0], A[1] + 0.08, table_z + 0.04]}
    arms = {
        side: arm_kinematics_for(scenario, side).solve(
            to_pose(RigidTransform(tool_down_rotation(0.0), p_WG)),
            scenario.initial_arm_positions[side],
        ).q
        for side, p_WG in tool_at.items()
    }
    assert all(q is not None for q in arms.values())
    frame = render_frame(scenario, arm_positions=arms)
    seen = perception_for(scenario).perceive(frame.depth, frame.X_WC)
    assert_seen_as_placed(scenario, seen)


# --- the Drake system and the command line --------------------------------------------------

def test_leaf_system_alone(scene_frames):
    scenario, frame = scene_frames[TASKS[-1].stem]
    system = PerceptionSystem(perception_for(scenario))
    context = system.CreateDefaultContext()
    image = ImageDepth32F(frame.depth.shape[1], frame.depth.shape[0])
    image.mutable_data[:] = frame.depth[..., None]
    system.GetInputPort("depth_image").FixValue(context, image)
    system.GetInputPort("X_WC").FixValue(context, RigidTransform(frame.X_WC))
    landmarks = system.GetOutputPort("landmarks").Eval(context)
    objects = object_poses(scenario)
    names = expected_names(objects)
    assert sorted((lm.name, lm.type) for lm in landmarks) == sorted(
        (names[o.name], o.type) for o in objects
    )
    assert system.num_continuous_states() == 0 and system.num_abstract_states() == 0


def test_cli_perceive_json(capsys):
    scene = TASKS[1]
    assert main(["perceive", str(scene), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["atoms"]) == {a.to_pddl() for a in expected_state(load_scenario(scene))}
    objects = object_poses(load_scenario(scene))
    assert {lm["name"] for lm in out["landmarks"]} == {
        *expected_names(objects).values(), "posa", "posb", "posc", "posm"
    }


def test_cli_perceive_noise_still_sees_the_scene(capsys):
    scene = TASKS[-1]
    assert main(["perceive", str(scene), "--noise", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["noise"] is True
    assert set(out["atoms"]) == {a.to_pddl() for a in expected_state(load_scenario(scene))}


def test_cli_perceive_lists_what_it_counts_in_aligned_columns(capsys, base_scenario, tmp_path):
    scene = TASKS[-1]
    assert main(["perceive", str(scene)]) == 0
    lines = capsys.readouterr().out.splitlines()
    n_objects = len(object_poses(load_scenario(scene)))
    assert lines[0].startswith(f"{n_objects} object(s) and 4 position(s) seen")
    header = lines[1]
    rows = lines[2:2 + n_objects + 4]
    assert all(not r.startswith("(") for r in rows)
    # Every column starts where its header does.
    for title in ("type", "conf", "x", "dims"):
        column = header.index(title)
        assert all(r[column - 1] == " " and r[column] != " " for r in rows), title


def test_cli_bad_scene_is_one_line_exit_2(capsys, tmp_path):
    assert main(["perceive", str(tmp_path / "missing.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "missing.yaml" in err and "\n" not in err


def test_the_table_top_is_read_from_the_table_model_and_its_weld(base_scenario):
    """Against the model file read with a plain XML parser and the weld's translation."""
    import xml.etree.ElementTree as ElementTree

    from iropro_drake.camera.scene import table_top
    from iropro_drake.paths import MODELS_DIR

    model = ElementTree.parse(MODELS_DIR / "table" / "table.sdf").getroot()
    top = model.find(".//collision[@name='top']")
    size = [float(v) for v in top.find("geometry/box/size").text.split()]
    offset = [float(v) for v in top.find("pose").text.split()][:3]
    (weld,) = [d.add_weld for d in base_scenario.directives
               if d.add_weld is not None and d.add_weld.child == "table::table_top"]
    p_WT = weld.X_PC.GetDeterministicValue().translation()
    table = table_top(base_scenario)
    assert table.size == pytest.approx(size[:2])
    assert table.centre == pytest.approx(p_WT[:2] + offset[:2])
    assert table.z == pytest.approx(p_WT[2] + offset[2] + size[2] / 2)
    assert table.yaw == pytest.approx(0.0)


# --- issue 20: blocks that touch, off-centre stacks, a crowded table, a Kinect ----------
# (type, xy, bottom, yaw). The camera looks along +x from x ≈ 0.19 m: "towards" it is -x.
TOUCHING = [("cube", (0.86, 0.12), 0.0, 1.1),
            ("roof", (0.86 + 0.054 * np.cos(1.1), 0.12 + 0.054 * np.sin(1.1)), 0.0, 1.1)]
OFF_CENTRE = [("cube", (0.76, 0.11), 0.0, 0.0), ("roof", (0.748, 0.11), 0.05, 0.31)]
CROWDED = CROWD  # the synthetic test's crowded table, rendered by the station
# Houses the robot built in `iropro eval` runs (seed 1, runs 10 and 62 of task 8 with
# nudges): the BASE turned 14-20° under the CUBE, the ROOF 2-3 cm off the cube's centre.
# Seen before as two cubes and a disc, and as three OBJECTs.
HOUSES = [[("base", (0.786, 0.012), 0.0, np.radians(-20)), ("cube", (0.787, 0.011), 0.04, 0.0),
           ("roof", (0.765, -0.009), 0.09, 0.0)],
          [("base", (0.785, -0.019), 0.0, np.radians(-14)), ("cube", (0.785, -0.02), 0.04, 0.0),
           ("roof", (0.765, -0.015), 0.09, 0.0)]]
FAMILIES = {"touching": TOUCHING, "off-centre": OFF_CENTRE, "crowded": CROWDED,
            "house-turned": HOUSES[0], "house-roof-off": HOUSES[1]}


@pytest.fixture(scope="module")
def families(base_scenario):
    return dict(zip(FAMILIES, rendered_scenes(base_scenario, FAMILIES.values()), strict=True))


@pytest.mark.parametrize("sensor", ["ideal", "kinect"])
@pytest.mark.parametrize("family", FAMILIES)
def test_blocks_that_touch_or_stand_off_centre_are_each_seen(families, family, sensor):
    """Touching blocks are split with the block catalogue, an off-centre stack (a roof
    12 mm off its cube towards the camera, turned 18°) is a roof on a cube, and a crowded
    table is seen block by block; also through the Kinect-like sensor model. Blocks
    under others are placed less surely (their middle is hidden)."""
    scenario, frame = families[family]
    depth = frame.depth
    if sensor == "kinect":
        depth = KinectModel().apply(depth, np.random.default_rng(20))
    seen = perception_for(scenario).perceive(depth, frame.X_WC)
    assert_seen_as_placed(scenario, seen, pose_mm=16, dims_mm=8)


def test_cli_perceive_with_the_kinect_sensor(capsys):
    scene = next(p for p in TASKS if p.stem == "task8")
    assert main(["perceive", str(scene), "--json", "--sensor", "kinect"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["sensor"] == "kinect"
    assert frozenset(Atom(predicate=a[1:-1].split()[0], args=tuple(a[1:-1].split()[1:]))
                     for a in out["atoms"]) == expected_state(load_scenario(scene))
