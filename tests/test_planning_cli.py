"""``iropro plan`` / ``validate`` / ``explain`` as a user meets them: every exit code, each
with its one line, files in any letter case, and --timeout bounding the whole command."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from planning_domains import scene_problem, tasks, write_files

from iropro_drake.cli import main
from iropro_drake.paths import PLANNERS_DIR, PROJECT_ROOT
from iropro_drake.planning import cli as planning_cli
from iropro_drake.planning import hints as hints_module
from iropro_drake.planning import planner
from iropro_drake.planning.model import lit
from iropro_drake.planning.pddl_io import write_problem
from iropro_drake.planning.planner import TimedOut

FOREIGN = PLANNERS_DIR / "foreign"
JARGON = ("No relaxed solution", "mutex", "Traceback", "fast mode")


@pytest.fixture(scope="module")
def task1(tmp_path_factory) -> list[str]:
    """Domain, problem and plan files of the first taught task (move a CUBE)."""
    return write_files(tmp_path_factory.mktemp("task1"), tasks()[0], plan=True)


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    return lines[0]


def test_ipc_blocksworld_in_upper_case_is_planned(capsys):
    files = [str(FOREIGN / "blocksworld-ipc.pddl"), str(FOREIGN / "blocksworld-ipc-4-0.pddl")]
    assert main(["plan", *files]) == 0
    plan = capsys.readouterr().out.splitlines()
    assert plan[-1] == "(stack d c)" and len(plan) == 6  # optimal: three pick-up/stack pairs
    plan_file = FOREIGN / "blocksworld-ipc-4-0.plan"
    try:
        plan_file.write_text("\n".join(line.upper() for line in plan) + "\n")
        assert main(["validate", *files, str(plan_file)]) == 0
    finally:
        plan_file.unlink()
    assert "valid plan of 6 step(s)" in capsys.readouterr().out


def test_a_goal_already_true_gives_an_empty_plan_and_says_so(task1, tmp_path, capsys):
    done = scene_problem("done", {"posc": ("cube1",)}, (lit("on", "cube1", "posc"),))
    (tmp_path / "p.pddl").write_text(write_problem(done))
    assert main(["plan", task1[0], str(tmp_path / "p.pddl")]) == 0
    out = capsys.readouterr()
    assert out.out == ""
    assert one_line(out.err) == "the goal already holds: empty plan"


@pytest.mark.parametrize(
    "stacks, goals, words",
    [
        # move takes only CUBEs: the translator finds no relaxed solution
        ({"posb": ("base1",)}, (lit("on", "base1", "posm"),), "can never be reached"),
        # one block in two places: the goal violates a mutex
        ({}, (lit("on", "cube1", "posa"), lit("on", "cube1", "posb")), "at the same time"),
    ],
    ids=["no-relaxed-solution", "goal-mutex"],
)
def test_unsolvable_is_said_in_the_users_words_and_points_to_explain(
    task1, tmp_path, capsys, stacks, goals, words
):
    problem = scene_problem("p", {**stacks, "posc": ("cube1",)}, goals)
    (tmp_path / "p.pddl").write_text(write_problem(problem))
    assert main(["plan", task1[0], str(tmp_path / "p.pddl")]) == 3
    line = one_line(capsys.readouterr().err)
    assert words in line and f"iropro explain {task1[0]} {tmp_path / 'p.pddl'}" in line
    assert not any(j in line for j in JARGON)


def test_the_planner_crashing_exits_5_with_one_line(task1, tmp_path, monkeypatch, capsys):
    crash = tmp_path / "fast-downward.py"
    crash.write_text("import os, signal\nprint('search: bad things')\nos.kill(os.getpid(), 11)\n")
    monkeypatch.setattr(planner, "fast_downward_driver", lambda: crash)
    assert main(["plan", *task1[:2]]) == 5
    line = one_line(capsys.readouterr().err)
    assert line.startswith("the planner failed:") and "bad things" in line


@pytest.mark.parametrize("command", ["plan", "explain"])
def test_timeout_zero_exits_2_with_one_line(task1, command, capsys):
    assert main([command, *task1[:2], "--timeout", "0"]) == 2
    assert one_line(capsys.readouterr().err) == (
        f"iropro {command}: --timeout: must be a positive number of seconds, got 0.0"
    )


BROKEN_DOMAIN = "(define (domain d)\n  (:predicates (p))\n  (:action a :parameters ()\n"


@pytest.mark.parametrize("command", ["validate", "explain"])
@pytest.mark.parametrize("fault", ["missing", "syntax"])
def test_bad_files_exit_2_with_one_line_naming_the_file(task1, tmp_path, capsys, command, fault):
    domain = tmp_path / "domain.pddl"
    if fault == "syntax":
        domain.write_text(BROKEN_DOMAIN)
    extra = [task1[2]] if command == "validate" else []
    assert main([command, str(domain), task1[1], *extra]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith(f"iropro {command}: {domain}")
    assert ("cannot read" if fault == "missing" else ":3: unexpected end of file") in line


def test_validate_with_a_bad_plan_file_exits_2(task1, tmp_path, capsys):
    plan = tmp_path / "plan.txt"
    plan.write_text("move cube1 posc posb\n")
    assert main(["validate", *task1[:2], str(plan)]) == 2
    assert f"{plan}:1: expected '(action arg ...)'" in one_line(capsys.readouterr().err)


def test_explain_gives_the_planner_only_what_is_left_of_its_timeout(task1, monkeypatch, capsys):
    given = []

    def slow_planner(domain, problem, *, timeout_s, **_):
        given.append(timeout_s)
        return TimedOut(timeout_s, timeout_s)

    monkeypatch.setattr(planner, "solve", slow_planner)
    monkeypatch.setattr(planning_cli, "startup_seconds", lambda: 1.5)
    assert main(["explain", *task1[:2], "--timeout", "2"]) == 0
    assert len(given) == 1 and 0 < given[0] <= 2 - 1.5
    out = capsys.readouterr().out
    assert "no plan within 2 s" in out and not any(j in out for j in JARGON)
    # Nothing left for the planner: it is not started, the time-out is reported.
    monkeypatch.setattr(planning_cli, "startup_seconds", lambda: 2.5)
    assert main(["explain", *task1[:2], "--timeout", "2"]) == 0
    assert len(given) == 1
    assert "no plan within 2 s" in capsys.readouterr().out
    assert hints_module.MIN_PLANNER_S > 0


def test_start_up_counts_only_for_a_process_started_for_the_command():
    assert planning_cli.startup_seconds() == 0.0  # pytest is not `iropro`
    script = textwrap.dedent(
        """
        import sys, time
        time.sleep(0.3)
        sys.argv[0] = "/usr/bin/iropro"
        from iropro_drake.planning.cli import startup_seconds
        print(startup_seconds())
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert float(result.stdout) >= 0.3
