"""Keyframe teaching: demonstrate an action on the simulated Baxter, store it as a keyframe
program relative to landmarks, replay it on other objects and positions.

Plain parts (no Drake): ``program`` (the pydantic model), ``anchoring`` (relative-frame
rule, stacking), ``trajectory`` (timing within limits). Drake parts: ``kinematics`` (IK),
``source`` (the keyframe trajectory LeafSystem), ``demo`` (the demonstration API).
"""
