"""Runs spread over Ray: one actor per worker, each keeping its own Workcell.

Drake objects do not pickle, so each actor builds its Workcell once and resets the
scene per run; each run is one actor task (``EvalWorker.run``), given to whichever actor
is free. Local by default (``workers`` processes on this machine, a Ray instance in a
temp dir of its own, no dashboard); ``address`` joins a running cluster unchanged.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from iropro_drake.errors import UserInputError
from iropro_drake.evaluation.outcomes import RunKind
from iropro_drake.evaluation.tables import RunSpec

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class EvalTask:
    """What a run tries: a scene, its stacks (position -> blocks bottom up), goals."""

    name: str
    scene: str
    stacks: Mapping[str, tuple[str, ...]]
    goal_texts: tuple[str, ...]


class EvalWorker:
    """One worker: a Workcell built once, the taught actions, runs one at a time."""

    def __init__(self, library_json: str, tasks: Mapping[str, EvalTask], out: str | None,
                 sensor: str = "ideal"):
        from iropro_drake.teaching.library import ActionLibrary

        self.tasks = dict(tasks)
        self.library = ActionLibrary.from_json(library_json)
        self.out = Path(out) if out else None
        self.sensor = sensor
        self.workcell = self._new_workcell()

    def _new_workcell(self):
        from iropro_drake.workcell.workcell import Workcell

        return Workcell(next(iter(self.tasks.values())).scene, sensor=self.sensor)

    def ready(self) -> bool:
        return True

    def run(self, spec: RunSpec) -> dict:
        from iropro_drake.evaluation.runner import run_once

        started = time.perf_counter()
        try:
            record = run_once(self.workcell, self.library, spec, self.tasks[spec.task],
                              self.out)
        except Exception as error:  # a broken run is recorded, the evaluation goes on
            log.exception("run %s broke", spec.run_id)
            record = {**spec.as_dict(), "kind": str(RunKind.ERROR),
                      "reason": f"{type(error).__name__}: {error}",
                      "wall_seconds": round(time.perf_counter() - started, 3)}
            # What broke may have left the Workcell mid-execution (it then refuses every
            # later table): the next run gets a new one.
            self.workcell = self._new_workcell()
        return record


@dataclass
class Cluster:
    """What the evaluation ran on: node addresses, workers, time to start them."""

    nodes: list[str]
    workers: int
    start_seconds: float


def start_ray(*, workers: int | None, address: str | None):
    """Ray, local (own temp dir) or joined at ``address``; (temp dir or None)."""
    try:
        import ray
    except ModuleNotFoundError:
        raise UserInputError("eval: needs Ray: pip install 'iropro-drake[eval]'") from None

    if address:
        ray.init(address=address, log_to_driver=False)
        return None
    temp = tempfile.mkdtemp(prefix="iropro-ray-")
    ray.init(num_cpus=workers, include_dashboard=False, _temp_dir=temp, log_to_driver=False)
    return temp


def node_addresses() -> list[str]:
    import ray

    return sorted({n["NodeManagerAddress"] for n in ray.nodes() if n.get("Alive")})


def run_on_ray(specs: Sequence[RunSpec], *, library_json: str, tasks: Mapping[str, EvalTask],
               out: Path, workers: int | None, address: str | None,
               on_record: Callable[[dict, float], None],
               check_nodes: Callable[[list[str]], None] | None = None,
               sensor: str = "ideal") -> Cluster:
    """Run ``specs`` on Ray (the camera's errors: ``sensor``); ``on_record(record,
    round_trip_s)`` as each finishes (an interrupt stops the rest; what finished was
    already handed over)."""
    started = time.perf_counter()
    temp = start_ray(workers=workers, address=address)
    import ray

    try:
        nodes = node_addresses()
        if check_nodes is not None:
            check_nodes(nodes)
        count = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        count = max(1, min(count, len(specs)))
        actor = ray.remote(num_cpus=1)(EvalWorker)
        actors = [actor.remote(library_json, dict(tasks), str(out), sensor)
                  for _ in range(count)]
        ray.get([a.ready.remote() for a in actors])
        cluster = Cluster(nodes, count, time.perf_counter() - started)
        _dispatch(actors, list(specs), on_record)
        return cluster
    finally:
        ray.shutdown()
        if temp:
            shutil.rmtree(temp, ignore_errors=True)


def _dispatch(actors, specs: list[RunSpec], on_record) -> None:
    """One run in flight per actor; the next goes to whichever actor finishes first."""
    import ray

    waiting = list(reversed(specs))
    flying: dict = {}

    def give(actor) -> None:
        if waiting:
            flying[actor.run.remote(waiting.pop())] = (actor, time.perf_counter())

    for actor in actors:
        give(actor)
    while flying:
        done, _ = ray.wait(list(flying), num_returns=1)
        actor, sent = flying.pop(done[0])
        record = ray.get(done[0])
        on_record(record, time.perf_counter() - sent)
        give(actor)
