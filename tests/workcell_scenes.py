"""Worlds as a camera would report them, written by hand, and a demonstration recorded
on them (task 1's: the suction arm moves base1 from C onto B). Shared by the workcell's
tests that need no simulation."""

from __future__ import annotations

import numpy as np

from iropro_drake.planning.study import scene, static_facts
from iropro_drake.teaching.demo import DemoRecorder
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.world import Landmark, Pose, WorldState

TABLE_Z = 0.78
POSITIONS = {"posa": (0.656, -0.33), "posb": (0.76, -0.01), "posc": (0.656, 0.25),
             "posm": (0.656, -0.02)}
Q = np.zeros(7)


def position(name: str) -> Landmark:
    x, y = POSITIONS[name]
    return Landmark(name=name, type="position", pose=Pose(xyz=(x, y, TABLE_Z)),
                    dims=(0.05, 0.05, 0.001))


def base_on(name: str, where: str, bottom: float = TABLE_Z) -> Landmark:
    x, y = POSITIONS[where]
    return Landmark(name=name, type="base", pose=Pose(xyz=(x, y, bottom + 0.02)),
                    dims=(0.04, 0.11, 0.04))


def world(stacks: dict[str, tuple[str, ...]], blocks: list[Landmark]) -> WorldState:
    names = sorted(b.name for b in blocks)
    atoms = scene(stacks) | static_facts(names)
    return WorldState(landmarks=(*(position(p) for p in POSITIONS), *blocks),
                      atoms=tuple(sorted(atoms, key=lambda a: (a.predicate, a.args))))


def down(x, y, z) -> Pose:
    return Pose.from_xyz_rpy((x, y, z), (np.pi, 0.0, 0.0))


def teach_move() -> TaughtAction:
    """The suction arm shown moving base1 from C onto B (task 1's demonstration)."""
    before = world({"posc": ("base1",)}, [base_on("base1", "posc")])
    after = world({"posb": ("base1",)}, [base_on("base1", "posb")])
    demo = DemoRecorder(arm="right", name="Move", before=before)
    cx, cy = POSITIONS["posc"]
    bx, by = POSITIONS["posb"]
    top = TABLE_Z + 0.04
    for xyz, grip in (((cx, cy, top + 0.1), None), ((cx, cy, top), "on"),
                      ((cx, cy, top + 0.1), None), ((bx, by, top + 0.1), None),
                      ((bx, by, top + 0.003), "off"), ((bx, by, top + 0.1), None)):
        demo.add_keyframe(down(*xyz), Q)
        if grip:
            demo.add_gripper(grip)
    return demo.finish(after)
