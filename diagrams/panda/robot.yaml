# A Franka Panda at the table (the Franka hand, a two-finger parallel gripper: a claw):
# loaded on top of diagrams/_station.yaml, under every scene, by
# load_scenario(scene, robot="panda"). Models from example-robot-data (models/panda/).
# Frames: world W on the floor; the arm's base panda::panda_link0 on a stand as high as
# the table top, 0.14 m behind the table's near edge: W + (0.31, 0, 0.78). The marked
# positions (diagrams/_station.yaml) stay where they are for Baxter: 0.36-0.49 m from the
# base, well inside the Panda's reach with the hand pointing down.
description: "Franka Panda at the table"
directives:
- add_model:
    name: pedestal
    file: package://iropro_drake/models/panda/pedestal.sdf
- add_weld:
    parent: world
    child: pedestal::pedestal_top
    X_PC:
      translation: [0.31, 0, 0.78]
- add_model:
    name: panda
    file: package://iropro_drake/models/panda/panda_arm.urdf
- add_weld:
    parent: pedestal::pedestal_top
    child: panda::panda_link0
- add_model:
    name: hand
    file: package://iropro_drake/models/panda/franka_hand.sdf
# As in the package's URDF: the hand sits on the flange turned -45 degrees about z.
- add_weld:
    parent: panda::panda_link8
    child: hand::panda_hand
    X_PC:
      rotation: !Rpy {deg: [0, 0, -45]}
- add_model:
    name: table
    file: package://iropro_drake/models/table/table.sdf
- add_weld:
    parent: world
    child: table::table_top
    X_PC:
      translation: [0.75, 0, 0.78]
robot:
  name: the Panda
  base_frame: pedestal::pedestal_top
  arms:
  - name: main
    model: panda
    joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5,
             panda_joint6, panda_joint7]
    # PD gains per joint (Nm/rad, Nms/rad), torques clamped to the effort limits (87 Nm
    # on joints 1-4, 12 Nm on 5-7); damping near critical for the Panda's link inertias.
    kp: [600.0, 600.0, 500.0, 500.0, 80.0, 80.0, 30.0]
    kd: [60.0, 60.0, 40.0, 40.0, 6.0, 5.0, 1.5]
    gripper: claw
    hand_frame: panda_link8
    wrist_joint: 6
  # The marked positions the arm reaches with the hand pointing down (the symbolic
  # study's reach; IK-checked by tests/test_station_panda.py): all four.
  reach:
    main: [posa, posb, posc, posm]
  grippers:
  # The Franka hand: one motor drives both fingers (coupled), 0-0.04 m each (80 mm stroke),
  # 70 N continuous grasping force; friction grasp on the rubber finger tips.
  - name: claw
    model: hand
    tool_frame: hand_tool
    finger_joints: [panda_finger_joint1, panda_finger_joint2]
    closed_opening: 0.0
    finger_travel: 0.04
    coupled: true
# An RGB-D camera (Kinect-like: 640x480, 57 deg horizontal field of view, depth 0.5-4 m) on
# the stand's pole, over the arm's shoulder: the same view of the table as Baxter's head
# camera, at world (0.189, 0.04, 1.705), pitched 0.876 rad down, looking along +x.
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
    base_frame: world
    translation: [0.189, 0.04, 1.705]
    rotation: !Rpy {deg: [-140.1911, 0, -90]}
  rgb: true
  depth: true
  label: true
  renderer_class: !RenderEngineVtkParams {}
# The arm starts where it waits (below): out of the camera's view, so the first look at the
# table sees every block.
initial_arm_positions:
  main: [0.164, -1.099, -1.388, -2.391, -1.116, 1.794, -1.378]
# Where the arm waits between plan steps and after a demonstration, so the camera sees the
# table: the hand pointing down at (0.40, -0.45, 1.0), beside the stand and clear of the
# camera's image (no arm or hand pixel in its label image, also 10 cm lower).
clear_view_arm_positions:
  main: [0.164, -1.099, -1.388, -2.391, -1.116, 1.794, -1.378]
# The arm at work: the hand pointing down 12 cm above the table's middle (0.70, -0.02), elbow
# up, wrist mid-range. The waiting pose above hides the arm from the camera only with the
# upper arm leaning back and the forearm turned out (another IK branch than the table's), so
# IK seeded from it alone carried that branch to the table: to a wrist at its limit and a
# flip on the way down (a 6.8 s descent of 10 cm). Seeded from here too, the quickest
# solution to reach is the table's.
working_arm_positions:
  main: [-0.025, -0.052, -0.026, -2.757, -0.005, 2.703, -0.832]
initial_claw_opening: 0.07
