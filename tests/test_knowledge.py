"""World knowledge on the ground floor: the type rules' static facts and domain types."""

import pytest

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge import default_types, static_atoms
from iropro_drake.knowledge.rules import DEFAULT_TYPES_FILE, load_types
from iropro_drake.world import Atom


def facts(*atoms):
    return {Atom(predicate=a[0], args=a[1:]) for a in atoms}


def test_static_atoms_of_a_house_on_two_positions():
    types = {"posa": "position", "posb": "position", "base1": "base", "cube1": "cube",
             "roof1": "roof"}
    atoms = static_atoms(types)
    assert {a for a in atoms if a.predicate == "flat"} == facts(
        ("flat", "posa"), ("flat", "posb"), ("flat", "base1"), ("flat", "cube1"))
    # a position is never thin, even if a types file said so; only the blocks are
    assert {a for a in atoms if a.predicate == "thin"} == facts(("thin", "cube1"),
                                                                 ("thin", "roof1"))
    stackable = {a.args for a in atoms if a.predicate == "stackable"}
    assert ("roof1", "cube1") in stackable and ("cube1", "roof1") not in stackable
    assert ("base1", "posa") in stackable and ("base1", "cube1") not in stackable
    assert not any(top == under for top, under in stackable)
    assert not any(top.startswith("pos") for top, _ in stackable)  # a position stays put


def test_static_atoms_follow_the_knowledge_given(tmp_path):
    text = DEFAULT_TYPES_FILE.read_text().replace("thin: [cube, roof]", "thin: [cube, position]")
    (tmp_path / "types.yaml").write_text(text)
    custom = load_types(tmp_path / "types.yaml")
    types = {"posa": "position", "roof1": "roof", "cube1": "cube"}
    thin = {a for a in static_atoms(types, custom) if a.predicate == "thin"}
    assert thin == facts(("thin", "cube1"))
    assert {a for a in static_atoms(types) if a.predicate == "thin"} == facts(
        ("thin", "cube1"), ("thin", "roof1"))


def test_the_domain_types_are_the_study_blocks_and_the_discs_are_added_later():
    knowledge = default_types()
    assert knowledge.domain_parents() == {
        "position": "element", "obj": "element", "cube": "obj", "base": "obj", "roof": "obj"}
    assert {"small_disc", "medium_disc", "large_disc"} <= set(knowledge.hierarchy)
    assert not any(t.endswith("_disc") for t in knowledge.domain_types)


def test_a_domain_type_without_its_parent_is_refused(tmp_path):
    text = DEFAULT_TYPES_FILE.read_text().replace(
        "domain_types: [position, obj, cube, base, roof]", "domain_types: [position, cube]")
    (tmp_path / "types.yaml").write_text(text)
    with pytest.raises(UserInputError, match="domain_types.*'cube'.*'obj'"):
        load_types(tmp_path / "types.yaml")
