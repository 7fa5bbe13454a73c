"""A goal shown, not typed, through the web API over the symbolic workcell: blocks set by
hand, the proposed rows saved as the problem's goals, the table put back; the
arrangements that cannot be a goal are refused in words and nothing saved is lost."""

from __future__ import annotations

from test_web_api import error, ok


def problem(api, domain_id: int, scene: str) -> str:
    ok(api.post("/api/scene/reset", json={"scene": scene}))
    made = ok(api.post(f"/api/domains/{domain_id}/problems",
                       json={"name": f"shown-{scene}", "goals": []}), 201)
    ok(api.post(f"/api/problems/{made['id']}/detect"))
    return f"/api/problems/{made['id']}"


def test_the_house_shown_becomes_the_goal_and_the_table_goes_back(client, domain):  # noqa: F811
    url = problem(client, domain["id"], "task8")
    error(client.post(f"{url}/show_goal/put", json={"block": "cube1", "on": "base1"}), 422,
          "press Show the goal first")
    start = ok(client.post(f"{url}/show_goal/start"))
    error(client.post(f"{url}/show_goal/use", json={}), 422,
          "no block is anywhere other than at the start")
    ok(client.post(f"{url}/show_goal/put", json={"block": "cube1", "on": "base1"}))
    error(client.post(f"{url}/show_goal/put", json={"block": "cube9", "on": "base1"}), 422,
          "sees no 'cube9'")
    error(client.post(f"{url}/show_goal/put", json={"block": "Cube 1", "on": "base1"}), 422,
          "block")
    ok(client.post(f"{url}/show_goal/put", json={"block": "roof1", "on": "cube1"}))
    shown = ok(client.post(f"{url}/show_goal/use", json={}))
    assert [g["pddl"] for g in shown["goals"]] == ["(on cube1 base1)", "(on roof1 cube1)"]
    assert [g["text"] for g in shown["goals"]] == ["CUBE1 is on BASE1", "ROOF1 is on CUBE1"]
    assert shown["world"]["landmarks"] == start["landmarks"]  # the table is back
    saved = ok(client.get(url))
    assert [g["pddl"] for g in saved["goals"]] == ["(on cube1 base1)", "(on roof1 cube1)"]
    error(client.post(f"{url}/show_goal/use", json={}), 422, "press Show the goal first")
    # All the on relations, when asked; a cancelled showing puts the blocks back too.
    ok(client.post(f"{url}/show_goal/start"))
    ok(client.post(f"{url}/show_goal/put", json={"block": "cube1", "on": "base1"}))
    every = ok(client.post(f"{url}/show_goal/use", json={"all_on": True}))
    assert [g["pddl"] for g in every["goals"]] == [
        "(on base1 posb)", "(on cube1 base1)", "(on roof1 posc)"]
    assert every["changed"] == ["(on cube1 base1)"]
    ok(client.post(f"{url}/show_goal/start"))
    ok(client.post(f"{url}/show_goal/put", json={"block": "roof1", "on": "posm"}))
    back = ok(client.post(f"{url}/show_goal/cancel"))
    assert back["landmarks"] == start["landmarks"]
    assert [g["pddl"] for g in ok(client.get(url))["goals"]] == [
        "(on base1 posb)", "(on cube1 base1)", "(on roof1 posc)"]
