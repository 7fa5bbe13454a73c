"""Workcell subcommands: teach, replay, solve and study, all in one simulated workcell.

Exit codes: 0 done and seen done; 2 bad input; otherwise the code of the outcome's
failure kind (``workcell.states.EXIT_CODES``: 3 no plan, 6 execution failed, the reason on
stderr, 7 a pose or landmark out of the arm's reach). Drake is imported inside the
handlers so that ``iropro --help`` stays fast.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from iropro_drake.errors import UserInputError, invalid
from iropro_drake.robots import ARMS, add_robot_argument, gripper_of_arm
from iropro_drake.workcell.states import EXECUTION_FAILED_EXIT, exit_code


def register(subparsers) -> None:
    teach = subparsers.add_parser(
        "teach", help="scripted demonstration: move one block onto a landmark; write the "
        "taught action (model + keyframes) as JSON")
    teach.add_argument("scene", help="scene name (task1) or YAML file")
    teach.add_argument("--arm", choices=ARMS,
                       help="the robot's arm that shows it: " + _arm_help()
                       + " (with --refine: the action's)")
    teach.add_argument("--block", required=True, help="block as the camera names it, e.g. base1")
    teach.add_argument("--goal", required=True, help="where to put it: A, B, C, M or a landmark")
    teach.add_argument("--name", default="move", help="action name (default move)")
    teach.add_argument("--out", type=Path, required=True, help="taught action JSON file")
    teach.add_argument("--refine", type=Path, metavar="ACTION.json",
                       help="show this taught action once more: it is refined by the new "
                       "demonstration (matched by role) and written to --out")
    add_robot_argument(teach)
    teach.set_defaults(handler=teach_handler)

    replay = subparsers.add_parser(
        "replay", help="run a taught action on a scene; done only when the camera sees it")
    replay.add_argument("action", type=Path, help="taught action JSON (from iropro teach)")
    replay.add_argument("scene", help="scene name (task1) or YAML file")
    replay.add_argument("--bind", action="append", default=[], metavar="PARAM=LANDMARK",
                        help="bind a parameter to a landmark the camera sees (e.g. to=posm); "
                        "unbound parameters take the landmark they were taught on")
    replay.add_argument("--json", action="store_true", help="print one JSON line")
    add_robot_argument(replay)
    replay.set_defaults(handler=replay_handler)

    solve = subparsers.add_parser(
        "solve", help="perceive a scene, plan to the goal, execute and verify each step")
    solve.add_argument("scene", help="scene name (task8) or YAML file")
    solve.add_argument("--actions", type=Path, required=True,
                       help="taught actions JSON (iropro study --save-actions)")
    goal = solve.add_mutually_exclusive_group(required=True)
    goal.add_argument("--goal", action="append",
                      help="a goal such as (on cube1 base1); repeat for more")
    goal.add_argument("--goal-scene", metavar="GOAL.yaml",
                      help="a scene file of the end arrangement (or a scene name): the "
                      "blocks are set so by hand, perceived, and the on relations that "
                      "changed become the goal; then the table goes back to the start")
    solve.add_argument("--all-on", action="store_true",
                       help="with --goal-scene: every on relation shown, not only the changed")
    solve.add_argument("--max-replans", type=int, default=3)
    solve.add_argument("--json", action="store_true", help="print one JSON line at the end")
    add_robot_argument(solve)
    solve.set_defaults(handler=solve_handler)

    study = subparsers.add_parser(
        "study", help="run the user study's tasks end to end (teach, edit, plan, execute)")
    study.add_argument("task", nargs="?", default="all", help="1..8, hanoi or all (default)")
    study.add_argument("--json", action="store_true", help="one JSON line per task")
    study.add_argument("--save-actions", type=Path, help="write the taught actions here")
    add_robot_argument(study)
    study.set_defaults(handler=study_handler)


def _arm_help() -> str:
    return ", ".join(f"{arm} = {gripper}" for arm, gripper in gripper_of_arm().items())


def _writable(path: Path) -> Path:
    if not path.parent.is_dir():
        raise UserInputError(f"--out: {path.parent} is not a directory")
    return path


def _goal_landmark(text: str) -> str:
    lowered = text.strip().lower()
    return f"pos{lowered}" if len(lowered) == 1 else lowered


def teach_handler(args) -> int:
    out = _writable(args.out)
    if args.refine is not None:
        return refine_handler(args, out)
    if args.arm is None:
        raise UserInputError(f"--arm: say which arm shows it ({_arm_help()})")
    from iropro_drake.workcell.scripted import demonstrate_pick_and_place
    from iropro_drake.workcell.workcell import Workcell

    workcell = Workcell(args.scene, robot=args.robot)
    taught = demonstrate_pick_and_place(workcell, args.arm, args.block,
                                        _goal_landmark(args.goal), name=args.name)
    out.write_text(taught.to_json())
    print(f"taught {taught.signature()} with the {taught.arm} arm: "
          f"{len(taught.program.steps)} steps; pre {' '.join(taught.model.preconditions)}; "
          f"wrote {out}")
    return 0


def refine_handler(args, out: Path) -> int:
    """``iropro teach --refine``: the action shown once more, refined, written to --out;
    the changes (and questions about hand edits) on stdout."""
    from iropro_drake.teaching.library import ActionLibrary
    from iropro_drake.teaching.refine import check_same_arm
    from iropro_drake.teaching.taught import TaughtAction
    from iropro_drake.workcell.scripted import show_again
    from iropro_drake.workcell.workcell import Workcell

    taught = _load(args.refine, TaughtAction, "taught action")
    if args.arm is not None:  # say so before the long demonstration
        check_same_arm(taught, args.arm, args.block)
    workcell = Workcell(args.scene, robot=args.robot)
    library, refinement = show_again(workcell, ActionLibrary(actions=(taught,)),
                                     taught.name, args.block, _goal_landmark(args.goal),
                                     arm=args.arm)
    refined = library.action(taught.name)
    out.write_text(refined.to_json())
    for line in refinement.changes:
        print(line)
    for question in refinement.questions:
        print(f"question: {question.text}")
    print(f"refined {refined.signature()} from {len(refined.demonstrations)} "
          f"demonstrations; wrote {out}")
    return 0


def _load(path: Path, model, what: str):
    from pydantic import ValidationError

    if not path.is_file():
        raise UserInputError(f"{path}: no such {what} file")
    try:
        return model.from_json(path.read_text())
    except ValidationError as error:
        raise invalid(error, str(path)) from None


def parse_binding(pairs: list[str]) -> dict[str, str]:
    binding = {}
    for pair in pairs:
        parameter, sep, landmark = pair.partition("=")
        if not sep or not parameter.strip() or not landmark.strip():
            raise UserInputError(f"--bind: {pair!r}: write PARAM=LANDMARK, e.g. to=posm")
        binding[parameter.strip().lower()] = _goal_landmark(landmark)
    return binding


def replay_handler(args) -> int:
    from iropro_drake.teaching.library import ActionLibrary
    from iropro_drake.teaching.taught import TaughtAction
    from iropro_drake.workcell.workcell import Workcell

    action = _load(args.action, TaughtAction, "taught action")
    binding = parse_binding(args.bind)
    workcell = Workcell(args.scene, robot=args.robot)
    outcome = workcell.replay(ActionLibrary(actions=(action,)), action.name, binding)
    if args.json:
        print(json.dumps(_outcome_json(outcome)))
    else:
        print(f"{outcome.status}: {' '.join(outcome.steps)}"
              + (f" ({outcome.reason})" if outcome.reason else ""))
        for text in outcome.collateral:
            print(f"also changed: {text}")
    return exit_code(outcome.failure)


def solve_handler(args) -> int:
    from iropro_drake.station.scenario import load_scenario
    from iropro_drake.teaching.library import ActionLibrary
    from iropro_drake.workcell.stock import resolve_scene
    from iropro_drake.workcell.workcell import Workcell

    library = _load(args.actions, ActionLibrary, "actions")
    if args.max_replans < 0:
        raise UserInputError("--max-replans: must be 0 or more")
    if args.all_on and not args.goal_scene:
        raise UserInputError("--all-on: only with --goal-scene")
    if args.goal_scene:
        # a bad file says so before simulating
        load_scenario(resolve_scene(args.goal_scene), args.robot)
    workcell = Workcell(args.scene, robot=args.robot, max_replans=args.max_replans)
    if args.goal_scene:
        args.goal = list(_shown_goal(workcell, args.goal_scene, args.all_on, args.json))
    if not args.json:
        workcell.subscribe(lambda event: print(f"{event.time:7.2f}  {event.text}", flush=True)
                           if event.kind not in ("perceived", "world_changed") else None)
    result = workcell.plan(library, args.goal)
    if not result.ok:
        print(f"iropro solve: no plan: {result.reason} (see iropro explain for more)",
              file=sys.stderr)
        if args.json:
            print(json.dumps({"status": "unsolvable", "reason": result.reason}))
        return exit_code(result.failure)
    outcome = workcell.execute(library, result.steps, args.goal)
    if args.json:
        print(json.dumps({**_outcome_json(outcome), "goals": list(args.goal),
                          "plan": [s.to_pddl() for s in result.steps]}))
    if not outcome.ok:
        print(f"iropro solve: {outcome.status}: {outcome.reason}", file=sys.stderr)
    return exit_code(outcome.failure)


def _shown_goal(workcell, goal_scene: str, all_on: bool, quiet: bool) -> tuple[str, ...]:
    """The goal rows a goal scene shows (set by hand, perceived, table put back)."""
    workcell.start_showing_goal()
    try:
        workcell.arrange(goal_scene)
        shown = workcell.use_as_goal(all_on=all_on)
    finally:
        workcell.cancel_showing_goal()
    if not quiet:
        print("goal shown: " + "; ".join(shown.words()), flush=True)
    return shown.texts()


def study_handler(args) -> int:
    from iropro_drake.workcell.study_session import TASK_IDS, run_study
    from iropro_drake.workcell.workcell import Workcell

    wanted = TASK_IDS if args.task == "all" else (args.task.lower(),)
    if any(t not in TASK_IDS for t in wanted):
        raise UserInputError(f"task: {args.task!r} is not one of {', '.join(TASK_IDS)} or all")
    if args.save_actions is not None:
        _writable(args.save_actions)
    started = time.perf_counter()

    def show(result):
        if args.json:
            print(json.dumps(result.as_dict()), flush=True)
            return
        seconds = sum(result.seconds.values())
        verdict = "ok" if result.ok else f"FAILED: {result.reason}"
        print(f"task {result.task:>5}  {result.title:<32} {' '.join(result.plan) or '-'}  "
              f"{seconds:5.1f} s  {verdict}", flush=True)

    results, library = run_study(Workcell("task1", robot=args.robot), wanted, on_result=show)
    if args.save_actions is not None:
        args.save_actions.write_text(library.to_json())
    if not args.json:
        passed = sum(r.ok for r in results)
        print(f"{passed} of {len(results)} tasks done in {time.perf_counter() - started:.0f} s")
    return 0 if all(r.ok for r in results) else EXECUTION_FAILED_EXIT


def _outcome_json(outcome) -> dict:
    return {"status": outcome.status, "ok": outcome.ok, "reason": outcome.reason,
            "failure": outcome.failure,
            "steps": list(outcome.steps), "replans": outcome.replans,
            "collateral": list(outcome.collateral),
            "sim_seconds": round(outcome.sim_seconds, 2),
            "wall_seconds": round(outcome.wall_seconds, 2),
            "events": [e.as_dict() for e in outcome.events]}

