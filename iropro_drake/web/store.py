"""What the GUI saves: one SQLite file (WAL, synchronous=FULL), every write a transaction.

Tables: ``domains`` (the paper's "users": a set of taught actions over one PDDL base of
types and predicates), ``actions`` with ``action_versions`` (each edit is a new version;
undo/redo move ``current``; an edit after an undo drops the redone-able versions),
``problems`` (perceived landmarks + initial atoms, goals), ``plans``, ``executions`` with
``execution_events``, and ``activity`` (what the user did, when; exportable as CSV).

An action's data is a JSON document (see ``web.actions``): the PDDL model, the keyframe
program and which landmark role each parameter is. The store does not interpret it.

``export_domain`` gives files (``domain.pddl``, ``problems/<name>.pddl``,
``actions.json``); ``import_domain`` reads them back; export -> import -> export is
byte-identical.
"""

from __future__ import annotations

import csv
import io
import json
import re
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    Column,
    Connection,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
    create_engine,
    delete,
    event,
    func,
    insert,
    select,
    text,
    update,
)
from sqlalchemy.exc import IntegrityError

from iropro_drake.errors import UserInputError

DB_FILE = "iropro.sqlite3"
EXPORT_FORMAT = "iropro-domain/1"

metadata = MetaData()

domains = Table(
    "domains",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("title", String(80), nullable=False, unique=True),
    Column("base_pddl", Text, nullable=False),
    Column("created_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
)
actions = Table(
    "actions",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("domain_id", ForeignKey("domains.id", ondelete="CASCADE"), nullable=False),
    Column("name", String(64), nullable=False),
    Column("current", Integer, nullable=False),
    Column("created_at", String(32), nullable=False),
    UniqueConstraint("domain_id", "name"),
)
action_versions = Table(
    "action_versions",
    metadata,
    Column("action_id", ForeignKey("actions.id", ondelete="CASCADE"), primary_key=True),
    Column("version", Integer, primary_key=True),
    Column("data", JSON, nullable=False),
    Column("note", String(200), nullable=False, default=""),
    Column("created_at", String(32), nullable=False),
)
problems = Table(
    "problems",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("domain_id", ForeignKey("domains.id", ondelete="CASCADE"), nullable=False),
    Column("name", String(64), nullable=False),
    Column("world", JSON, nullable=False),  # WorldState JSON: landmarks + atoms
    Column("goals", JSON, nullable=False),  # list of PDDL literal strings
    Column("created_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
    UniqueConstraint("domain_id", "name"),
)
plans = Table(
    "plans",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("problem_id", ForeignKey("problems.id", ondelete="CASCADE"), nullable=False),
    Column("ok", Boolean, nullable=False),
    Column("steps", JSON, nullable=False),  # list of "(move cube1 posc posb)"
    Column("seconds", Float, nullable=False),
    Column("reason", Text, nullable=False, default=""),
    Column("hints", JSON, nullable=False),
    Column("created_at", String(32), nullable=False),
)
executions = Table(
    "executions",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("plan_id", ForeignKey("plans.id", ondelete="CASCADE"), nullable=False),
    Column("status", String(16), nullable=False),  # running, done, failed, stopped
    Column("result", Text, nullable=False, default=""),
    Column("started_at", String(32), nullable=False),
    Column("finished_at", String(32)),
)
execution_events = Table(
    "execution_events",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("execution_id", ForeignKey("executions.id", ondelete="CASCADE"), nullable=False),
    Column("sim_time", Float, nullable=False),
    Column("kind", String(32), nullable=False),
    Column("text", Text, nullable=False),
    Column("step", Integer),
    Column("data", JSON, nullable=False),
)
activity = Table(
    "activity",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("at", String(32), nullable=False),
    Column("domain_id", Integer),  # no foreign key: the log outlives a deleted domain
    Column("what", String(64), nullable=False),
    Column("detail", Text, nullable=False, default=""),
)

TITLE_RE = re.compile(r"^[^\x00-\x1f]{1,80}$")
NAME_RE = re.compile(r"^[a-z][a-z0-9_\-]{0,63}$")


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def default_data_dir() -> Path:
    """``$XDG_DATA_HOME/iropro-drake`` (``~/.local/share/iropro-drake``)."""
    import os

    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "iropro-drake"


class NotFound(UserInputError):
    """A domain, action, problem, plan or execution that does not exist (HTTP 404)."""

    status_code = 404


class Conflict(UserInputError):
    """A name already taken, or nothing to undo (HTTP 409)."""

    status_code = 409


def check_title(title: str, field: str = "title") -> str:
    title = title.strip()
    if not TITLE_RE.match(title):
        raise UserInputError(f"{field}: 1 to 80 characters, no control characters")
    return title


def check_name(name: str, field: str = "name") -> str:
    if not NAME_RE.match(name):
        raise UserInputError(
            f"{field}: {name!r} must start with a lowercase letter and use only lowercase "
            "letters, digits, '-' and '_' (at most 64)"
        )
    return name


@dataclass(frozen=True)
class ActionRow:
    id: int
    domain_id: int
    name: str
    version: int
    versions: int
    data: dict[str, Any]


class Store:
    """The GUI's persistence; thread-safe (SQLite serialises writers, a lock orders ours)."""

    def __init__(self, data_dir: str | Path):
        self.data_dir = Path(data_dir)
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.data_dir / DB_FILE
        self.engine = create_engine(
            f"sqlite:///{self.path}",
            connect_args={"check_same_thread": False, "timeout": 30},
        )
        event.listen(self.engine, "connect", _configure_sqlite)
        self._write_lock = threading.Lock()
        metadata.create_all(self.engine)

    def close(self) -> None:
        self.engine.dispose()

    @contextmanager
    def _write(self) -> Iterator[Connection]:
        """One transaction: committed (and fsynced) on exit, rolled back on an error."""
        with self._write_lock, self.engine.begin() as conn:
            yield conn

    def _read(self):
        return self.engine.connect()

    def integrity(self) -> str:
        with self._read() as conn:
            return conn.execute(text("PRAGMA integrity_check")).scalar_one()

    # ------------------------------------------------------------------ activity log

    def log(self, what: str, detail: str = "", domain_id: int | None = None) -> None:
        with self._write() as conn:
            _log(conn, what, detail, domain_id)

    def activity(self, limit: int = 1000) -> list[dict]:
        with self._read() as conn:
            rows = conn.execute(select(activity).order_by(activity.c.id.desc()).limit(limit))
            return [dict(r._mapping) for r in rows]

    def activity_csv(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out)
        writer.writerow(["id", "at", "domain_id", "what", "detail"])
        with self._read() as conn:
            for r in conn.execute(select(activity).order_by(activity.c.id)):
                writer.writerow([r.id, r.at, r.domain_id or "", r.what, r.detail])
        return out.getvalue()

    # ------------------------------------------------------------------ domains

    def create_domain(self, title: str, base_pddl: str) -> dict:
        title = check_title(title)
        stamp = now()
        with self._write() as conn:
            self._require_free_title(conn, title)
            new_id = conn.execute(
                insert(domains).values(
                    title=title, base_pddl=base_pddl, created_at=stamp, updated_at=stamp
                )
            ).inserted_primary_key[0]
            _log(conn, "create domain", title, new_id)
        return self.domain(new_id)

    def _require_free_title(self, conn, title: str, other_than: int | None = None) -> None:
        query = select(domains.c.id).where(func.lower(domains.c.title) == title.lower())
        found = conn.execute(query).scalar()
        if found is not None and found != other_than:
            raise Conflict(f"title: there is already a domain called {title!r}")

    def domains(self) -> list[dict]:
        counts = (
            select(actions.c.domain_id, func.count().label("n"))
            .group_by(actions.c.domain_id)
            .subquery()
        )
        query = (
            select(domains, func.coalesce(counts.c.n, 0).label("action_count"))
            .outerjoin(counts, counts.c.domain_id == domains.c.id)
            .order_by(domains.c.title)
        )
        with self._read() as conn:
            return [dict(r._mapping) for r in conn.execute(query)]

    def domain(self, domain_id: int) -> dict:
        with self._read() as conn:
            row = conn.execute(select(domains).where(domains.c.id == domain_id)).first()
        if row is None:
            raise NotFound(f"domain_id: there is no domain {domain_id}")
        return dict(row._mapping)

    def rename_domain(self, domain_id: int, title: str) -> dict:
        title = check_title(title)
        with self._write() as conn:
            self._exists(conn, domains, domain_id, "domain")
            self._require_free_title(conn, title, other_than=domain_id)
            conn.execute(
                update(domains)
                .where(domains.c.id == domain_id)
                .values(title=title, updated_at=now())
            )
            _log(conn, "rename domain", title, domain_id)
        return self.domain(domain_id)

    def set_base(self, domain_id: int, base_pddl: str) -> None:
        with self._write() as conn:
            self._exists(conn, domains, domain_id, "domain")
            conn.execute(
                update(domains)
                .where(domains.c.id == domain_id)
                .values(base_pddl=base_pddl, updated_at=now())
            )

    def copy_domain(self, domain_id: int, title: str) -> dict:
        bundle = self.export_domain(domain_id)
        return self.import_domain(bundle, title=title, what="copy domain")

    def delete_domain(self, domain_id: int) -> None:
        with self._write() as conn:
            row = self._exists(conn, domains, domain_id, "domain")
            conn.execute(delete(domains).where(domains.c.id == domain_id))
            _log(conn, "delete domain", row.title, domain_id)

    def _exists(self, conn, table: Table, row_id: int, what: str):
        row = conn.execute(select(table).where(table.c.id == row_id)).first()
        if row is None:
            raise NotFound(f"{what}_id: there is no {what} {row_id}")
        return row

    # ------------------------------------------------------------------ actions

    def actions(self, domain_id: int) -> list[ActionRow]:
        self.domain(domain_id)
        with self._read() as conn:
            rows = conn.execute(
                select(actions).where(actions.c.domain_id == domain_id).order_by(actions.c.name)
            ).all()
            return [self._action_row(conn, r) for r in rows]

    def _action_row(self, conn, row) -> ActionRow:
        data = conn.execute(
            select(action_versions.c.data).where(
                action_versions.c.action_id == row.id, action_versions.c.version == row.current
            )
        ).scalar_one()
        count = conn.execute(
            select(func.max(action_versions.c.version)).where(action_versions.c.action_id == row.id)
        ).scalar_one()
        return ActionRow(row.id, row.domain_id, row.name, row.current, count, data)

    def action(self, action_id: int) -> ActionRow:
        with self._read() as conn:
            row = self._exists(conn, actions, action_id, "action")
            return self._action_row(conn, row)

    def action_by_name(self, domain_id: int, name: str) -> ActionRow:
        with self._read() as conn:
            row = conn.execute(
                select(actions).where(actions.c.domain_id == domain_id, actions.c.name == name)
            ).first()
            if row is None:
                raise NotFound(f"action: there is no action called {name!r}")
            return self._action_row(conn, row)

    def add_action(self, domain_id: int, name: str, data: dict, note: str = "taught") -> ActionRow:
        check_name(name)
        stamp = now()
        with self._write() as conn:
            self._exists(conn, domains, domain_id, "domain")
            try:
                with conn.begin_nested():
                    new_id = conn.execute(
                        insert(actions).values(
                            domain_id=domain_id, name=name, current=1, created_at=stamp
                        )
                    ).inserted_primary_key[0]
            except IntegrityError:
                raise Conflict(f"name: there is already an action called {name!r}") from None
            conn.execute(
                insert(action_versions).values(
                    action_id=new_id, version=1, data=data, note=note, created_at=stamp
                )
            )
            _log(conn, f"{note} action", name, domain_id)
        return self.action(new_id)

    def edit_action(self, action_id: int, data: dict, note: str, name: str | None = None):
        """Save a new version (dropping versions an undo had stepped back over)."""
        with self._write() as conn:
            row = self._exists(conn, actions, action_id, "action")
            if name is not None and name != row.name:
                check_name(name)
                clash = conn.execute(
                    select(actions.c.id).where(
                        actions.c.domain_id == row.domain_id, actions.c.name == name
                    )
                ).first()
                if clash:
                    raise Conflict(f"name: there is already an action called {name!r}")
            conn.execute(
                delete(action_versions).where(
                    action_versions.c.action_id == action_id,
                    action_versions.c.version > row.current,
                )
            )
            version = row.current + 1
            conn.execute(
                insert(action_versions).values(
                    action_id=action_id,
                    version=version,
                    data=data,
                    note=note[:200],
                    created_at=now(),
                )
            )
            conn.execute(
                update(actions)
                .where(actions.c.id == action_id)
                .values(current=version, name=name or row.name)
            )
            _log(conn, "edit action", f"{name or row.name}: {note}", row.domain_id)
        return self.action(action_id)

    def move_version(self, action_id: int, delta: int) -> ActionRow:
        """Undo (-1) or redo (+1)."""
        word = "undo" if delta < 0 else "redo"
        with self._write() as conn:
            row = self._exists(conn, actions, action_id, "action")
            target = row.current + delta
            found = conn.execute(
                select(action_versions.c.data).where(
                    action_versions.c.action_id == action_id,
                    action_versions.c.version == target,
                )
            ).first()
            if target < 1 or found is None:
                raise Conflict(f"{word}: nothing to {word} for action {row.name}")
            name = found.data.get("name", row.name)
            conn.execute(
                update(actions).where(actions.c.id == action_id).values(current=target, name=name)
            )
            _log(conn, f"{word} action edit", row.name, row.domain_id)
        return self.action(action_id)

    def history(self, action_id: int) -> list[dict]:
        with self._read() as conn:
            self._exists(conn, actions, action_id, "action")
            rows = conn.execute(
                select(
                    action_versions.c.version, action_versions.c.note, action_versions.c.created_at
                )
                .where(action_versions.c.action_id == action_id)
                .order_by(action_versions.c.version)
            )
            return [dict(r._mapping) for r in rows]

    def delete_action(self, action_id: int) -> None:
        with self._write() as conn:
            row = self._exists(conn, actions, action_id, "action")
            conn.execute(delete(actions).where(actions.c.id == action_id))
            _log(conn, "delete action", row.name, row.domain_id)

    # ------------------------------------------------------------------ problems

    def problems(self, domain_id: int) -> list[dict]:
        self.domain(domain_id)
        with self._read() as conn:
            rows = conn.execute(
                select(problems).where(problems.c.domain_id == domain_id).order_by(problems.c.id)
            )
            return [dict(r._mapping) for r in rows]

    def problem(self, problem_id: int) -> dict:
        with self._read() as conn:
            return dict(self._exists(conn, problems, problem_id, "problem")._mapping)

    def create_problem(self, domain_id: int, name: str, world: dict, goals: list[str]) -> dict:
        check_name(name)
        stamp = now()
        with self._write() as conn:
            self._exists(conn, domains, domain_id, "domain")
            try:
                with conn.begin_nested():
                    new_id = conn.execute(
                        insert(problems).values(
                            domain_id=domain_id,
                            name=name,
                            world=world,
                            goals=goals,
                            created_at=stamp,
                            updated_at=stamp,
                        )
                    ).inserted_primary_key[0]
            except IntegrityError:
                raise Conflict(f"name: there is already a problem called {name!r}") from None
            _log(conn, "create problem", name, domain_id)
        return self.problem(new_id)

    def update_problem(
        self,
        problem_id: int,
        *,
        world: dict | None = None,
        goals: list[str] | None = None,
        what: str = "edit problem",
    ) -> dict:
        values: dict[str, Any] = {"updated_at": now()}
        if world is not None:
            values["world"] = world
        if goals is not None:
            values["goals"] = goals
        with self._write() as conn:
            row = self._exists(conn, problems, problem_id, "problem")
            conn.execute(update(problems).where(problems.c.id == problem_id).values(**values))
            _log(conn, what, row.name, row.domain_id)
        return self.problem(problem_id)

    def delete_problem(self, problem_id: int) -> None:
        with self._write() as conn:
            row = self._exists(conn, problems, problem_id, "problem")
            conn.execute(delete(problems).where(problems.c.id == problem_id))
            _log(conn, "delete problem", row.name, row.domain_id)

    # ------------------------------------------------------------------ plans, executions

    def add_plan(
        self,
        problem_id: int,
        *,
        ok: bool,
        steps: list[str],
        seconds: float,
        reason: str,
        hints: list[dict],
    ) -> dict:
        with self._write() as conn:
            row = self._exists(conn, problems, problem_id, "problem")
            new_id = conn.execute(
                insert(plans).values(
                    problem_id=problem_id,
                    ok=ok,
                    steps=steps,
                    seconds=seconds,
                    reason=reason,
                    hints=hints,
                    created_at=now(),
                )
            ).inserted_primary_key[0]
            outcome = f"{len(steps)} steps" if ok else f"no plan: {reason}"
            _log(conn, "plan", f"{row.name}: {outcome}", row.domain_id)
        return self.plan(new_id)

    def plan(self, plan_id: int) -> dict:
        with self._read() as conn:
            return dict(self._exists(conn, plans, plan_id, "plan")._mapping)

    def latest_plan(self, problem_id: int) -> dict | None:
        with self._read() as conn:
            row = conn.execute(
                select(plans).where(plans.c.problem_id == problem_id).order_by(plans.c.id.desc())
            ).first()
        return dict(row._mapping) if row else None

    def start_execution(self, plan_id: int) -> dict:
        with self._write() as conn:
            plan = self._exists(conn, plans, plan_id, "plan")
            new_id = conn.execute(
                insert(executions).values(plan_id=plan_id, status="running", started_at=now())
            ).inserted_primary_key[0]
            problem = conn.execute(select(problems).where(problems.c.id == plan.problem_id)).first()
            _log(conn, "execute", f"{problem.name}: plan {plan_id}", problem.domain_id)
        return self.execution(new_id)

    def add_event(self, execution_id: int, event: dict) -> None:
        with self._write() as conn:
            conn.execute(
                insert(execution_events).values(
                    execution_id=execution_id,
                    sim_time=float(event.get("time", 0.0)),
                    kind=event["kind"],
                    text=event.get("text", ""),
                    step=event.get("step"),
                    data=event.get("data") or {},
                )
            )

    def finish_execution(self, execution_id: int, status: str, result: str) -> dict:
        with self._write() as conn:
            self._exists(conn, executions, execution_id, "execution")
            conn.execute(
                update(executions)
                .where(executions.c.id == execution_id)
                .values(status=status, result=result, finished_at=now())
            )
        return self.execution(execution_id)

    def execution(self, execution_id: int) -> dict:
        with self._read() as conn:
            row = dict(self._exists(conn, executions, execution_id, "execution")._mapping)
            events = conn.execute(
                select(execution_events)
                .where(execution_events.c.execution_id == execution_id)
                .order_by(execution_events.c.id)
            )
            row["events"] = [dict(e._mapping) for e in events]
        return row

    # ------------------------------------------------------------------ export / import

    def export_domain(self, domain_id: int) -> dict[str, str]:
        """Files of a domain: ``domain.pddl``, ``problems/<name>.pddl``, ``actions.json``."""
        from iropro_drake.web.actions import domain_of, problem_of

        domain_row = self.domain(domain_id)
        action_rows = self.actions(domain_id)
        problem_rows = self.problems(domain_id)
        domain = domain_of(domain_row["base_pddl"], [a.data for a in action_rows])
        from iropro_drake.planning import write_domain, write_problem

        files = {"domain.pddl": write_domain(domain)}
        for p in problem_rows:
            files[f"problems/{p['name']}.pddl"] = write_problem(problem_of(domain, p))
        document = {
            "format": EXPORT_FORMAT,
            "title": domain_row["title"],
            "base": domain_row["base_pddl"],
            "actions": [a.data for a in action_rows],
            "problems": [
                {"name": p["name"], "landmarks": p["world"].get("landmarks", [])}
                for p in problem_rows
            ],
        }
        files["actions.json"] = json.dumps(document, indent=2, sort_keys=True) + "\n"
        return files

    def import_domain(
        self, files: dict[str, str], title: str | None = None, what: str = "import domain"
    ) -> dict:
        """A new domain from exported files (checked fully before anything is written)."""
        from iropro_drake.web.actions import parse_bundle

        bundle = parse_bundle(files)
        title = check_title(title or bundle.title)
        stamp = now()
        with self._write() as conn:
            self._require_free_title(conn, title)
            domain_id = conn.execute(
                insert(domains).values(
                    title=title, base_pddl=bundle.base, created_at=stamp, updated_at=stamp
                )
            ).inserted_primary_key[0]
            for data in bundle.actions:
                action_id = conn.execute(
                    insert(actions).values(
                        domain_id=domain_id, name=data["name"], current=1, created_at=stamp
                    )
                ).inserted_primary_key[0]
                conn.execute(
                    insert(action_versions).values(
                        action_id=action_id,
                        version=1,
                        data=data,
                        note="imported",
                        created_at=stamp,
                    )
                )
            for p in bundle.problems:
                conn.execute(
                    insert(problems).values(
                        domain_id=domain_id,
                        name=p["name"],
                        world=p["world"],
                        goals=p["goals"],
                        created_at=stamp,
                        updated_at=stamp,
                    )
                )
            _log(conn, what, title, domain_id)
        return self.domain(domain_id)


def _configure_sqlite(dbapi_connection, _record) -> None:
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=FULL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


def _log(conn, what: str, detail: str, domain_id: int | None) -> None:
    conn.execute(insert(activity).values(at=now(), domain_id=domain_id, what=what, detail=detail))
