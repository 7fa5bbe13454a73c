"""Problems (perceived landmarks + initial atoms, goals), their plans, and executions
with their events."""

from __future__ import annotations

from typing import Any

from sqlalchemy import insert, select, update

from iropro_drake.web.store.schema import (
    Database,
    check_name,
    execution_events,
    executions,
    log_activity,
    now,
    plans,
    problems,
)


class ProblemRecords(Database):
    # ------------------------------------------------------------------ problems

    def problems(self, domain_id: int) -> list[dict]:
        with self._read() as conn:
            rows = self._domain_rows(conn, problems, domain_id, problems.c.id)
            return [dict(r._mapping) for r in rows]

    def problem(self, problem_id: int) -> dict:
        with self._read() as conn:
            return dict(self._exists(conn, problems, problem_id, "problem")._mapping)

    def create_problem(self, domain_id: int, name: str, world: dict, goals: list[str]) -> dict:
        check_name(name)
        stamp = now()
        with self._write() as conn:
            new_id = self._insert_named(
                conn,
                problems,
                "a problem",
                domain_id=domain_id,
                name=name,
                world=world,
                goals=goals,
                created_at=stamp,
                updated_at=stamp,
            )
            log_activity(conn, "create problem", name, domain_id)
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
            log_activity(conn, what, row.name, row.domain_id)
        return self.problem(problem_id)

    def delete_problem(self, problem_id: int) -> None:
        self._delete_named(problems, problem_id, "problem")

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
            log_activity(conn, "plan", f"{row.name}: {outcome}", row.domain_id)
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
            log_activity(conn, "execute", f"{problem.name}: plan {plan_id}", problem.domain_id)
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
