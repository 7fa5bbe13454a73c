"""The claw in the full simulation, both ways: squeezed it lifts a CUBE; open, or closed
only to the cube's width (touching, not squeezing), it leaves the cube on the table."""

import numpy as np
import pytest
from station_rig import Rig, scene

from iropro_drake.knowledge.blocks import block_dims
from iropro_drake.knowledge.grippers import CLAW_FULL_OPENING

TIP_HEIGHT = 0.012  # finger tips above the cube's bottom when closing
LIFT = 0.10
CUBE_WIDTH = block_dims("cube")[0]


@pytest.mark.parametrize(
    ("command", "lifted"),
    [(0.0, True), (CLAW_FULL_OPENING, False), (CUBE_WIDTH + 0.001, False)],
    ids=["squeezed", "open", "closed_to_width"],
)
def test_claw_lifts_the_cube_only_when_squeezing(command, lifted):
    rig = Rig(scene("task7"))
    start = rig.object_pose("cube1")[:3, 3].copy()
    bottom = start[2] - block_dims("cube")[2] / 2
    rig.fix("claw.command", [CLAW_FULL_OPENING])
    rig.move("left", [start[0], start[1], bottom + 0.2], 1.2)
    rig.move("left", [start[0], start[1], bottom + TIP_HEIGHT], 0.8)
    rig.wait(0.2)
    rig.fix("claw.command", [command])
    rig.wait(0.6)
    opening = rig.output("claw.state_measured")[0]
    rig.move("left", [start[0], start[1], bottom + TIP_HEIGHT + LIFT], 0.8)
    rig.wait(0.3)
    assert rig.tool_pose("left")[2, 3] - (bottom + TIP_HEIGHT) > 0.09  # the claw went up
    end = rig.object_pose("cube1")[:3, 3]
    if lifted:
        assert end[2] - start[2] > 0.09
    else:
        assert opening > CUBE_WIDTH - 0.0005  # the pads were not pressed into the cube
        assert np.linalg.norm(end - start) < 0.003  # it stayed on the table
