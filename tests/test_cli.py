"""The top-level ``iropro`` command: every area's subcommands, one-line errors."""

import subprocess
import sys

import pytest

from iropro_drake.cli import build_parser, main

SUBCOMMANDS = {"run", "simulate", "snapshot", "perceive", "plan", "validate", "explain",
               "teach", "replay", "solve", "study", "gui", "eval"}


def test_every_area_registers_its_subcommands():
    parser = build_parser()
    choices = next(a for a in parser._actions if a.dest == "command").choices
    assert set(choices) == SUBCOMMANDS


def test_a_user_error_is_one_line_and_exit_2(tmp_path, capsys):
    missing = tmp_path / "nowhere.pddl"
    assert main(["plan", str(missing), str(missing)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("iropro plan: ") and str(missing) in err
    assert "\n" not in err


def test_unknown_subcommand_exits_2():
    with pytest.raises(SystemExit) as exit_info:
        main(["fly"])
    assert exit_info.value.code == 2


def test_console_script_help_runs_without_drake_import():
    code = ("import sys; from iropro_drake.cli import build_parser; build_parser(); "
            "print('pydrake' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


def test_eval_refuses_bad_input_in_one_line(tmp_path, capsys):
    actions = tmp_path / "actions.json"
    actions.write_text('{"actions": []}')
    assert main(["eval", str(tmp_path / "none.json")]) == 2
    assert main(["eval", str(actions), "--faults", "nudge,wobble"]) == 2
    assert main(["eval", "--replay", str(tmp_path), "run00000"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 3 and "--faults: wobble" in lines[1] and "--replay" in lines[2]
