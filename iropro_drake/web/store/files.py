"""A domain as files and back: ``domain.pddl``, ``problems/<name>.pddl`` and
``actions.json``; export -> import -> export is byte-identical."""

from __future__ import annotations

import json

from sqlalchemy import insert

from iropro_drake.web.store.schema import (
    Database,
    action_versions,
    actions,
    check_title,
    domains,
    log_activity,
    now,
    problems,
)

EXPORT_FORMAT = "iropro-domain/1"


class FileRecords(Database):
    # ------------------------------------------------------------------ export / import

    def export_domain(self, domain_id: int) -> dict[str, str]:
        """Files of a domain: ``domain.pddl``, ``problems/<name>.pddl``, ``actions.json``."""
        from iropro_drake.web.actions import library_of, problem_of

        domain_row = self.domain(domain_id)
        action_rows = self.actions(domain_id)
        problem_rows = self.problems(domain_id)
        library = library_of(domain_row["base_pddl"], [a.action for a in action_rows])
        domain = library.domain()
        from iropro_drake.planning import write_domain, write_problem

        files = {"domain.pddl": write_domain(domain)}
        for p in problem_rows:
            files[f"problems/{p['name']}.pddl"] = write_problem(problem_of(domain, p))
        document = {
            "format": EXPORT_FORMAT,
            "title": domain_row["title"],
            "base": domain_row["base_pddl"],
            "actions": [a.action.document() for a in action_rows],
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
        from iropro_drake.web.bundle import parse_bundle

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
            for taught in bundle.actions:
                action_id = conn.execute(
                    insert(actions).values(
                        domain_id=domain_id, name=taught.name, current=1, created_at=stamp
                    )
                ).inserted_primary_key[0]
                conn.execute(
                    insert(action_versions).values(
                        action_id=action_id,
                        version=1,
                        data=taught.document(),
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
            log_activity(conn, what, title, domain_id)
        return self.domain(domain_id)
