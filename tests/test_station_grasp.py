"""Grasping, physically: claw friction and suction seal, scripted with IK joint targets."""

import numpy as np
import pytest

from iropro_drake.station.blocks import OBJECT_DIMS
from iropro_drake.station.kinematics import tool_down_rotation
from iropro_drake.station.scenario import load_scenario, position_xy, scene_files
from iropro_drake.station.scripted import (
    CLAW_GRASP_TIP_HEIGHT,
    CLAW_OPEN,
    CLAW_SQUEEZE,
    StationRunner,
    pick_and_place,
)


def _scene(stem):
    return load_scenario(next(p for p in scene_files() if p.stem == stem))


def _placed_error(scenario, record, target):
    """Distance (m) of the object's final centre from where it should rest at ``target``."""
    expected = [*position_xy(scenario, target), record.start[2, 3]]
    return float(np.linalg.norm(record.final[:3, 3] - expected))


@pytest.fixture(scope="module")
def claw_runs():
    """task7: the claw moves the CUBE M -> B, then the ROOF C -> M."""
    scenario = _scene("task7")
    runner = StationRunner(scenario)
    return scenario, {
        "cube1": pick_and_place(runner, "left", "cube1", position_xy(scenario, "B")),
        "roof1": pick_and_place(runner, "left", "roof1", position_xy(scenario, "M")),
    }


@pytest.fixture(scope="module")
def suction_runs():
    """task8: vacuum switched on 3 cm above the CUBE, then the suction moves the CUBE
    A -> M and the BASE B -> A."""
    scenario = _scene("task8")
    runner = StationRunner(scenario)
    cube_start = runner.object_pose("cube1")
    xy = position_xy(scenario, "A")
    top = cube_start[2, 3] + 0.025
    runner.move_tool("right", [*xy, top + 0.03], 0.0, 1.2)
    runner.set_suction(True)
    runner.wait(0.3)
    held_in_air = runner.holding()
    runner.move_tool("right", [*xy, top + 0.12], 0.0, 0.6)
    air = {
        "held": held_in_air,
        "moved": float(np.linalg.norm(runner.object_pose("cube1")[:3, 3] - cube_start[:3, 3])),
    }
    runner.set_suction(False)
    runner.wait(0.1)
    return (
        scenario,
        air,
        {
            "cube1": pick_and_place(runner, "right", "cube1", position_xy(scenario, "M")),
            "base1": pick_and_place(runner, "right", "base1", position_xy(scenario, "A")),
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


@pytest.mark.parametrize(("name", "target"), [("cube1", "M"), ("base1", "A")])
def test_suction_lifts_and_places_cube_and_base(suction_runs, name, target):
    scenario, _, records = suction_runs
    record = records[name]
    assert record.moved_before_grasp < 0.002
    assert record.lift > 0.09
    assert _placed_error(scenario, record, target) < 0.01
    assert record.final[2, 2] > 0.99


def test_suction_switched_on_in_the_air_lifts_nothing(suction_runs):
    _, air, _ = suction_runs
    assert not air["held"]
    assert air["moved"] < 0.001


CLAW_OFF_CENTRE = 0.004  # m along the closing axis (pads open 5.5 mm clear of each side)


@pytest.fixture(scope="module")
def off_centre_squeeze():
    """task7: the claw lowered around the CUBE 4 mm off its centre along the closing axis,
    then squeezed; returns the cube's offset from the tool along that axis before and
    after, the finger positions and the measured opening."""
    scenario = _scene("task7")
    runner = StationRunner(scenario)
    X_WO = runner.object_pose("cube1")
    yaw = float(np.arctan2(X_WO[1, 0], X_WO[0, 0]))
    closing_axis = tool_down_rotation(yaw).matrix()[:, 1]
    bottom = X_WO[2, 3] - OBJECT_DIMS["cube"][2] / 2
    tip = X_WO[:3, 3] + CLAW_OFF_CENTRE * closing_axis
    runner.set_claw(CLAW_OPEN)
    runner.move_tool("left", [tip[0], tip[1], bottom + 0.2], yaw, 1.2)
    runner.move_tool("left", [tip[0], tip[1], bottom + CLAW_GRASP_TIP_HEIGHT], yaw, 0.8)
    runner.wait(0.3)

    def offset():
        X_WG = runner.tool_pose("left")
        return float((runner.object_pose("cube1")[:3, 3] - X_WG[:3, 3]) @ X_WG[:3, 1])

    before = offset()
    runner.set_claw(CLAW_SQUEEZE)
    runner.wait(0.6)
    plant = runner.plant
    fingers = plant.GetPositions(
        plant.GetMyContextFromRoot(runner.context), plant.GetModelInstanceByName("claw")
    )
    opening = runner.station.GetOutputPort("claw.state_measured").Eval(runner.context)[0]
    return before, offset(), fingers, opening


def test_claw_fingers_close_together_and_centre_an_off_centre_block(off_centre_squeeze):
    before, after, fingers, opening = off_centre_squeeze
    assert abs(before) > 0.0015  # it started off-centre (IK and arm: ~2 mm of the 4)
    assert abs(after) < 0.001  # pushed to the middle (independent fingers: 2.8 mm off)
    assert abs(fingers[0] - fingers[1]) < 0.0005
    assert opening == pytest.approx(0.066, abs=0.003)  # the cube's width, pads pressed in
