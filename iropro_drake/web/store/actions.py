"""Taught actions with their versions: each edit a new version, undo/redo move
``current``, an edit after an undo drops the versions it had stepped back over. A
version's document is the ``TaughtAction``'s JSON; rows are read back as TaughtActions
(a document that cannot be read is refused with a message naming the action)."""

from __future__ import annotations

from dataclasses import dataclass

from sqlalchemy import delete, func, insert, select, update

from iropro_drake.teaching.taught import TaughtAction
from iropro_drake.web.store.schema import (
    Conflict,
    Database,
    NotFound,
    action_versions,
    actions,
    check_name,
    log_activity,
    now,
)


@dataclass(frozen=True)
class ActionRow:
    id: int
    domain_id: int
    name: str
    version: int
    versions: int
    action: TaughtAction


class ActionRecords(Database):
    # ------------------------------------------------------------------ actions

    def actions(self, domain_id: int) -> list[ActionRow]:
        with self._read() as conn:
            rows = self._domain_rows(conn, actions, domain_id, actions.c.name)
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
        taught = TaughtAction.from_document(data)
        return ActionRow(row.id, row.domain_id, row.name, row.current, count, taught)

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

    def add_action(self, domain_id: int, action: TaughtAction, note: str = "taught") -> ActionRow:
        name = check_name(action.name)
        stamp = now()
        with self._write() as conn:
            new_id = self._insert_named(
                conn,
                actions,
                "an action",
                domain_id=domain_id,
                name=name,
                current=1,
                created_at=stamp,
            )
            conn.execute(
                insert(action_versions).values(
                    action_id=new_id,
                    version=1,
                    data=action.document(),
                    note=note,
                    created_at=stamp,
                )
            )
            log_activity(conn, f"{note} action", name, domain_id)
        return self.action(new_id)

    def edit_action(
        self, action_id: int, action: TaughtAction, note: str, *, based_on: int
    ) -> ActionRow:
        """Save ``action`` as the version after ``based_on`` (dropping versions an undo had
        stepped back over) if ``based_on`` is still the current one, else Conflict: the
        version read and the version written are one transaction (compare-and-swap), so two
        edits of one version cannot both succeed and lose one. The row takes the action's
        name."""
        name = action.name
        with self._write() as conn:
            row = self._exists(conn, actions, action_id, "action")
            if row.current != based_on:
                raise Conflict(
                    f"version: action {row.name} changed (version {row.current}, not "
                    f"{based_on}) while this edit was made; reload it and edit again"
                )
            if name != row.name:
                check_name(name)
                self._require_free_name(conn, row, name)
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
                    data=action.document(),
                    note=note[:200],
                    created_at=now(),
                )
            )
            conn.execute(
                update(actions).where(actions.c.id == action_id).values(current=version, name=name)
            )
            log_activity(conn, "edit action", f"{name}: {note}", row.domain_id)
        return self.action(action_id)

    @staticmethod
    def _require_free_name(conn, row, name: str) -> None:
        clash = conn.execute(
            select(actions.c.id).where(
                actions.c.domain_id == row.domain_id, actions.c.name == name, actions.c.id != row.id
            )
        ).first()
        if clash:
            raise Conflict(f"name: there is already an action called {name!r}")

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
            if name != row.name:  # the version undone to may have the name another now has
                self._require_free_name(conn, row, name)
            conn.execute(
                update(actions).where(actions.c.id == action_id).values(current=target, name=name)
            )
            log_activity(conn, f"{word} action edit", row.name, row.domain_id)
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
        self._delete_named(actions, action_id, "action")
