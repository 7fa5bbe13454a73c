"""Problems: the initial state (detected, rows editable), the goal rows, the plan."""

from __future__ import annotations

from fastapi import APIRouter, Response, status

from iropro_drake.errors import UserInputError
from iropro_drake.planning import edits
from iropro_drake.planning.model import ModelError
from iropro_drake.web import actions as docs
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import ERRORS, Id, ProblemIn, ProblemOut, ProblemPatch
from iropro_drake.world import Atom, WorldState

router = APIRouter(prefix="/api", tags=["problems"], responses=ERRORS)
EMPTY_WORLD = {"landmarks": [], "atoms": []}


def _out(store, problem_id: int) -> dict:
    row = store.problem(problem_id)
    domain, rows = views.domain_of(store, row["domain_id"])
    return views.problem_out(store, domain, row, views.arms_of(rows))


@router.get("/domains/{domain_id}/problems", response_model=list[ProblemOut])
def list_problems(domain_id: Id, store: StoreDep):
    domain, rows = views.domain_of(store, domain_id)
    arms = views.arms_of(rows)
    return [views.problem_out(store, domain, p, arms) for p in store.problems(domain_id)]


@router.post(
    "/domains/{domain_id}/problems", response_model=ProblemOut, status_code=status.HTTP_201_CREATED
)
def create_problem(domain_id: Id, body: ProblemIn, store: StoreDep):
    domain, _ = views.domain_of(store, domain_id)
    check_goal_predicates(domain, list(body.goals))
    row = store.create_problem(domain_id, body.name, EMPTY_WORLD, list(body.goals))
    return _out(store, row["id"])


def check_goal_predicates(domain, goals: list[str]) -> None:
    """Goals before the table is detected: known predicates with their arity (the
    objects are checked once they are seen)."""
    for text in goals:
        atom = docs.parse_goal(text).atom
        try:
            arity = domain.predicate(atom.predicate).arity
        except ModelError as error:
            raise UserInputError(f"goals: {error}") from None
        if len(atom.args) != arity:
            raise UserInputError(f"goals: {atom.predicate} takes {arity} argument(s): {text}")


@router.get("/problems/{problem_id}", response_model=ProblemOut)
def get_problem(problem_id: Id, store: StoreDep):
    return _out(store, problem_id)


@router.patch("/problems/{problem_id}", response_model=ProblemOut)
def edit_problem(problem_id: Id, body: ProblemPatch, store: StoreDep):
    """Replace the initial-state rows and/or the goal rows (each checked first)."""
    row = store.problem(problem_id)
    domain, _ = views.domain_of(store, row["domain_id"])
    world = docs.world_of(row["world"])
    new_world = None
    if body.atoms is not None:
        atoms = []
        for text in body.atoms:
            literal = _literal("atoms", text)
            if not literal.positive:
                raise UserInputError(f"atoms: write what is true, without 'not': {text}")
            atoms.append(Atom(predicate=literal.atom.predicate, args=literal.atom.args))
        world = WorldState(
            landmarks=world.landmarks,
            atoms=tuple(sorted(set(atoms), key=lambda a: (a.predicate, a.args))),
        )
        docs.check_atoms(domain, world)
        new_world = docs.world_json(world)
    goals = None
    if body.goals is not None:
        docs.check_goals(domain, world, list(body.goals))
        goals = [_literal("goals", g).to_pddl() for g in body.goals]
    store.update_problem(problem_id, world=new_world, goals=goals)
    return _out(store, problem_id)


def _literal(field: str, text: str):
    try:
        return edits.parse_literal(text)
    except edits.EditRejected as error:
        raise UserInputError(f"{field}: {error}") from None


@router.delete("/problems/{problem_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_problem(problem_id: Id, store: StoreDep):
    store.delete_problem(problem_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.post("/problems/{problem_id}/detect", response_model=ProblemOut)
async def detect(problem_id: Id, store: StoreDep, sim: SimDep):
    """The initial state is what the head camera sees now."""
    store.problem(problem_id)
    world = await sim.perceive()
    store.update_problem(problem_id, world=docs.world_json(world), what="detect initial state")
    return _out(store, problem_id)


@router.post("/problems/{problem_id}/check")
async def check(problem_id: Id, store: StoreDep, sim: SimDep) -> dict:
    """Detect the table now and say which goals hold (after an execution)."""
    row = store.problem(problem_id)
    world = await sim.perceive()
    atoms = world.atom_set()
    goals = []
    for text in row["goals"]:
        literal = docs.parse_goal(text)
        reached = (literal.atom in atoms) == literal.positive
        goals.append({"pddl": text, "text": docs.sentence(literal), "reached": reached})
    store.log("check goals", f"{sum(g['reached'] for g in goals)}/{len(goals)} reached")
    return {
        "world": views.world_out(docs.world_json(world)),
        "goals": goals,
        "reached": all(g["reached"] for g in goals),
    }


@router.post(
    "/problems/{problem_id}/plan",
    response_model=ProblemOut,
)
async def plan(problem_id: Id, store: StoreDep, sim: SimDep):
    row = store.problem(problem_id)
    library, rows = views.library_of(store, row["domain_id"])
    domain = library.domain()
    if not rows:
        raise UserInputError("actions: teach an action first: there is nothing to plan with")
    if not row["goals"]:
        raise UserInputError("goals: add at least one goal row")
    world = docs.world_of(row["world"])
    if not world.landmarks:
        raise UserInputError("initial state: detect the table first")
    docs.check_goals(domain, world, row["goals"])
    result = await sim.plan(library, list(row["goals"]), world)
    words = views.StepWords(domain, views.arms_of(rows))  # steps said as the plan's are
    reason = words.text(str(result.get("reason", "")))
    hints = [views.hint_link(h, {r.name: r.id for r in rows}) for h in why(domain, row, result)]
    # one sentence once: the reason is the headline, a hint that only repeats it goes
    hints = [{**h, "message": words.text(h["message"])} for h in hints]
    hints = [h for h in hints if h["message"] != reason]
    store.add_plan(
        problem_id,
        ok=bool(result["ok"]),
        steps=list(result.get("steps", [])),
        seconds=float(result.get("seconds", 0.0)),
        reason=reason,
        hints=hints,
    )
    return _out(store, problem_id)  # "no plan" is an answer (plan.ok false), not an error


def why(domain, row: dict, result: dict) -> list[dict]:
    """Hints for the plan, from ``planning.hints.explain`` (the one explanation): what a
    plan found breaks, or why there is none — the workcell's own explanation (it knows
    the arms' reach) when it gave one, else this domain's."""
    from iropro_drake.planning.hints import EXPLAIN_TIMEOUT_S, explain
    from iropro_drake.planning.plans import PlanStep

    if not result["ok"] and result.get("hints"):
        return list(result["hints"])
    try:
        problem = docs.problem_of(domain, row)
    except UserInputError:
        return list(result.get("hints", []))
    plan = None
    if result["ok"]:
        plan = [PlanStep.parse(s) for s in result["steps"]]
    hints = explain(domain, problem, plan=plan, timeout_s=EXPLAIN_TIMEOUT_S)
    return views.hints_of(h for h in hints if h.code != "plan-found")  # warnings only
