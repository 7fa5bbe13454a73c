"""Show it again, through the web API over the symbolic workcell: the second showing
refines the action as one new version (undo steps back), the changes and questions come
back in words, each showing's motion can be chosen; a showing with the other gripper is
refused in words and nothing saved is lost."""

from __future__ import annotations

from test_teaching_refine import THIN_TO
from test_web_api import error, ok, teach

from iropro_drake.planning.words import say


def show_cube_onto_base(api, arm="right"):
    ok(api.post("/api/scene/reset", json={"scene": "task4"}))
    ok(api.post("/api/demo/start", json={"arm": arm}))
    above = {"landmark": "cube1", "height": 0.0}
    ok(api.post("/api/demo/move_above", json=above))
    ok(api.post("/api/demo/save_pose"))
    ok(api.post("/api/demo/gripper", json={"action": "on" if arm == "right" else "close"}))
    ok(api.post("/api/demo/move_above", json={"landmark": "base1", "height": 0.045}))
    ok(api.post("/api/demo/save_pose"))
    ok(api.post("/api/demo/gripper", json={"action": "off" if arm == "right" else "open"}))


def test_show_it_again_refines_as_one_version_with_undo(client, domain):  # noqa: F811
    action = teach(client, domain["id"])
    url = f"/api/actions/{action['id']}"
    show_cube_onto_base(client)
    out = ok(client.post(f"{url}/refine"))
    assert out["action"]["signature"] == "move(OBJECT, POSITION, ELEMENT)"
    assert out["changes"][1].startswith("?to may now be a BASE as well as a POSITION")
    assert "you put CUBE1 on BASE1" in out["changes"][1] and out["questions"] == []
    assert out["action"]["version"] == action["version"] + 1
    shown = ok(client.get(f"{url}/demonstrations"))
    assert [(d["text"], d["chosen"]) for d in shown] == [
        ("BASE1 from position C onto position B", True),
        ("CUBE1 from position C onto BASE1", False)]
    chosen = ok(client.post(f"{url}/demonstrations/1/choose"))
    assert chosen["version"] == action["version"] + 2
    assert ok(client.get(f"{url}/demonstrations"))[1]["chosen"]
    error(client.post(f"{url}/demonstrations/5/choose"), 422, "6 is not one of the 2")
    ok(client.post(f"{url}/undo"))
    undone = ok(client.post(f"{url}/undo"))
    assert undone["signature"] == "move(BASE, POSITION, POSITION)"
    assert len(ok(client.get(f"{url}/demonstrations"))) == 1


def test_a_question_answers_with_an_edit_and_another_gripper_is_refused(client, domain):  # noqa: F811, E501
    action = teach(client, domain["id"])
    url = f"/api/actions/{action['id']}"
    ok(client.post(f"{url}/edits", json={"op": "add_precondition", "literal": "(thin ?to)"}))
    show_cube_onto_base(client, arm="left")
    before = ok(client.get(url))
    error(client.post(f"{url}/refine"), 422, "with the claw; move uses the suction cup")
    assert ok(client.get(url)) == before  # nothing merged, nothing lost
    error(client.post(f"{url}/refine"), 422, "start a demonstration first")
    show_cube_onto_base(client)
    out = ok(client.post(f"{url}/refine"))
    (question,) = out["questions"]
    assert question["text"].startswith(f'you added "{say(THIN_TO)}" by hand')
    assert question["edit"] == {"op": "remove_precondition", "literal": "(thin ?to)"}
    answered = ok(client.post(f"{url}/edits", json=question["edit"]))
    assert "(thin ?to)" not in [c["pddl"] for c in answered["conditions"]["preconditions"]]
