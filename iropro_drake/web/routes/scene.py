"""The table: detect it (labelled landmarks), reload a scene, the simulation's state."""

from __future__ import annotations

from fastapi import APIRouter

from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.web import actions as docs
from iropro_drake.web import views
from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import ERRORS, SceneIn, WorldOut

router = APIRouter(prefix="/api", tags=["scene"], responses=ERRORS)


def scene_names() -> list[str]:
    return sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml") if not p.stem.startswith("_"))


@router.get("/scenes")
def scenes() -> list[str]:
    return scene_names()


@router.post("/scene/detect", response_model=WorldOut)
async def detect(sim: SimDep, store: StoreDep):
    world = await sim.perceive()
    store.log("detect", f"{len(world.landmarks)} landmarks")
    return views.world_out(docs.world_json(world))


@router.post("/scene/reset", response_model=WorldOut)
async def reset(body: SceneIn, sim: SimDep, store: StoreDep):
    from iropro_drake.errors import UserInputError

    if body.scene not in scene_names():
        raise UserInputError(f"scene: no scene {body.scene!r} (one of {', '.join(scene_names())})")
    world = await sim.reset(body.scene)
    store.log("reset scene", body.scene)
    return views.world_out(docs.world_json(world))
