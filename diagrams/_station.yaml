# Shared by every scene (scene files hold only what differs, usually `objects`).
# Loaded with yaml_load_typed into iropro_drake.station.scenario.Scenario.
# Frames: world W on the floor; baxter::base = W + (0, 0, 0.93); base-frame xy = world xy.
description: "Baxter at the table"
simulation_duration: 5.0
plant_config:
  time_step: 0.002
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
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
# Positions A B C M (landmarks posa posb posc posm); xy in the base (= world) frame.
positions:
- {name: A, xy: [0.656, -0.33], size: 0.05, rgba: [0.85, 0.2, 0.2, 1]}
- {name: B, xy: [0.76, -0.01], size: 0.05, rgba: [0.2, 0.7, 0.2, 1]}
- {name: C, xy: [0.656, 0.25], size: 0.05, rgba: [0.2, 0.3, 0.85, 1]}
- {name: M, xy: [0.656, -0.02], size: 0.05, rgba: [0.9, 0.9, 0.9, 1]}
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
# Meshcat gets the illustration only, 32 times a simulated second: with Drake's defaults
# (illustration, proximity and inertia, each at 64 Hz) a headless page received ~2800
# websocket messages per simulated second, now ~285 (issue 18: a slow page falls behind).
visualization:
  publish_contacts: false
  enable_alpha_sliders: false
  publish_proximity: false
  publish_inertia: false
  publish_period: 0.03125
