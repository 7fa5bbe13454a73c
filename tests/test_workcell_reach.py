"""Reach by inverse kinematics, as the planner gets it: what each arm reaches with its
tool pointing down, for positions and for blocks where they stand."""

from __future__ import annotations

from iropro_drake.planning.study import STUDY_REACH


def test_positions_each_arm_reaches_are_what_the_study_assumes(workcell):
    world = workcell.reset("task8")
    positions = [lm for lm in world.landmarks if lm.type == "position"]
    reach = workcell.reach(positions)
    assert {arm: tuple(names) for arm, names in reach.items()} == STUDY_REACH


def test_a_block_is_reached_where_it_stands(workcell):
    world = workcell.reset("task8")  # cube1 on A, base1 on B, roof1 on C
    reach = workcell.reach([lm for lm in world.landmarks if lm.type != "position"])
    assert "cube1" not in reach["left"] and "cube1" in reach["right"]
    assert {"base1", "roof1"} <= set(reach["left"]) & set(reach["right"])


def test_reach_is_in_the_exported_pddl(workcell, study):
    _, library, _, _ = study
    workcell.reset("task8")
    result = workcell.plan(library, ["(on cube1 base1)", "(on roof1 cube1)"])
    assert result.ok
    assert "(reaches_right posa)" in result.problem_pddl
    assert "(reaches_left posa)" not in result.problem_pddl
    assert "(reaches_left ?obj)" in result.domain_pddl and "(when" in result.domain_pddl
