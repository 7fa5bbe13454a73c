"""Keyframe teaching: programs stored relative to landmarks, replayed as trajectories.

Plain parts (no Drake): ``program`` (the pydantic model), ``anchoring`` (relative-frame
rule, binding, stacking), ``trajectory`` (timing within limits). Drake parts (arm FK / IK
come from ``iropro_drake.station.kinematics``): ``replay`` (program + binding ->
trajectory or a reason) and ``source`` (the keyframe trajectory LeafSystem). The
demonstration itself runs in the workcell (``iropro_drake.workcell``).
"""
