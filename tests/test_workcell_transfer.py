"""A demonstration with a low transfer, replayed with a block standing on the way: the
transfer goes over it (the keyframes near the blocks stay as taught) and it stays
standing; nothing else on the table moved. The cube, set down beside M's centre in the
demonstration, is set on its centre."""

from __future__ import annotations

import numpy as np

from iropro_drake.station.kinematics import tool_down_pose
from iropro_drake.teaching.library import ActionLibrary
from iropro_drake.workcell.scripted import SUCTION_PRESS_M
from iropro_drake.world import Pose

LOW_M = 0.02  # the user lifts the cube only 2 cm before carrying it from C to M
ASIDE_M = 0.006  # and sets it down this far beside M's centre (still on M)
CENTRED_M = 0.003  # the replay sets it on M's centre, not where the user did


def teach_low_transfer(workcell):
    """The suction carries CUBE1 from C to M just 2 cm above the table (nothing between)
    and sets it down ASIDE_M off M's centre."""
    before = workcell.start_demo("right", "low_move")
    cube, target = before.landmark("cube1"), before.landmark("posm")
    x, y, z = cube.pose.xyz
    grasp_z = z + cube.dims[2] / 2 - SUCTION_PRESS_M
    gx, gy, gz = target.pose.xyz
    gx += ASIDE_M
    place_z = gz + 0.003 + cube.dims[2] - SUCTION_PRESS_M
    yaw = cube.pose.yaw()
    for xyz, then in (((x, y, grasp_z + 0.08), None), ((x, y, grasp_z), "on"),
                      ((x, y, grasp_z + LOW_M), None), ((gx, gy, place_z + LOW_M), None),
                      ((gx, gy, place_z), "off"), ((gx, gy, place_z + 0.08), None)):
        workcell.move_to(tool_down_pose(xyz, yaw))
        workcell.save_pose()
        if then:
            workcell.gripper(then)
    return workcell.finish_demo()


def test_a_low_transfer_replayed_over_a_standing_block_leaves_it_standing_cube_centred(workcell):
    workcell.reset("task2")
    workcell.remove("base1")  # the table clear but for the cube while the user shows it
    taught = teach_low_transfer(workcell)
    workcell.reset("task2")
    c, m = (workcell.perceive().landmark(p).pose.xyz for p in ("posc", "posm"))
    standing = workcell.true_pose("base1")
    across = Pose.from_xyz_rpy(((c[0] + m[0]) / 2, (c[1] + m[1]) / 2, standing.xyz[2]),
                               (0.0, 0.0, np.pi / 2))  # halfway, its long side across the way
    workcell.place("base1", across)
    before = workcell.true_pose("base1")
    outcome = workcell.replay(ActionLibrary(actions=(taught,)), taught.name)
    after = workcell.true_pose("base1")
    assert outcome.ok, (taught.signature(), outcome.reason)
    assert outcome.collateral == ()
    assert np.linalg.norm(np.subtract(after.xyz, before.xyz)) < 0.005
    assert abs(after.rotation()[2, 2]) > 0.99  # still upright
    placed = workcell.true_pose("cube1").xyz
    assert np.linalg.norm(np.subtract(placed[:2], m[:2])) < CENTRED_M
