"""What the page's live views ask of the simulation: the dragged arm's position, and a
moment of simulated time for a 3D view that attaches (the simulation rests otherwise)."""

from __future__ import annotations

from fastapi import APIRouter

from iropro_drake.web.deps import SimDep
from iropro_drake.web.schemas import ERRORS, PoseOut

router = APIRouter(prefix="/api", tags=["view"], responses=ERRORS)


@router.get("/demo/pose", response_model=PoseOut, tags=["demonstration"])
async def demo_pose(sim: SimDep):
    """Where the demonstration arm's tool is now, and whether the arm is relaxed (the page
    reads it while the user drags the arm in the 3D view)."""
    return await sim.tool_pose()


@router.post("/view/wake", status_code=204)
def wake(sim: SimDep) -> None:
    """Run the simulation for a moment so that a 3D view that just attached draws the
    robot and the blocks as they are."""
    sim.wake()
