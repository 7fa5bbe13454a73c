"""The station: Baxter at the table as one Drake diagram (see ``station.station``).

Modules: ``scenario`` (scene files and plain read-outs), ``station`` (``make_station``,
the port contract), ``drivers`` (arms, claw, suction), ``kinematics`` (one arm's FK, IK,
differential IK, Cartesian lines; teaching uses it too), ``scripted`` (drive it by
script), ``snapshot`` (images + ground truth), ``cli`` (subcommands).
"""
