"""Collateral damage found by comparing the whole table before and after a step (no Drake).

Task 5 as a user saw it: the plan carried CUBE2 from A over M and knocked ROOF2 off
BASE1 on its way; the step's own effects held, so only a look at the whole table tells.
"""

from __future__ import annotations

from workcell_scenes import POSITIONS, TABLE_Z, base_on, position, world

from iropro_drake.planning.model import atom
from iropro_drake.planning.study import static_facts
from iropro_drake.workcell.collateral import Change, disturbances, moved_by
from iropro_drake.world import Landmark, Pose, WorldState

CUBE = (0.04, 0.04, 0.04)
ROOF = (0.04, 0.11, 0.04)


def block(name: str, dims, xyz) -> Landmark:
    kind = "".join(c for c in name if c.isalpha())
    return Landmark(name=name, type=kind, pose=Pose(xyz=xyz), dims=dims)


def on_top(name: str, dims, where: str, level: int = 1) -> Landmark:
    x, y = POSITIONS[where]
    return block(name, dims, (x, y, TABLE_Z + 0.04 * level + dims[2] / 2))


def table(landmarks: list[Landmark], on: dict[str, str]) -> WorldState:
    """A world with the atoms written out (on as given; clear for what nothing is on)."""
    names = sorted(lm.name for lm in landmarks)
    atoms = set(static_facts(names))
    atoms |= {atom("on", top, below) for top, below in on.items()}
    covered = set(on.values())
    atoms |= {atom("clear", n) for n in [*POSITIONS, *names] if n not in covered}
    return WorldState(landmarks=(*(position(p) for p in POSITIONS), *landmarks),
                      atoms=tuple(sorted(atoms, key=lambda a: (a.predicate, a.args))))


BEFORE = table([on_top("cube2", CUBE, "posa", 0), base_on("base1", "posm"),
                on_top("roof2", ROOF, "posm")],
               {"cube2": "posa", "base1": "posm", "roof2": "base1"})
EXPECTED_ATOMS = {a for a in BEFORE.atoms if a.args[:1] != ("cube2",)} | {
    a for a in world({"posb": ("cube2",)}, []).atoms if a.args[:1] == ("cube2",)}


def after(roof: Landmark, roof_on: str | None, cube_at="posb") -> WorldState:
    on = {"cube2": cube_at, "base1": "posm"}
    if roof_on:
        on["roof2"] = roof_on
    return table([on_top("cube2", CUBE, cube_at, 0), base_on("base1", "posm"), roof], on)


def test_the_step_moves_only_the_blocks_whose_support_it_changes():
    assert moved_by(BEFORE.atoms, EXPECTED_ATOMS) == {"cube2"}


def test_a_block_knocked_off_its_support_is_told_with_where_it_lies():
    # ROOF2 lies on the table between M (0.656, -0.02) and B (0.76, -0.01), nearer M
    fallen = block("roof2", ROOF, (0.70, -0.017, TABLE_Z + 0.02))
    (found,) = disturbances(BEFORE, after(fallen, None), {"cube2"},
                            moving="moving CUBE2")
    assert found.change is Change.KNOCKED_OFF and found.was_on == "base1"
    assert found.text == ("while moving CUBE2, ROOF2 was knocked off BASE1; "
                          "it now lies between M and B")


def test_the_moved_block_and_small_jitter_are_not_collateral():
    jitter = on_top("roof2", ROOF, "posm")
    jitter = jitter.model_copy(update={"pose": Pose(xyz=(jitter.pose.xyz[0] + 0.01,
                                                          *jitter.pose.xyz[1:]))})
    assert disturbances(BEFORE, after(jitter, "base1"), {"cube2"}) == ()


def test_a_push_on_the_same_support_beyond_15_mm_is_reported():
    x, y, z = on_top("roof2", ROOF, "posm").pose.xyz
    pushed = block("roof2", ROOF, (x, y + 0.02, z))
    (found,) = disturbances(BEFORE, after(pushed, "base1"), {"cube2"})
    assert found.change is Change.PUSHED
    assert found.text == "ROOF2 was pushed 2 cm; it now lies on BASE1"


def test_a_block_no_longer_seen_is_reported_and_a_renamed_one_is_paired():
    gone = table([on_top("cube2", CUBE, "posb", 0), base_on("base1", "posm")],
                 {"cube2": "posb", "base1": "posm"})
    (found,) = disturbances(BEFORE, gone, {"cube2"})
    assert found.change is Change.GONE and "no longer sees it" in found.text
    toppled = block("cube3", CUBE, (0.656, 0.10, TABLE_Z + 0.02))  # a roof on its side
    (found,) = disturbances(BEFORE, after(toppled, None), {"cube2"})
    assert found.block == "roof2" and found.renamed == "cube3"
    assert found.text.endswith("(the camera now calls it CUBE3)")


def test_a_block_carried_on_the_moved_one_is_not_collateral():
    before = table([base_on("base1", "posm"), on_top("roof2", ROOF, "posm")],
                   {"base1": "posm", "roof2": "base1"})
    moved = table([base_on("base1", "posb"), on_top("roof2", ROOF, "posb")],
                  {"base1": "posb", "roof2": "base1"})
    assert disturbances(before, moved, {"base1"}) == ()
