"""The workcell's commands as a user runs them: teach, replay, solve, study; each bad input
gives one line and exit 2 before any simulation."""

from __future__ import annotations

import json
import re

import pytest

from iropro_drake.cli import main
from iropro_drake.paths import PROJECT_ROOT
from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.workcell.states import EXIT_CODES, FailureKind


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def actions_file(study, tmp_path_factory):
    _, library, _, _ = study
    path = tmp_path_factory.mktemp("actions") / "actions.json"
    path.write_text(library.to_json())
    return path


def test_solve_builds_the_house_and_says_each_step(capsys, actions_file):
    code, out, err = run(capsys, "solve", "task8", "--actions", str(actions_file),
                         "--goal", "(on cube1 base1)", "--goal", "(on roof1 cube1)", "--json")
    assert code == 0, err
    result = json.loads(out.strip().splitlines()[-1])
    assert result["ok"] and result["plan"] == ["(move cube1 posa base1)",
                                               "(claw_move roof1 posc cube1)"]
    kinds = [e["kind"] for e in result["events"]]
    assert kinds.count("verified") == 2 and kinds[-1] == "done"


def test_solve_without_a_plan_exits_3_with_the_reason(capsys, actions_file):
    code, _, err = run(capsys, "solve", "task8", "--actions", str(actions_file),
                       "--goal", "(on base1 roof1)")
    assert code == 3
    assert "no plan" in err and "explain" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv, words", [
    (["solve", "task8", "--actions", "/nonexistent.json", "--goal", "(on a b)"], "no such"),
    (["solve", "nosuchscene", "--actions", "{actions}", "--goal", "(on a b)"], "no such scene"),
    (["solve", "task8", "--actions", "{actions}", "--goal", "on cube1"], "cannot read"),
    (["solve", "task8", "--actions", "{actions}", "--goal", "(on cube1 base1)",
      "--max-replans", "-1"], "--max-replans"),
    (["teach", "task1", "--arm", "right", "--block", "base1", "--goal", "B",
      "--out", "/nonexistent/dir/a.json"], "not a directory"),
    (["study", "9"], "not one of"),
    (["replay", "/nonexistent.json", "task1"], "no such"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, actions_file, argv, words):
    argv = [a.replace("{actions}", str(actions_file)) for a in argv]
    code, _, err = run(capsys, *argv)
    assert code == 2, err
    assert words in err and len(err.strip().splitlines()) == 1


def test_teach_then_replay_elsewhere_and_bad_bindings(capsys, tmp_path):
    out_file = tmp_path / "move.json"
    code, out, err = run(capsys, "teach", "task1", "--arm", "right", "--block", "base1",
                         "--goal", "B", "--out", str(out_file))
    assert code == 0, err
    taught = TaughtAction.from_json(out_file.read_text())
    assert taught.signature() == "move(BASE, POSITION, POSITION)" and "wrote" in out
    code, out, err = run(capsys, "replay", str(out_file), "task1", "--bind", "to=M", "--json")
    assert code == 0, err
    assert json.loads(out)["status"] == "done"
    # Taught on a BASE: a ROOF is not one, so the replay fails (exit 6) saying so.
    code, out, err = run(capsys, "replay", str(out_file), "task6", "--bind", "obj=roof1",
                         "--bind", "from=C", "--bind", "to=M", "--json")
    assert code == 6
    result = json.loads(out)
    assert result["status"] == "failed" and "must be BASE, but roof1 is ROOF" in result["reason"]
    for bind, words in (("dest=posm", "no parameter 'dest'"), ("to=posz", "posz"),
                        ("to", "PARAM=LANDMARK")):
        code, _, err = run(capsys, "replay", str(out_file), "task1", "--bind", bind)
        assert code == 2 and words in err, err


def test_the_readme_prints_the_exit_code_table_of_the_failure_kinds():
    text = (PROJECT_ROOT / "README.md").read_text()
    printed = dict(re.findall(r"^\| `([a-z_]+)` \| (\d+) \|", text, flags=re.MULTILINE))
    assert {FailureKind(k): int(v) for k, v in printed.items()} == EXIT_CODES
    assert set(EXIT_CODES) == set(FailureKind)  # every kind has its code
