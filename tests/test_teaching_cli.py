"""``iropro teach`` / ``iropro replay`` argument and file errors (no simulation)."""

from iropro_drake.cli import main
from iropro_drake.paths import DIAGRAMS_DIR

SCENE = str(DIAGRAMS_DIR / "task8.yaml")


def test_replay_missing_or_bad_program_is_one_line_exit_2(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "none.json"), SCENE]) == 2
    assert "no such program file" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text('{"arm": "middle", "steps": []}')
    assert main(["replay", str(bad), SCENE]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "arm" in err and "bad.json" in err


def test_replay_bad_binding_and_teach_unknown_block(tmp_path, capsys):
    program = tmp_path / "p.json"
    program.write_text('{"arm": "left", "steps": []}')
    assert main(["replay", str(program), SCENE, "--bind", "posb"]) == 2
    assert "TAUGHT=NOW" in capsys.readouterr().err
    out = str(tmp_path / "out.json")
    assert main(["teach", SCENE, "--arm", "left", "--block", "nosuch", "--goal", "M",
                 "--out", out]) == 2
    assert "nosuch" in capsys.readouterr().err
