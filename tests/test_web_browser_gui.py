"""Issue 18 in a real browser (Playwright + Debian's chromium, DOM only: no 3D canvas),
over the symbolic workcell's server: the moments that stopped or misled a novice.

Each test sets up through the API and looks at what the page shows."""

from __future__ import annotations

import re

import httpx
import pytest
from test_web_api import teach
from test_web_browser import Server, ready, scene_in_view


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = Server(tmp_path_factory.mktemp("gui18"), "task1", symbolic=True)
    yield s
    assert s.stop() == 0


@pytest.fixture
def http(server):
    with httpx.Client(base_url=server.url, timeout=60) as client:
        client.post("/api/scene/reset", json={"scene": "task1"}).raise_for_status()
        yield client


class Watched:
    """A page with what its console said and which requests failed."""

    def __init__(self, browser, width=1280, height=900):
        self.page = browser.new_page(viewport={"width": width, "height": height})
        self.page.set_default_timeout(30_000)
        self.page.on("dialog", lambda d: d.accept())
        self.errors: list[str] = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on(
            "response",
            lambda r: r.status >= 400 and self.errors.append(f"{r.status} {r.url}"),
        )

    def open(self, url: str):
        self.page.goto(url)
        ready(self.page)
        return self.page


@pytest.fixture
def watched(browser):
    w = Watched(browser)
    yield w
    w.page.close()


def domain_with_move(http) -> dict:
    domain = http.post(
        "/api/domains", json={"title": f"Blocks {len(http.get('/api/domains').json()) + 1}"}
    )
    domain.raise_for_status()
    teach(http, domain.json()["id"])  # (the demonstration moved base1 from C to B)
    http.post("/api/scene/reset", json={"scene": "task1"}).raise_for_status()
    return domain.json()


def problem(http, domain: dict, goals: list[str], name: str = "p") -> int:
    made = http.post(f"/api/domains/{domain['id']}/problems", json={"name": name, "goals": []})
    made.raise_for_status()
    pid = made.json()["id"]
    http.post(f"/api/problems/{pid}/detect").raise_for_status()
    http.patch(f"/api/problems/{pid}", json={"goals": goals}).raise_for_status()
    return pid


def test_first_load_logs_no_error(server, watched):
    """Item 5: no 404 (the icon) in the console on the first load."""
    page = watched.open(server.url)
    page.wait_for_timeout(300)
    assert watched.errors == []


def test_no_plan_is_said_once_as_an_answer_and_goes_after_load_scene_and_detect(
    server, http, watched
):
    """Items 1, 2, 5: one sentence (no bullet repeating the headline), no 422 in the
    console, and the old message clears once the table is loaded and detected again."""
    pid = problem(http, domain_with_move(http), ["(on base1 posa)", "(on base1 posc)"])
    page = watched.open(f"{server.url}/problems/{pid}")
    page.click("#plan")
    page.wait_for_selector("#no-plan")
    headline = page.inner_text("#no-plan")
    reason = headline.split(": ", 1)[1]
    assert page.inner_text("#plan-out").count(reason) == 1
    assert not re.search(r"\b(posa|posc|base1)\b", page.inner_text("#plan-out"))
    assert watched.errors == []
    # The problem's reload after Load scene held back: until it is answered the page is
    # not this problem's yet, so Load scene is not done (a late answer once put the old
    # plan's message back over a newer detection, in a fresh clone's suite).
    held = []
    page.route(f"**/api/problems/{pid}", lambda route: held.append(route)
               if route.request.method == "GET" else route.continue_())
    page.click("#reset-scene")
    page.wait_for_function("document.querySelector('#detect-result').textContent !== ''")
    page.wait_for_timeout(300)
    assert page.locator("#reset-scene").is_disabled() and len(held) == 1
    held[0].continue_()
    page.unroute(f"**/api/problems/{pid}")
    page.wait_for_function("!document.querySelector('#reset-scene').disabled")
    page.click("#detect")
    page.wait_for_selector("#detect-result:has-text('Baxter sees')")
    assert page.locator("#no-plan").count() == 0
    page.reload()
    ready(page)
    assert page.locator("#no-plan").count() == 0  # not just hidden: that plan is gone


def test_detect_again_after_an_execution_updates_the_initial_state(server, http, watched):
    """Item 2: after the execution the initial-state panel says it is out of date;
    Detect again makes what Baxter sees the initial state, and Plan starts from it."""
    pid = problem(http, domain_with_move(http), ["(on base1 posm)"])
    page = watched.open(f"{server.url}/problems/{pid}")
    assert "BASE1 is on position C" in page.inner_text("#init")
    # where things stand is in sight; the facts derived from it are folded (one line)
    assert "can be stacked on" not in page.inner_text("#init")
    assert "more facts Baxter works out" in page.inner_text("#init-more summary")
    page.click("#plan")
    page.wait_for_selector("#plan-steps li")
    page.click("#execute")
    page.wait_for_selector("#goal-result")
    page.wait_for_selector("#init-stale:not([hidden])")
    page.click("#detect-again")
    page.wait_for_selector("#init li:has-text('BASE1 is on position M')")
    assert "BASE1 is on position C" not in page.inner_text("#init")
    assert page.is_hidden("#init-stale")
    page.click("#plan")
    page.wait_for_selector("#plan-out:has-text('nothing to do')")
    assert page.locator("#plan-steps li").count() == 0


def demonstrating(server, http, watched, title: str):
    """A new domain's New action page: Detect (the page says what it sees), then a
    demonstration started with the first arm."""
    domain = http.post("/api/domains", json={"title": title}).json()
    page = watched.open(f"{server.url}/domains/{domain['id']}/actions/new")
    page.click("#detect")
    page.wait_for_selector("#detect-result:has-text('Baxter sees BASE1')")
    page.click("#start-demo")
    page.wait_for_selector("#demo-controls:not([hidden])")
    return page


def test_the_map_follows_the_block_the_gripper_carries(server, http, watched):
    """Item 2: during a demonstration the map shows the block where the arm takes it;
    Detect says what it found; the relax button reads as a button (item 5)."""
    page = demonstrating(server, http, watched, "Carry")
    assert page.inner_text("#relax") == "Hold the arm still"
    assert "relaxed" in page.inner_text("#relax-state")
    # while relaxed (dragged in the 3D view) the page reads and shows where the tool is
    page.wait_for_selector("#tool:has-text('Gripper at x')")
    page.click("#relax")
    page.wait_for_selector("#relax[aria-pressed='false']")
    assert page.inner_text("#relax") == "Relax the arm"
    where = "document.querySelector('#map rect[data-name=base1]').getAttribute('x')"
    start = float(page.evaluate(where))
    page.select_option("#above", "base1")
    page.click("#go-above")
    page.wait_for_function("!document.querySelector('#go-above').disabled")
    page.select_option("#step-size", "0.1")
    page.click("[data-jog='z'][data-sign='-1']")
    page.wait_for_function("!document.querySelector('[data-jog]').disabled")
    page.click("[data-grip='on']")
    page.wait_for_selector("#demo-steps li")
    page.click("[data-jog='z'][data-sign='1']")
    page.wait_for_function("!document.querySelector('[data-jog]').disabled")
    page.wait_for_selector("#map-note:has-text('moves with the gripper')")
    page.select_option("#above", "posb")
    page.click("#go-above")
    page.wait_for_function("!document.querySelector('#go-above').disabled")
    moved = float(page.evaluate(where))
    assert abs(moved - start) > 50  # C to B is 0.26 m: about 100 px on the map
    page.click("[data-grip='off']")
    page.wait_for_selector("#map-note:has-text('Out of date')")
    assert watched.errors == []


def test_a_grasp_on_nothing_is_said_on_the_page_and_on_its_step(server, http, watched):
    """Off-script walk: "Suction on" with the cup 10 cm above BASE1 holds nothing. The page
    says so in words with what to do, the step shows it, the map does not carry BASE1."""
    page = demonstrating(server, http, watched, "Missed")
    page.click("#relax")  # hold the arm: the tool's position is read once, not polled
    page.wait_for_selector("#relax[aria-pressed='false']")
    page.select_option("#above", "base1")
    page.click("#go-above")
    page.wait_for_function("!document.querySelector('#go-above').disabled")
    page.click("[data-grip='on']")
    page.wait_for_selector("#demo-steps li .step-mark")
    said = page.inner_text("#message")
    assert said.startswith("The suction cup sealed on nothing: BASE1 is 10 cm below the cup.")
    assert "Suction off" in said
    # the line that follows what the robot does says it too (it said "Gripper on: done")
    page.wait_for_selector("#progress:has-text('Switching the suction on: it held nothing')")
    step = page.inner_text("#demo-steps li:nth-child(1)")
    assert "sealed on nothing" in step and "(left out of the action)" in step
    assert not page.is_visible("#map-note")  # BASE1 stays where it stands on the map
    page.click("[data-grip='off']")
    page.wait_for_selector("#demo-steps li:nth-child(2)")
    page.select_option("#step-size", "0.1")
    page.click("[data-jog='z'][data-sign='-1']")
    page.wait_for_function("!document.querySelector('[data-jog]').disabled")
    page.click("[data-grip='on']")
    page.wait_for_selector("#demo-steps li:nth-child(3)")
    page.click("#save-pose")
    page.wait_for_selector("#demo-steps li:nth-child(4)")
    page.select_option("#above", "posb")
    page.click("#go-above")
    page.wait_for_function("!document.querySelector('#go-above').disabled")
    page.click("#save-pose")
    page.wait_for_selector("#demo-steps li:nth-child(5)")
    page.click("[data-grip='off']")
    page.wait_for_selector("#demo-steps li:nth-child(6)")
    page.click("#finish-demo button[type=submit]")
    page.wait_for_selector("#program li")
    # the step that missed is not in the action; step 1 says its list is the table before
    assert len(page.query_selector_all("#program li")) == 5
    assert page.inner_text("#detect-result").startswith("Before the demonstration Baxter saw")
    assert watched.errors == []


def test_a_stack_is_one_label_and_no_labels_overlap(server, http, watched):
    """Item 3: task 5's ROOF across a BASE on M is one label; no two labels overlap."""
    http.post("/api/scene/reset", json={"scene": "task5"}).raise_for_status()
    domain = http.post("/api/domains", json={"title": "Stacks"}).json()
    page = watched.open(f"{server.url}/domains/{domain['id']}/actions/new")
    page.click("#detect")
    page.wait_for_selector("#detect-result:has-text('Baxter sees')")
    texts = page.evaluate(
        "[...document.querySelectorAll('#map svg text[data-stack]')]"
        ".map((t) => t.getAttribute('aria-label'))"
    )
    stacked = [t for t in texts if " on " in t]
    assert len(stacked) == 1 and re.fullmatch(r"ROOF\d on BASE\d", stacked[0]), texts
    boxes = page.evaluate(
        "[...document.querySelectorAll('#map svg text')].map((t) => {"
        " const b = t.getBBox(); return [b.x, b.y, b.x + b.width, b.y + b.height]; })"
    )
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not (a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]), (a, b)


GIVE_A_3D_VIEW = """(() => {
  const column = document.querySelector('.view3d');
  column.querySelector('p').remove();
  const frame = document.createElement('iframe');
  frame.id = 'meshcat';
  const line = document.createElement('p');
  line.className = 'small';
  line.textContent = '3D view: open Meshcat in its own tab. Names of things are on the map below.';
  column.prepend(frame, line);
})()"""


def test_the_view_column_stays_in_sight_at_the_plan_below_the_top_bar(server, http, watched):
    """Item 4: at the plan section the 3D view and the map are on screen, below the
    sticky bar (docs/gui-problem-plan-column.png: the same place in the full-simulation
    browser test, with the 3D view)."""
    pid = problem(http, domain_with_move(http), ["(on base1 posm)"])
    page = watched.open(f"{server.url}/problems/{pid}")
    page.evaluate(GIVE_A_3D_VIEW)  # as the template has it when Meshcat runs (not here)
    page.click("#plan")
    page.wait_for_selector("#plan-steps li")
    page.click("#init-more summary")  # all the facts unfolded: a long page
    page.evaluate("document.querySelector('#p3').scrollIntoView()")
    page.wait_for_timeout(200)
    assert page.evaluate("window.scrollY") > 300  # the page did scroll
    bar = page.evaluate("document.querySelector('.topbar').getBoundingClientRect().bottom")
    column = page.evaluate(
        "(() => { const r = document.querySelector('.view3d').getBoundingClientRect();"
        " return [r.top, r.bottom]; })()"
    )
    map_box = page.evaluate(
        "(() => { const r = document.querySelector('#map svg').getBoundingClientRect();"
        " return [r.top, r.bottom]; })()"
    )
    assert column[0] >= bar, (column, bar)
    assert column[1] <= 900, column  # all of the column in the window
    assert 0 < map_box[0] and map_box[1] <= 900, map_box
    legend = page.evaluate("document.querySelector('.legend').getBoundingClientRect().bottom")
    assert legend <= 900


IDS = re.compile(r"\b(?:pos[a-z]|(?:base|cube|roof)\d)\b|\b(?:BASE|CUBE|ROOF) (?:base|cube|roof)\d")


def test_plan_steps_replans_and_status_lines_say_no_ids(server, http, watched):
    """Item 1: the plan's steps, a replan (the table changed before Execute) and every
    status line name things as the map does ("BASE1", "position M"), never by id or as
    type and id ("BASE base1")."""
    pid = problem(http, domain_with_move(http), ["(on base1 posm)"])
    page = watched.open(f"{server.url}/problems/{pid}")
    page.click("#plan")
    page.wait_for_selector("#plan-steps li")
    assert page.inner_text("#plan-steps li").startswith(
        "move BASE1 from position C onto position M, with the suction gripper"
    )
    # the table changes under the plan: BASE1 now on B (task 2's table)
    http.post("/api/scene/reset", json={"scene": "task2"}).raise_for_status()
    page.click("#execute")
    page.wait_for_selector(".replan")
    page.wait_for_selector("#goal-result")
    replan = page.inner_text(".replan")
    assert replan.startswith("Planned again (") and "move BASE1 from position B" in replan
    assert page.evaluate(AFTER, [".replan", "#exec-state"])  # what happened, then the end
    assert "move BASE1 from position B onto position M" in page.inner_text("#plan-steps")
    said = [page.inner_text(s) for s in ("#plan-out", "#execution", "#progress")]
    assert not [t for t in said if IDS.search(t)], said
    execution = http.get("/api/snapshot").json()["execution"]
    assert not IDS.search(execution["text"] + " ".join(execution["step_texts"])), execution


# Does the first selector's element come before the second's in the page?
AFTER = """([a, b]) => Boolean(document.querySelector(a).compareDocumentPosition(
  document.querySelector(b)) & Node.DOCUMENT_POSITION_FOLLOWING)"""


def test_a_failed_execution_says_why_once_below_what_happened(server, http, watched):
    """BASE1 is taken away before Execute (task 7's table): the step is marked failed and
    the reason is said once, on the last line, not again beside the step."""
    pid = problem(http, domain_with_move(http), ["(on base1 posm)"])
    page = watched.open(f"{server.url}/problems/{pid}")
    page.click("#plan")
    page.wait_for_selector("#plan-steps li")
    http.post("/api/scene/reset", json={"scene": "task7"}).raise_for_status()
    page.click("#execute")
    page.wait_for_selector("#goal-result")
    state = page.inner_text("#exec-state")
    assert state.startswith("Failed: "), state
    reason = state.removeprefix("Failed: ")
    assert page.inner_text("section:has(#p3)").count(reason) == 1
    assert page.inner_text("[data-status='1']") == "✗ failed"
    assert page.evaluate(AFTER, ["#exec-state", "#goal-result"])


def test_the_review_page_3d_view_shows_the_scene_not_only_the_grid(tmp_path, browser):
    """Item 4: after Detect, the review page's 3D view (Meshcat, loading with the page)
    draws the table's things, not only its grid: the symbolic server's Meshcat shows task
    5's positions and blocks as boxes (the full simulation's robot and table are checked
    the same way on the review page of the task-1 browser test, IROPRO_WEB_MESHCAT=1)."""
    server = Server(tmp_path, "task5", symbolic=True, meshcat=True)
    try:
        with httpx.Client(base_url=server.url, timeout=60) as http:
            domain = http.post("/api/domains", json={"title": "View"}).json()
            count = len(http.post("/api/scene/detect").json()["landmarks"])
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(f"{server.url}/domains/{domain['id']}/review")
        ready(page)
        assert page.get_attribute("#meshcat", "src").startswith("http://localhost:")
        assert scene_in_view(page, count) >= count  # one box per position and block
        page.close()
    finally:
        assert server.stop() == 0
