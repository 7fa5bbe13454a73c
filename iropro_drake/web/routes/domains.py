"""Domains (the paper's "users"): list, create, rename, copy, delete, export, import,
review; the activity log."""

from __future__ import annotations

import base64
import io
import re
import zipfile
from typing import Annotated

from fastapi import APIRouter, Query, Response, status

from iropro_drake.errors import UserInputError
from iropro_drake.planning.hints import EXPLAIN_TIMEOUT_S, explain
from iropro_drake.web import actions as docs
from iropro_drake.web import views
from iropro_drake.web.deps import StoreDep
from iropro_drake.web.schemas import ERRORS, DomainIn, DomainOut, Files, Id, ReviewOut, Vocabulary

router = APIRouter(prefix="/api", tags=["domains"], responses=ERRORS)
# ``{domain_id:int}`` where a path could also read /domains/import: PATCH there is 405.


@router.get("/domains", response_model=list[DomainOut])
def list_domains(store: StoreDep):
    return store.domains()


@router.post("/domains", response_model=DomainOut, status_code=status.HTTP_201_CREATED)
def create_domain(body: DomainIn, store: StoreDep):
    return store.create_domain(body.title, docs.base_pddl())


@router.get("/domains/{domain_id:int}", response_model=DomainOut)
def get_domain(domain_id: Id, store: StoreDep):
    return {**store.domain(domain_id), "action_count": len(store.actions(domain_id))}


@router.patch("/domains/{domain_id:int}", response_model=DomainOut)
def rename_domain(domain_id: Id, body: DomainIn, store: StoreDep):
    store.rename_domain(domain_id, body.title)
    return get_domain(domain_id, store)


@router.post(
    "/domains/{domain_id}/copy", response_model=DomainOut, status_code=status.HTTP_201_CREATED
)
def copy_domain(domain_id: Id, body: DomainIn, store: StoreDep):
    copy = store.copy_domain(domain_id, body.title)
    return get_domain(copy["id"], store)


@router.delete("/domains/{domain_id:int}", status_code=status.HTTP_204_NO_CONTENT)
def delete_domain(domain_id: Id, store: StoreDep):
    store.delete_domain(domain_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


# Exports are GETs and write nothing (not even the activity log): a GET must not change
# state, whoever makes the browser send it.
@router.get("/domains/{domain_id}/export", response_model=Files)
def export_domain(domain_id: Id, store: StoreDep):
    return {"files": store.export_domain(domain_id)}


@router.get("/domains/{domain_id}/export.zip", response_class=Response)
def export_zip(domain_id: Id, store: StoreDep):
    """The exported files in one zip (what Import reads back)."""
    title = store.domain(domain_id)["title"]
    files = store.export_domain(domain_id)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for path, text in sorted(files.items()):
            archive.writestr(path, text)
    slug = re.sub(r"[^A-Za-z0-9_-]+", "-", title).strip("-") or "domain"
    return Response(
        buffer.getvalue(),
        media_type="application/zip",
        headers={"Content-Disposition": f'attachment; filename="{slug}.zip"'},
    )


@router.post("/domains/import", response_model=DomainOut, status_code=status.HTTP_201_CREATED)
def import_domain(body: Files, store: StoreDep):
    """Files as exported (``files``), or the exported zip (``zip_base64``)."""
    files = dict(body.files)
    if body.zip_base64:
        files.update(unzip(body.zip_base64))
    imported = store.import_domain(files, title=body.title)
    return get_domain(imported["id"], store)


MAX_MEMBER_BYTES = 2_000_000
MAX_MEMBERS = 500
MAX_UNZIPPED_BYTES = 8_000_000  # what the files of one import may hold together


def unzip(data: str) -> dict[str, str]:
    """The text files of an exported zip, each read at most ``MAX_MEMBER_BYTES`` far: a
    member that declares more, or turns out longer than it declared, is refused (a zip
    bomb never unpacks into memory)."""
    try:
        raw = base64.b64decode(data, validate=True)
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            members = [m for m in archive.infolist() if not m.is_dir()]
            if len(members) > MAX_MEMBERS:
                raise UserInputError(f"zip_base64: more than {MAX_MEMBERS} files")
            if sum(m.file_size for m in members) > MAX_UNZIPPED_BYTES:
                raise UserInputError("zip_base64: its files hold more than 8 MB together")
            return {_member_path(m.filename): _text(archive, m) for m in members}
    except (ValueError, zipfile.BadZipFile, EOFError, NotImplementedError) as error:
        raise UserInputError(f"zip_base64: not a zip file ({error})") from None


def _member_path(name: str) -> str:
    return name.split("/", 1)[1] if name.count("/") > 1 else name


def _text(archive: zipfile.ZipFile, member: zipfile.ZipInfo) -> str:
    too_big = f"zip_base64: {member.filename} is larger than 2 MB"
    if member.file_size > MAX_MEMBER_BYTES:
        raise UserInputError(too_big)
    with archive.open(member) as stream:
        data = stream.read(MAX_MEMBER_BYTES + 1)
    if len(data) > MAX_MEMBER_BYTES:
        raise UserInputError(too_big)
    return data.decode("utf-8", errors="replace")


@router.get("/domains/{domain_id}/vocabulary", response_model=Vocabulary)
def vocabulary(domain_id: Id, store: StoreDep):
    """Predicates (with their arity and argument types) and types, for the row editors."""
    domain, _ = views.domain_of(store, domain_id)
    return views.vocabulary(domain)


@router.get("/domains/{domain_id}/review", response_model=ReviewOut)
def review_domain(domain_id: Id, store: StoreDep, problem_id: Id | None = None):
    """The domain in plain words, and the planner's hints for one of its problems (the
    given one, else the latest)."""
    domain, rows = views.domain_of(store, domain_id)
    problems = store.problems(domain_id)
    chosen = None
    if problem_id is not None:
        chosen = store.problem(problem_id)
        if chosen["domain_id"] != domain_id:
            from iropro_drake.web.store import NotFound

            raise NotFound(f"problem_id: problem {problem_id} is not in domain {domain_id}")
    elif problems:
        chosen = problems[-1]
    hints = []
    if chosen is not None:
        ids = {r.name: r.id for r in rows}
        plan = store.latest_plan(chosen["id"])
        if plan and plan["hints"]:  # what the plan menu said (planning.hints.explain)
            found = plan["hints"]
        else:
            problem = docs.problem_of(domain, chosen)
            found = views.hints_of(explain(domain, problem, timeout_s=EXPLAIN_TIMEOUT_S))
        words = views.StepWords(domain, views.arms_of(rows))  # as the problem page says it
        hints = [views.hint_link({**h, "message": words.text(h["message"])}, ids)
                 for h in found]
    return {
        "domain_id": domain_id,
        "problem_id": chosen["id"] if chosen else None,
        "actions": [
            {
                "id": r.id,
                "name": r.name,
                "signature": r.action.signature(),
                "text": views.domain_sentences(r.action),
            }
            for r in rows
        ],
        "hints": hints,
    }


@router.get("/activity", tags=["activity"])
def activity(store: StoreDep, limit: Annotated[int, Query(ge=1, le=10_000)] = 200) -> list[dict]:
    return store.activity(limit)


@router.get("/activity.csv", tags=["activity"], response_class=Response)
def activity_csv(store: StoreDep):
    return Response(
        store.activity_csv(),
        media_type="text/csv",
        headers={"Content-Disposition": 'attachment; filename="iropro-activity.csv"'},
    )
