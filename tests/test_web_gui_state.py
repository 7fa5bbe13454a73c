"""Issue 18 through the API (TestClient over the symbolic workcell): words without ids,
one palette for the map and the 3D view, state that is never stale without saying so."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from test_web_api import TO_C, ok, problem_with_goals, teach
from web_fake import SymbolicWorkcell

from iropro_drake.paths import MODELS_DIR
from iropro_drake.web import views
from iropro_drake.workcell.landmark_view import LandmarkView

STATIC = Path(views.__file__).with_name("static")


# ------------------------------------------------------------------------- words


@pytest.mark.parametrize(
    ("raw", "said"),
    [
        (
            "replanned (roof2 is on nothing the camera can tell, but it should be on base1)",
            "replanned (ROOF2 is on nothing the camera can tell, but it should be on BASE1)",
        ),
        (
            "keyframe 1 relative to torso: no IK solution within joint limits",
            "pose 1 relative to the robot: the arm cannot get there",
        ),
        ("Moving the arm above posa", "Moving the arm above position A"),
        (
            "small_disc1 onto posm; ?obj stays; cube12",
            "SMALL_DISC1 onto position M; ?obj stays; CUBE12",
        ),
    ],
)
def test_plain_words_never_show_landmark_ids(raw, said):
    assert views.plain(raw) == said


def test_steps_and_facts_in_event_texts_are_said_in_words(client, domain):
    """A step or fact written as PDDL inside an event's text (the supervisor's) is a
    sentence for the page; with the plan's domain a step says from where onto where,
    a replan says why and what now, a step list carries its sentences."""
    bare = views.StepWords()
    assert bare.text("goal (on base1 posm) does not hold") == (
        "goal BASE1 is on position M does not hold"
    )
    assert bare.text("step 1 of 2: (move base1 posb posm)") == (
        "step 1 of 2: move BASE1, position B, position M"
    )
    # neither a plural nor a parameter in brackets is a step
    assert bare.text("A plan of 1 step(s) exists; its first parameter (?obj)") == (
        "A plan of 1 step(s) exists; its first parameter (obj)"
    )
    assert bare.text("Change it (2 changes, all at once): take BASE1 (a BASE)") == (
        "Change it (2 changes, all at once): take BASE1 (a BASE)"
    )
    assert bare.text("add 'nothing is on ?to' (clear ?to)") == "add 'nothing is on ?to' (clear ?to)"
    teach(client, domain["id"])
    library, rows = views.library_of(client.app.state.store, domain["id"])
    words = views.StepWords(library.domain(), views.arms_of(rows))
    said = views.event_out(
        {
            "kind": "replanned",
            "text": "replanned (base1 is on posb): (move base1 posb posm) (move base1 posm posa)",
            "data": {"why": "base1 is on posb", "steps": ["(move base1 posb posm)"]},
        },
        words,
    )
    move = "move BASE1 from position B onto position M, with the suction gripper"
    assert said["text"] == f"Planned again (BASE1 is on position B): {move}"
    assert said["data"]["step_texts"] == [move]
    assert words.text("step 1 of 2: (move base1 posb posm)") == f"step 1 of 2: {move}"
    assert words.text("(move base1 posb posm) (move base1 posm posa)").count("; then move") == 1


def test_the_facts_say_what_thin_and_flat_mean(client, domain):
    ok(client.post("/api/scene/reset", json={"scene": "task2"}))  # a CUBE: thin and flat
    texts = [a["text"] for a in ok(client.post("/api/scene/detect"))["atoms"]]
    assert "the claw can grip CUBE1" in texts
    assert "CUBE1 has a flat top to put things on" in texts
    assert not [t for t in texts if re.search(r"\bis (thin|flat)\b", t)]


def test_the_status_line_names_the_landmark_as_the_page_does(client, domain):
    heard: list[dict] = []
    client.app.state.sim.add_listener(heard.append)
    ok(client.post("/api/demo/start", json={"arm": "right"}))
    try:
        for axis, step in TO_C:
            ok(client.post("/api/demo/jog", json={"axis": axis, "step": step}))
        ok(client.post("/api/demo/move_above", json={"landmark": "posb", "height": 0.1}))
        said = [e["text"] for e in heard if e["kind"] == "progress"]
        assert "Moving the arm above position B" in said
        assert not [t for t in said if "posb" in t]
        # the dragged arm's position can be read (the page shows it while relaxed)
        ok(client.post("/api/demo/relax", json={"relaxed": True}))
        pose = ok(client.get("/api/demo/pose"))
        assert pose["relaxed"] is True and len(pose["xyz"]) == 3
    finally:
        ok(client.post("/api/demo/cancel"))


# ------------------------------------------------------------------------- palette


def model_colour(block_type: str) -> str:
    sdf = ET.parse(MODELS_DIR / "blocks" / f"{block_type}.sdf").getroot()
    rgb = sdf.findtext("model/link/visual/material/diffuse").split()[:3]
    return "#" + "".join(f"{round(float(v) * 255):02x}" for v in rgb)


class RecordingView:
    """Stands in for Meshcat: records the colour of each box drawn."""

    def __init__(self):
        self.colours: dict[str, tuple[float, float, float]] = {}

    def Delete(self, path):  # noqa: N802 - Meshcat's names
        pass

    def SetObject(self, path, shape, rgba):  # noqa: N802
        self.colours[path.rsplit("/", 1)[-1]] = (rgba.r(), rgba.g(), rgba.b())

    def SetTransform(self, path, X):  # noqa: N802
        pass


def test_map_legend_and_3d_view_use_the_models_colours(client, domain):
    """One palette: each block's map colour is its model's colour in the 3D view, and the
    boxes drawn over perceived blocks in Meshcat have the same colour."""
    ok(client.post("/api/scene/reset", json={"scene": "task5"}))  # cubes, roofs, a base
    world = ok(client.post("/api/scene/detect"))
    blocks = [lm for lm in world["landmarks"] if lm["type"] != "position"]
    assert {lm["type"] for lm in blocks} >= {"cube", "roof", "base"}
    for lm in blocks:
        assert lm["colour"] == model_colour(lm["type"]), lm
    view = RecordingView()  # what the workcell draws with the colours the GUI gives it
    LandmarkView(view, views.TYPE_COLOURS).draw(SymbolicWorkcell("task5").perceive())
    for lm in blocks:
        r, g, b = view.colours[lm["name"]]
        assert lm["colour"] == "#" + "".join(f"{round(v * 255):02x}" for v in (r, g, b))
    # and the page holds no colour table of its own
    for path in (STATIC / "js").glob("*.js"):
        assert not re.search(r"#[0-9a-fA-F]{6}\b", path.read_text()), path.name


# ------------------------------------------------------------------------- stale state


def test_an_old_plan_is_not_shown_once_the_initial_state_is_detected_again(client, domain):
    teach(client, domain["id"])
    url, _ = problem_with_goals(client, domain, ["(on base1 posa)", "(on base1 posc)"])
    assert ok(client.post(f"{url}/plan"))["plan"]["ok"] is False
    assert ok(client.get(url))["plan"] is not None
    ok(client.post("/api/scene/reset", json={"scene": "task1"}))
    assert ok(client.post(f"{url}/detect"))["plan"] is None  # planned for another table


def test_the_snapshot_world_is_the_latest_seen_and_says_when_out_of_date(client, domain):
    ok(client.post("/api/scene/reset", json={"scene": "task1"}))
    ok(client.post("/api/scene/detect"))
    snap = ok(client.get("/api/snapshot"))
    assert snap["world_stale"] is False
    base = next(lm for lm in snap["world"]["landmarks"] if lm["name"] == "base1")
    assert base["label"] == "BASE1" and base["colour"] == model_colour("base")
    sim = client.app.state.sim
    from iropro_drake.world import Pose

    sim.submit(lambda wc: wc.place("base1", Pose(xyz=(0.76, -0.01, 0.80)))).result(5)
    assert ok(client.get("/api/snapshot"))["world_stale"] is True
    seen = ok(client.post("/api/scene/detect"))
    moved = next(lm for lm in seen["landmarks"] if lm["name"] == "base1")
    snap = ok(client.get("/api/snapshot"))
    assert snap["world_stale"] is False
    assert next(lm for lm in snap["world"]["landmarks"] if lm["name"] == "base1") == moved


def test_every_page_attaches_the_3d_view_afresh(client, domain):
    """Item 4: each page carries the Meshcat address for its script to attach (the view
    is re-attached on every page, also one restored from the browser's cache) and may
    ask the resting simulation to draw the robot as it is now."""
    sim = client.app.state.sim
    sim._update(meshcat_url="http://localhost:7000")
    try:
        for url in ("/", f"/domains/{domain['id']}/actions", f"/domains/{domain['id']}/review"):
            html = client.get(url).text
            assert 'id="meshcat"' in html and 'src="http://localhost:7000"' in html, url
    finally:
        sim._update(meshcat_url=None)
    assert client.post("/api/view/wake").status_code == 204
    script = (STATIC / "js" / "view3d.js").read_text()
    assert "frame.src = frame.dataset.src" in script and "pageshow" in script
