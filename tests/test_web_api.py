"""The web API with TestClient over the symbolic workcell: every route, bad input (each a
4xx naming the field, nothing saved lost), the same-origin guard; and a served instance:
SSE delivery, the snapshot, SIGKILL in a burst of saves."""

from __future__ import annotations

import base64
import json
import re
import signal
import threading
import time

import httpx
from web_fake import BASE_URL

from iropro_drake.web.store import Store

# Right arm from home (0.6, -0.3, 0.95) to base1 on C (0.656, 0.25; top 0.82), then B.
TO_C = [("y", 0.3), ("y", 0.25), ("x", 0.055), ("z", -0.1)]
TO_B = [("z", 0.1), ("y", -0.25), ("x", 0.1), ("z", -0.1)]


def ok(response, code=200):
    assert response.status_code == code, response.text
    return response.json() if response.content else None


def teach(client, domain_id: int, name: str = "move") -> dict:
    ok(client.post("/api/demo/start", json={"arm": "right"}))
    for axis, step in TO_C:
        ok(client.post("/api/demo/jog", json={"axis": axis, "step": step}))
    assert ok(client.post("/api/demo/save_pose"))["anchor"] == "base1"
    ok(client.post("/api/demo/gripper", json={"action": "on"}))
    for axis, step in TO_B:
        ok(client.post("/api/demo/jog", json={"axis": axis, "step": step}))
    assert ok(client.post("/api/demo/save_pose"))["anchor"] == "posb"
    ok(client.post("/api/demo/gripper", json={"action": "off"}))
    return ok(client.post("/api/demo/finish", json={"domain_id": domain_id, "name": name}), 201)


def error(response, code, *words):
    assert response.status_code == code, response.text
    detail = response.json()["detail"]
    for word in words:
        assert word in detail, detail
    return response.json()


# ------------------------------------------------------------------------- domains


def test_domains_create_rename_copy_delete_and_errors_name_the_field(client, domain):
    error(client.post("/api/domains", json={"title": domain["title"]}), 409, "title")
    error(client.post("/api/domains", json={"title": ""}), 422, "title")
    error(client.post("/api/domains", json={"title": "x", "extra": 1}), 422, "extra")
    renamed = ok(
        client.patch(f"/api/domains/{domain['id']}", json={"title": domain["title"] + "r"})
    )
    assert renamed["title"] == domain["title"] + "r"
    copy = ok(client.post(f"/api/domains/{domain['id']}/copy", json={"title": "Copy of"}), 201)
    assert copy["id"] != domain["id"]
    ok(client.delete(f"/api/domains/{copy['id']}"), 204)
    error(client.get(f"/api/domains/{copy['id']}"), 404, "domain_id")
    titles = [d["title"] for d in ok(client.get("/api/domains"))]
    assert renamed["title"] in titles and "Copy of" not in titles


def test_foreign_origin_is_refused_and_own_origin_allowed(client):
    refused = client.post(
        "/api/domains", json={"title": "evil"}, headers={"Origin": "http://evil.example"}
    )
    error(refused, 403, "origin")
    assert "evil" not in [d["title"] for d in ok(client.get("/api/domains"))]
    own = client.post("/api/domains", json={"title": "Own origin"}, headers={"Origin": BASE_URL})
    assert own.status_code == 201
    # another site's page cannot read either (its fetch sends its Origin)
    assert client.get("/api/domains", headers={"Origin": "http://evil.example"}).status_code == 403


# ------------------------------------------------------------------------- actions


def test_teach_by_demonstration_gives_the_move_with_its_conditions(client, domain):
    action = teach(client, domain["id"])
    assert action["signature"] == "move(BASE, POSITION, POSITION)"
    texts = [c["text"] for c in action["conditions"]["preconditions"]]
    assert texts == ["nothing is on POSITION (to)", "BASE (obj) is on POSITION (from)"]
    assert [s["kind"] for s in action["steps"]] == ["keyframe", "gripper", "keyframe", "gripper"]
    listed = ok(client.get(f"/api/domains/{domain['id']}/actions"))
    assert [a["signature"] for a in listed] == ["move(BASE, POSITION, POSITION)"]
    error(
        client.post("/api/demo/finish", json={"domain_id": domain["id"], "name": "move"}),
        409,
        "already an action",
    )


def test_edits_are_validated_and_nothing_saved_is_lost(client, domain):
    action = teach(client, domain["id"])
    url = f"/api/actions/{action['id']}"
    before = ok(client.get(url))
    error(
        client.post(f"{url}/edits", json={"op": "add_precondition", "literal": "on ?obj"}),
        422,
        "cannot read",
    )
    error(
        client.post(
            f"{url}/edits", json={"op": "set_type", "parameter": "?obj", "type": "pyramid"}
        ),
        422,
        "unknown type PYRAMID",
    )
    error(
        client.post(f"{url}/edits", json={"op": "add_precondition", "literal": "(on ?from ?obj)"}),
        422,
        "a position cannot be on anything",
    )
    error(
        client.post(f"{url}/edits", json={"op": "add_precondition", "literal": "(ontop ?obj)"}),
        422,
        "unknown predicate",
    )
    assert ok(client.get(url))["document"] == before["document"]  # nothing changed
    widened = ok(
        client.post(f"{url}/edits", json={"op": "set_type", "parameter": "?obj", "type": "OBJECT"})
    )
    assert widened["signature"] == "move(OBJECT, POSITION, POSITION)"
    negated = ok(
        client.post(f"{url}/edits", json={"op": "negate_precondition", "literal": "(clear ?to)"})
    )
    assert "something is on POSITION (to)" in [
        c["text"] for c in negated["conditions"]["preconditions"]
    ]
    undone = ok(client.post(f"{url}/undo"))
    assert undone["signature"] == "move(OBJECT, POSITION, POSITION)" and undone["version"] == 2
    assert ok(client.post(f"{url}/undo"))["signature"] == "move(BASE, POSITION, POSITION)"
    error(client.post(f"{url}/undo"), 409, "nothing to undo")
    assert ok(client.post(f"{url}/redo"))["version"] == 2
    renamed = ok(client.post(f"{url}/edits", json={"op": "rename", "name": "carry"}))
    assert renamed["name"] == "carry"
    copy = ok(client.post(f"{url}/copy", json={"name": "carry2"}), 201)
    assert copy["signature"] == "carry2(OBJECT, POSITION, POSITION)"
    ok(client.delete(f"/api/actions/{copy['id']}"), 204)
    error(client.get(f"/api/actions/{copy['id']}"), 404, "action_id")


def test_every_edit_is_the_librarys_and_a_program_is_named_after_its_action(client, domain):
    action = teach(client, domain["id"], "place")
    url = f"/api/actions/{action['id']}"
    document = ok(client.get(url))["document"]
    assert document["name"] == document["program"]["name"] == "place"
    # renaming a parameter is the library's edit (the web had none): its rules answer
    edit = {"op": "rename_parameter", "parameter": "to", "name": "target"}
    renamed = ok(client.post(f"{url}/edits", json=edit))
    assert [p["name"] for p in renamed["parameters"]] == ["?obj", "?from", "?target"]
    assert "nothing is on POSITION (target)" in [
        c["text"] for c in renamed["conditions"]["preconditions"]
    ]
    assert renamed["document"]["roles"]["?target"] == document["roles"]["?to"]
    assert renamed["history"][-1]["note"] == "to is now called target"
    clash = {"op": "rename_parameter", "parameter": "target", "name": "obj"}
    error(client.post(f"{url}/edits", json=clash), 422, "name:", "already has obj")
    missing = {"op": "rename_parameter", "parameter": "nothing", "name": "x"}
    error(client.post(f"{url}/edits", json=missing), 422, "parameter:", "no nothing")
    error(client.post(f"{url}/edits", json={"op": "rename_parameter", "name": "x"}), 422,
          "parameter:")
    error(client.post(f"{url}/edits", json={"op": "set_type", "parameter": "?obj"}), 422,
          "type:")
    assert ok(client.get(url))["document"] == renamed["document"]  # refused: nothing saved
    # set_type and negate round-trip
    wide = {"op": "set_type", "parameter": "?obj", "type": "OBJECT"}
    assert ok(client.post(f"{url}/edits", json=wide))["signature"] == (
        "place(OBJECT, POSITION, POSITION)")
    narrow = {"op": "set_type", "parameter": "?obj", "type": "BASE"}
    assert ok(client.post(f"{url}/edits", json=narrow))["document"] == renamed["document"]
    flip = {"op": "negate_precondition", "literal": "(clear ?target)"}
    ok(client.post(f"{url}/edits", json=flip))
    back = {"op": "negate_precondition", "literal": "(not (clear ?target))"}
    flipped_back = ok(client.post(f"{url}/edits", json=back))["document"]
    assert set(flipped_back["model"]["preconditions"]) == set(
        renamed["document"]["model"]["preconditions"])
    # the program follows its action's name: rename, copy
    carried = ok(client.post(f"{url}/edits", json={"op": "rename", "name": "carry"}))
    assert carried["document"]["program"]["name"] == "carry"
    copy = ok(client.post(f"{url}/copy", json={"name": "carry2"}), 201)
    assert copy["document"]["name"] == copy["document"]["program"]["name"] == "carry2"
    assert copy["document"]["program"]["steps"] == carried["document"]["program"]["steps"]


def test_program_steps_reorder_delete_reanchor_and_try_it(client, domain):
    action = teach(client, domain["id"])
    url = f"/api/actions/{action['id']}"
    moved = ok(client.post(f"{url}/program", json={"op": "move", "index": 1, "to": 0}))
    assert [s["kind"] for s in moved["steps"]][:2] == ["gripper", "keyframe"]
    back = ok(client.post(f"{url}/undo"))
    assert [s["kind"] for s in back["steps"]][:2] == ["keyframe", "gripper"]
    roles = {a["label"]: a["value"] for a in back["anchors"]}  # landmark -> program role
    assert {"BASE1", "position B", "position C"} <= set(roles)
    anchored = ok(
        client.post(
            f"{url}/program", json={"op": "reanchor", "index": 2, "anchor": roles["position C"]}
        )
    )
    assert anchored["steps"][2] == {
        "kind": "keyframe",
        "text": "move relative to position C",
        "anchor": roles["position C"],
    }
    error(
        client.post(f"{url}/program", json={"op": "reanchor", "index": 1, "anchor": "torso"}),
        422,
        "gripper step",
    )
    error(client.post(f"{url}/program", json={"op": "delete", "index": 9}), 422, "no step 10")
    fewer = ok(client.post(f"{url}/program", json={"op": "delete", "index": 3}))
    assert len(fewer["steps"]) == 3
    ok(client.post("/api/scene/reset", json={"scene": "task1"}))
    outcome = ok(client.post(f"{url}/try", json={}))
    assert outcome["ok"] is True
    world = ok(client.post("/api/scene/detect"))
    assert {"pddl": "(on base1 posb)", "text": "BASE1 is on position B"} in world["atoms"]


def test_try_it_on_a_table_that_does_not_allow_it_says_why_in_words(client, domain):
    """Try it right after the demonstration (BASE1 is on B now, not on C): the answer says
    what must hold first in the page's words, no PDDL and no ids."""
    action = teach(client, domain["id"])
    outcome = ok(client.post(f"/api/actions/{action['id']}/try", json={}))
    assert outcome["ok"] is False
    assert outcome["reason"] == (
        "move BASE1 from position C onto position B, with the suction gripper: it can only "
        "start when nothing is on position B and BASE1 is on position C, and that does not "
        "hold now")
    assert not re.search(r"\(|\bpos[a-z]\b|\bbase1\b", outcome["reason"]), outcome["reason"]


def test_demo_steps_can_be_reanchored_reordered_and_deleted_before_finishing(client, domain):
    ok(client.post("/api/demo/start", json={"arm": "right"}))
    ok(client.post("/api/demo/move_above", json={"landmark": "base1", "height": 0.1}))
    ok(client.post("/api/demo/jog", json={"axis": "z", "step": -0.1}))
    ok(client.post("/api/demo/save_pose"))
    ok(client.post("/api/demo/gripper", json={"action": "on"}))
    steps = ok(client.get("/api/demo/steps"))
    assert steps == [{"kind": "keyframe", "anchor": "base1"}, {"kind": "gripper", "action": "on"}]
    edit = "/api/demo/steps"
    assert ok(client.post(edit, json={"op": "reanchor", "index": 0, "anchor": "posc"}))[0] == {
        "kind": "keyframe",
        "anchor": "posc",
    }
    assert ok(client.post(edit, json={"op": "move", "index": 1, "to": 0}))[0]["kind"] == "gripper"
    error(client.post(edit, json={"op": "reanchor", "index": 0, "anchor": "posc"}), 422, "gripper")
    error(client.post(edit, json={"op": "move", "index": 0, "to": 5}), 422, "to")
    assert len(ok(client.post(edit, json={"op": "delete", "index": 0}))) == 1
    error(client.post("/api/demo/move_above", json={"landmark": "nothing"}), 422, "landmark")
    ok(client.post("/api/demo/cancel"))


def test_a_grasp_on_nothing_is_said_and_marked_on_its_step(client, domain):
    """The suction switched on 10 cm above BASE1: the answer says why it holds nothing,
    the step keeps the words (the page shows them), the taught action leaves it out; a
    grasp on the block says nothing."""
    ok(client.post("/api/demo/start", json={"arm": "right"}))
    ok(client.post("/api/demo/move_above", json={"landmark": "base1", "height": 0.1}))
    missed = ok(client.post("/api/demo/gripper", json={"action": "on"}))["missed"]
    assert missed == "the suction cup sealed on nothing: BASE1 is 10 cm below the cup"
    ok(client.post("/api/demo/gripper", json={"action": "off"}))
    ok(client.post("/api/demo/jog", json={"axis": "z", "step": -0.1}))
    assert ok(client.post("/api/demo/gripper", json={"action": "on"}))["missed"] is None
    ok(client.post("/api/demo/save_pose"))  # the grasp pose, after the grip: as a user may
    steps = ok(client.get("/api/demo/steps"))
    assert [s.get("mark") for s in steps] == [missed, None, None, None]
    for axis, step in TO_B:
        ok(client.post("/api/demo/jog", json={"axis": axis, "step": step}))
    ok(client.post("/api/demo/save_pose"))
    ok(client.post("/api/demo/gripper", json={"action": "off"}))
    action = ok(client.post("/api/demo/finish", json={"domain_id": domain["id"], "name": "m"}),
                201)
    # the grasp that missed is left out of the taught action (replayed it would miss again)
    assert [s["kind"] for s in action["steps"]] == [
        "gripper", "gripper", "keyframe", "keyframe", "gripper"]
    assert [s["text"] for s in action["steps"] if s["kind"] == "gripper"] == [
        "gripper off", "gripper on", "gripper off"]


def test_an_unreachable_pose_is_refused_and_the_demo_goes_on(client, domain):
    ok(client.post("/api/demo/start", json={"arm": "left"}))
    ok(client.post("/api/demo/save_pose"))
    error(client.post("/api/demo/jog", json={"axis": "z", "step": -0.3}), 422, "cannot reach")
    error(client.post("/api/demo/jog", json={"axis": "x", "step": 2.0}), 422, "step")
    error(client.post("/api/demo/gripper", json={"action": "on"}), 422, "claw")
    snapshot = ok(client.get("/api/snapshot"))
    assert snapshot["demo"]["arm"] == "left" and len(snapshot["demo"]["steps"]) == 1
    error(
        client.post("/api/demo/finish", json={"domain_id": domain["id"], "name": "nothing"}),
        422,
        "changed nothing",
    )
    ok(client.post("/api/demo/cancel"))
    error(client.post("/api/demo/save_pose"), 422, "demo")


# ------------------------------------------------------------------------- problems


def problem_with_goals(client, domain, goals):
    problem = ok(
        client.post(f"/api/domains/{domain['id']}/problems", json={"name": "p1", "goals": []}), 201
    )
    url = f"/api/problems/{problem['id']}"
    ok(client.post(f"{url}/detect"))
    return url, ok(client.patch(url, json={"goals": goals}))


def test_goal_and_state_rows_are_checked(client, domain):
    teach(client, domain["id"])
    url, problem = problem_with_goals(client, domain, ["(on base1 posc)"])
    assert problem["goals"] == [{"pddl": "(on base1 posc)", "text": "BASE1 is on position C"}]
    error(client.patch(url, json={"goals": ["(on cube9 posb)"]}), 422, "goals", "cube9")
    error(client.patch(url, json={"goals": ["(on base1"]}), 422, "goals", "cannot read")
    error(client.patch(url, json={"goals": ["(ontop base1 posb)"]}), 422, "unknown predicate")
    error(client.patch(url, json={"atoms": ["(on base1 pyramid1)"]}), 422, "atoms")
    assert ok(client.get(url))["goals"] == problem["goals"]  # nothing saved lost
    facts = [a["pddl"] for a in problem["world"]["atoms"]]
    fewer = ok(client.patch(url, json={"atoms": [f for f in facts if f != "(clear posa)"]}))
    assert "(clear posa)" not in [a["pddl"] for a in fewer["world"]["atoms"]]
    error(client.post(f"/api/domains/{domain['id']}/problems", json={"name": "p1"}), 409, "name")
    error(
        client.post(f"/api/domains/{domain['id']}/problems", json={"name": "Bad Name"}),
        422,
        "name",
    )


def test_plan_execute_and_the_goal_is_seen(client, domain):
    teach(client, domain["id"])
    url, _ = problem_with_goals(client, domain, ["(on base1 posc)"])
    planned = ok(client.post(f"{url}/plan"))["plan"]
    assert planned["ok"] and [s["pddl"] for s in planned["steps"]] == ["(move base1 posb posc)"]
    assert planned["steps"][0]["text"] == (
        "move BASE1 from position B onto position C, with the suction gripper"
    )
    execution = ok(client.post(f"/api/plans/{planned['id']}/execute"), 202)
    error(client.post(f"/api/plans/{planned['id']}/execute"), 409, "already executing")
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        record = ok(client.get(f"/api/executions/{execution['id']}"))
        if record["status"] != "running":
            break
        time.sleep(0.1)
    assert record["status"] == "done", record
    kinds = [e["kind"] for e in record["events"]]
    assert kinds[:1] == ["execution_started"] and "step_verified" in kinds
    assert kinds[-1] == "execution_done"
    execution = ok(client.get("/api/snapshot"))["execution"]  # as the server tracked it
    assert execution["steps"] == ["(move base1 posb posc)"] and execution["ok"] is True
    assert execution["status"] == {"1": "verified"} and execution["running"] is False
    checked = ok(client.post(f"{url}/check"))
    assert checked["reached"] is True


def test_an_unsolvable_problem_is_an_answer_with_hints_and_is_recorded(client, domain):
    """ "No plan" is the planner's answer (200, plan.ok false), not a client error; its
    reason is said once (no hint repeats it), in plain words (no landmark ids)."""
    teach(client, domain["id"])
    url, _ = problem_with_goals(client, domain, ["(on base1 posa)", "(on base1 posc)"])
    plan = ok(client.post(f"{url}/plan"))["plan"]
    assert plan["ok"] is False and plan["reason"], plan
    assert plan["reason"] not in [h["message"] for h in plan["hints"]]
    for text in [plan["reason"], *(h["message"] for h in plan["hints"])]:
        assert not re.search(r"\b(posa|posc|base1)\b", text), text
    stored = ok(client.get(url))["plan"]
    assert stored["ok"] is False and stored["reason"] == plan["reason"]
    review = ok(client.get(f"/api/domains/{domain['id']}/review"))
    assert review["hints"] and review["actions"][0]["signature"].startswith("move(")
    error(client.post(f"/api/plans/{stored['id']}/execute"), 422, "no steps")


def test_a_no_plan_hint_says_its_plan_as_the_plan_steps_are_said(client, domain):
    """CUBE1 to B with a move taught on a BASE: the hint to widen the type says the plan
    it would give as the page says plan steps, and the parameter as the editor names it."""
    teach(client, domain["id"])
    ok(client.post("/api/scene/reset", json={"scene": "task4"}))
    url, problem = problem_with_goals(client, domain, ["(on cube1 posb)"])
    review = f"/api/domains/{domain['id']}/review?problem_id={problem['id']}"
    before = ok(client.get(review))["hints"]  # not planned yet: the review explains it
    plan = ok(client.post(f"{url}/plan"))["plan"]
    assert plan["ok"] is False
    for said in (" ".join(h["message"] for h in before),
                 " ".join([plan["reason"], *(h["message"] for h in plan["hints"])])):
        assert "Change move (one change): its first parameter (obj) from BASE to " in said, said
        assert "(a CUBE)" in said, said
        assert ("Then the plan is: move CUBE1 from position C onto position B, with the "
                "suction gripper.") in said, said
        assert "?" not in said and "(move" not in said, said


def test_the_review_gives_the_plan_menus_explanation(client, domain):
    """One explanation (planning.hints.explain): the review repeats the plan menu's."""
    teach(client, domain["id"])
    url, _ = problem_with_goals(client, domain, ["(on base1 posa)", "(on base1 posc)"])
    plan = ok(client.post(f"{url}/plan"))["plan"]  # "no plan" is an answer (issue 18)
    said = [plan["reason"], *(h["message"] for h in plan["hints"])]  # the reason said once
    review = ok(client.get(f"/api/domains/{domain['id']}/review"))
    assert sorted(h["message"] for h in review["hints"]) == sorted(said)
    assert all({"edits", "group"} <= set(h) for h in review["hints"])


def test_plan_needs_actions_goals_and_a_detected_table(client, domain):
    problem = ok(client.post(f"/api/domains/{domain['id']}/problems", json={"name": "p2"}), 201)
    url = f"/api/problems/{problem['id']}"
    error(client.post(f"{url}/plan"), 422, "teach an action first")
    teach(client, domain["id"])
    error(client.post(f"{url}/plan"), 422, "goals")
    error(client.patch(url, json={"goals": ["(clear posa)"]}), 422, "unknown object posa")
    early = {"name": "p3", "goals": ["(clear posa)"]}
    problem = ok(client.post(f"/api/domains/{domain['id']}/problems", json=early), 201)
    error(client.post(f"/api/problems/{problem['id']}/plan"), 422, "detect the table first")


def test_stop_during_execution(client, domain):
    teach(client, domain["id"])
    url, _ = problem_with_goals(client, domain, ["(on base1 posc)"])
    planned = ok(client.post(f"{url}/plan"))["plan"]
    execution = ok(client.post(f"/api/plans/{planned['id']}/execute"), 202)
    ok(client.post("/api/stop"))
    deadline = time.monotonic() + 10
    while ok(client.get(f"/api/executions/{execution['id']}"))["status"] == "running":
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert ok(client.get(f"/api/executions/{execution['id']}"))["status"] == "stopped"


# ------------------------------------------------------------------------- files, log


def same(a: dict[str, str], b: dict[str, str]) -> bool:
    """Exported files equal but for the title (an import under another title)."""

    def untitled(files):
        doc = json.loads(files["actions.json"])
        doc.pop("title")
        return {**files, "actions.json": doc}

    return untitled(a) == untitled(b)


def test_export_import_round_trip_through_the_api_and_zip(client, domain):
    teach(client, domain["id"])
    problem_with_goals(client, domain, ["(on base1 posc)"])
    files = ok(client.get(f"/api/domains/{domain['id']}/export"))["files"]
    assert sorted(files) == ["actions.json", "domain.pddl", "problems/p1.pddl"]
    copy = ok(client.post("/api/domains/import", json={"files": files, "title": "Imported"}), 201)
    assert same(ok(client.get(f"/api/domains/{copy['id']}/export"))["files"], files)
    archive = client.get(f"/api/domains/{domain['id']}/export.zip")
    assert archive.headers["content-type"] == "application/zip"
    payload = {"zip_base64": base64.b64encode(archive.content).decode(), "title": "From zip"}
    zipped = ok(client.post("/api/domains/import", json=payload), 201)
    assert same(ok(client.get(f"/api/domains/{zipped['id']}/export"))["files"], files)
    error(client.post("/api/domains/import", json={"zip_base64": "bm90IGEgemlw"}), 422, "zip")
    bad = {"files": {"domain.pddl": "(define (domain x) (:predicates (on ?a"}}
    error(client.post("/api/domains/import", json=bad), 422, "domain.pddl")


def test_activity_log_and_csv(client, domain):
    rows = ok(client.get("/api/activity?limit=5"))
    assert rows[0]["what"] in ("create domain", "reset scene")
    csv = client.get("/api/activity.csv")
    assert csv.headers["content-type"].startswith("text/csv")
    assert csv.text.splitlines()[0] == "id,at,domain_id,what,detail"
    assert any(domain["title"] in line for line in csv.text.splitlines())


def test_pages_render_and_link_every_menu(client, domain):
    teach(client, domain["id"])
    problem = ok(client.post(f"/api/domains/{domain['id']}/problems", json={"name": "pp"}), 201)
    action_id = ok(client.get(f"/api/domains/{domain['id']}/actions"))[0]["id"]
    d = domain["id"]
    for path in (
        "/",
        f"/domains/{d}/actions",
        f"/domains/{d}/actions/new",
        f"/actions/{action_id}",
        f"/domains/{d}/problems",
        f"/problems/{problem['id']}",
        f"/domains/{d}/review",
    ):
        page = client.get(path)
        assert page.status_code == 200, path
        if path != "/":
            for menu in ("actions", "problems", "review"):
                assert f'href="/domains/{d}/{menu}"' in page.text
    assert client.get("/domains/999999/actions").status_code == 404


def test_scene_routes(client):
    names = ok(client.get("/api/scenes"))
    assert "task1" in names and "_station" not in names
    error(client.post("/api/scene/reset", json={"scene": "nope"}), 422, "scene")
    world = ok(client.post("/api/scene/reset", json={"scene": "task3"}))
    assert {lm["label"] for lm in world["landmarks"]} >= {"BASE1", "BASE2", "ROOF1"}
    ok(client.post("/api/scene/reset", json={"scene": "task1"}))


# ------------------------------------------------------------------------- served


def serve(tmp_path):
    from test_web_browser import Server

    return Server(tmp_path, "task1", symbolic=True)


def test_sse_delivers_events_and_the_snapshot_reconnects(tmp_path):
    server = serve(tmp_path)
    try:
        received: list[dict] = []
        opened = threading.Event()

        def listen():
            with httpx.stream("GET", f"{server.url}/api/events", timeout=30) as stream:
                for line in stream.iter_lines():
                    if line.startswith("data:"):
                        event = json.loads(line[5:])
                        event["received"] = time.time()
                        received.append(event)
                        opened.set()
                        if event.get("kind") == "world":
                            return

        thread = threading.Thread(target=listen, daemon=True)
        thread.start()
        assert opened.wait(30)
        assert received[0]["kind"] == "hello" and "time" in received[0]["snapshot"]
        httpx.post(f"{server.url}/api/scene/detect", timeout=30).raise_for_status()
        thread.join(30)
        kinds = [e["kind"] for e in received]
        assert "progress" in kinds and kinds[-1] == "world"
        snapshot = httpx.get(f"{server.url}/api/snapshot", timeout=30).json()
        assert snapshot["world"]["landmarks"] and snapshot["last_event"] >= received[-1]["id"]
    finally:
        assert server.stop() == 0


def test_sigkill_during_a_burst_of_saves_loses_nothing_acknowledged(tmp_path):
    server = serve(tmp_path)
    acked: list[str] = []
    stop = threading.Event()

    def burst():
        with httpx.Client(base_url=server.url, timeout=10) as http:
            for i in range(100_000):
                if stop.is_set():
                    return
                title = f"burst {i}"
                try:
                    response = http.post("/api/domains", json={"title": title})
                except httpx.HTTPError:
                    return
                if response.status_code == 201:
                    acked.append(title)

    thread = threading.Thread(target=burst, daemon=True)
    thread.start()
    deadline = time.monotonic() + 60
    while len(acked) < 30 and time.monotonic() < deadline:
        time.sleep(0.01)
    server.process.send_signal(signal.SIGKILL)
    server.process.wait(10)
    stop.set()
    thread.join(10)
    assert server.process.returncode == -signal.SIGKILL and len(acked) >= 30
    store = Store(tmp_path)
    assert store.integrity() == "ok"
    titles = {d["title"] for d in store.domains()}
    assert set(acked) <= titles
    store.close()
    restarted = serve(tmp_path)
    try:
        listed = {d["title"] for d in httpx.get(f"{restarted.url}/api/domains").json()}
        assert set(acked) <= listed
    finally:
        assert restarted.stop() == 0


def test_gui_refuses_a_non_loopback_host_without_allow_remote(capsys):
    from iropro_drake.cli import main
    from iropro_drake.web.cli import is_loopback

    assert main(["gui", "--host", "0.0.0.0", "--data", "/nonexistent"]) == 2
    assert "--allow-remote" in capsys.readouterr().err
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5")
