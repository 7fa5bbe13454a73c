"""The suction cup in the full simulation: it seals on a flat top and nowhere else, lifts a
block of known mass and not a heavier one, and its seal band and tilt limit hold at their
edges. Outcomes are what a user would see: the block rises with the cup or stays put."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix
from station_rig import Rig, scene

from iropro_drake.knowledge.blocks import block_model
from iropro_drake.station.drivers import SUCTION_MAX_TILT, SUCTION_SEAL_BAND
from iropro_drake.station.scenario import SceneObject, position_xy, replace, table_top_z

PRESS = 0.002  # m: the cup's face pushed this far below the block's highest point
LIFT = 0.10


@pytest.fixture(scope="module")
def task8():
    return scene("task8")


def _one_block(scenario, block_type: str, at: str = "M"):
    """``scenario`` with a single block, named b1, resting on position ``at``."""
    height = block_model(block_type).dims[2]
    p = [*position_xy(scenario, at), table_top_z(scenario) + height / 2]
    block = SceneObject(name="b1", type=block_type, X_WO=Transform(RigidTransform(p)))
    return replace(scenario, objects=[block])


def _press_vacuum_lift(scenario, block_type: str, mass: float | None = None):
    """Lowers the cup onto b1's highest point, switches the vacuum on and lifts LIFT m.
    Returns (b1's rise, b1's horizontal shift, the cup's rise, holding after the lift)."""
    rig = Rig(_one_block(scenario, block_type))
    if mass is not None:
        rig.body("b1").SetMass(rig.plant_context, mass)
    xy, peak = position_xy(scenario, "M"), table_top_z(scenario) + block_model(block_type).dims[2]
    rig.move("right", [*xy, peak + 0.08], 1.0)
    rig.move("right", [*xy, peak - PRESS], 0.6)
    rig.wait(0.2)
    start, cup_start = rig.object_pose("b1")[:3, 3].copy(), rig.tool_pose("right")[:3, 3].copy()
    rig.fix("suction.command", [1.0])
    rig.wait(0.3)
    rig.move("right", [*xy, peak - PRESS + LIFT], 0.8)
    rig.wait(0.3)
    end = rig.object_pose("b1")[:3, 3]
    return (
        float(end[2] - start[2]),
        float(np.linalg.norm(end[:2] - start[:2])),
        float(rig.tool_pose("right")[2, 3] - cup_start[2]),
        rig.output("suction.holding")[0] > 0.5,
    )


def test_cup_pressed_on_a_roof_ridge_lifts_nothing(task8):
    rise, shift, cup_rise, holding = _press_vacuum_lift(task8, "roof")
    assert cup_rise > 0.09  # the cup went up
    assert not holding
    assert abs(rise) < 0.001 and shift < 0.002  # the roof is where it was


@pytest.mark.parametrize(("mass", "lifted"), [(0.6, True), (1.5, False)])
def test_cup_lifts_a_block_of_known_mass_not_a_heavier_one(task8, mass, lifted):
    """A CUBE made 0.6 kg rides up with the cup; made 1.5 kg it stays on the table."""
    rise, _, cup_rise, holding = _press_vacuum_lift(task8, "cube", mass)
    assert cup_rise > 0.09
    if lifted:
        assert rise > 0.09 and holding
    else:
        assert abs(rise) < 0.002 and not holding


EDGE = 0.0005  # m beyond or short of the band edge
TILT_EDGE = np.radians(1.0)
CUP_HEIGHT = 0.15  # m above the table: a block not sealed falls back onto the table


def _block_offered_to_the_cup(scenario, gap: float, tilt: float, x_O: float = 0.0):
    """The cup held still in the air, vacuum on from t = 0, and a CUBE placed (at rest) with
    its top ``gap`` below the cup's face centre, tilted ``tilt`` about its y axis, the cup
    ``x_O`` from the top's centre. Returns b1's height above the table 0.5 s later."""
    rig = Rig(_one_block(scenario, "cube"))
    top = table_top_z(scenario)
    q = rig.ik("right", [*position_xy(scenario, "M"), top + CUP_HEIGHT])
    rig.plant.SetPositions(rig.plant_context, rig.plant.GetModelInstanceByName("right_arm"), q)
    rig.fix("right_arm.position", q)
    X_WT = rig.tool_pose("right")
    # The cube's z axis against the cup's axis, then tilted; its top plane at `gap`.
    R_WO = (RotationMatrix(X_WT[:3, :3]) @ RotationMatrix.MakeXRotation(np.pi)
            @ RotationMatrix.MakeYRotation(tilt))
    p_OT = [x_O, 0.0, block_model("cube").top.height + gap]
    p_WO = X_WT[:3, 3] - R_WO.matrix() @ p_OT
    rig.plant.SetFreeBodyPose(rig.plant_context, rig.body("b1"), RigidTransform(R_WO, p_WO))
    rig.fix("suction.command", [1.0])
    rig.wait(0.5)
    return float(rig.object_pose("b1")[2, 3] - top)


@pytest.mark.parametrize(
    ("gap", "held"), [(SUCTION_SEAL_BAND[1] - EDGE, True), (SUCTION_SEAL_BAND[1] + EDGE, False)]
)
def test_seal_band_edge(task8, gap, held):
    height = _block_offered_to_the_cup(task8, gap, 0.0)
    assert height > CUP_HEIGHT - 0.05 if held else height == pytest.approx(0.025, abs=0.002)


@pytest.mark.parametrize(
    ("tilt", "held"), [(SUCTION_MAX_TILT - TILT_EDGE, True), (SUCTION_MAX_TILT + TILT_EDGE, False)]
)
def test_tilt_limit_edge(task8, tilt, held):
    """The cup 3 mm in from the top's edge, tilted so its rim hangs past that edge (a flat
    cup tilted over the middle of a top would dig its rim in)."""
    height = _block_offered_to_the_cup(task8, 0.002, -tilt, x_O=0.030)
    assert height > CUP_HEIGHT - 0.06 if held else height == pytest.approx(0.025, abs=0.002)
