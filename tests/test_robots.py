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


def test_what_the_claw_holds_comes_from_the_robots_hand():
    """Each robot's claw is its scenario's: the Franka hand opens to 80 mm and shuts its
    pads together, Baxter's claw 76.6 mm down to 35 mm; a block 7.3 cm across fits only
    the first, one 3.6 cm across is gripped only by it too."""
    from iropro_drake.knowledge.blocks import BlockModel
    from iropro_drake.knowledge.grippers import CLAW, ClawGeometry, holdable, why_not_held
    from iropro_drake.planning.study import scene_problem

    panda, baxter = robots.robot("panda").claw, robots.robot().claw
    assert panda == ClawGeometry(closed_opening=0.0, finger_travel=0.04)
    assert baxter == CLAW
    wide = BlockModel("wide", (0.073, 0.073, 0.05), 0.1, None)
    narrow = BlockModel("narrow", (0.036, 0.036, 0.05), 0.1, None)
    assert why_not_held("claw", wide, panda) is None
    assert why_not_held("claw", wide, baxter).endswith("opens round 7.1 cm at most")
    assert why_not_held("claw", narrow, panda) is None
    assert "close past it" in why_not_held("claw", narrow, baxter)
    assert holdable(["claw"], {"cube1": "cube"}, panda) == {"claw": ["cube1"]}
    problem = scene_problem("t", {"posc": ("cube1",)}, (), robot="panda")
    assert lit("claw_can_hold", "cube1").atom in problem.init
