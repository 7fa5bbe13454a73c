"""The robots as plain data (``iropro_drake.robots``) and what reads them above the station."""

import pytest

from iropro_drake import robots
from iropro_drake.planning.model import lit
from iropro_drake.planning.reach import arm_of, is_reach, reach_facts
from iropro_drake.planning.study import action_arms, study_reach
from iropro_drake.planning.words import say


def test_each_robot_folder_names_its_arms_and_grippers():
    assert robots.robot_names() == ("baxter", "panda")
    assert robots.default_robot() == "baxter"
    assert robots.robot().arms == (("left", "claw"), ("right", "suction"))
    assert robots.robot("panda").arms == (("main", "claw"),)
    assert robots.gripper_of_arm() == {"left": "claw", "main": "claw", "right": "suction"}
    with pytest.raises(KeyError):
        robots.robot("ur5")


def test_the_study_actions_follow_the_robots_grippers():
    assert action_arms() == {"move": "right", "claw_move": "left"}
    assert action_arms("panda") == {"move": "main"}
    assert study_reach("panda") == {"main": ("posa", "posb", "posc", "posm")}
    assert "posa" not in study_reach()["left"]


def test_reach_predicates_are_per_arm_and_read_in_words():
    assert reach_facts({"main": ["posa"]}) == {lit("reaches_main", "posa").atom}
    assert is_reach("reaches_main") and arm_of("reaches_main") == "main"
    assert not is_reach("reaches_nowhere")
    assert say(lit("reaches_main", "posa", positive=False)) == (
        "the main arm does not reach position A")


def test_the_gui_offers_the_robots_arms_the_cup_first():
    from iropro_drake.web.pages import _arm_choices

    baxter = _arm_choices(robots.robot().arms)
    assert [(a["value"], a["label"]) for a in baxter] == [
        ("right", "Right arm (suction)"), ("left", "Left arm (claw)")]
    panda = _arm_choices(robots.robot("panda").arms)
    assert [(a["value"], a["gripper"]) for a in panda] == [("main", "claw")]
