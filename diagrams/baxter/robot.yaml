# Baxter at the table (claw on the left arm, suction on the right): loaded on top of
# diagrams/_station.yaml, under every scene, by load_scenario(scene, robot="baxter").
# Frames: world W on the floor; baxter::base = W + (0, 0, 0.93); base-frame xy = world xy.
description: "Baxter at the table"
directives:
- add_model:
    name: baxter
    file: package://iropro_drake/models/baxter/baxter_torso.urdf
- add_weld:
    parent: world
    child: baxter::base
    X_PC:
      translation: [0, 0, 0.93]
- add_model:
    name: left_arm
    file: package://iropro_drake/models/baxter/left_arm.urdf
- add_weld:
    parent: baxter::left_arm_mount
    child: left_arm::left_arm_mount
- add_model:
    name: right_arm
    file: package://iropro_drake/models/baxter/right_arm.urdf
- add_weld:
    parent: baxter::right_arm_mount
    child: right_arm::right_arm_mount
- add_model:
    name: claw
    file: package://iropro_drake/models/baxter/claw.sdf
- add_weld:
    parent: left_arm::left_hand
    child: claw::left_gripper_base
- add_model:
    name: suction
    file: package://iropro_drake/models/baxter/suction.sdf
- add_weld:
    parent: right_arm::right_hand
    child: suction::right_suction_cup
- add_model:
    name: table
    file: package://iropro_drake/models/table/table.sdf
# Table top 0.15 m below the base frame: both arms reach it (reach is worked out by IK
# for every landmark when a problem is made: iropro_drake/workcell/reach.py).
- add_weld:
    parent: world
    child: table::table_top
    X_PC:
      translation: [0.75, 0, 0.78]
robot:
  name: Baxter
  base_frame: baxter::base
  arms:
  - name: left
    model: left_arm
    joints: [left_s0, left_s1, left_e0, left_e1, left_w0, left_w1, left_w2]
    # PD gains per joint (Nm/rad, Nms/rad); torques are clamped to effort limits. The
    # damping is sized for the coupled link inertias (s0 and e0 share ~1.5 kg m^2): at
    # working poses every mode of the held arm has a damping ratio >= 0.8, so a step
    # settles in ~0.6 s without ringing.
    kp: [800.0, 1000.0, 400.0, 400.0, 60.0, 60.0, 30.0]
    kd: [100.0, 100.0, 50.0, 40.0, 6.0, 5.0, 1.0]
    gripper: claw
    hand_frame: left_hand
    wrist_joint: 6
  - name: right
    model: right_arm
    joints: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]
    kp: [800.0, 1000.0, 400.0, 400.0, 60.0, 60.0, 30.0]
    kd: [100.0, 100.0, 50.0, 40.0, 6.0, 5.0, 1.0]
    gripper: suction
    hand_frame: right_hand
    wrist_joint: 6
  # The marked positions each arm reaches with its tool pointing down (the symbolic
  # study's reach; IK-checked by tests/test_workcell_reach.py): the claw misses A.
  reach:
    left: [posb, posc, posm]
    right: [posa, posb, posc, posm]
  grippers:
  # Baxter's electric gripper: one motor moves both fingers (mirrored), so they are
  # coupled; a finger that touches first pushes the object to the centre, not off it.
  - name: claw
    model: claw
    tool_frame: left_gripper
    finger_joints: [left_gripper_l_finger_joint, left_gripper_r_finger_joint]
    closed_opening: 0.035
    finger_travel: 0.0208
    coupled: true
  - name: suction
    model: suction
    tool_frame: right_gripper
# Kinect-like head camera: 640x480, 57 deg horizontal field of view, depth 0.5-4 m; in
# the base frame at (0.189, 0.04, 0.775), pitched 0.876 rad down, looking along +x.
camera:
  name: head
  width: 640
  height: 480
  focal: !FocalLength {x: 589.367, y: 589.367}
  clipping_near: 0.05
  clipping_far: 5.0
  z_near: 0.5
  z_far: 4.0
  X_PB:
    base_frame: baxter::base
    translation: [0.189, 0.04, 0.775]
    rotation: !Rpy {deg: [-140.1911, 0, -90]}
  rgb: true
  depth: true
  label: true
  renderer_class: !RenderEngineVtkParams {}
initial_arm_positions:
  left: [0.6, -0.55, 0.0, 1.3, 0.0, 0.8, 0.0]
  right: [-0.6, -0.55, 0.0, 1.3, 0.0, 0.8, 0.0]
# Where an arm waits between plan steps and after a demonstration, so the head camera sees
# the table: near the table's side, tool pointing down 0.22 m above the top (left: tool at
# (0.6, 0.65, 1.0); right: (0.65, -0.55, 1.0)), and no part of the arm in the camera's
# image even 10 cm nearer the table (tests/test_workcell_sim.py checks the label image). Nearer
# the marked positions than the start, so each step's trips out and back are shorter.
# Elbow up, wrist unflipped: replays keep the configuration they come from when they can
# (teaching/replay.py), so a plan's steps stay in this one.
clear_view_arm_positions:
  left: [-0.145, -0.91, -0.013, 1.448, 0.007, 1.034, -0.942]
  right: [0.34, -0.822, -0.025, 1.494, 0.024, 0.899, 1.091]
initial_claw_opening: 0.07
