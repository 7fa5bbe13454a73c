"""The GUI's SQLite store: versions with undo/redo, activity CSV, export/import, crashes."""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import textwrap

import pytest
from sqlalchemy import select, update
from workcell_scenes import teach_move

from iropro_drake.errors import UserInputError
from iropro_drake.planning.study import study_tasks
from iropro_drake.teaching.taught import ActionModel, TaughtAction
from iropro_drake.web import actions as docs
from iropro_drake.web.store import Conflict, NotFound, Store
from iropro_drake.web.store.schema import action_versions


@pytest.fixture
def store(tmp_path):
    s = Store(tmp_path)
    yield s
    s.close()


def task_world(task):
    """A WorldState JSON with the study task's objects and initial atoms."""
    from iropro_drake.world import Atom, Landmark, Pose, WorldState

    landmarks = [
        Landmark(name=o.name, type=o.type, pose=Pose(xyz=(0.6, 0.1 * i, 0.8)), dims=(0.05,) * 3)
        for i, o in enumerate(task.problem.objects)
    ]
    atoms = sorted(task.problem.init, key=lambda a: (a.predicate, a.args))
    world = WorldState(
        landmarks=tuple(landmarks),
        atoms=tuple(Atom(predicate=a.predicate, args=a.args) for a in atoms),
    )
    return docs.world_json(world)


def taught_of(action) -> TaughtAction:
    """An action as a plain PDDL import gives it: a model, no keyframe program."""
    return TaughtAction(name=action.name, arm="right", model=ActionModel.of(action), program=None)


def move_doc() -> TaughtAction:
    """The move a demonstration of cube1 from C to B gives (without its motion)."""
    from iropro_drake.planning import infer_action
    from iropro_drake.planning.model import atom

    before = {atom("on", "cube1", "posc"), atom("clear", "cube1"), atom("clear", "posb")}
    after = {atom("on", "cube1", "posb"), atom("clear", "cube1"), atom("clear", "posc")}
    types = {"cube1": "cube", "posb": "position", "posc": "position"}
    action = infer_action("move", before, after, types, program_id="move")
    return taught_of(action)


def test_sqlite_is_wal_with_full_sync(store):
    with store.engine.connect() as conn:
        from sqlalchemy import text

        assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"
        assert conn.execute(text("PRAGMA synchronous")).scalar() == 2  # FULL
        assert conn.execute(text("PRAGMA foreign_keys")).scalar() == 1


def test_domain_titles_are_unique_and_renames_are_logged(store):
    d = store.create_domain("My blocks", docs.base_pddl())
    with pytest.raises(Conflict, match="title"):
        store.create_domain("my blocks", docs.base_pddl())
    store.rename_domain(d["id"], "Table tasks")
    assert [x["title"] for x in store.domains()] == ["Table tasks"]
    with pytest.raises(NotFound, match="domain_id"):
        store.rename_domain(d["id"] + 1, "x")
    whats = [row["what"] for row in store.activity()]
    assert whats[:2] == ["rename domain", "create domain"]


def test_action_versions_undo_redo_and_an_edit_after_undo_drops_redo(store):
    d = store.create_domain("D", docs.base_pddl())
    row = store.add_action(d["id"], move_doc())
    library = docs.library_of(d["base_pddl"], [row.action])
    edited = library.add_precondition("move", "(clear ?obj)").action("move")
    row2 = store.edit_action(row.id, edited, "added condition (clear ?obj)", based_on=1)
    assert row2.version == 2 and "(clear ?obj)" in row2.action.model.preconditions
    undone = store.move_version(row.id, -1)
    assert undone.action == row.action
    assert store.move_version(row.id, +1).action == edited
    store.move_version(row.id, -1)
    other = library.set_parameter_type("move", "?obj", "OBJECT").action("move")
    with pytest.raises(Conflict, match="version"):  # an edit of a version no longer current
        store.edit_action(row.id, other, "?obj is now OBJECT", based_on=2)
    store.edit_action(row.id, other, "?obj is now OBJECT", based_on=1)
    with pytest.raises(Conflict, match="nothing to redo"):
        store.move_version(row.id, +1)
    assert [h["version"] for h in store.history(row.id)] == [1, 2]
    with pytest.raises(Conflict, match="already an action"):
        store.add_action(d["id"], move_doc())


def test_a_version_is_a_taught_actions_json_and_an_unreadable_one_is_refused(store):
    d = store.create_domain("D", docs.base_pddl())
    row = store.add_action(d["id"], move_doc())
    with store.engine.connect() as conn:
        data = conn.execute(select(action_versions.c.data)).scalar_one()
    assert TaughtAction.model_validate(data) == move_doc()
    with store.engine.begin() as conn:
        conn.execute(update(action_versions).values(data={"name": "move", "steps": []}))
    with pytest.raises(UserInputError, match="action 'move': a stored document of format None"):
        store.action(row.id)


def test_a_program_saved_under_another_name_is_read_named_after_its_action(store):
    d = store.create_domain("D", docs.base_pddl())
    taught = teach_move()
    row = store.add_action(d["id"], taught.renamed("carry"))
    old = {**taught.document(), "name": "carry"}  # what the GUI saved before: "move"
    with store.engine.begin() as conn:
        conn.execute(update(action_versions).values(data=old))
    read = store.action(row.id).action
    assert read.name == read.program.name == "carry"
    assert read.program.steps == taught.program.steps
    imported = {**move_doc().document(), "roles": {"?obj": "obj1"}}  # an old PDDL import
    assert TaughtAction.from_document(imported) == move_doc()


def test_edits_are_checked_with_the_rules_plain_message(store):
    library = docs.library_of(docs.base_pddl(), [move_doc()])
    with pytest.raises(UserInputError, match="position, and a position cannot be on"):
        library.add_precondition("move", "(on ?from ?obj)")
    with pytest.raises(UserInputError, match="unknown type PYRAMID"):
        library.set_parameter_type("move", "?obj", "pyramid")
    with pytest.raises(UserInputError, match="cannot read"):
        library.add_precondition("move", "on ?obj")


def test_conditions_read_as_plain_sentences():
    rows = docs.conditions(move_doc())
    texts = [r["text"] for r in rows["preconditions"]]
    assert "CUBE (obj) is on POSITION (from)" in texts
    assert "nothing is on POSITION (to)" in texts
    assert move_doc().signature() == "move(CUBE, POSITION, POSITION)"


def test_activity_log_exports_as_csv(store):
    d = store.create_domain("D, with a comma", docs.base_pddl())
    store.log("detect", "2 landmarks", d["id"])
    rows = list(csv.reader(io.StringIO(store.activity_csv())))
    assert rows[0] == ["id", "at", "domain_id", "what", "detail"]
    assert rows[1][3:] == ["create domain", "D, with a comma"]
    assert rows[2][3:] == ["detect", "2 landmarks"]


def test_export_import_round_trips_exactly(tmp_path):
    first = Store(tmp_path / "a")
    task = study_tasks()[2]
    d = first.create_domain("Swap", docs.base_pddl())
    first.add_action(d["id"], taught_of(task.domain.action("move")))
    goals = [g.to_pddl() for g in task.problem.goals]
    first.create_problem(d["id"], "task3", task_world(task), goals)
    files = first.export_domain(d["id"])
    assert set(files) == {"domain.pddl", "problems/task3.pddl", "actions.json"}
    assert "(:action move" in files["domain.pddl"]
    second = Store(tmp_path / "b")
    imported = second.import_domain(files)
    assert imported["title"] == "Swap"
    assert second.export_domain(imported["id"]) == files
    # a copy is an import under another title
    copy = first.copy_domain(d["id"], "Swap (copy)")
    again = first.export_domain(copy["id"])
    assert again["domain.pddl"] == files["domain.pddl"]
    assert again["problems/task3.pddl"] == files["problems/task3.pddl"]


def test_import_of_a_plain_pddl_domain_and_bad_files(store):
    task = study_tasks()[0]
    from iropro_drake.planning import write_domain, write_problem

    files = {
        "domain.pddl": write_domain(task.domain),
        "problems/task1.pddl": write_problem(task.problem),
    }
    d = store.import_domain(files, title="From PDDL")
    assert [a.name for a in store.actions(d["id"])] == ["move"]
    assert store.problems(d["id"])[0]["goals"] == [g.to_pddl() for g in task.problem.goals]
    with pytest.raises(UserInputError, match="domain.pddl is missing"):
        store.import_domain({"actions.json": "{}"})
    with pytest.raises(UserInputError, match=r"domain.pddl:\d+"):
        store.import_domain({"domain.pddl": "(define (domain x) (:predicates (on ?a"})
    assert len(store.domains()) == 1  # nothing half-imported


WRITER = textwrap.dedent(
    """
    import sys
    from iropro_drake.web.store import Store
    store = Store(sys.argv[1])
    d = store.create_domain("Crash", "(define (domain iropro))")
    print("domain", d["id"], flush=True)
    i = 0
    while True:
        i += 1
        store.log("save", f"burst {i}", d["id"])
        print("ack", i, flush=True)
    """
)


def test_sigkill_in_a_burst_of_saves_loses_no_acknowledged_save(tmp_path):
    process = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(tmp_path)],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    acked = 0
    try:
        for line in process.stdout:
            if line.startswith("ack"):
                acked = int(line.split()[1])
                if acked >= 200:
                    break
        process.send_signal(signal.SIGKILL)
        # acks printed after the kill signal was sent are not read: still counted below
        for line in process.stdout:
            if line.startswith("ack"):
                acked = int(line.split()[1])
    finally:
        process.kill()
        process.wait()
    assert process.returncode == -signal.SIGKILL
    reopened = Store(tmp_path)
    assert reopened.integrity() == "ok"
    details = {row["detail"] for row in reopened.activity(limit=100_000) if row["what"] == "save"}
    assert {f"burst {i}" for i in range(1, acked + 1)} <= details
    reopened.close()
