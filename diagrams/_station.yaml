# Shared by every robot and scene: simulation settings and the marked positions (scene
# files hold only what differs, usually `objects`; the robot, its camera and the table
# come from diagrams/<robot>/robot.yaml). Loaded with yaml_load_typed into
# iropro_drake.station.scenario.Scenario: this file, then the robot's, then the scene.
# Frames: world W on the floor; the table top at z = 0.78, its centre at (0.75, 0).
simulation_duration: 5.0
plant_config:
  time_step: 0.002
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
# Positions A B C M (landmarks posa posb posc posm); xy in the base (= world) frame.
positions:
- {name: A, xy: [0.656, -0.33], size: 0.05, rgba: [0.85, 0.2, 0.2, 1]}
- {name: B, xy: [0.76, -0.01], size: 0.05, rgba: [0.2, 0.7, 0.2, 1]}
- {name: C, xy: [0.656, 0.25], size: 0.05, rgba: [0.2, 0.3, 0.85, 1]}
- {name: M, xy: [0.656, -0.02], size: 0.05, rgba: [0.9, 0.9, 0.9, 1]}
# Meshcat gets the illustration only, 32 times a simulated second: with Drake's defaults
# (illustration, proximity and inertia, each at 64 Hz) a headless page received ~2800
# websocket messages per simulated second, now ~285 (issue 18: a slow page falls behind).
visualization:
  publish_contacts: false
  enable_alpha_sliders: false
  publish_proximity: false
  publish_inertia: false
  publish_period: 0.03125
