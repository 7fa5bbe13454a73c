"""Benchmark problems kept in ``planners/``: Tower of Hanoi, house building, the study.

The files are generated from these functions (``python -m iropro_drake.planning.benchmarks``
rewrites them); a test checks that the files and the functions agree.
"""

from __future__ import annotations

from pathlib import Path

from iropro_drake.knowledge.grippers import holdable
from iropro_drake.knowledge.rules import static_atoms
from iropro_drake.paths import PLANNERS_DIR
from iropro_drake.planning.hold import HOLD_PREDICATES, hold_facts
from iropro_drake.planning.model import Problem, TypedName, atom, lit
from iropro_drake.planning.pddl_io import write_domain, write_plan, write_problem
from iropro_drake.planning.problems import PARTIAL_DOMAIN_FILE, partial_domain_text
from iropro_drake.planning.reach import reach_facts
from iropro_drake.planning.study import study_domains, study_planning_domain, study_tasks
from iropro_drake.robots import robot
from iropro_drake.vocabulary import POSITION_TYPE

HANOI_DISCS = (3, 4, 5, 6, 7, 8)
HOUSE_OBJECTS = (3, 6, 10, 15)
HOUSE_PARTS = ("base", "cube", "roof")  # bottom to top


def hanoi_problem(discs: int) -> Problem:
    """All discs on the first of three pegs; goal: the same tower on the third."""
    pegs = ["peg1", "peg2", "peg3"]
    names = [f"d{i}" for i in range(1, discs + 1)]  # d1 smallest
    init = {atom("smaller", peg, d) for peg in pegs for d in names}
    init |= {atom("smaller", big, small) for i, small in enumerate(names) for big in names[i + 1 :]}
    tower = [pegs[0], *reversed(names)]  # bottom to top
    init |= {atom("on", top, below) for below, top in zip(tower, tower[1:], strict=False)}
    init |= {atom("clear", names[0]), atom("clear", pegs[1]), atom("clear", pegs[2])}
    goal = [pegs[2], *reversed(names)]
    goals = tuple(lit("on", top, below) for below, top in zip(goal, goal[1:], strict=False))
    objects = tuple(TypedName(n) for n in (*pegs, *names))
    return Problem(f"hanoi-{discs}", "hanoi", objects, frozenset(init), goals)


def house_problem(objects: int) -> Problem:
    """``objects`` blocks (base, cube, roof, base, ...) on as many positions.

    Each full triple starts as one upside-down tower on its own position (roof at the
    bottom, then cube, then base) and must become a house: cube on base, roof on cube.
    Left-over blocks stand alone. Solved with the study's final domain (suction ``move``
    for BASEs and CUBEs, ``claw_move`` for ROOFs). A table with more positions than the
    station has: the facts come from perception's type rules, and both arms reach it all.
    """
    positions = [f"pos{i}" for i in range(1, objects + 1)]
    blocks = [f"{HOUSE_PARTS[i % 3]}{i // 3 + 1}" for i in range(objects)]
    columns = [[p] for p in positions]
    goals = []
    houses = objects // 3
    for h in range(houses):
        base, cube, roof = blocks[3 * h : 3 * h + 3]
        columns[h] += [roof, cube, base]
        goals += [lit("on", cube, base), lit("on", roof, cube)]
    for i, block in enumerate(blocks[3 * houses :]):
        columns[houses + i].append(block)
    types = {p: POSITION_TYPE for p in positions} | {b: b.rstrip("0123456789") for b in blocks}
    init = {atom("on", top, below) for c in columns for below, top in zip(c, c[1:], strict=False)}
    init |= {atom("clear", c[-1]) for c in columns}
    init |= static_atoms(types)
    init |= reach_facts({arm: list(types) for arm in robot().arm_names})
    init |= hold_facts(holdable(HOLD_PREDICATES, {b: types[b] for b in blocks}))
    objects_ = tuple(TypedName(name, t) for name, t in types.items())
    return Problem(f"house-{objects}", "iropro", objects_, frozenset(init), tuple(goals))


def benchmark_files() -> dict[Path, str]:
    """Every generated file under planners/ and its text."""
    files = {PARTIAL_DOMAIN_FILE: partial_domain_text()}
    for n in HANOI_DISCS:
        files[PLANNERS_DIR / "hanoi" / f"hanoi-{n}.pddl"] = write_problem(hanoi_problem(n))
    files[PLANNERS_DIR / "house" / "domain.pddl"] = write_domain(
        study_planning_domain(study_domains()[-1])
    )
    for n in HOUSE_OBJECTS:
        files[PLANNERS_DIR / "house" / f"house-{n}.pddl"] = write_problem(house_problem(n))
    for task in study_tasks():
        folder = PLANNERS_DIR / "study" / f"task{task.number}"
        files[folder / "domain.pddl"] = write_domain(task.planning_domain())
        files[folder / "problem.pddl"] = write_problem(task.problem)
        files[folder / "plan.txt"] = write_plan(task.plan)
    return files


def main() -> None:
    for path, text in benchmark_files().items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(path.relative_to(PLANNERS_DIR.parent))


if __name__ == "__main__":
    main()
