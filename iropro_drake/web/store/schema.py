"""The store's SQLite schema and connection: the tables, the checks of titles and names,
the errors (404, 409), and ``Database`` (one engine, WAL, synchronous=FULL; every write
one transaction under a lock)."""

from __future__ import annotations

import re
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path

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
    insert,
    select,
    text,
    update,
)
from sqlalchemy.exc import DatabaseError, IntegrityError

from iropro_drake.errors import UserInputError

DB_FILE = "iropro.sqlite3"

metadata = MetaData()

domains = Table(
    "domains",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("title", String(80), nullable=False, unique=True),
    Column("base_pddl", Text, nullable=False),
    Column("created_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
    sqlite_autoincrement=True,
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
    sqlite_autoincrement=True,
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
    sqlite_autoincrement=True,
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
    sqlite_autoincrement=True,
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
    sqlite_autoincrement=True,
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
    sqlite_autoincrement=True,
)
activity = Table(
    "activity",
    metadata,
    Column("id", Integer, primary_key=True),
    Column("at", String(32), nullable=False),
    Column("domain_id", Integer),  # no foreign key: the log outlives a deleted domain
    Column("what", String(64), nullable=False),
    Column("detail", Text, nullable=False, default=""),
    sqlite_autoincrement=True,
)

# Control characters (C0, DEL, C1) and the bidi overrides/isolates that reorder what is
# shown (U+202E makes "gpj.exe" read "exe.jpg"); one pattern for the API and the store.
TITLE_PATTERN = r"^[^\u0000-\u001f\u007f-\u009f\u061c\u200e\u200f\u2028-\u202e\u2066-\u2069]+$"
TITLE_RE = re.compile(TITLE_PATTERN)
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


class DamagedDatabase(UserInputError):
    """The SQLite file is not a database or fails ``PRAGMA quick_check``."""


def check_title(title: str, field: str = "title") -> str:
    title = title.strip() if isinstance(title, str) else ""
    if not (len(title) <= 80 and TITLE_RE.match(title)):
        raise UserInputError(
            f"{field}: 1 to 80 characters, no control characters or direction overrides"
        )
    return title


def same_title(a: str, b: str) -> bool:
    """Titles equal but for case, in every script (SQLite's lower() folds ASCII only)."""
    return a.casefold() == b.casefold()


def check_name(name: str, field: str = "name") -> str:
    if not NAME_RE.match(name):
        raise UserInputError(
            f"{field}: {name!r} must start with a lowercase letter and use only lowercase "
            "letters, digits, '-' and '_' (at most 64)"
        )
    return name


class Database:
    """The connection the record classes share; thread-safe (SQLite serialises writers,
    a lock orders ours)."""

    def __init__(self, data_dir: str | Path):
        self.data_dir = Path(data_dir)
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.data_dir / DB_FILE
        self.engine = create_engine(
            f"sqlite:///{self.path}",
            connect_args={"check_same_thread": False, "timeout": 30},
        )
        event.listen(self.engine, "connect", _configure_sqlite)
        event.listen(self.engine, "begin", _begin)
        self._write_lock = threading.Lock()
        self._check_file()
        metadata.create_all(self.engine)
        self._close_interrupted()

    def _check_file(self) -> None:
        """Refuse a damaged file before anything reads or writes it (a server that lists
        nothing but saves everything would lose work)."""
        try:
            with self.engine.connect() as conn:
                found = [str(r) for r in conn.exec_driver_sql("PRAGMA quick_check").scalars()]
        except DatabaseError as error:
            found = [str(error.orig)]
        if found != ["ok"]:
            self.engine.dispose()
            raise DamagedDatabase(
                f"{self.path}: the database is damaged ({'; '.join(found)[:160]}); move the "
                "file away to start with an empty one, or put back a copy"
            )

    def _close_interrupted(self) -> None:
        """Executions still "running" from a server that stopped: they are not."""
        with self._write() as conn:
            conn.execute(
                update(executions)
                .where(executions.c.status == "running")
                .values(status="stopped", result="the server stopped", finished_at=now())
            )

    def close(self) -> None:
        self.engine.dispose()

    @contextmanager
    def _write(self) -> Iterator[Connection]:
        """One transaction: committed (and fsynced) on exit, rolled back on an error."""
        with self._write_lock, self.engine.connect() as conn:
            conn.execution_options(immediate=True)  # what it reads is what it writes over
            with conn.begin():
                yield conn

    def _read(self):
        return self.engine.connect()

    def integrity(self) -> str:
        with self._read() as conn:
            return conn.execute(text("PRAGMA integrity_check")).scalar_one()

    def _exists(self, conn, table: Table, row_id: int, what: str):
        row = conn.execute(select(table).where(table.c.id == row_id)).first()
        if row is None:
            raise NotFound(f"{what}_id: there is no {what} {row_id}")
        return row

    def _domain_rows(self, conn, table: Table, domain_id: int, order_by) -> list:
        """The rows of ``table`` in one domain (NotFound when there is no such domain)."""
        self._exists(conn, domains, domain_id, "domain")
        query = select(table).where(table.c.domain_id == domain_id).order_by(order_by)
        return conn.execute(query).all()

    def _insert_named(self, conn, table: Table, what: str, **values) -> int:
        """Insert a row of an existing domain whose name is unique in it; ``what`` is "an
        action" or "a problem" for the Conflict that a name already taken raises."""
        self._exists(conn, domains, values["domain_id"], "domain")
        try:
            with conn.begin_nested():
                return conn.execute(insert(table).values(**values)).inserted_primary_key[0]
        except IntegrityError:
            raise Conflict(f"name: there is already {what} called {values['name']!r}") from None

    def _delete_named(self, table: Table, row_id: int, what: str) -> None:
        """Delete an action or problem (its versions, plans... cascade) and log it."""
        with self._write() as conn:
            row = self._exists(conn, table, row_id, what)
            if table is problems:
                self._refuse_while_executing(conn, problems.c.id == row_id, "problem_id")
            conn.execute(delete(table).where(table.c.id == row_id))
            log_activity(conn, f"delete {what}", row.name, row.domain_id)

    def _refuse_while_executing(self, conn, which, field: str) -> None:
        """Deleting what a running execution records into would strand it (409)."""
        query = (
            select(executions.c.id)
            .join(plans, plans.c.id == executions.c.plan_id)
            .join(problems, problems.c.id == plans.c.problem_id)
            .where(executions.c.status == "running", which)
        )
        if conn.execute(query).first() is not None:
            raise Conflict(f"{field}: its plan is executing; stop the execution first")


def _configure_sqlite(dbapi_connection, _record) -> None:
    # The driver's own implicit BEGIN comes only before the first write, so the reads of a
    # write transaction would see a state another writer can change: ``_begin`` decides.
    dbapi_connection.isolation_level = None
    cursor = dbapi_connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=FULL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


def _begin(conn) -> None:
    """BEGIN IMMEDIATE for a write (it holds SQLite's write lock from its first read: a
    compare-and-swap), a plain BEGIN for a read."""
    immediate = conn.get_execution_options().get("immediate")
    conn.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")


def log_activity(conn, what: str, detail: str, domain_id: int | None) -> None:
    conn.execute(insert(activity).values(at=now(), domain_id=domain_id, what=what, detail=detail))
