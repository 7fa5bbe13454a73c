"""Planning speed: our API against Fast Downward's own command line on the same files.

For Hanoi 3-8, house building with 3/6/10/15 objects and the eight study tasks: wall time
of ``solve()`` (model in memory; ``own_s`` is the part spent outside the planner
subprocess), of reading the files and solving, and of the bare ``fast-downward.py``
command line with the same search, plus plan lengths. Also compares
optimal search configurations, and measures how long a time-out really takes
(``solve`` with a 1 s bound, ``iropro plan --timeout 2`` and ``iropro explain --timeout 5``
on house-15, as whole processes): the tests assert only the outcome; and problems with
reach (conditional effects, compiled away for astar(ipdb())) against the same without.
Prints one JSON line.

    .venv/bin/python bench/planning.py [--repeat N] [--only timeouts|reach]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from iropro_drake.paths import PLANNERS_DIR, PROJECT_ROOT
from iropro_drake.planning.benchmarks import HANOI_DISCS, HOUSE_OBJECTS
from iropro_drake.planning.pddl_io import read_domain, read_problem
from iropro_drake.planning.planner import (
    FAST_SEARCH,
    OPTIMAL_SEARCH,
    Solved,
    fast_downward_driver,
    solve,
)
from iropro_drake.planning.reach import reach_facts, with_reach
from iropro_drake.robots import robot

OPTIMAL_CONFIGS = {
    "blind": ("--search", "astar(blind())"),
    "ipdb": ("--search", "astar(ipdb())"),
    "lmcut": ("--search", "astar(lmcut())"),
}


def problems() -> list[tuple[str, Path, Path]]:
    cases = [
        (
            f"hanoi-{n}",
            PLANNERS_DIR / "hanoi" / "domain.pddl",
            PLANNERS_DIR / "hanoi" / f"hanoi-{n}.pddl",
        )
        for n in HANOI_DISCS
    ]
    cases += [
        (
            f"house-{n}",
            PLANNERS_DIR / "house" / "domain.pddl",
            PLANNERS_DIR / "house" / f"house-{n}.pddl",
        )
        for n in HOUSE_OBJECTS
    ]
    for task in sorted((PLANNERS_DIR / "study").iterdir()):
        cases.append((f"study-{task.name}", task / "domain.pddl", task / "problem.pddl"))
    return cases


def bare_command_line(domain: Path, problem: Path, search: tuple[str, ...], timeout: float):
    """Wall time of fast-downward.py itself; None when it ran past ``timeout``."""
    alias = list(search[:2]) if search[:1] == ("--alias",) else []
    with tempfile.TemporaryDirectory() as tmp:
        command = [
            sys.executable,
            str(fast_downward_driver()),
            "--plan-file",
            "plan",
            *alias,
            str(domain),
            str(problem),
            *search[len(alias) :],
        ]
        start = time.perf_counter()
        try:
            subprocess.run(command, cwd=tmp, capture_output=True, timeout=timeout, check=True)
        except subprocess.TimeoutExpired:
            return None
        return time.perf_counter() - start


def timed(fn):
    start = time.perf_counter()
    result = fn()
    return time.perf_counter() - start, result


def measure(name, domain_path, problem_path, fast, repeat, timeout):
    """Medians over ``repeat`` rounds; each round runs the three ways one after another."""
    domain = read_domain(domain_path)
    problem = read_problem(problem_path, domain)
    search = FAST_SEARCH if fast else OPTIMAL_SEARCH
    row = {"problem": name, "mode": "fast" if fast else "optimal"}
    api, own, files, bare = [], [], [], []
    for _ in range(repeat):
        seconds, outcome = timed(lambda: solve(domain, problem, fast=fast, timeout_s=timeout))
        row["outcome"] = type(outcome).__name__
        if not isinstance(outcome, Solved):
            return row
        row["length"] = outcome.length
        api.append(seconds)
        own.append(seconds - outcome.seconds)
        files.append(
            timed(
                lambda: solve(
                    read_domain(domain_path),
                    read_problem(problem_path),
                    fast=fast,
                    timeout_s=timeout,
                )
            )[0]
        )
        bare.append(bare_command_line(domain_path, problem_path, search, timeout))
    median = statistics.median
    row.update(
        api_s=round(median(api), 3),
        own_s=round(median(own), 4),
        api_files_s=round(median(files), 3),
    )
    if None not in bare:
        row.update(fd_cli_s=round(median(bare), 3), overhead=round(median(files) / median(bare), 2))
    return row


def compare_configs(timeout: float) -> list[dict]:
    rows = []
    for name, domain_path, problem_path in problems():
        if name not in {"hanoi-8", "house-10", "study-task8"}:
            continue
        domain, problem = read_domain(domain_path), read_problem(problem_path)
        for config, search in OPTIMAL_CONFIGS.items():
            outcome = solve(domain, problem, search=search, timeout_s=timeout)
            rows.append(
                {
                    "problem": name,
                    "config": config,
                    "outcome": type(outcome).__name__,
                    "seconds": round(outcome.seconds, 3),
                    "length": getattr(outcome, "length", None),
                }
            )
    return rows


def with_full_reach(domain, problem):
    """The problem with reach added: the first action on the default robot's last arm,
    the others on its first, every parameter anchored, every object reached by every arm."""
    first, *_, last = robot().arm_names
    arms = {a.name: last if i == 0 else first for i, a in enumerate(domain.actions)}
    anchored = {a.name: [p.name for p in a.parameters] for a in domain.actions}
    names = list(problem.object_types)
    init = problem.init | reach_facts({arm: names for arm in robot().arm_names})
    return with_reach(domain, arms, anchored), dataclasses.replace(problem, init=init)


def reach_rows(timeout: float) -> list[dict]:
    """The default optimal search with and without reach (its conditional effects are
    compiled away for astar(ipdb()))."""
    rows = []
    for name, domain_path, problem_path in problems():
        if name not in {"house-6", "house-10", "study-task3", "study-task8"}:
            continue
        plain = read_domain(domain_path)
        plain_problem = read_problem(problem_path, plain)
        cases = {"without reach": (plain, plain_problem)}
        cases["with reach"] = with_full_reach(plain, plain_problem)
        for case, (domain, problem) in cases.items():
            start = time.perf_counter()
            outcome = solve(domain, problem, timeout_s=timeout)
            rows.append(
                {
                    "problem": name,
                    "case": case,
                    "outcome": type(outcome).__name__,
                    "seconds": round(time.perf_counter() - start, 3),
                    "length": getattr(outcome, "length", None),
                }
            )
    return rows


def command_seconds(*args: str) -> tuple[float, int]:
    """Wall time and exit code of one ``iropro`` command in a fresh interpreter."""
    start = time.perf_counter()
    result = subprocess.run(
        [sys.executable, "-m", "iropro_drake.cli", *args],
        cwd=PROJECT_ROOT,
        capture_output=True,
        timeout=120,
    )
    return time.perf_counter() - start, result.returncode


def timeouts() -> list[dict]:
    """How far past its bound each time-out runs (``over_s``), on the hardest problem."""
    domain_path = PLANNERS_DIR / "house" / "domain.pddl"
    problem_path = PLANNERS_DIR / "house" / "house-15.pddl"
    domain = read_domain(domain_path)
    problem = read_problem(problem_path, domain)
    seconds, outcome = timed(lambda: solve(domain, problem, timeout_s=1.0))
    rows = [{"what": "solve", "bound_s": 1.0, "outcome": type(outcome).__name__}]
    rows[0].update(seconds=round(seconds, 3), over_s=round(seconds - 1.0, 3))
    for command, bound in (("plan", 2.0), ("explain", 5.0)):
        seconds, code = command_seconds(
            command, "--timeout", str(bound), str(domain_path), str(problem_path)
        )
        rows.append(
            {
                "what": f"iropro {command}",
                "bound_s": bound,
                "exit": code,
                "seconds": round(seconds, 3),
                "over_s": round(seconds - bound, 3),
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per measurement (median)")
    parser.add_argument("--timeout", type=float, default=30.0, help="bound per solve (s)")
    parser.add_argument("--only", choices=("timeouts", "reach"), help="measure only this part")
    args = parser.parse_args()
    header = {
        "bench": "planning",
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
    }
    if args.only == "timeouts":
        print(json.dumps({**header, "timeouts": timeouts()}))
        return
    if args.only == "reach":
        print(json.dumps({**header, "reach": reach_rows(args.timeout)}))
        return
    rows = []
    for name, domain_path, problem_path in problems():
        repeat = 1 if name in {"house-10", "house-15", "hanoi-8"} else args.repeat
        rows.append(measure(name, domain_path, problem_path, False, repeat, args.timeout))
        if name.startswith("house"):
            rows.append(measure(name, domain_path, problem_path, True, repeat, args.timeout))
    print(
        json.dumps(
            {
                **header,
                "optimal_search": " ".join(OPTIMAL_SEARCH),
                "timeout_s": args.timeout,
                "solves": rows,
                "configs": compare_configs(args.timeout),
                "reach": reach_rows(args.timeout),
                "timeouts": timeouts(),
            }
        )
    )


if __name__ == "__main__":
    main()
