"""The Franka Panda's models equal Franka's published limits; its scenario builds a station.

Datasheet numbers: Franka Control Interface documentation, "Robot and interface
specifications" / "Limits for Panda" (https://frankaemika.github.io/docs/control_parameters.html)
and the Franka hand's product sheet (stroke 80 mm, 40 mm per finger; continuous grasping
force 70 N).
"""

import numpy as np
import pytest

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station import scenario as sc

# Joint limits, Franka Control Interface "Limits for Panda" (rad, rad/s, Nm).
Q_MIN = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)
Q_MAX = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)
DQ_MAX = (2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100)
TAU_MAX = (87, 87, 87, 87, 12, 12, 12)
HAND_STROKE_M = 0.080
HAND_FORCE_N = 70


@pytest.fixture(scope="module")
def panda():
    return sc.load_scenario(DIAGRAMS_DIR / "task1.yaml", "panda")


@pytest.fixture(scope="module")
def plant(panda):
    from iropro_drake.station.kinematics import kinematics_plant

    return kinematics_plant(panda.directives)


def test_panda_joint_limits_match_the_datasheet(panda, plant):
    (arm,) = panda.robot.arms
    joints = [plant.GetJointByName(name) for name in arm.joints]
    np.testing.assert_allclose([j.position_lower_limits()[0] for j in joints], Q_MIN)
    np.testing.assert_allclose([j.position_upper_limits()[0] for j in joints], Q_MAX)
    np.testing.assert_allclose([j.velocity_upper_limits()[0] for j in joints], DQ_MAX)
    efforts = [plant.GetJointActuatorByName(f"{name}_motor").effort_limit()
               for name in arm.joints]
    np.testing.assert_allclose(efforts, TAU_MAX)


def test_the_franka_hand_strokes_80_mm_with_70_n(panda, plant):
    hand = panda.robot.gripper("claw")
    fingers = [plant.GetJointByName(name) for name in hand.finger_joints]
    stroke = sum(j.position_upper_limits()[0] - j.position_lower_limits()[0] for j in fingers)
    assert stroke == pytest.approx(HAND_STROKE_M)
    assert hand.closed_opening + 2 * hand.finger_travel == pytest.approx(HAND_STROKE_M)
    for joint in fingers:
        assert plant.GetJointActuatorByName(joint.name()).effort_limit() == HAND_FORCE_N


def test_the_panda_scenario_names_one_arm_with_the_claw_and_a_fixed_camera(panda):
    assert panda.robot.arm_names() == ("main",)
    assert panda.robot.gripper_of_arm() == {"main": "claw"}
    assert panda.camera.X_PB.base_frame == "world"
    # the same marked positions as every robot's (diagrams/_station.yaml)
    baxter = sc.load_scenario(DIAGRAMS_DIR / "task1.yaml")
    assert [p.xy for p in panda.positions] == [p.xy for p in baxter.positions]
    assert [o.name for o in panda.objects] == [o.name for o in baxter.objects]


def test_the_panda_reaches_every_marked_position_pointing_down(panda):
    from iropro_drake.station.kinematics import arm_kinematics_for, tool_down_pose

    kinematics = arm_kinematics_for(panda, "main")
    seed = np.array(panda.clear_view_arm_positions["main"])
    top = sc.table_top_z(panda)
    for position in panda.positions:
        for height in (0.02, 0.15):
            pose = tool_down_pose((*position.xy, top + height), 0.0)
            assert kinematics.solve(pose, seed).ok, (position.name, height)


def test_an_unknown_robot_is_refused_naming_the_robots():
    known = r"robot: 'ur5' is unknown \(robots: baxter, panda\)"
    with pytest.raises(sc.UserInputError, match=known):
        sc.load_scenario(DIAGRAMS_DIR / "task1.yaml", "ur5")


def test_the_panda_station_holds_its_pose_and_the_hand_closes_on_nothing(panda):
    from pydrake.systems.analysis import Simulator

    from iropro_drake.station.station import fix_default_inputs, make_station

    station = make_station(scenario=panda)
    names = {station.get_input_port(i).get_name() for i in range(station.num_input_ports())}
    assert {"main_arm.position", "main_arm.mode", "claw.command"} <= names
    assert "suction.command" not in names
    simulator = Simulator(station)
    context = station.GetMyContextFromRoot(simulator.get_mutable_context())
    fix_default_inputs(station, context, panda)
    station.GetInputPort("claw.command").FixValue(context, [0.0])  # closes on nothing
    simulator.AdvanceTo(0.5)
    q = station.GetOutputPort("main_arm.state_measured").Eval(context)[:7]
    np.testing.assert_allclose(q, panda.initial_arm_positions["main"], atol=2e-3)
    opening = station.GetOutputPort("claw.state_measured").Eval(context)[0]
    assert opening == pytest.approx(0.0, abs=2e-3)
    assert station.GetOutputPort("claw.holding").Eval(context)[0] == 0.0


def test_from_the_waiting_pose_the_panda_works_over_the_table_in_the_tables_branch(panda):
    """The waiting pose hides the arm in another IK branch than the table's; seeded from
    it and from the scenario's working pose (the quickest solution wins, as replays
    choose), every keyframe above a marked position is in the table's branch: reached in
    under 2 s, and the 10 cm down to the block under 1 s (from the waiting pose alone,
    C's went to a wrist at its limit and a 7 s flip on the way down)."""
    from iropro_drake.station.kinematics import arm_kinematics_for, tool_down_pose
    from iropro_drake.teaching.replay import default_limits
    from iropro_drake.teaching.trajectory import JointPath, segment_duration

    kinematics = arm_kinematics_for(panda, "main")
    limits = default_limits(kinematics)
    wait = np.array(panda.clear_view_arm_positions["main"])
    assert len(kinematics.working_seeds) == 1

    def travel(q_from, q_to):
        return segment_duration(JointPath(np.vstack([q_from, q_to])), limits)

    top = sc.table_top_z(panda)
    for position in panda.positions:
        above = tool_down_pose((*position.xy, top + 0.12), 0.0)
        found = [s.q for s in (kinematics.solve(above, seed)
                               for seed in (wait, *kinematics.working_seeds)) if s.ok]
        q_above = min(found, key=lambda q: travel(wait, q))
        assert travel(wait, q_above) < 2.0, position.name
        down = kinematics.solve(tool_down_pose((*position.xy, top + 0.02), 0.0), q_above)
        assert down.ok and travel(q_above, down.q) < 1.0, position.name
