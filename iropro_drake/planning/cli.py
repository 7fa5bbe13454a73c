"""``iropro plan``, ``iropro validate`` and ``iropro explain``.

plan:     exit 0 plan found (printed one action a line; an empty plan when the goal
          already holds), 3 unsolvable, 4 time-out, 2 bad input (the message names file
          and line), 5 planner crash.
validate: exit 0 valid, 1 with the first failure, 2 bad input.
explain:  says why there is no plan (the cheapest changes that make one exist, each with
          its edits) or what a plan breaks (--plan); exit 0, 2 bad input. --timeout
          bounds the whole command; --history names the user's own edits (never undone).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

MIN_PLANNER_S = 0.05
EXIT_RESERVE_S = 0.2  # kept from --timeout for killing the planner and exiting


def register(subparsers) -> None:
    plan = subparsers.add_parser("plan", help="solve a PDDL problem with Fast Downward")
    _files(plan)
    plan.add_argument("--fast", action="store_true", help="satisficing (lama-first), not optimal")
    plan.add_argument(
        "--timeout",
        type=float,
        default=60.0,
        metavar="S",
        help="wall-time bound in seconds (default 60)",
    )
    plan.add_argument("--json", action="store_true", help="print the outcome as JSON")
    plan.set_defaults(handler=run_plan)

    validate = subparsers.add_parser("validate", help="replay a plan symbolically")
    _files(validate)
    validate.add_argument("plan", help="plan file, one (action arg ...) a line")
    validate.set_defaults(handler=run_validate)

    explain = subparsers.add_parser("explain", help="say why there is no plan, in plain words")
    _files(explain)
    explain.add_argument(
        "--timeout",
        type=float,
        default=30.0,
        metavar="S",
        help="wall-time bound in seconds for the whole command (default 30)",
    )
    explain.add_argument(
        "--plan", metavar="FILE", help="a plan to review: what each of its steps breaks"
    )
    explain.add_argument(
        "--history",
        metavar="FILE",
        help='the user\'s edits, JSON: [["set_type", "move", "?obj", "BASE"], ...]; none is undone',
    )
    explain.add_argument("--json", action="store_true", help="print the hints as JSON")
    explain.set_defaults(handler=run_explain)


def _files(parser) -> None:
    parser.add_argument("domain", help="PDDL domain file")
    parser.add_argument("problem", help="PDDL problem file")


def _read(args):
    from iropro_drake.planning.pddl_io import read_domain, read_problem

    domain = read_domain(args.domain)
    return domain, read_problem(args.problem, domain)


def _timeout(value: float) -> float:
    from iropro_drake.errors import UserInputError

    if not value > 0:
        raise UserInputError(f"--timeout: must be a positive number of seconds, got {value}")
    return value


def run_plan(args) -> int:
    from iropro_drake.errors import UserInputError
    from iropro_drake.planning.planner import InvalidInput, Solved, TimedOut, Unsolvable, solve

    timeout = _timeout(args.timeout)
    domain, problem = _read(args)
    # --timeout bounds the whole command: the planner gets what start-up left of it.
    budget = max(MIN_PLANNER_S, timeout - startup_seconds() - EXIT_RESERVE_S)
    outcome = solve(domain, problem, fast=args.fast, timeout_s=budget)
    if isinstance(outcome, InvalidInput):
        raise UserInputError(f"{args.problem}: {outcome.message}")
    if args.json:
        print(json.dumps(outcome_json(outcome)))
    elif isinstance(outcome, Solved):
        if not outcome.plan:
            print("the goal already holds: empty plan", file=sys.stderr)
        for step in outcome.plan:
            print(step.to_pddl())
    elif isinstance(outcome, Unsolvable):
        print(
            f"no plan: {outcome.reason}; to see why, run: "
            f"iropro explain {args.domain} {args.problem}",
            file=sys.stderr,
        )
    elif isinstance(outcome, TimedOut):
        print(f"no plan within {timeout:g} s (try --fast or a longer --timeout)", file=sys.stderr)
    else:
        print(f"the planner failed: {outcome.message}", file=sys.stderr)
    return outcome.exit_code


def startup_seconds() -> float:
    """Time this process spent before the command, when it was started for the command
    (``iropro ...`` or ``python -m iropro_drake.cli ...``); 0 when the command runs in a
    long-lived process (tests, a GUI), whose age says nothing about the command."""
    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    started_for_it = Path(sys.argv[0]).name == "iropro" or (
        spec is not None and spec.name == "iropro_drake.cli"
    )
    return seconds_since_process_start() if started_for_it else 0.0


def seconds_since_process_start() -> float:
    """Wall time since this process started (Linux /proc; 0 where unavailable)."""
    try:
        fields = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_ticks = int(fields[19])  # field 22 of stat: start time in clock ticks
        uptime = float(Path("/proc/uptime").read_text().split()[0])
        return max(0.0, uptime - start_ticks / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return 0.0


def outcome_json(outcome) -> dict:
    from iropro_drake.planning.planner import Solved, TimedOut, Unsolvable

    if isinstance(outcome, Solved):
        return {
            "outcome": "plan",
            "length": outcome.length,
            "optimal": outcome.optimal,
            "seconds": round(outcome.seconds, 3),
            "plan": [step.to_pddl() for step in outcome.plan],
        }
    if isinstance(outcome, Unsolvable):
        return {
            "outcome": "unsolvable",
            "reason": outcome.reason,
            "proved": outcome.proved,
            "seconds": round(outcome.seconds, 3),
        }
    if isinstance(outcome, TimedOut):
        return {
            "outcome": "timeout",
            "limit_s": outcome.limit_s,
            "seconds": round(outcome.seconds, 3),
        }
    return {"outcome": "error", "message": outcome.message}


def run_validate(args) -> int:
    from iropro_drake.planning.pddl_io import read_plan
    from iropro_drake.planning.plans import validate_plan

    domain, problem = _read(args)
    check = validate_plan(domain, problem, read_plan(args.plan))
    if check.valid:
        print(check.message)
        return 0
    print(f"invalid: {check.message}")
    return 1


def run_explain(args) -> int:
    from iropro_drake.planning.hints import explain
    from iropro_drake.planning.pddl_io import read_domain, read_plan, read_problem

    timeout = _timeout(args.timeout)
    domain = read_domain(args.domain)
    problem = read_problem(args.problem)  # goals naming unknown objects are hints here
    plan = read_plan(args.plan) if getattr(args, "plan", None) else None
    history = read_history(args.history) if getattr(args, "history", None) else ()
    # --timeout bounds the whole command, as for plan.
    budget = timeout - startup_seconds() - EXIT_RESERVE_S
    hints = explain(
        domain, problem, plan=plan, history=history, timeout_s=budget, shown_timeout_s=timeout
    )
    if args.json:
        print(json.dumps([hint.__dict__ for hint in hints]))
    else:
        for hint in hints:
            print(f"- {hint.message}")
    return 0


def read_history(path: str) -> tuple:
    """``[["set_type", "move", "?obj", "BASE"], ...]`` -> the edits, as ``UserEdit``."""
    from iropro_drake.errors import UserInputError
    from iropro_drake.planning.excuses import UserEdit

    try:
        data = json.loads(Path(path).read_text())
    except OSError as error:
        raise UserInputError(f"{path}: cannot read ({error.strerror})") from None
    except json.JSONDecodeError as error:
        raise UserInputError(f"{path}: not valid JSON ({error.msg}, line {error.lineno})") from None
    if not isinstance(data, list) or not all(
        isinstance(e, list) and e and all(isinstance(w, str) for w in e) for e in data
    ):
        raise UserInputError(
            f'{path}: write a list of edits, like [["set_type", "move", "?obj", "BASE"]]'
        )
    return tuple(UserEdit(e[0], tuple(e[1:])) for e in data)
