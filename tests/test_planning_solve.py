"""Planning with Fast Downward: the taught tasks, Hanoi, outcomes, time-outs, the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from planning_domains import scene_problem, stages, steps, tasks, write_files

from iropro_drake.cli import main
from iropro_drake.paths import PLANNERS_DIR, PROJECT_ROOT
from iropro_drake.planning import edits, planner
from iropro_drake.planning.benchmarks import hanoi_problem, house_problem
from iropro_drake.planning.model import lit
from iropro_drake.planning.pddl_io import (
    read_domain,
    read_problem,
    write_domain,
    write_problem,
)
from iropro_drake.planning.planner import (
    InvalidInput,
    Solved,
    TimedOut,
    Unsolvable,
    fast_downward_driver,
    solve,
)
from iropro_drake.planning.plans import validate_plan

HOUSE_DOMAIN = PLANNERS_DIR / "house" / "domain.pddl"
HARD = PLANNERS_DIR / "house" / "house-15.pddl"  # no optimal plan within minutes


@pytest.fixture(scope="module")
def task_files(tmp_path_factory) -> dict[int, list[str]]:
    """Task number -> [domain, problem, plan] files."""
    root = tmp_path_factory.mktemp("tasks")
    return {
        number: write_files(root / f"task{number}", task, plan=True)
        for number, task in enumerate(tasks(), start=1)
    }


def test_driver_is_found_in_the_installed_package():
    assert fast_downward_driver().name == "fast-downward.py"


@pytest.mark.parametrize("task", tasks(), ids=lambda t: t.problem.name)
def test_taught_task_is_solved_optimally(task):
    expected = validate_plan(task.domain, task.problem, task.plan)
    assert expected.valid, expected.message
    outcome = solve(task.domain, task.problem)
    assert isinstance(outcome, Solved)
    assert outcome.optimal
    assert outcome.length == len(task.plan)
    assert validate_plan(task.domain, task.problem, outcome.plan).valid


def test_task2_needs_the_generalised_object_parameter():
    task = tasks()[1]
    assert isinstance(solve(stages()["move_cube"], task.problem), Unsolvable)


def test_task3_swap_needs_a_free_position_and_clear_to():
    task = tasks()[2]
    assert {"posm"} <= {arg for step in task.plan for arg in step.args}
    careless = edits.remove_precondition(task.domain, "move", "(clear ?to)")
    careless = edits.remove_effect(careless, "move", "(clear ?to)", positive=False)
    shortcut = solve(careless, task.problem)
    assert isinstance(shortcut, Solved) and shortcut.length == 2  # passes through each other
    assert not validate_plan(task.domain, task.problem, shortcut.plan).valid
    blocked = scene_problem(
        "swap-full",
        {"posa": ("base2",), "posb": ("base1",), "posc": ("roof1",), "posm": ("cube1",)},
        task.problem.goals,
    )
    assert isinstance(solve(task.domain, blocked), Unsolvable)


def test_task4_needs_element_parameters_and_clear_obj():
    task = tasks()[3]
    assert isinstance(solve(stages()["move_obj"], task.problem), Unsolvable)
    move = task.domain.action("move")
    assert {p.name: p.type for p in move.parameters} == {
        "?obj": "obj",
        "?from": "element",
        "?to": "element",
    }
    carry = (*task.plan, *steps("move base1 posm posb"))  # the base with the cube on it
    without = edits.remove_precondition(task.domain, "move", "(clear ?obj)")
    assert validate_plan(without, task.problem, carry).valid
    check = validate_plan(task.domain, task.problem, carry)
    assert check.step == 2 and check.failed == (lit("clear", "base1"),)


def test_task5_stackable_stops_a_cube_on_a_roof():
    task = tasks()[4]
    without = edits.remove_precondition(task.domain, "move", "(stackable ?obj ?to)")
    for roof in ("roof1", "roof2"):
        on_roof = steps(f"move cube2 posa {roof}")
        assert validate_plan(without, task.problem, on_roof).valid
        check = validate_plan(task.domain, task.problem, on_roof)
        assert not check.valid
        assert check.failed[0] == lit("stackable", "cube2", roof)


def test_task6_a_roof_is_not_flat_so_only_the_claw_moves_it():
    task = tasks()[5]
    by_suction = steps("move roof1 posc posm")
    assert validate_plan(stages()["stackable"], task.problem, by_suction).valid
    check = validate_plan(task.domain, task.problem, by_suction)
    assert check.failed == (lit("flat", "roof1"),)
    suction_only = edits.remove_action(task.domain, "claw_move")
    assert isinstance(solve(suction_only, task.problem), Unsolvable)
    claw = task.domain.action("claw_move")
    assert claw.parameter("obj").type == "obj"
    assert lit("thin", "?obj") in claw.preconditions


def test_task7_needs_element_parameters_for_the_claw():
    task = tasks()[6]
    assert isinstance(solve(stages()["claw"], task.problem), Unsolvable)
    claw = task.domain.action("claw_move")
    assert (claw.parameter("from").type, claw.parameter("to").type) == ("element", "element")
    on_roof = scene_problem(
        "p", {"posc": ("roof1",), "posm": ("roof2",)}, (lit("on", "roof1", "roof2"),)
    )
    assert isinstance(solve(task.domain, on_roof), Unsolvable)


def test_task8_claw_only_takes_what_the_suction_cannot():
    task = tasks()[7]
    by_claw = steps("claw_move cube1 posa base1", "claw_move roof1 posc cube1")
    assert validate_plan(stages()["claw_element"], task.problem, by_claw).valid
    check = validate_plan(task.domain, task.problem, by_claw)
    assert check.step == 1 and check.failed == (lit("flat", "cube1", positive=False),)
    outcome = solve(task.domain, task.problem)
    assert isinstance(outcome, Solved) and outcome.plan == task.plan


@pytest.mark.parametrize("discs", [3, 4, 5, 6])
def test_hanoi_is_solved_in_two_to_the_n_minus_one(discs):
    domain = read_domain(PLANNERS_DIR / "hanoi" / "domain.pddl")
    problem = hanoi_problem(discs)
    outcome = solve(domain, problem)
    assert isinstance(outcome, Solved)
    assert outcome.length == 2**discs - 1
    assert validate_plan(domain, problem, outcome.plan).valid


def test_fast_mode_plans_a_house_that_optimal_search_cannot():
    domain = read_domain(HOUSE_DOMAIN)
    problem = house_problem(15)
    outcome = solve(domain, problem, fast=True, timeout_s=30)
    assert isinstance(outcome, Solved) and not outcome.optimal
    assert validate_plan(domain, problem, outcome.plan).valid


def test_unsolvable_and_invalid_input_are_distinct_outcomes():
    domain = stages()["house"]
    impossible = scene_problem("p", {"posa": ("cube1",)}, (lit("on", "cube1", "cube1"),))
    outcome = solve(domain, impossible)
    assert isinstance(outcome, Unsolvable) and outcome.proved
    ghost = scene_problem("p", {"posa": ("cube1",)}, (lit("on", "cube9", "posb"),))
    outcome = solve(domain, ghost)
    assert isinstance(outcome, InvalidInput)
    assert "unknown object cube9" in outcome.message


def _processes_in(folder: Path) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if str(folder) in os.readlink(entry / "cwd"):
                found.append(int(entry.name))
        except OSError:
            continue
    return found


def _live_members(pgid: int) -> list[int]:
    """Processes of group ``pgid`` still running (zombies do not count: on this VM
    PID 1 does not reap the killed search process)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            found.append(int(entry.name))
    return found


def _group_gone(pgid: int, patience_s: float = 10.0) -> bool:
    """SIGKILL is delivered asynchronously: wait (bounded) for the group to die."""
    deadline = time.monotonic() + patience_s
    while _live_members(pgid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_time_out_kills_the_planner_and_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    started = []

    class RecordingPopen(subprocess.Popen):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            started.append(self.pid)

    monkeypatch.setattr(planner.subprocess, "Popen", RecordingPopen)
    domain = read_domain(HOUSE_DOMAIN)
    outcome = solve(domain, house_problem(15), timeout_s=1.0)
    assert isinstance(outcome, TimedOut) and outcome.limit_s == 1.0
    assert len(started) == 1
    assert _group_gone(started[0])  # the driver's process group (translator, search)
    assert list(tmp_path.iterdir()) == []
    assert _processes_in(tmp_path) == []


# ---------------------------------------------------------------- command line


def test_cli_plan_prints_one_action_a_line(task_files, capsys):
    files = task_files[3][:2]
    assert main(["plan", *files]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and all(line.startswith("(move ") for line in lines)
    code = main(["plan", "--json", *files])
    result = json.loads(capsys.readouterr().out)
    assert (code, result["outcome"], result["length"]) == (0, "plan", 3)


def test_cli_plan_exit_codes_for_unsolvable_and_bad_input(task_files, tmp_path, capsys):
    move_cube, task1_problem = task_files[1][:2]
    assert main(["plan", move_cube, task_files[2][1]]) == 3  # move takes only CUBEs
    broken = tmp_path / "domain.pddl"
    broken.write_text(Path(move_cube).read_text().replace(":precondition", ":precondtion"))
    assert main(["plan", str(broken), task1_problem]) == 2
    err = capsys.readouterr().err
    assert f"{broken}:" in err and "precondtion" in err
    assert main(["plan", "--fast", move_cube, task1_problem]) == 0


def test_cli_validate_exit_codes(task_files, tmp_path, capsys):
    files = task_files[3][:2]
    assert main(["validate", *task_files[3]]) == 0
    onto_base1 = tmp_path / "plan.txt"
    onto_base1.write_text("(move base2 posa posb)\n")
    assert main(["validate", *files, str(onto_base1)]) == 1
    assert "precondition (clear posb) does not hold" in capsys.readouterr().out


def test_cli_explain_prints_the_hint(task_files, capsys):
    assert main(["explain", task_files[1][0], task_files[2][1]]) == 0
    assert "its first parameter (?obj) from CUBE to OBJECT" in capsys.readouterr().out


def test_cli_time_out_exits_4_with_one_line_and_leaves_nothing(tmp_path):
    """The wall time this takes is measured in bench/planning.py, not asserted here."""
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "iropro_drake.cli",
            "plan",
            "--timeout",
            "2",
            str(HOUSE_DOMAIN),
            str(HARD),
        ],
        cwd=PROJECT_ROOT,
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "TMPDIR": str(tmp_path)},
    )
    assert result.returncode == 4, result.stderr
    assert result.stdout == ""
    assert result.stderr.strip() == "no plan within 2 s (try --fast or a longer --timeout)"
    assert list(tmp_path.iterdir()) == []
    assert _processes_in(tmp_path) == []


def test_written_files_solve_like_the_model(tmp_path):
    task = tasks()[7]
    (tmp_path / "d.pddl").write_text(write_domain(task.domain))
    (tmp_path / "p.pddl").write_text(write_problem(task.problem))
    assert main(["plan", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl")]) == 0


def test_foreign_domain_and_problem_are_solved():
    domain = read_domain(PLANNERS_DIR / "foreign" / "gripper.pddl")
    problem = read_problem(PLANNERS_DIR / "foreign" / "gripper-fetch.pddl", domain)
    outcome = solve(domain, problem)
    assert isinstance(outcome, Solved)
    assert [s.to_pddl() for s in outcome.plan] == ["(switch)", "(pick b1 kitchen left)"]
