"""Teaching subcommands: ``iropro teach`` (a scripted demo) and ``iropro replay``.

Drake is imported inside the handlers so that ``iropro --help`` stays fast.
"""

from __future__ import annotations

import json
from pathlib import Path

from iropro_drake.errors import UserInputError


def register(subparsers) -> None:
    teach = subparsers.add_parser(
        "teach", help="scripted demo: move one block to a position; write the program JSON"
    )
    teach.add_argument("scene", type=Path)
    teach.add_argument("--arm", choices=("left", "right"), required=True,
                       help="left = claw, right = suction")
    teach.add_argument("--block", required=True, help="scene object name, e.g. cube1")
    teach.add_argument("--goal", required=True, help="position: A, B, C, M (or posb)")
    teach.add_argument("--out", type=Path, required=True, help="program JSON file")
    teach.set_defaults(handler=teach_handler)

    replay = subparsers.add_parser("replay", help="run a program on a scene headless")
    replay.add_argument("program", type=Path)
    replay.add_argument("scene", type=Path)
    replay.add_argument("--bind", action="append", default=[], metavar="TAUGHT=NOW",
                        help="bind the role taught on landmark TAUGHT to landmark NOW "
                        "(e.g. posb=posm); other roles bind to landmarks of the same name")
    replay.add_argument("--json", action="store_true", help="print one JSON line")
    replay.set_defaults(handler=replay_handler)


def teach_handler(args) -> int:
    from iropro_drake.station.scenario import load_scenario
    from iropro_drake.teaching.demo import Demonstration
    from iropro_drake.teaching.rig import position_landmark
    from iropro_drake.teaching.scripted import teach_pick_and_place

    scenario = load_scenario(args.scene)
    if args.block not in {o.name for o in scenario.objects}:
        raise UserInputError(f"--block: no object {args.block!r} in {args.scene}")
    try:
        goal = position_landmark(scenario, args.goal)
    except KeyError:
        raise UserInputError(f"--goal: no position {args.goal!r} in {args.scene}") from None
    program = teach_pick_and_place(Demonstration(scenario), args.arm, args.block, goal)
    args.out.write_text(program.to_json())
    print(f"wrote {args.out}: {len(program.steps)} steps, roles "
          + ", ".join(f"{r.name}={r.taught_on}" for r in program.roles))
    return 0


def load_program(path: Path):
    from pydantic import ValidationError

    from iropro_drake.teaching.program import Program

    if not path.is_file():
        raise UserInputError(f"{path}: no such program file")
    try:
        return Program.from_json(path.read_text())
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(file)"
        raise UserInputError(f"{path}: {where}: {first['msg']}") from None


def parse_renames(pairs: list[str]) -> dict[str, str]:
    renames = {}
    for pair in pairs:
        taught, sep, now = pair.partition("=")
        if not sep or not taught or not now:
            raise UserInputError(f"--bind: {pair!r} is not TAUGHT=NOW")
        renames[taught] = now
    return renames


def replay_handler(args) -> int:
    from iropro_drake.station.scenario import load_scenario
    from iropro_drake.teaching.anchoring import bind_by_name
    from iropro_drake.teaching.rig import ReplayRig

    program = load_program(args.program)
    renames = parse_renames(args.bind)
    rig = ReplayRig(load_scenario(args.scene))
    landmarks = rig.landmarks()
    binding = bind_by_name(program, landmarks, renames)
    result = rig.run(program, binding)
    objects = {lm.name: [round(v, 4) for v in lm.pose.xyz]
               for lm in rig.landmarks() if lm.type != "position"}
    summary = {"status": result.status, "sim_time": round(result.sim_seconds, 3),
               "wall_time": round(result.wall_seconds, 3), "objects": objects}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{result.status} after {summary['sim_time']} s simulated "
              f"({summary['wall_time']} s wall)")
        for name, xyz in objects.items():
            print(f"  {name}: {xyz}")
    return 0 if result.done else 1
