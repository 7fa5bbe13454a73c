"""What the GUI saves: one SQLite file (WAL, synchronous=FULL), every write a transaction.

Tables: ``domains`` (the paper's "users": a set of taught actions over one PDDL base of
types and predicates), ``actions`` with ``action_versions`` (each edit is a new version;
undo/redo move ``current``; an edit after an undo drops the redone-able versions),
``problems`` (perceived landmarks + initial atoms, goals), ``plans``, ``executions`` with
``execution_events``, and ``activity`` (what the user did, when; exportable as CSV).

An action's version is a ``teaching.TaughtAction``'s JSON (the model, the keyframe program
and which program role each parameter is); the store reads it back as a TaughtAction and
refuses, naming the action, a document it cannot read.

``export_domain`` gives files (``domain.pddl``, ``problems/<name>.pddl``,
``actions.json``); ``import_domain`` reads them back; export -> import -> export is
byte-identical.
"""

from __future__ import annotations

from iropro_drake.web.store.actions import ActionRecords, ActionRow
from iropro_drake.web.store.domains import DomainRecords
from iropro_drake.web.store.files import EXPORT_FORMAT, FileRecords
from iropro_drake.web.store.problems import ProblemRecords
from iropro_drake.web.store.schema import (
    DB_FILE,
    Conflict,
    NotFound,
    check_name,
    check_title,
    default_data_dir,
)

__all__ = [
    "DB_FILE",
    "EXPORT_FORMAT",
    "ActionRow",
    "Conflict",
    "NotFound",
    "Store",
    "check_name",
    "check_title",
    "default_data_dir",
]


class Store(DomainRecords, ActionRecords, ProblemRecords, FileRecords):
    """The GUI's persistence: domains and the activity log, actions and their versions,
    problems, plans and executions, export and import (one class per module)."""
