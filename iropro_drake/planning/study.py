"""The iRoPro user study's eight tasks (and the Tower of Hanoi), one canonical list.

As the paper lists them (task: main solution):

1 move a BASE: create a new action by demonstration (suction ``move``)
2 move a BASE to any position: create a new problem
3 swap two BASEs: the condition "is clear" (here it comes with the demonstration)
4 stack a CUBE on a BASE: modify types (OBJECT)
5 do not stack a CUBE on a ROOF: add the condition "is stackable"
6 move a ROOF: create a new action by demonstration (claw ``claw_move``)
7 stack a ROOF on a CUBE: modify types (ELEMENT)
8 build a house (BASE, CUBE, ROOF)

Each task names its scene (``diagrams/<scene>.yaml``), what the user teaches (a
demonstration: arm, block, target) and the edits they make (operations of
``planning.edits``, which ``teaching.ActionLibrary`` offers under the same names), the goal
and the plans that are right. ``study_domains()`` builds the domains symbolically
(demonstrations inferred from the before/after states) for the planning tests; the
workcell's study session does the same physically. Reach: which arm reaches which
position pointing down is the robot's (``study_reach``, from its scenario file, checked
by IK in the tests; the first robot's claw does not reach A); the system adds reach to every
taught action, so no edit is needed for it.

The robot decides the taught actions: with a suction cup and a claw, ``move`` is taught
with the cup's arm and ``claw_move`` (task 6) with the claw's; a robot with only a claw
teaches ``move`` with it in task 1, and that one action (after task 4's and 5's edits)
also moves the roofs of tasks 6 to 8 (``study_tasks(robot)``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache

from iropro_drake.knowledge.grippers import holdable
from iropro_drake.knowledge.rules import default_types, static_atoms
from iropro_drake.planning import edits
from iropro_drake.planning.hold import HOLD_PREDICATES, hold_facts, with_hold
from iropro_drake.planning.inference import infer_action
from iropro_drake.planning.model import Domain, Literal, Problem, TypedName, atom, lit
from iropro_drake.planning.plans import PlanStep
from iropro_drake.planning.problems import load_partial_domain
from iropro_drake.planning.reach import reach_facts, with_reach
from iropro_drake.positions import position_names
from iropro_drake.robots import robot as robot_names
from iropro_drake.vocabulary import POSITION_TYPE
from iropro_drake.world import Atom


def study_reach(robot: str | None = None) -> dict[str, tuple[str, ...]]:
    """Which positions each arm of ``robot`` (None: the default robot) reaches with its
    tool pointing down (its scenario's ``reach``); a block is reached where its stack
    stands."""
    return dict(robot_names(robot).reach)


STUDY_REACH = study_reach()  # the default robot's
# Parameters a pick-and-place program's keyframes are relative to (the block and where it
# goes); the arm must reach them.
PICK_AND_PLACE_ANCHORS = ("?obj", "?to")


def object_type(name: str) -> str:
    if name in position_names():
        return POSITION_TYPE
    return name.rstrip("0123456789").rstrip("_")


def scene(stacks: Mapping[str, tuple[str, ...]]) -> frozenset[Atom]:
    """Dynamic atoms (on, clear) of stacks listed bottom to top on each position."""
    atoms = set()
    for position in position_names():
        column = (position, *stacks.get(position, ()))
        atoms |= {atom("on", top, below) for below, top in zip(column, column[1:], strict=False)}
        atoms.add(atom("clear", column[-1]))
    return frozenset(atoms)


def static_facts(objects: list[str]) -> frozenset[Atom]:
    """flat, thin and stackable facts, from the same type rules perception uses."""
    return static_atoms({e: object_type(e) for e in (*position_names(), *objects)})


def stack_reach(
    stacks: Mapping[str, tuple[str, ...]], reach: Mapping[str, Iterable[str]] | None = None
) -> frozenset[Atom]:
    """Reach facts for positions and for each block (the reach of its stack's position);
    ``reach`` defaults to the default robot's."""
    reach = STUDY_REACH if reach is None else reach
    reached = {}
    for arm, positions in reach.items():
        names = set(positions)
        names |= {b for p, column in stacks.items() if p in names for b in column}
        reached[arm] = sorted(names)
    return reach_facts(reached)


def scene_problem(
    name: str, stacks: Mapping[str, tuple[str, ...]], goals: tuple[Literal, ...],
    robot: str | None = None,
) -> Problem:
    blocks = sorted({b for column in stacks.values() for b in column})
    objects = [TypedName(p, POSITION_TYPE) for p in position_names()]
    objects += [TypedName(b, object_type(b)) for b in blocks]
    holds = hold_facts(holdable(HOLD_PREDICATES, {b: object_type(b) for b in blocks},
                                robot_names(robot).claw))
    init = scene(stacks) | static_facts(blocks) | stack_reach(stacks, study_reach(robot)) | holds
    return Problem(name, "iropro", tuple(objects), init, goals)


@dataclass(frozen=True)
class Edit:
    """One user edit: an operation of ``planning.edits`` (and of ``ActionLibrary``)."""

    operation: str
    args: tuple

    def apply(self, target):
        if isinstance(target, Domain):
            return getattr(edits, self.operation)(target, *self.args)
        return getattr(target, self.operation)(*self.args)

    def __str__(self) -> str:
        return f"{self.operation}{self.args}"


@dataclass(frozen=True)
class Demonstration:
    """The user shows ``action`` with ``arm``: ``block`` from where it stands onto
    ``target`` (a landmark)."""

    action: str
    arm: str
    block: str
    target: str


@dataclass(frozen=True)
class StudyTask:
    number: int
    title: str
    solution: str  # the paper's main solution
    scene: str  # diagrams/<scene>.yaml
    stacks: Mapping[str, tuple[str, ...]]  # the scene as stacks (what perception sees)
    goals: tuple[Literal, ...]
    plans: tuple[tuple[PlanStep, ...], ...]  # the right plans (the first is shown)
    teach: Demonstration | None = None
    edits: tuple[Edit, ...] = ()
    domain: Domain = field(default=None, compare=False)  # the user's domain after it
    problem: Problem = field(default=None, compare=False)
    robot: str | None = None  # whose study (None: the default robot's)

    @property
    def plan(self) -> tuple[PlanStep, ...]:
        return self.plans[0]

    @property
    def goal_texts(self) -> tuple[str, ...]:
        return tuple(g.to_pddl() for g in self.goals)

    def planning_domain(self) -> Domain:
        """The domain with reach, as the planner gets it."""
        return study_planning_domain(self.domain, self.robot)


def study_planning_domain(domain: Domain, robot: str | None = None) -> Domain:
    arms = {
        name: arm for name, arm in action_arms(robot).items()
        if name in {a.name for a in domain.actions}
    }
    anchored = {name: PICK_AND_PLACE_ANCHORS for name in arms}
    return with_hold(with_reach(domain, arms, anchored), arms)


def action_arms(robot: str | None = None) -> dict[str, str]:
    """The arm each study action is taught with on ``robot``: ``move`` with the suction
    cup's arm and ``claw_move`` with the claw's; with a claw alone, ``move`` with it."""
    names = robot_names(robot)
    cup, claw = names.arm_with("suction"), names.arm_with("claw")
    if cup is None:
        return {"move": claw}
    return {"move": cup} | ({"claw_move": claw} if claw is not None else {})


def _steps(*texts: str) -> tuple[PlanStep, ...]:
    return tuple(PlanStep.parse(t) for t in texts)


def _edit(operation: str, *args) -> Edit:
    return Edit(operation, args)


def _on(x: str, y: str) -> Literal:
    return lit("on", x, y)


# (title, solution, scene stacks, goals, plans, teach, edits)
_TASKS = (
    (
        "move a BASE",
        "create a new action by demonstration",
        {"posc": ("base1",)},
        (_on("base1", "posm"),),
        (_steps("move base1 posc posm"),),
        Demonstration("move", "", "base1", "posb"),
        (),
    ),
    (
        "move a BASE to any position",
        "create a new problem",
        {"posb": ("base1",), "posc": ("cube1",)},
        (_on("base1", "posa"),),
        (_steps("move base1 posb posa"),),
        None,
        (),
    ),
    (
        "swap two BASEs",
        "is clear: the target must be clear (came with the demonstration)",
        {"posa": ("base2",), "posb": ("base1",), "posc": ("roof1",)},
        (_on("base1", "posa"), _on("base2", "posb")),
        (
            _steps("move base1 posb posm", "move base2 posa posb", "move base1 posm posa"),
            _steps("move base2 posa posm", "move base1 posb posa", "move base2 posm posb"),
        ),
        None,
        (),
    ),
    (
        "stack a CUBE on a BASE",
        "modify types (OBJECT)",
        {"posc": ("cube1",), "posm": ("base1",)},
        (_on("cube1", "base1"),),
        (_steps("move cube1 posc base1"),),
        None,
        (
            _edit("generalise_parameter", "move", "?obj", "OBJECT"),
            _edit("generalise_parameter", "move", "?from", "ELEMENT"),
            _edit("generalise_parameter", "move", "?to", "ELEMENT"),
            _edit("add_precondition", "move", "(clear ?obj)"),
        ),
    ),
    (
        "do not stack a CUBE on a ROOF",
        "add the condition is stackable",
        {"posa": ("cube2",), "posb": ("roof1",), "posc": ("cube1",), "posm": ("base1", "roof2")},
        (lit("clear", "posa"),),
        (_steps("move cube2 posa cube1"),),
        None,
        (_edit("add_precondition", "move", "(stackable ?obj ?to)"),),
    ),
    (
        "move a ROOF with the claw",
        "create a new action by demonstration",
        {"posb": ("base1",), "posc": ("roof1",)},
        (_on("roof1", "posm"),),
        (_steps("claw_move roof1 posc posm"),),
        Demonstration("claw_move", "", "roof1", "posm"),
        (),  # no "(flat ?obj)" on move: the system knows the cup cannot hold a roof
    ),
    (
        "stack a ROOF on a CUBE",
        "modify types (ELEMENT)",
        {"posc": ("roof1",), "posm": ("cube1",)},
        (_on("roof1", "cube1"),),
        (_steps("claw_move roof1 posc cube1"),),
        None,
        (
            _edit("generalise_parameter", "claw_move", "?from", "ELEMENT"),
            _edit("generalise_parameter", "claw_move", "?to", "ELEMENT"),
            _edit("add_precondition", "claw_move", "(clear ?obj)"),
            _edit("add_precondition", "claw_move", "(stackable ?obj ?to)"),
        ),
    ),
    (
        "build a house",
        "use what was taught",
        {"posa": ("cube1",), "posb": ("base1",), "posc": ("roof1",)},
        (_on("cube1", "base1"), _on("roof1", "cube1")),
        (_steps("move cube1 posa base1", "claw_move roof1 posc cube1"),),
        None,
        (),
    ),
)


def demonstrated(demo: Demonstration, stacks: Mapping[str, tuple[str, ...]]):
    """The action inferred from a demonstration on ``stacks`` (symbolic)."""
    before = {p: column for p, column in stacks.items()}
    after = {p: tuple(b for b in column if b != demo.block) for p, column in stacks.items()}
    after[demo.target] = (*after.get(demo.target, ()), demo.block)
    blocks = sorted({b for column in stacks.values() for b in column})
    types = {n: object_type(n) for n in (*position_names(), *blocks)}
    statics = static_facts(blocks)
    return infer_action(
        demo.action, scene(before) | statics, scene(after) | statics, types, program_id=demo.action
    )


def _one_action_rows(rows):
    """The task rows for a robot whose one gripper holds every block: ``move`` does it
    all, so task 6 teaches nothing and task 7's edits were made in tasks 4 and 5."""
    one = []
    for title, solution, stacks, goals, plans, teach, task_edits in rows:
        if teach is not None and teach.action == "claw_move":
            teach, solution = None, "use move: the one gripper holds a ROOF too"
        if any(e.args[0] == "claw_move" for e in task_edits):
            task_edits, solution = (), "nothing to edit: move was widened in tasks 4 and 5"
        plans = tuple(tuple(PlanStep("move", s.args) if s.action == "claw_move" else s
                            for s in plan) for plan in plans)
        one.append((title, solution, stacks, goals, plans, teach, task_edits))
    return tuple(one)


def study_tasks(robot: str | None = None) -> tuple[StudyTask, ...]:
    """The eight tasks as the user does them on ``robot`` (None: the default robot)."""
    return _study_tasks(robot_names(robot).folder)


@cache
def _study_tasks(robot: str) -> tuple[StudyTask, ...]:
    arms = action_arms(robot)
    rows = _TASKS if "claw_move" in arms else _one_action_rows(_TASKS)
    tasks = []
    domain = load_partial_domain()
    for number, (title, solution, stacks, goals, plans, teach, task_edits) in enumerate(
        rows, start=1
    ):
        if teach is not None:
            teach = dataclasses.replace(teach, arm=arms[teach.action])
            domain = edits.add_action(domain, demonstrated(teach, stacks))
        for edit in task_edits:
            domain = edit.apply(domain)
        problem = scene_problem(f"task{number}", stacks, goals, robot)
        tasks.append(
            StudyTask(number, title, solution, f"task{number}", stacks, goals, plans,
                      teach, task_edits, domain, problem, robot)
        )
    return tuple(tasks)


def study_domains(robot: str | None = None) -> tuple[Domain, ...]:
    """The user's domain after each task's teaching or edits, tasks 1 to 8."""
    return tuple(task.domain for task in study_tasks(robot))


HANOI_STACKS = {"posc": ("large_disc1", "medium_disc1", "small_disc1"), "posa": ("base1",)}
HANOI_GOALS = (
    _on("small_disc1", "medium_disc1"),
    _on("medium_disc1", "large_disc1"),
    _on("large_disc1", "posb"),
)
HANOI_MOVES = 7


def hanoi_types() -> dict[str, str]:
    """The disc types perception knows, for ``add_types`` on the study's final domain."""
    return {t: p for t, p in default_types().hierarchy.items() if t.endswith("_disc")}


def hanoi_problem(robot: str | None = None) -> Problem:
    return scene_problem("hanoi", HANOI_STACKS, HANOI_GOALS, robot)
