"""Randomized tables, one per run, made from the run's seed alone (no Drake).

A run's seed comes from the evaluation's seed and the run's index (``run_seed``), so any
run can be made again alone. Each stack of the task's scene (a bottom block and what
stands on it) goes to a marked position none of the others took, or, with probability
``anywhere_share``, anywhere on the table's working area; it stands up to ``jitter_m``
off the position's centre and turned by up to ``yaw_rad`` about the vertical.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from iropro_drake.positions import marked_positions

FAULTS = ("none", "nudge", "move-target", "remove")
JITTER_M = 0.01
YAW_RAD = np.radians(20.0)
ANYWHERE_SHARE = 0.25
MIN_GAP_M = 0.12  # centre to centre: two blocks (0.11 x 0.04 m at most) never touch
AREA_MARGIN_M = 0.02  # the working area: the marked positions' bounding box, this bigger


@dataclass(frozen=True)
class Placement:
    """Where a stack's bottom block stands (world xy, yaw); ``on`` the position or None."""

    block: str
    xy: tuple[float, float]
    yaw: float
    on: str | None


@dataclass(frozen=True)
class RunSpec:
    """Everything a run needs, all of it from (evaluation seed, index)."""

    run_id: str
    seed: int
    task: str
    fault: str
    placements: tuple[Placement, ...]

    def as_dict(self) -> dict:
        return {"run_id": self.run_id, "seed": self.seed, "task": self.task,
                "fault": self.fault,
                "placements": [{"block": p.block, "xy": list(p.xy), "yaw": p.yaw, "on": p.on}
                               for p in self.placements]}


def run_seed(seed: int, index: int) -> int:
    """A 32-bit seed for run ``index`` of an evaluation seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0])


def run_id(index: int) -> str:
    return f"run{index:05d}"


def working_area() -> tuple[tuple[float, float], tuple[float, float]]:
    """(x range, y range) of the table where blocks may stand: around the positions."""
    xy = np.array([p.xy for p in marked_positions()])
    low, high = xy.min(axis=0) - AREA_MARGIN_M, xy.max(axis=0) + AREA_MARGIN_M
    return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))


def randomize_table(stacks: Mapping[str, Sequence[str]], rng: np.random.Generator, *,
                    jitter_m: float = JITTER_M, yaw_rad: float = YAW_RAD,
                    anywhere_share: float = ANYWHERE_SHARE) -> tuple[Placement, ...]:
    """One placement per stack (keyed by its bottom block) of the scene's ``stacks``
    (position landmark -> blocks bottom up)."""
    free = list(marked_positions())
    placed: list[Placement] = []
    for bottom in sorted(blocks[0] for blocks in stacks.values() if blocks):
        yaw = float(rng.uniform(-yaw_rad, yaw_rad))
        anywhere = rng.uniform() < anywhere_share or not free
        xy = _anywhere(rng, placed) if anywhere else None
        if xy is not None:
            placed.append(Placement(bottom, _rounded(xy), yaw, None))
        elif free:
            position = free.pop(int(rng.integers(len(free))))
            r, angle = jitter_m * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
            xy = (position.xy[0] + r * np.cos(angle), position.xy[1] + r * np.sin(angle))
            placed.append(Placement(bottom, _rounded(xy), yaw, position.landmark))
        else:
            raise ValueError(f"no room on the table for {bottom}")
        free = [p for p in free if _distance(p.xy, placed[-1].xy) >= MIN_GAP_M + jitter_m]
    return tuple(placed)


def _anywhere(rng, placed: Sequence[Placement], tries: int = 50):
    (x0, x1), (y0, y1) = working_area()
    for _ in range(tries):
        xy = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
        if all(_distance(xy, p.xy) >= MIN_GAP_M for p in placed):
            return xy
    return None


def make_run(seed: int, index: int, tasks: Sequence[str], faults: Sequence[str],
             stacks_of: Mapping[str, Mapping[str, Sequence[str]]], **table) -> RunSpec:
    """Run ``index``: its task (round robin over ``tasks``), fault and table."""
    own = run_seed(seed, index)
    rng = np.random.default_rng(own)
    task = tasks[index % len(tasks)]
    fault = faults[int(rng.integers(len(faults)))]
    return RunSpec(run_id(index), own, task, fault,
                   randomize_table(stacks_of[task], rng, **table))


def _distance(a, b) -> float:
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def _rounded(xy) -> tuple[float, float]:
    return (round(float(xy[0]), 4), round(float(xy[1]), 4))
