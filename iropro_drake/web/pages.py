"""The HTML pages (server-rendered skeletons; ``static/app.js`` loads the page's own ES
module, ``static/js/<page>.js``, which fills it from the API).

The paper's menus, each one click from the top bar: Home (domains), Actions (list, new,
edit), Problems (initial state, goal, plan, execute), Review. Meshcat's 3D view sits
beside every page in an iframe.
"""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse
from fastapi.templating import Jinja2Templates

from iropro_drake.web.deps import SimDep, StoreDep
from iropro_drake.web.schemas import Id

router = APIRouter(include_in_schema=False)
templates = Jinja2Templates(directory=Path(__file__).parent / "templates")


def _page(request: Request, sim, name: str, title: str, **context) -> HTMLResponse:
    domain = context.get("domain")
    return templates.TemplateResponse(
        request,
        f"{name}.html",
        {
            "page": name,
            "title": title,
            "domain": domain,
            "meshcat_url": sim.snapshot().meshcat_url,
            "arms": _arm_choices(sim.snapshot().arms),
            "robot": sim.snapshot().robot,
            **context,
        },
    )


def _arm_choices(arms) -> list[dict]:
    """The robot's arms for the demonstration's arm buttons, the suction cup's first (the
    study's first action is taught with it), else in the robot's order."""
    ordered = sorted(arms, key=lambda pair: pair[1] != "suction")
    return [{"value": arm, "gripper": gripper, "label": f"{arm.capitalize()} arm ({gripper})"}
            for arm, gripper in ordered]


@router.get("/", response_class=HTMLResponse)
def home(request: Request, sim: SimDep):
    return _page(request, sim, "home", "Home")


@router.get("/domains/{domain_id}/actions", response_class=HTMLResponse)
def actions_page(domain_id: Id, request: Request, sim: SimDep, store: StoreDep):
    return _page(request, sim, "actions", "Actions", domain=store.domain(domain_id))


@router.get("/domains/{domain_id}/actions/new", response_class=HTMLResponse)
def new_action_page(domain_id: Id, request: Request, sim: SimDep, store: StoreDep):
    return _page(request, sim, "new_action", "New action", domain=store.domain(domain_id))


@router.get("/actions/{action_id}", response_class=HTMLResponse)
def action_page(action_id: Id, request: Request, sim: SimDep, store: StoreDep):
    row = store.action(action_id)
    return _page(
        request,
        sim,
        "action",
        f"Action {row.name}",
        domain=store.domain(row.domain_id),
        action_id=action_id,
    )


@router.get("/domains/{domain_id}/problems", response_class=HTMLResponse)
def problems_page(domain_id: Id, request: Request, sim: SimDep, store: StoreDep):
    return _page(request, sim, "problems", "Problems", domain=store.domain(domain_id))


@router.get("/problems/{problem_id}", response_class=HTMLResponse)
def problem_page(problem_id: Id, request: Request, sim: SimDep, store: StoreDep):
    row = store.problem(problem_id)
    return _page(
        request,
        sim,
        "problem",
        f"Problem {row['name']}",
        domain=store.domain(row["domain_id"]),
        problem_id=problem_id,
    )


@router.get("/domains/{domain_id}/review", response_class=HTMLResponse)
def review_page(domain_id: Id, request: Request, sim: SimDep, store: StoreDep):
    return _page(request, sim, "review", "Review", domain=store.domain(domain_id))
