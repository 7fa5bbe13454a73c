"""Model, inference from a demonstration, edits and their rules, PDDL reading and writing."""

from __future__ import annotations

import pytest
from planning_domains import stages, tasks

from iropro_drake.errors import UserInputError
from iropro_drake.knowledge import default_types
from iropro_drake.paths import PLANNERS_DIR
from iropro_drake.planning import edits
from iropro_drake.planning.benchmarks import benchmark_files
from iropro_drake.planning.edits import EditRejected
from iropro_drake.planning.inference import infer_action
from iropro_drake.planning.model import (
    Action,
    Domain,
    ModelError,
    PredicateSignature,
    TypedName,
    TypeHierarchy,
    atom,
    display_type,
    lit,
)
from iropro_drake.planning.pddl_io import (
    parse_domain,
    parse_plan,
    parse_problem,
    read_domain,
    read_problem,
    write_domain,
    write_problem,
)
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.problems import load_partial_domain, problem_from_world
from iropro_drake.world import Atom, Landmark, Pose, WorldState

POSITIONS = {"posa": "position", "posb": "position", "posc": "position", "posm": "position"}


@pytest.fixture(scope="module")
def partial():
    return load_partial_domain()


@pytest.fixture(scope="module")
def move_domain():
    return stages()["move_cube"]


# ---------------------------------------------------------------- the partial domain


def test_partial_domain_is_loaded_from_its_file(partial):
    assert sorted(p.name for p in partial.predicates) == [
        "claw_can_hold",
        "clear",
        "flat",
        "on",
        "reaches_left",
        "reaches_right",
        "stackable",
        "suction_can_hold",
        "thin",
    ]
    assert partial.predicate("reaches_left").params[0].type == "element"
    assert partial.predicate("claw_can_hold").params[0].type == "obj"  # blocks, not positions
    assert partial.types.ancestors("base") == ("base", "obj", "element", "object")
    assert partial.types.ancestors("position") == ("position", "element", "object")
    assert partial.actions == ()
    assert set(partial.types.names()) == {
        "object",
        "element",
        "position",
        "obj",
        "cube",
        "base",
        "roof",
    }
    assert display_type("obj") == "OBJECT"
    # the types are the world knowledge's, the file is this domain written out
    assert dict(partial.types.parents) == {"element": "object"} | default_types().domain_parents()
    assert read_domain(PLANNERS_DIR / "iropro-domain.pddl") == partial


def test_type_hierarchy_rejects_object_as_a_declared_type_and_cycles():
    with pytest.raises(ModelError, match="built-in root"):
        TypeHierarchy.of({"object": "element", "element": "object"})
    with pytest.raises(ModelError) as error:
        TypeHierarchy.of({"a": "b", "b": "a"})
    assert error.value.code == "type-cycle"
    with pytest.raises(ModelError) as error:
        TypeHierarchy.of({"a": "nothing"})
    assert error.value.code == "unknown-type"


def test_domain_rejects_inconsistent_actions_on_creation(partial):
    bad = Action("move", (TypedName("?x", "cube"),), (lit("on", "?x"),))
    with pytest.raises(ModelError) as error:
        Domain("d", partial.types, partial.predicates, (bad,))
    assert error.value.code == "wrong-arity"
    strict = PredicateSignature("holds", (TypedName("?b", "base"),))
    with pytest.raises(ModelError) as error:
        Domain(
            "d",
            partial.types,
            (strict,),
            (Action("a", (TypedName("?c", "cube"),), (lit("holds", "?c"),)),),
        )
    assert error.value.code == "type-mismatch"


# ---------------------------------------------------------------- inference


def test_inference_gives_the_papers_move_action_with_negative_effects():
    """Move a CUBE from A to B: the paper's action model, delete effects included."""
    o1 = {
        atom("on", "cube1", "posa"),
        atom("clear", "cube1"),
        atom("clear", "posb"),
        atom("clear", "posc"),
        atom("flat", "cube1"),
    }
    o2 = {
        atom("on", "cube1", "posb"),
        atom("clear", "cube1"),
        atom("clear", "posa"),
        atom("clear", "posc"),
        atom("flat", "cube1"),
    }
    action = infer_action("Move", o1, o2, {"cube1": "cube", **POSITIONS}, program_id="kf-7")
    assert action == Action(
        name="move",
        parameters=(
            TypedName("?obj", "cube"),
            TypedName("?from", "position"),
            TypedName("?to", "position"),
        ),
        preconditions=(lit("on", "?obj", "?from"), lit("clear", "?to")),
        add_effects=(atom("on", "?obj", "?to"), atom("clear", "?from")),
        del_effects=(atom("on", "?obj", "?from"), atom("clear", "?to")),
        program_id="kf-7",
    )
    assert "(not (on ?obj ?from))" in write_domain(edits.add_action(load_partial_domain(), action))


def test_inference_reads_world_states_and_types_from_landmarks():
    def world(on_what: str) -> WorldState:
        marks = [
            Landmark(name=n, type=t, pose=Pose(), dims=(0.05, 0.05, 0.05))
            for n, t in {"base1": "base", **POSITIONS}.items()
        ]
        atoms = [Atom(predicate="on", args=("base1", on_what))]
        return WorldState(landmarks=tuple(marks), atoms=tuple(atoms))

    action = infer_action("shift", world("posc"), world("posm"), None)
    assert [(p.name, p.type) for p in action.parameters] == [
        ("?obj", "base"),
        ("?from", "position"),
        ("?to", "position"),
    ]


def test_inference_rejects_an_empty_demonstration_and_untyped_objects():
    same = {atom("on", "cube1", "posa")}
    with pytest.raises(UserInputError, match="changed nothing"):
        infer_action("move", same, same, {"cube1": "cube", **POSITIONS})
    with pytest.raises(UserInputError, match="unknown type for cube1"):
        infer_action("move", same, {atom("on", "cube1", "posb")}, POSITIONS)


def test_problem_from_world_types_objects_by_landmark_type():
    marks = (
        Landmark(name="cube1", type="cube", pose=Pose(), dims=(0.05, 0.05, 0.05)),
        Landmark(name="posa", type="position", pose=Pose(), dims=(0.1, 0.1, 0.0)),
    )
    world = WorldState(landmarks=marks, atoms=(Atom(predicate="on", args=("cube1", "posa")),))
    problem = problem_from_world(world, [lit("clear", "posa")])
    assert problem.object_types == {"cube1": "cube", "posa": "position"}
    assert problem.init == frozenset(world.atoms)
    # A block seen as a disc is an OBJECT to a domain without discs (a knocked block
    # measured like one made every replan of an evaluation run fail).
    disc = Landmark(name="small_disc1", type="small_disc", pose=Pose(), dims=(0.07, 0.07, 0.03))
    seen = WorldState(landmarks=(*marks, disc), atoms=world.atoms)
    assert problem_from_world(seen, []).object_types["small_disc1"] == "obj"
    unknown = Landmark(name="cup1", type="cup", pose=Pose(), dims=(0.07, 0.07, 0.03))
    with pytest.raises(UserInputError, match="unknown type CUP"):
        problem_from_world(WorldState(landmarks=(*marks, unknown), atoms=world.atoms), [])
    bad = WorldState(landmarks=marks, atoms=(Atom(predicate="ontop", args=("cube1",)),))
    with pytest.raises(UserInputError, match="unknown predicate 'ontop'"):
        problem_from_world(bad, [])


# ---------------------------------------------------------------- edits


def test_generalise_copy_rename_and_program_edits(move_domain):
    d = edits.generalise_parameter(move_domain, "move", "obj", "OBJECT")
    assert d.action("move").parameter("obj").type == "obj"
    d = edits.generalise_parameter(d, "move", "?obj", "element")
    assert d.action("move").parameter("obj").type == "element"
    d = edits.copy_action(d, "move", "Shift")
    assert d.action("shift").preconditions == d.action("move").preconditions
    d = edits.rename_action(d, "shift", "slide")
    assert [a.name for a in d.actions] == ["move", "slide"]
    d = edits.attach_program(d, "slide", "program-12")
    assert d.action("slide").program_id == "program-12"
    d = edits.remove_precondition(d, "slide", "(clear ?to)")
    d = edits.remove_effect(d, "slide", "(clear ?to)", positive=False)
    assert lit("clear", "?to") not in d.action("slide").preconditions
    d = edits.add_precondition(d, "slide", "(not (on ?obj ?to))")
    assert lit("on", "?obj", "?to", positive=False) in d.action("slide").preconditions


@pytest.mark.parametrize(
    ("edit", "code", "words"),
    [
        (
            lambda d: edits.add_precondition(d, "move", "(clear ?obj ?to)"),
            "wrong-arity",
            "clear takes 1 argument",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(ontop ?obj)"),
            "unknown-predicate",
            "unknown predicate 'ontop'",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(clear ?x)"),
            "unknown-variable",
            "unknown variable ?x",
        ),
        (
            lambda d: edits.generalise_parameter(d, "move", "obj", "BASE"),
            "not-more-general",
            "BASE is not more general than CUBE",
        ),
        (
            lambda d: edits.generalise_parameter(d, "move", "obj", "TABLE"),
            "unknown-type",
            "unknown type TABLE",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(on ?from ?obj)"),
            "position-on-something",
            "?from is a position",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(on ?obj ?obj)"),
            "on-itself",
            "nothing can be on itself",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(clear ?to)"),
            "duplicate",
            "already a precondition",
        ),
        (lambda d: edits.add_effect(d, "move", "(on ?obj ?to)"), "duplicate", "already an effect"),
        (
            lambda d: edits.add_precondition(d, "move", "(on ?obj ?to)"),
            "one-on-two",
            "?obj would be on both ?from and ?to",
        ),
        (
            lambda d: edits.remove_effect(d, "move", "(on ?obj ?from)", positive=False),
            "one-on-two",
            "after the action, ?obj would be on both",
        ),
        (
            lambda d: edits.remove_effect(d, "move", "(clear ?to)", positive=False),
            "clear-but-covered",
            "?to would be clear while ?obj is on it",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(clear ?from)"),
            "clear-but-covered",
            "?from would be clear while ?obj is on it",
        ),
        (
            lambda d: edits.add_precondition(d, "move", "(not (clear ?to))"),
            "contradiction",
            "both (clear ?to) and (not (clear ?to))",
        ),
        (
            lambda d: edits.add_effect(d, "move", "(on ?obj ?from)"),
            "contradiction",
            "both add and delete",
        ),
        (lambda d: edits.copy_action(d, "move", "move"), "duplicate-action", "already"),
        (lambda d: edits.rename_action(d, "move", "2move"), "bad-name", "start with a letter"),
        (
            lambda d: edits.remove_precondition(d, "jump", "(clear ?to)"),
            "unknown-action",
            "no action called 'jump'",
        ),
    ],
)
def test_each_edit_rule_rejects_its_bad_input(move_domain, edit, code, words):
    with pytest.raises(EditRejected) as error:
        edit(move_domain)
    assert error.value.code == code
    assert words in str(error.value)
    assert error.value.exit_code == 2


def test_two_objects_on_one_position_is_rejected(partial):
    pair = Action(
        "pair",
        (TypedName("?a", "cube"), TypedName("?b", "cube"), TypedName("?p", "position")),
        (lit("on", "?a", "?p"), lit("on", "?b", "?p")),
    )
    with pytest.raises(EditRejected) as error:
        edits.add_action(partial, pair)
    assert error.value.code == "two-on-one"
    assert "?a and ?b would both be on ?p" in str(error.value)


# ---------------------------------------------------------------- PDDL writer and reader


@pytest.mark.parametrize("task", tasks(), ids=lambda t: t.problem.name)
def test_write_read_round_trip(task):
    domain_text = write_domain(task.domain)
    assert write_domain(task.domain) == domain_text  # deterministic
    assert parse_domain(domain_text) == task.domain
    problem_text = write_problem(task.problem)
    assert parse_problem(problem_text, domain=task.domain) == task.problem


def test_generated_files_in_planners_match_their_generators():
    stale = [str(p) for p, text in benchmark_files().items() if p.read_text() != text]
    assert stale == [], "run: python -m iropro_drake.planning.benchmarks"


FOREIGN_DOMAIN = (PLANNERS_DIR / "foreign" / "gripper.pddl").read_text()


def test_reader_accepts_foreign_typed_strips_with_constants_and_zero_ary_predicates():
    domain = parse_domain(FOREIGN_DOMAIN, "gripper.pddl")
    assert domain.name == "gripper-like"
    assert domain.types.is_subtype("ball", "thing")
    assert domain.constant_types == {"left": "gripper", "right": "gripper"}
    assert domain.predicate("lights-on").arity == 0
    pick = domain.action("pick")
    assert lit("carry", "?b", "?g", positive=False) in pick.preconditions
    assert domain.action("switch").preconditions == (lit("lights-on", positive=False),)
    assert parse_domain(write_domain(domain)) == domain


def test_reader_accepts_untyped_strips():
    hanoi = read_domain(PLANNERS_DIR / "hanoi" / "domain.pddl")
    assert {p.type for p in hanoi.action("move").parameters} == {"object"}
    problem = read_problem(PLANNERS_DIR / "hanoi" / "hanoi-3.pddl", hanoi)
    assert atom("on", "d3", "peg1") in problem.init
    assert parse_domain(write_domain(hanoi)) == hanoi


def test_reader_reads_any_letter_case_like_fast_downward():
    ipc = read_domain(PLANNERS_DIR / "foreign" / "blocksworld-ipc.pddl")
    assert ipc.name == "blocks"
    assert [a.name for a in ipc.actions] == ["pick-up", "put-down", "stack", "unstack"]
    assert lit("handempty") in ipc.action("pick-up").preconditions
    problem = read_problem(PLANNERS_DIR / "foreign" / "blocksworld-ipc-4-0.pddl", ipc)
    assert problem.name == "blocks-4-0" and lit("on", "d", "c") in problem.goals
    lower = GOOD_MOVE.format(pre="(Clear ?Y)")
    shouted = (
        lower.upper()
        .replace("(:ACTION MOVE", "; program: Move_Program-7\n  (:Action MOVE")
        .replace(":TYPING", ":Typing")
    )
    domain = parse_domain(shouted)
    assert domain == parse_domain(lower.replace("(:action", "; program: Move_Program-7\n(:action"))
    assert domain.action("move").program_id == "Move_Program-7"  # comments keep their case
    with pytest.raises(UserInputError, match=r"^d:8: .*unknown predicate 'ontop'"):
        parse_domain(GOOD_MOVE.format(pre="(ONTOP ?X ?Y)"), "d")


GOOD_MOVE = """(define (domain d)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x ?y - block) (clear ?x - block))
  (:action move
    :parameters (?x ?y - block)
    :precondition (and (clear ?x)
                       {pre})
    :effect (on ?x ?y)))
"""


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        (GOOD_MOVE.replace(":precondition", ":precondtion"), 7, "unexpected ':precondtion'"),
        (GOOD_MOVE.format(pre="(clear ?y)")[:-3], 9, "a ')' is missing"),
        (GOOD_MOVE.format(pre="(ontop ?x ?y)"), 8, "unknown predicate 'ontop'"),
        (GOOD_MOVE.format(pre="(on ?x)"), 8, "on takes 2 argument(s)"),
        (GOOD_MOVE.format(pre="(clear ?z)"), 8, "unknown variable ?z"),
        (GOOD_MOVE.format(pre="(or (clear ?y) (clear ?x))"), 2, "disjunctive"),
        (GOOD_MOVE.format(pre="").replace(":typing", ":typing :fluents"), 2, ":fluents is not"),
    ],
)
def test_reader_reports_errors_as_file_line_message(text, line, words):
    with pytest.raises(UserInputError) as error:
        parse_domain(text, "bad.pddl")
    message = str(error.value)
    assert message.startswith(f"bad.pddl:{line}: "), message
    assert words.lower() in message.lower()


def test_problem_errors_name_the_file_and_line(move_domain):
    text = write_problem(tasks()[0].problem).replace("(on cube1 posc)", "(on cube1\n    table)")
    with pytest.raises(UserInputError) as error:
        parse_problem(text, "p.pddl", move_domain)
    assert str(error.value).startswith("p.pddl:")
    assert "unknown object table" in str(error.value)
    line = int(str(error.value).split(":")[1])
    assert "(on cube1" in text.splitlines()[line - 1]


def test_plan_reader_skips_comments_and_reports_bad_lines():
    steps = parse_plan("(move A posa posb)\n; cost = 1 (unit cost)\n")
    assert [s.to_pddl() for s in steps] == ["(move a posa posb)"]
    with pytest.raises(UserInputError, match=r"^plan.txt:2: expected"):
        parse_plan("(move a b c)\nmove a b\n", "plan.txt")
    with pytest.raises(UserInputError, match=r"^plan.txt:1: expected"):
        parse_plan("(move (a) b)\n", "plan.txt")


@pytest.mark.parametrize("text", ["(move cube1 posc posb)", "  (MOVE Cube1 posc posb) ",
                                  "move cube1 posc posb", "( move  cube1 posc posb )"])
def test_a_plan_step_reads_the_same_however_it_is_written(text):
    step = PlanStep.parse(text)
    assert step == PlanStep("move", ("cube1", "posc", "posb"))
    assert PlanStep.parse(step.to_pddl()) == step


@pytest.mark.parametrize("text", ["", "()", "  ", "((move a))", "(move (a) b)", "(move a"])
def test_a_plan_step_that_is_none_is_refused(text):
    with pytest.raises(ModelError) as error:
        PlanStep.parse(text)
    assert error.value.code == "bad-step"


def test_package_exports_the_api():
    import iropro_drake.planning as planning
    from iropro_drake.planning import explain, infer_action, review, solve, validate_plan

    assert all(callable(f) for f in (explain, infer_action, review, solve, validate_plan))
    assert all(hasattr(planning, name) for name in planning.__all__)


def test_one_vocabulary_for_the_shared_type_names(partial):
    from iropro_drake import robots, vocabulary
    from iropro_drake.planning.model import PDDL_ROOT_TYPE

    assert partial.types.ancestors(vocabulary.OBJECT_TYPE) == (
        vocabulary.OBJECT_TYPE,
        vocabulary.ELEMENT_TYPE,
        PDDL_ROOT_TYPE,
    )
    assert partial.types.is_subtype(vocabulary.POSITION_TYPE, vocabulary.ELEMENT_TYPE)
    # the type rules' root is ELEMENT, planning's is PDDL's built-in object above it
    assert vocabulary.ELEMENT_TYPE != PDDL_ROOT_TYPE
    assert default_types().ancestors(vocabulary.OBJECT_TYPE) == [
        vocabulary.OBJECT_TYPE,
        vocabulary.ELEMENT_TYPE,
    ]
    assert display_type(vocabulary.OBJECT_TYPE) == "OBJECT"
    assert set(robots.gripper_of_arm()) == set(robots.ARMS)
