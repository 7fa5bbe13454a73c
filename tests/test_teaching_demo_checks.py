"""A keyframe that puts the gripper or its load into a block is told at teaching time
(no simulation: the recorder and a world written by hand)."""

from __future__ import annotations

from workcell_scenes import POSITIONS, TABLE_Z, Q, base_on, down, world

from iropro_drake.teaching.demo import DemoRecorder

TOP = TABLE_Z + 0.04  # a base's top


def recorder() -> DemoRecorder:
    before = world({"posc": ("base1",), "posm": ("base2",)},
                   [base_on("base1", "posc"), base_on("base2", "posm")])
    return DemoRecorder(arm="right", name="Move", before=before)


def save(demo: DemoRecorder, xyz, grip=None) -> str | None:
    X_WG = down(*xyz)
    saved = demo.add_keyframe(X_WG, Q)
    said = demo.collision(saved.index, X_WG)
    if grip:
        demo.add_gripper(grip)
    return said


def test_a_pick_and_place_as_taught_touches_only_what_it_should():
    demo = recorder()
    (cx, cy), (bx, by) = POSITIONS["posc"], POSITIONS["posb"]
    said = [save(demo, (cx, cy, TOP + 0.1)), save(demo, (cx, cy, TOP), "on"),
            save(demo, (cx, cy, TOP + 0.1)), save(demo, (bx, by, TOP + 0.1)),
            save(demo, (bx, by, TOP + 0.003), "off"), save(demo, (bx, by, TOP + 0.1))]
    assert said == [None] * 6


def test_carrying_a_block_low_through_another_is_told_and_can_be_deleted():
    demo = recorder()
    (cx, cy), (mx, my) = POSITIONS["posc"], POSITIONS["posm"]
    save(demo, (cx, cy, TOP + 0.1))
    save(demo, (cx, cy, TOP), "on")
    said = save(demo, (mx, my + 0.06, TOP + 0.01))  # BASE1 held 1 cm up, into BASE2
    assert said == ("pose 3 puts the gripper and the block it holds into BASE2: the arm "
                    "would push it there; move clear of it and save the pose again (or "
                    "delete this one)")
    assert save(demo, (mx, my + 0.06, TOP + 0.08)) is None  # high enough over it


def test_the_pose_after_a_grasp_is_checked_for_a_lifted_block_only_when_it_lifts():
    """The lifted-mass check's trigger: a pose 1 cm or more above the grasp just after it
    (not one level with it, nor after a grasp already marked as holding nothing)."""
    demo = recorder()
    cx, cy = POSITIONS["posc"]
    save(demo, (cx, cy, TOP + 0.1))
    save(demo, (cx, cy, TOP), "on")
    save(demo, (cx, cy, TOP + 0.003))  # index 3: slid, not lifted
    assert demo.lifted_block(3) == (False, None)
    lifted = recorder()
    save(lifted, (cx, cy, TOP + 0.1))
    save(lifted, (cx, cy, TOP), "on")
    save(lifted, (cx, cy, TOP + 0.05))
    assert lifted.lifted_block(3) == (True, "base1")
    lifted.mark(2, "the suction cup sealed on nothing")
    assert lifted.lifted_block(3) == (False, None)
