"""Request dependencies as ``Annotated`` aliases."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from iropro_drake.web.simthread import SimThread
from iropro_drake.web.store import Store


def get_store(request: Request) -> Store:
    return request.app.state.store


def get_sim(request: Request) -> SimThread:
    return request.app.state.sim


StoreDep = Annotated[Store, Depends(get_store)]
SimDep = Annotated[SimThread, Depends(get_sim)]
