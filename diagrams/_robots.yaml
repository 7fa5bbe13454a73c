# The robot a scene is loaded with when none is named (`--robot`): a folder here holding
# robot.yaml. Every robot's arm names mean the same gripper (an arm `left` carries the
# claw on every robot that has one), since taught actions name their arm.
default: baxter
