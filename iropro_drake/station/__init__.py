"""The station: the scenario's robot at the table as one Drake diagram (see ``station.station``).

Modules: ``scenario`` (scene files and plain read-outs; block sizes come from
``iropro_drake.knowledge.blocks``), ``station`` (``make_station``, the
port contract), ``drivers`` (arms, claw, suction), ``kinematics`` (one arm's FK, IK,
Cartesian lines; teaching and the workcell use it too), ``snapshot``
(images + ground truth), ``cli`` (subcommands). Arms are moved by the workcell's
trajectory source (``iropro_drake.workcell``).
"""
