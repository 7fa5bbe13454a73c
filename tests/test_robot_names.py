"""Nothing above the scenario names a robot: no robot or Baxter arm name in the code.

The robot is its scenario (``diagrams/<robot>/robot.yaml``) and its models; the code
reads arms, grippers, camera and poses from there. This greps every Python file of the
package and the benches (models/, diagrams/ and tests/ may name robots) for the robots'
names and for Baxter's arm names used as names (a quoted "left"/"right", ``left_arm``,
``reaches_right`` ...); plain English "left" and "right" are fine.
"""

import re

from iropro_drake.paths import PROJECT_ROOT

ROBOT_NAMES = re.compile(r"baxter|panda|franka", re.IGNORECASE)
ARM_NAMES = re.compile(r"""["'](left|right)["']|\b(left|right)_(arm|gripper|hand)\b"""
                       r"|\breaches_(left|right)\b")
SOURCES = sorted((*(PROJECT_ROOT / "iropro_drake").rglob("*.py"),
                  *(PROJECT_ROOT / "bench").rglob("*.py")))


def named_robots(paths) -> list[str]:
    """``path:line: text`` for every line naming a robot or a Baxter arm."""
    found = []
    for path in paths:
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            if ROBOT_NAMES.search(line) or ARM_NAMES.search(line):
                found.append(f"{path.name}:{number}: {line.strip()}")
    return found


def test_the_code_names_no_robot_and_no_baxter_arm():
    assert len(SOURCES) > 100
    assert named_robots(SOURCES) == []


def test_the_grep_finds_what_it_looks_for(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text('ARMS = ("left", "right")\nq = "left_arm.position"\n# the Panda\n'
                      "x = 1  # move it left of the block\n")
    assert [line.split(":")[1] for line in named_robots([sample])] == ["1", "2", "3"]
