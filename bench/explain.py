"""Explanation speed on the study's domains: ``planning.hints.explain`` wall time.

Cases: each study task's problem with the domain the user had before that task's fix
(what a new user meets, task 2 to 8, with reach), and the issue's three impossible goals
on the final domain (a house on A moved to C, a BASE on a CUBE, a CUBE on a ROOF). For
each: seconds, the first hint's code and group, and the planner calls it took. Prints one
JSON line with the load average (the machine is shared).

    .venv/bin/python bench/explain.py [--repeat N]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

from iropro_drake.planning import planner
from iropro_drake.planning.hints import explain
from iropro_drake.planning.model import lit
from iropro_drake.planning.study import scene_problem, study_planning_domain, study_tasks


def cases():
    tasks = study_tasks()
    for before, task in zip(tasks, tasks[1:], strict=False):
        domain = study_planning_domain(before.domain)
        yield f"task{task.number} before its fix", domain, task.problem
    final = tasks[-1].planning_domain()

    def on(x, y):
        return lit("on", x, y)

    house = {"posa": ("base1", "cube1", "roof1")}
    house_goals = (on("base1", "posc"), on("cube1", "base1"), on("roof1", "cube1"))
    yield "house on A to C", final, scene_problem("house", house, house_goals)
    yield (
        "BASE on CUBE",
        final,
        scene_problem("bc", {"posb": ("base1",), "posc": ("cube1",)}, (on("base1", "cube1"),)),
    )
    yield (
        "CUBE on ROOF",
        final,
        scene_problem("cr", {"posb": ("roof1",), "posc": ("cube1",)}, (on("cube1", "roof1"),)),
    )


def counting_planner_calls():
    calls = []
    solve = planner.solve

    def counted(*args, **kwargs):
        calls.append(1)
        return solve(*args, **kwargs)

    planner.solve = counted
    return calls


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    calls = counting_planner_calls()
    load_before = os.getloadavg()[0]
    rows = []
    for name, domain, problem in cases():
        times = []
        for _ in range(args.repeat):
            calls.clear()
            started = time.perf_counter()
            hints = explain(domain, problem, timeout_s=30)
            times.append(time.perf_counter() - started)
        top = hints[0] if hints else None
        rows.append(
            {
                "case": name,
                "median_s": round(statistics.median(times), 3),
                "max_s": round(max(times), 3),
                "planner_calls": len(calls),
                "top": top.code if top else None,
                "group": top.group if top else None,
            }
        )
    print(
        json.dumps(
            {
                "bench": "explain",
                "machine": f"{platform.machine()} {os.cpu_count()} cores",
                "load_1min_before_after": [round(load_before, 2), round(os.getloadavg()[0], 2)],
                "worst_median_s": max(r["median_s"] for r in rows),
                "worst_max_s": max(r["max_s"] for r in rows),
                "cases": rows,
            }
        )
    )


if __name__ == "__main__":
    main()
