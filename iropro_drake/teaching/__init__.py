"""Keyframe teaching: demonstrate an action on the simulated Baxter, store it as a keyframe
program relative to landmarks, replay it on other objects and positions.

Plain parts (no Drake): ``program`` (the pydantic model), ``anchoring`` (relative-frame
rule, binding, stacking), ``trajectory`` (timing within limits). Drake parts (arm FK / IK
come from ``iropro_drake.station.kinematics``): ``replay`` (program + binding ->
trajectory or a reason), ``source`` (the keyframe trajectory LeafSystem), ``rig``
(station + sources), ``demo`` (the demonstration API), ``scripted`` (scripted demos),
``cli``.
"""
