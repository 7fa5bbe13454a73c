"""Grasping, physically: claw friction and suction seal, driven with IK joint targets."""

from dataclasses import dataclass

import numpy as np
import pytest
from station_rig import Rig, scene

from iropro_drake.knowledge.blocks import block_dims, block_model
from iropro_drake.knowledge.grippers import CLAW_FULL_OPENING
from iropro_drake.station.kinematics import tool_down_rotation
from iropro_drake.station.scenario import position_xy, table_top_z

CLAW_GRASP_TIP_HEIGHT = 0.012  # finger tips above the object's bottom when grasping
CLAW_OPEN, CLAW_SQUEEZE = CLAW_FULL_OPENING, 0.0
APPROACH, LIFT = 0.12, 0.10


@dataclass
class Record:
    """What happened to the object during one pick-and-place."""

    start: np.ndarray  # X_WO before
    moved_before_grasp: float = 0.0  # largest displacement (m) before the grasp
    lift: float = 0.0  # highest rise (m) above its start while carried
    hanging_kg: list = None  # the gripper's lifted mass at the top of the lift
    final: np.ndarray | None = None  # X_WO after the tool has left


def _grip(rig: Rig, side: str, hold: bool) -> None:
    if side == "left":
        rig.fix("claw.command", [CLAW_SQUEEZE if hold else CLAW_OPEN])
    else:
        rig.fix("suction.command", [1.0 if hold else 0.0])


def _pick_and_place(rig: Rig, side: str, name: str, target_xy) -> Record:
    """The claw (left) or the cup (right) picks ``name`` straight down, lifts it LIFT m
    and sets it down on the table at ``target_xy``."""
    height = block_dims(next(o.type for o in rig.scenario.objects if o.name == name))[2]
    X0 = rig.object_pose(name)
    record = Record(start=X0)
    bottom, table = X0[2, 3] - height / 2, table_top_z(rig.scenario)
    yaw = float(np.arctan2(X0[1, 0], X0[0, 0]))
    grasp = CLAW_GRASP_TIP_HEIGHT if side == "left" else height - 0.002  # cup 2 mm in
    src, dst = X0[:2, 3], np.asarray(target_xy, dtype=float)

    def before():
        moved = float(np.linalg.norm(rig.object_pose(name)[:3, 3] - X0[:3, 3]))
        record.moved_before_grasp = max(record.moved_before_grasp, moved)

    def carried():
        record.lift = max(record.lift, float(rig.object_pose(name)[2, 3] - X0[2, 3]))

    if side == "left":
        _grip(rig, side, hold=False)
    rig.move(side, [*src, bottom + height + APPROACH], 1.2, yaw, watch=before)
    rig.move(side, [*src, bottom + grasp], 0.8, yaw, watch=before)
    rig.wait(0.2, watch=before)
    before_kg = rig.output("claw.lifted_mass" if side == "left" else "suction.lifted_mass")[0]
    _grip(rig, side, hold=True)
    rig.wait(0.4, watch=carried)
    rig.move(side, [*src, bottom + grasp + LIFT], 0.8, yaw, watch=carried)
    gripper = "claw" if side == "left" else "suction"
    record.hanging_kg = [before_kg, rig.output(f"{gripper}.lifted_mass")[0]]
    rig.move(side, [*dst, bottom + grasp + LIFT], 1.0, yaw, watch=carried)
    rig.move(side, [*dst, table + grasp + 0.003], 0.8, yaw)
    _grip(rig, side, hold=False)
    rig.wait(0.3)
    rig.move(side, [*dst, table + height + APPROACH], 0.6, yaw)
    rig.wait(0.2)
    record.final = rig.object_pose(name)
    return record


def _placed_error(scenario, record, target):
    """Distance (m) of the object's final centre from where it should rest at ``target``."""
    expected = [*position_xy(scenario, target), record.start[2, 3]]
    return float(np.linalg.norm(record.final[:3, 3] - expected))


@pytest.fixture(scope="module")
def claw_runs():
    """task7: the claw moves the CUBE M -> B, then the ROOF C -> M."""
    rig = Rig(scene("task7"))
    return rig.scenario, {
        "cube1": _pick_and_place(rig, "left", "cube1", position_xy(rig.scenario, "B")),
        "roof1": _pick_and_place(rig, "left", "roof1", position_xy(rig.scenario, "M")),
    }


@pytest.fixture(scope="module")
def suction_runs():
    """task8: vacuum switched on 3 cm above the CUBE, then the suction moves the CUBE
    A -> M and the BASE B -> A."""
    rig = Rig(scene("task8"))
    cube_start = rig.object_pose("cube1")
    xy = position_xy(rig.scenario, "A")
    top = cube_start[2, 3] + block_dims("cube")[2] / 2
    rig.move("right", [*xy, top + 0.03], 1.2)
    rig.fix("suction.command", [1.0])
    rig.wait(0.3)
    held_in_air = rig.output("suction.holding")[0] > 0.5
    rig.move("right", [*xy, top + 0.12], 0.6)
    air = {
        "held": held_in_air,
        "hanging_kg": rig.output("suction.lifted_mass")[0],
        "moved": float(np.linalg.norm(rig.object_pose("cube1")[:3, 3] - cube_start[:3, 3])),
    }
    rig.fix("suction.command", [0.0])
    rig.wait(0.1)
    return (
        rig.scenario,
        air,
        {
            "cube1": _pick_and_place(rig, "right", "cube1", position_xy(rig.scenario, "M")),
            "base1": _pick_and_place(rig, "right", "base1", position_xy(rig.scenario, "A")),
        },
    )


@pytest.mark.parametrize(("name", "target"), [("cube1", "B"), ("roof1", "M")])
def test_claw_lifts_and_places_cube_and_roof(claw_runs, name, target):
    scenario, records = claw_runs
    record = records[name]
    assert record.moved_before_grasp < 0.002
    assert record.lift > 0.095
    assert _placed_error(scenario, record, target) < 0.01
    assert record.final[2, 2] > 0.99  # upright
    # lifted mass: nothing hangs from the open claw at the block; the block after the lift
    assert record.hanging_kg == pytest.approx([0.0, block_model(name[:-1]).mass], abs=1e-6)


@pytest.mark.parametrize(("name", "target"), [("cube1", "M"), ("base1", "A")])
def test_suction_lifts_and_places_cube_and_base(suction_runs, name, target):
    scenario, _, records = suction_runs
    record = records[name]
    assert record.moved_before_grasp < 0.002
    assert record.lift > 0.09
    assert _placed_error(scenario, record, target) < 0.01
    assert record.final[2, 2] > 0.99
    assert record.hanging_kg == pytest.approx([0.0, block_model(name[:-1]).mass], abs=1e-6)


def test_suction_switched_on_in_the_air_lifts_nothing(suction_runs):
    _, air, _ = suction_runs
    assert not air["held"]
    assert air["moved"] < 0.001
    assert air["hanging_kg"] == 0.0


CLAW_OFF_CENTRE = 0.004  # m along the closing axis (pads open 5.5 mm clear of each side)


@pytest.fixture(scope="module")
def off_centre_squeeze():
    """task7: the claw lowered around the CUBE 4 mm off its centre along the closing axis,
    then squeezed; returns the cube's offset from the tool along that axis before and
    after, the finger positions and the measured opening."""
    rig = Rig(scene("task7"))
    X_WO = rig.object_pose("cube1")
    yaw = float(np.arctan2(X_WO[1, 0], X_WO[0, 0]))
    closing_axis = tool_down_rotation(yaw).matrix()[:, 1]
    bottom = X_WO[2, 3] - block_dims("cube")[2] / 2
    tip = X_WO[:3, 3] + CLAW_OFF_CENTRE * closing_axis
    rig.fix("claw.command", [CLAW_OPEN])
    rig.move("left", [tip[0], tip[1], bottom + 0.2], 1.2, yaw)
    rig.move("left", [tip[0], tip[1], bottom + CLAW_GRASP_TIP_HEIGHT], 0.8, yaw)
    rig.wait(0.3)

    def offset():
        X_WG = rig.tool_pose("left")
        return float((rig.object_pose("cube1")[:3, 3] - X_WG[:3, 3]) @ X_WG[:3, 1])

    before = offset()
    rig.fix("claw.command", [CLAW_SQUEEZE])
    rig.wait(0.6)
    fingers = rig.plant.GetPositions(rig.plant_context, rig.plant.GetModelInstanceByName("claw"))
    return before, offset(), fingers, rig.output("claw.state_measured")[0]


def test_claw_fingers_close_together_and_centre_an_off_centre_block(off_centre_squeeze):
    before, after, fingers, opening = off_centre_squeeze
    assert abs(before) > 0.0015  # it started off-centre (IK and arm: ~2 mm of the 4)
    assert abs(after) < 0.001  # pushed to the middle (independent fingers: 2.8 mm off)
    assert abs(fingers[0] - fingers[1]) < 0.0005
    assert opening == pytest.approx(0.066, abs=0.003)  # the cube's width, pads pressed in
