"""The station: Baxter at the table as one Drake diagram (see ``station.station``).

Modules: ``scenario`` (scene files and plain read-outs), ``station`` (``make_station``,
the port contract), ``drivers`` (arms, claw, suction), ``ik`` (tool IK), ``scripted``
(drive it by script), ``snapshot`` (images + ground truth), ``cli`` (subcommands).
"""
