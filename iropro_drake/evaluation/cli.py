"""``iropro eval``: taught actions tried on many randomized tables, on Ray.

``iropro eval ACTIONS.json [--tasks 8] [--runs N] [--seed S] [--faults nudge,none]
[--sensor ideal|kinect] [--workers K | --address ray://…|auto] [--out DIR]`` writes each
finished run to ``DIR/runs.jsonl`` (rerunning with the same ``--out`` resumes), then
``DIR/report.json`` and ``DIR/report.html``. ``iropro eval --replay DIR RUN_ID`` runs one
again (Meshcat on localhost) and says whether it ended as recorded. Exit codes: 0 done;
1 a replay ended otherwise than recorded; 2 bad input; 130 interrupted (finished runs
kept).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from iropro_drake.errors import UserInputError

CONFIG_FILE = "eval.json"
ACTIONS_COPY = "actions.json"
REPLAY_DIFFERS = 1
INTERRUPTED = 130


def register(subparsers) -> None:
    from iropro_drake.evaluation.tables import ANYWHERE_SHARE, FAULTS, JITTER_M

    p = subparsers.add_parser(
        "eval", help="try taught actions on many randomized tables (Ray); report.html")
    p.add_argument("actions", nargs="?", type=Path, help="taught actions JSON "
                   "(iropro study --save-actions)")
    p.add_argument("--tasks", default="8", help="study tasks to try, comma separated "
                   "(default 8)")
    p.add_argument("--goals", action="append", help="instead of the task's goals, e.g. "
                   "(on cube1 base1); repeat for more (the first task's scene)")
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--faults", default="none", help=f"comma separated from {','.join(FAULTS)}")
    p.add_argument("--anywhere", type=float, default=ANYWHERE_SHARE,
                   help="share of stacks put anywhere on the table, not on a position")
    p.add_argument("--jitter", type=float, default=JITTER_M, help="m off a position's centre")
    p.add_argument("--yaw", type=float, default=20.0, help="largest turn, degrees")
    p.add_argument("--sensor", choices=("ideal", "kinect"), default="ideal",
                   help="the head camera's depth errors: ideal (as rendered) or kinect "
                        "(Kinect v1-like, drawn from each run's seed)")
    p.add_argument("--workers", type=int, help="local worker processes (default: all CPUs)")
    p.add_argument("--address", help="join this Ray cluster (ray://host:10001 or auto)")
    p.add_argument("--out", type=Path, default=Path("eval-out"))
    p.add_argument("--require-loopback", action="store_true",
                   help="refuse unless every Ray node is 127.0.0.1 (tests, benches)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--replay", nargs=2, metavar=("DIR", "RUN_ID"),
                   help="run one recorded run again and compare")
    p.add_argument("--no-meshcat", action="store_true", help="replay without Meshcat")
    p.set_defaults(handler=eval_handler)


def eval_handler(args) -> int:
    if args.replay:
        return replay_handler(Path(args.replay[0]), args.replay[1], meshcat=not args.no_meshcat)
    config, library_json = settings(args)
    return run_evaluation(args, config, library_json)


def settings(args) -> tuple[dict, str]:
    """The evaluation's settings (checked) and the taught actions' text."""
    from iropro_drake.evaluation.tables import FAULTS

    if args.actions is None:
        raise UserInputError("actions: give the taught actions JSON (or --replay DIR RUN_ID)")
    if not args.actions.is_file():
        raise UserInputError(f"actions: {args.actions}: no such file")
    if args.runs < 1:
        raise UserInputError("--runs: must be 1 or more")
    if args.workers is not None and args.workers < 1:
        raise UserInputError("--workers: must be 1 or more")
    if not 0.0 <= args.anywhere <= 1.0:
        raise UserInputError("--anywhere: a share between 0 and 1")
    faults = [f.strip() for f in args.faults.split(",") if f.strip()]
    bad = [f for f in faults if f not in FAULTS]
    if bad or not faults:
        raise UserInputError(f"--faults: {','.join(bad) or 'none given'}: use {','.join(FAULTS)}")
    library_json = args.actions.read_text()
    _check_library(library_json, args.actions)
    config = {"tasks": _tasks(args), "faults": faults, "seed": args.seed,
              "sensor": args.sensor,
              "table": {"anywhere_share": args.anywhere, "jitter_m": args.jitter,
                        "yaw_rad": round(args.yaw * 3.141592653589793 / 180.0, 6)}}
    return config, library_json


def _check_library(text: str, path: Path) -> None:
    from pydantic import ValidationError

    from iropro_drake.errors import invalid
    from iropro_drake.teaching.library import ActionLibrary

    try:
        ActionLibrary.from_json(text)
    except ValidationError as error:
        raise invalid(error, str(path)) from None


def _tasks(args) -> dict:
    from iropro_drake.planning.edits import parse_literal
    from iropro_drake.planning.study import study_tasks

    known = {str(t.number): t for t in study_tasks()}
    wanted = [t.strip() for t in args.tasks.split(",") if t.strip()]
    unknown = [t for t in wanted if t not in known]
    if unknown or not wanted:
        raise UserInputError(f"--tasks: {','.join(unknown) or 'none given'}: use 1..8")
    goals = None
    if args.goals:
        try:
            goals = [parse_literal(g).to_pddl() for g in args.goals]
        except Exception as error:
            raise UserInputError(f"--goals: {error}") from None
    return {t: {"scene": known[t].scene,
                "stacks": {k: list(v) for k, v in sorted(known[t].stacks.items())},
                "goals": goals or list(known[t].goal_texts)} for t in wanted}


def eval_tasks(config: dict) -> dict:
    from iropro_drake.evaluation.engine import EvalTask

    return {name: EvalTask(name, t["scene"], {k: tuple(v) for k, v in t["stacks"].items()},
                           tuple(t["goals"])) for name, t in config["tasks"].items()}


def specs_for(config: dict, runs: int) -> list:
    from iropro_drake.evaluation.tables import make_run

    stacks = {name: t["stacks"] for name, t in config["tasks"].items()}
    return [make_run(config["seed"], i, list(config["tasks"]), config["faults"], stacks,
                     **config["table"]) for i in range(runs)]


def prepare_out(out: Path, config: dict, library_json: str) -> None:
    """A new ``out`` gets the settings and the actions; a used one must hold the same."""
    out.mkdir(parents=True, exist_ok=True)
    saved = out / CONFIG_FILE
    if saved.is_file():
        if json.loads(saved.read_text()) != config:
            raise UserInputError(f"--out: {out} holds an evaluation with other settings "
                                 "(tasks, faults, seed, table); use another --out")
        if (out / ACTIONS_COPY).read_text() != library_json:
            raise UserInputError(f"--out: {out} holds an evaluation of other actions")
        return
    saved.write_text(json.dumps(config, indent=1, sort_keys=True))
    (out / ACTIONS_COPY).write_text(library_json)


def run_evaluation(args, config: dict, library_json: str) -> int:
    from iropro_drake.evaluation.engine import run_on_ray
    from iropro_drake.evaluation.loopback import only_loopback
    from iropro_drake.evaluation.outcomes import RunKind, append_record, load_records
    from iropro_drake.evaluation.progress import ProgressBar
    from iropro_drake.evaluation.report import write_report

    out = args.out
    prepare_out(out, config, library_json)
    specs = specs_for(config, args.runs)
    records = load_records(out)
    todo = [s for s in specs if s.run_id not in records]
    bar = ProgressBar(len(specs), enabled=not args.no_progress)
    started, trips = time.perf_counter(), []

    def on_record(record: dict, round_trip: float) -> None:
        append_record(out, record)
        records[record["run_id"]] = record
        trips.append(round_trip - record.get("wall_seconds", 0.0))
        done = [records[s.run_id] for s in specs if s.run_id in records]
        bar.show(len(done), sum(r["kind"] == RunKind.GOAL_SEEN for r in done),
                 time.perf_counter() - started)

    def check_nodes(nodes: list[str]) -> None:
        if args.require_loopback and not only_loopback(nodes):
            raise UserInputError(f"--require-loopback: Ray registered {', '.join(nodes)}, "
                                 "not only 127.0.0.1 (run inside unshare --net)")

    cluster, code = None, 0
    try:
        if todo:
            cluster = run_on_ray(todo, library_json=library_json, tasks=eval_tasks(config),
                                 out=out, workers=args.workers, address=args.address,
                                 on_record=on_record, check_nodes=check_nodes,
                                 sensor=config["sensor"])
    except KeyboardInterrupt:
        code = INTERRUPTED
    finished = [records[s.run_id] for s in specs if s.run_id in records]
    extra = {"seed": config["seed"], "sensor": config["sensor"], "planned_runs": len(specs),
             "resumed_runs": len(specs) - len(todo), "interrupted": code == INTERRUPTED,
             "elapsed_seconds": round(time.perf_counter() - started, 2),
             "ray": _ray_figures(cluster, trips, len(todo))}
    summary = write_report(out, finished, extra)
    print(f"{summary['goal_seen']} of {summary['runs']} runs reached the goal "
          f"({(summary['success_rate'] or 0):.0%}, 95 % CI {summary['ci95'][0]:.0%}–"
          f"{summary['ci95'][1]:.0%}); wrote {out / 'report.html'}")
    return code


def _ray_figures(cluster, trips: list[float], launched: int) -> dict:
    if cluster is None:
        return {"nodes": [], "workers": 0, "runs_this_time": 0}
    return {"nodes": cluster.nodes, "workers": cluster.workers,
            "start_seconds": round(cluster.start_seconds, 2), "runs_this_time": launched,
            "overhead_per_run_seconds": round(sum(trips) / len(trips), 4) if trips else None}


def replay_handler(out: Path, run: str, *, meshcat: bool) -> int:
    """Run ``run`` of the evaluation in ``out`` again, in this process."""
    from iropro_drake.evaluation.outcomes import load_records
    from iropro_drake.evaluation.runner import run_once
    from iropro_drake.teaching.library import ActionLibrary
    from iropro_drake.workcell.workcell import Workcell

    if not (out / CONFIG_FILE).is_file():
        raise UserInputError(f"--replay: {out} holds no evaluation ({CONFIG_FILE} missing)")
    recorded = load_records(out).get(run)
    if recorded is None:
        raise UserInputError(f"--replay: {out} has no finished run {run!r}")
    config = json.loads((out / CONFIG_FILE).read_text())
    index = int(run.removeprefix("run"))
    spec = specs_for(config, index + 1)[index]
    if spec.as_dict()["placements"] != recorded["placements"]:
        raise UserInputError(f"--replay: {run}'s table does not follow from its seed "
                             "(written by another version?)")
    task = eval_tasks(config)[spec.task]
    view = _meshcat() if meshcat else None
    workcell = Workcell(task.scene, meshcat=view, sensor=config.get("sensor", "ideal"))
    library = ActionLibrary.from_json((out / ACTIONS_COPY).read_text())
    again = run_once(workcell, library, spec, task, None)
    same = again["kind"] == recorded["kind"] and again["plan"] == recorded["plan"]
    print(json.dumps({"run_id": run, "seed": spec.seed, "recorded": recorded["kind"],
                      "replayed": again["kind"], "same": same, "reason": again["reason"],
                      "plan": again["plan"]}))
    return 0 if same else REPLAY_DIFFERS


def _meshcat():
    from pydrake.geometry import Meshcat, MeshcatParams

    view = Meshcat(MeshcatParams(host="localhost"))
    print(f"Meshcat: {view.web_url()}", file=sys.stderr)
    return view



