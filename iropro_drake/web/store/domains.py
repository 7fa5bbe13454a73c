"""Domains and the activity log (what the user did, when; exportable as CSV)."""

from __future__ import annotations

import csv
import io

from sqlalchemy import delete, func, insert, select, update

from iropro_drake.web.store.schema import (
    Conflict,
    Database,
    NotFound,
    actions,
    activity,
    check_title,
    domains,
    log_activity,
    now,
    problems,
    same_title,
)

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def csv_cell(value: str) -> str:
    """A cell a spreadsheet shows as text: one that would start a formula gets a leading
    quote (OWASP's "CSV injection")."""
    return "'" + value if value.startswith(FORMULA_STARTS) else value


class DomainRecords(Database):
    # ------------------------------------------------------------------ activity log

    def log(self, what: str, detail: str = "", domain_id: int | None = None) -> None:
        with self._write() as conn:
            log_activity(conn, what, detail, domain_id)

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
                row = [r.id, r.at, r.domain_id or "", csv_cell(r.what), csv_cell(r.detail)]
                writer.writerow(row)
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
            log_activity(conn, "create domain", title, new_id)
        return self.domain(new_id)

    def _require_free_title(self, conn, title: str, other_than: int | None = None) -> None:
        for found, taken in conn.execute(select(domains.c.id, domains.c.title)):
            if same_title(taken, title) and found != other_than:
                raise Conflict(f"title: there is already a domain called {taken!r}")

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
            log_activity(conn, "rename domain", title, domain_id)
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
            self._refuse_while_executing(conn, problems.c.domain_id == domain_id, "domain_id")
            conn.execute(delete(domains).where(domains.c.id == domain_id))
            log_activity(conn, "delete domain", row.title, domain_id)
