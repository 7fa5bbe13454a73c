"""Teaching: the taught action and everything that makes, edits and replays it.

A *taught action* is what a user teaches by showing the robot once. It is one object,
``taught.TaughtAction``, made of three parts:

- the **model**: the PDDL action (typed parameters, preconditions, add and delete
  effects) inferred from what the camera saw before and after the demonstration;
- the **keyframe program**: the saved end-effector poses, each relative to a landmark
  role (``obj1``, ``pos1``) or the robot, and the gripper steps, for one arm;
- the **parameter -> role map**: which program role each parameter was taught on, so a
  plan step's objects tell the program which landmarks to move relative to.

Plain parts (no Drake): ``taught`` (the TaughtAction), ``library`` (``ActionLibrary``: a
domain of taught actions and the one place they are edited, by the GUI, the CLI and the
study alike), ``demo`` (``DemoRecorder`` and ``taught_action``, the glue from a
demonstration to a TaughtAction; the model itself is inferred by
``planning.inference``), ``program`` (the keyframe program), ``anchoring``
(relative-frame rule, binding, stacking), ``trajectory`` (timing within limits). Drake
parts (arm FK / IK come from ``iropro_drake.station.kinematics``): ``replay`` (program +
binding -> trajectory or a reason) and ``source`` (the keyframe trajectory LeafSystem).
The demonstration itself runs in the workcell (``iropro_drake.workcell``).
"""
