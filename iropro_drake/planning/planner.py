"""Solve a problem with Fast Downward (the ``up-fast-downward`` wheel) as a subprocess.

Each call writes our PDDL into a fresh temporary directory, runs the planner's driver
there with ``--plan-file`` in its own process group, and waits at most ``timeout_s``
of wall time; past that the whole group is killed and the directory removed, so
nothing is left running or on disk. The driver also gets a CPU-time limit as a
backstop in case this process itself dies.

Outcomes are typed: Solved (with the plan), Unsolvable, TimedOut, InvalidInput and
PlannerError (crash or out of memory); each carries the CLI exit code.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import logging
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from iropro_drake.planning.compile import (
    compilable,
    original_steps,
    without_conditional_effects,
)
from iropro_drake.planning.model import Domain, ModelError, Problem
from iropro_drake.planning.pddl_io import parse_plan, write_domain, write_problem
from iropro_drake.planning.plans import PlanStep

log = logging.getLogger(__name__)

# Optimal search: measured in bench/planning.py (see BENCHMARKS.md, "Planning").
OPTIMAL_SEARCH = ("--search", "astar(ipdb())")
# iPDB and LM-cut reject conditional effects (search exit 34), so they are compiled away
# (planning.compile); past its limit h^max, admissible and weaker, takes them as they are.
OPTIMAL_CONDITIONAL_SEARCH = ("--search", "astar(hmax())")
FAST_SEARCH = ("--alias", "lama-first")
DEFAULT_TIMEOUT_S = 60.0

# Fast Downward exit codes (driver/returncodes.py).
FD_SUCCESS = 0
FD_UNSOLVABLE = (10, 11)
FD_UNSOLVED_INCOMPLETE = 12
FD_OUT_OF_TIME = (21, 23, 24)
FD_INPUT_ERROR = (31, 33, 36)


@dataclass(frozen=True)
class Solved:
    plan: tuple[PlanStep, ...]
    optimal: bool
    seconds: float
    exit_code = 0

    @property
    def length(self) -> int:
        return len(self.plan)


@dataclass(frozen=True)
class Unsolvable:
    """No plan exists (``proved``) or the incomplete search found none."""

    reason: str
    proved: bool
    seconds: float
    exit_code = 3


@dataclass(frozen=True)
class TimedOut:
    limit_s: float
    seconds: float
    exit_code = 4


@dataclass(frozen=True)
class InvalidInput:
    message: str
    exit_code = 2


@dataclass(frozen=True)
class PlannerError:
    """The planner crashed or ran out of memory."""

    message: str
    returncode: int
    exit_code = 5


PlanOutcome = Solved | Unsolvable | TimedOut | InvalidInput | PlannerError


@cache
def fast_downward_driver() -> Path:
    """Path of ``fast-downward.py`` inside the installed up-fast-downward package."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("up-fast-downward is not installed (see pyproject.toml)")
    driver = Path(next(iter(spec.submodule_search_locations))) / "downward" / "fast-downward.py"
    if not driver.exists():
        raise RuntimeError(f"Fast Downward driver missing at {driver}")
    return driver


@dataclass(frozen=True)
class RunResult:
    returncode: int | None  # None: killed at the time limit
    output: str
    plan_text: str | None
    seconds: float


def run_fast_downward(
    domain_pddl: str, problem_pddl: str, search: tuple[str, ...], timeout_s: float
) -> RunResult:
    """Run the driver on two PDDL texts in a temporary directory, bounded in wall time."""
    with tempfile.TemporaryDirectory(prefix="iropro-fd-") as tmp:
        folder = Path(tmp)
        (folder / "domain.pddl").write_text(domain_pddl)
        (folder / "problem.pddl").write_text(problem_pddl)
        cpu_limit = str(math.ceil(timeout_s) + 1)
        # Driver options (an --alias) go before the input files, search options after.
        alias = list(search[:2]) if search[:1] == ("--alias",) else []
        command = [
            sys.executable,
            str(fast_downward_driver()),
            "--plan-file",
            "plan",
            "--overall-time-limit",
            cpu_limit,
            *alias,
            "domain.pddl",
            "problem.pddl",
            *search[len(alias) :],
        ]
        log.info("running %s", " ".join(command))
        start = time.perf_counter()
        process = subprocess.Popen(
            command,
            cwd=folder,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            start_new_session=True,
        )
        returncode: int | None
        try:
            output, _ = process.communicate(timeout=timeout_s)
            returncode = process.returncode
        except subprocess.TimeoutExpired:
            returncode, output = None, ""
            _kill_group(process)
        except BaseException:  # interrupted: leave nothing running
            _kill_group(process)
            raise
        seconds = time.perf_counter() - start
        plan_file = folder / "plan"
        plan_text = plan_file.read_text() if plan_file.exists() else None
    return RunResult(returncode, output or "", plan_text, seconds)


def _kill_group(process: subprocess.Popen) -> None:
    """Kill the driver and everything it started (translator, search), then reap it.

    Only called while the driver has not been reaped, so its group id is still ours."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.communicate()


def solve(
    domain: Domain,
    problem: Problem,
    *,
    fast: bool = False,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    search: tuple[str, ...] | None = None,
) -> PlanOutcome:
    """Plan for ``problem``: optimal by default, ``fast`` = lama-first (satisficing).

    ``search`` overrides the planner options (e.g. ``("--search", "astar(blind())")``);
    ``Solved.optimal`` is True only for the default optimal search. A problem that does
    not fit the domain comes back as InvalidInput without running the planner.
    Conditional effects (reach) are compiled into plain actions for the planner
    (``planning.compile``); the plan names the domain's own actions.
    """
    if timeout_s <= 0:
        raise ValueError("timeout_s must be positive")
    try:
        problem.check_against(domain)
    except ModelError as error:
        return InvalidInput(str(error))
    original: dict[str, str] = {}
    optimal_options = OPTIMAL_SEARCH
    if any(a.conditional_effects for a in domain.actions):
        if compilable(domain):
            domain, original = without_conditional_effects(domain)
        else:
            optimal_options = OPTIMAL_CONDITIONAL_SEARCH
    options = search or (FAST_SEARCH if fast else optimal_options)
    run = run_fast_downward(write_domain(domain), write_problem(problem), options, timeout_s)
    outcome = outcome_of(run, optimal=not fast and search is None, timeout_s=timeout_s)
    if isinstance(outcome, Solved) and original:
        return dataclasses.replace(outcome, plan=original_steps(outcome.plan, original))
    return outcome


def outcome_of(run: RunResult, *, optimal: bool, timeout_s: float) -> PlanOutcome:
    code = run.returncode
    if code is None or code in FD_OUT_OF_TIME:
        return TimedOut(timeout_s, run.seconds)
    if code == FD_SUCCESS and run.plan_text is not None:
        return Solved(parse_plan(run.plan_text, "planner output"), optimal, run.seconds)
    if code in FD_UNSOLVABLE:
        return Unsolvable(_unsolvable_reason(run.output), True, run.seconds)
    if code == FD_UNSOLVED_INCOMPLETE:
        return Unsolvable(
            "the search gave up without finding a plan (it does not try every order)",
            False,
            run.seconds,
        )
    if code in FD_INPUT_ERROR:
        return InvalidInput(_last_lines(run.output))
    return PlannerError(_last_lines(run.output), code)


# What the translator's verdicts mean, in the user's words.
UNSOLVABLE_WORDS = {
    "Goal violates a mutex!": "the goals cannot all be true at the same time",
    "No relaxed solution!": "some goal can never be reached from this scene, in any order "
    "of actions",
}
NO_SEQUENCE = "no sequence of the actions reaches the goal from this scene"


def _unsolvable_reason(output: str) -> str:
    for marker, words in UNSOLVABLE_WORDS.items():
        if marker in output:
            return words
    return NO_SEQUENCE


def _last_lines(output: str, count: int = 3) -> str:
    lines = [line for line in output.splitlines() if line.strip() and not line.startswith("INFO")]
    return " / ".join(lines[-count:]) or "no output"
