"""The web GUI's FastAPI application: ``create_app(build_workcell, store)``.

``build_workcell()`` makes the workcell (a ``WorkcellAPI``) inside the simulation thread
that will drive it (a workcell with Meshcat must be built and called from one thread).
The app starts that thread on startup and stops it on shutdown. ``settings``: the names
the server answers to and the body limit (``web.guard``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from contextlib import asynccontextmanager
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from iropro_drake.errors import UserInputError
from iropro_drake.web import pages, views
from iropro_drake.web.guard import Guard, WebSettings
from iropro_drake.web.routes import (
    actions,
    domains,
    events,
    executions,
    goal,
    problems,
    refine,
    scene,
    view,
)
from iropro_drake.web.routes.executions import Recorder
from iropro_drake.web.simthread import SimThread
from iropro_drake.web.store import Store
from iropro_drake.workcell.api import WorkcellAPI

log = logging.getLogger(__name__)
STATIC_DIR = Path(__file__).parent / "static"


def status_of(error: UserInputError) -> int:
    return getattr(error, "status_code", 422)


def field_of(message: str) -> str | None:
    head, sep, _ = message.partition(":")
    return head.strip() if sep and len(head) <= 40 and "\n" not in head else None


def methods_of(app: FastAPI, scope) -> list[str]:
    """The methods the routes of this request's path answer."""
    found: set[str] = set()
    for route in app.router.routes:
        match, _ = route.matches(scope)
        if match != Match.NONE:
            found |= getattr(route, "methods", None) or set()
    return sorted(found)


def add_error_handlers(app: FastAPI) -> None:
    """Every refusal as ``{"detail", "field"}``: a UserInputError with its status, a
    request the models refuse 422, a body that is not JSON 400."""

    @app.exception_handler(UserInputError)
    async def user_error(request: Request, error: UserInputError):
        message = str(error)
        return JSONResponse(
            status_code=status_of(error), content={"detail": message, "field": field_of(message)}
        )

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, error: StarletteHTTPException):
        headers = dict(error.headers or {})
        if error.status_code == 405:  # every method of the path, not the first route's
            headers["Allow"] = ", ".join(methods_of(request.app, request.scope))
        return JSONResponse(
            status_code=error.status_code, content={"detail": error.detail}, headers=headers
        )

    @app.exception_handler(RequestValidationError)
    async def bad_request(request: Request, error: RequestValidationError):
        problems = []
        unreadable = any(item.get("type") == "json_invalid" for item in error.errors())
        for item in error.errors():
            where = ".".join(str(p) for p in item.get("loc", ()) if p != "body")
            problems.append(f"{'body' if unreadable else where}: {item.get('msg')}")
        return JSONResponse(
            status_code=400 if unreadable else 422,
            content={
                "detail": "; ".join(problems) or "bad request",
                "field": field_of(problems[0]) if problems else None,
            },
        )


def create_app(
    build_workcell: Callable[[], WorkcellAPI],
    store: Store,
    *,
    settings: WebSettings | None = None,
    rate: float = 1.0,
    on_ready: Callable[[FastAPI], None] | None = None,
) -> FastAPI:
    sim = SimThread(build_workcell, rate=rate)
    sim.recorder = Recorder(store)
    sim.add_listener(sim.recorder)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        owner = not sim.started  # a test may have started it for several clients
        if owner:
            sim.start()
            log.info("simulation thread started")
        if on_ready is not None:
            on_ready(app)
        try:
            yield
        finally:
            if owner:
                sim.close()

    app = FastAPI(
        title="iRoPro on Drake",
        version="0.1.0",
        summary="Teach a simulated robot by demonstration; plan and execute with its actions.",
        lifespan=lifespan,
    )
    app.state.store = store
    app.state.sim = sim
    app.state.step_words = views.StepWords()  # the executing plan's (routes.executions)
    app.add_middleware(Guard, settings=settings or WebSettings())
    add_error_handlers(app)
    for module in (domains, actions, refine, problems, goal, executions, scene, events, view):
        app.include_router(module.router)
    app.include_router(pages.router)
    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    return app
