"""The web API over the full simulation (the Drake workcell in the simulation thread):
a pose the arm cannot reach, or a gripper verb the gripper lacks, is a 4xx naming it, and
the demonstration goes on."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from iropro_drake.web.app import create_app
from iropro_drake.web.store import Store

LOCAL = "http://127.0.0.1:8000"  # the server answers only to its own names


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    from iropro_drake.workcell import Workcell

    store = Store(tmp_path_factory.mktemp("websim"))
    with TestClient(create_app(lambda: Workcell("task1"), store), base_url=LOCAL) as c:
        yield c
    store.close()


def test_an_unreachable_pose_or_a_wrong_verb_is_a_4xx_and_the_demo_goes_on(client):
    assert client.post("/api/demo/start", json={"arm": "right"}).status_code == 200
    above = client.post("/api/demo/move_above", json={"landmark": "base1", "height": 0.1})
    assert above.status_code == 200, above.text
    refused = client.post("/api/demo/jog", json={"axis": "x", "step": 0.3})
    assert refused.status_code == 422
    assert "cannot reach" in refused.json()["detail"]
    wrong = client.post("/api/demo/gripper", json={"action": "close"})  # a claw's verb
    assert wrong.status_code == 422 and wrong.json()["field"] == "action", wrong.text
    saved = client.post("/api/demo/save_pose")
    assert saved.status_code == 200 and saved.json()["anchor"] == "base1"
    assert client.get("/api/demo/steps").json() == [{"kind": "keyframe", "anchor": "base1"}]
    assert client.post("/api/demo/cancel").status_code == 200


def test_jog_up_ten_centimetres_with_the_block_held_moves_ten(client):
    """Issue 18: "+z 10 cm" once moved the tool 8 cm (z 0.819 -> 0.900) with a block on
    the suction cup. Jogs start from where the arm is held, not where it sags to; the
    measured tool moves the full step. The dragged arm's position can be read."""
    assert client.post("/api/demo/start", json={"arm": "right"}).status_code == 200
    try:
        above = client.post("/api/demo/move_above", json={"landmark": "base1", "height": 0.1})
        assert above.status_code == 200, above.text
        down = client.post("/api/demo/jog", json={"axis": "z", "step": -0.1}).json()
        assert client.post("/api/demo/gripper", json={"action": "on"}).status_code == 200
        up = client.post("/api/demo/jog", json={"axis": "z", "step": 0.1}).json()
        assert up["xyz"][2] - down["xyz"][2] == pytest.approx(0.1, abs=0.003)
        assert client.post("/api/demo/relax", json={"relaxed": True}).status_code == 200
        pose = client.get("/api/demo/pose").json()
        assert pose["relaxed"] is True and pose["xyz"][2] > down["xyz"][2]
    finally:
        assert client.post("/api/demo/cancel").status_code == 200
