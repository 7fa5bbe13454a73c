"""The GUI in a real browser (Playwright + Debian's chromium, headless): study task 1
done entirely through the page, and task 3's fix (a wrong plan, the hint, the added
condition, the right plan). Screenshots of each page go to docs/.

The server is ``iropro gui --no-meshcat`` in a subprocess, stopped with SIGTERM (and must
exit 0). Task 1 runs the full simulation (the Drake workcell: perception from the head
camera, IK motions, supervised execution; IROPRO_WEB_SIM=0 makes it symbolic); task 3's
fix is symbolic (``tests/web_fake_server.py``: the GUI, API, store and SSE are the real
ones over ``web_fake.SymbolicWorkcell``, blocks move instantly), since it is about the
model, not the motion.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
DOCS = Path(__file__).resolve().parents[1] / "docs"
FULL_SIM = os.environ.get("IROPRO_WEB_SIM", "1") == "1"
MESHCAT = os.environ.get("IROPRO_WEB_MESHCAT") == "1"  # the 3D view too (costs a core)
ROBOT_MESHES = 40  # the full simulation's 3D view draws ~120 (robot, table, blocks)


class Server:
    """``iropro gui`` on a free port, in its own data folder; stopped with SIGTERM.
    ``symbolic``: the same server over the symbolic workcell (``web_fake_server.py``);
    ``robot``: the robot's scenario folder (``iropro gui --robot``)."""

    def __init__(
        self, data: Path, scene: str = "task1", symbolic: bool = True, meshcat: bool = False,
        robot: str | None = None,
    ):
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        if symbolic:
            command = [sys.executable, str(Path(__file__).with_name("web_fake_server.py"))]
        else:
            command = [sys.executable, "-m", "iropro_drake.cli", "gui"]
        command += ["--scene", scene, "--port", str(self.port), "--data", str(data)]
        if not meshcat:
            command.append("--no-meshcat")
        if robot:
            command += ["--robot", robot]
        self.process = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        self.lines: list[str] = []
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            line = self.process.stdout.readline()
            if not line:
                break
            self.lines.append(line)
            if line.startswith("Data:"):
                break
        if not any(line.startswith("iRoPro GUI:") for line in self.lines):
            self.stop()
            raise RuntimeError("the GUI did not start:\n" + "".join(self.lines))
        self.url = f"http://127.0.0.1:{self.port}"

    def stop(self) -> int:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode


def launch(playwright):
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: run make test (it installs chromium with apt-get)")
    return playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)


class Clicks:
    """Counts the user's clicks and choices (what the benchmark reports)."""

    def __init__(self, page):
        self.page = page
        self.count = 0

    def click(self, selector: str, **kw):
        self.count += 1
        self.page.click(selector, **kw)

    def select(self, selector: str, value: str):
        self.count += 1
        self.page.select_option(selector, value)

    def fill(self, selector: str, text: str):
        self.count += 1
        self.page.fill(selector, text)


def ready(page):
    page.wait_for_selector("body[data-ready='1']")


# In the Meshcat frame: how many visible meshes its scene holds (-1 before the viewer).
SCENE_MESHES = """() => { if (typeof viewer === 'undefined') return -1; let n = 0;
  viewer.scene.traverse((o) => { if (o.isMesh && o.visible) n += 1; }); return n; }"""


def scene_in_view(page, at_least: int, timeout_s: float = 60.0) -> int:
    """Waits until the page's 3D view (Meshcat's frame) draws ``at_least`` meshes (the
    scene, not only its grid); returns how many it draws."""
    frame = page.query_selector("#meshcat").content_frame()
    deadline, count = time.monotonic() + timeout_s, -1
    while time.monotonic() < deadline:
        count = frame.evaluate(SCENE_MESHES)
        if count >= at_least:
            return count
        page.wait_for_timeout(250)
    raise AssertionError(f"the 3D view draws {count} meshes, not {at_least}: only its grid")


def shot(page, name: str):
    """docs/gui-<name>.png when IROPRO_WEB_SCREENSHOTS=1 (the README shows them)."""
    if os.environ.get("IROPRO_WEB_SCREENSHOTS") == "1":
        page.evaluate("window.scrollTo(0, 0)")  # the sticky bar at the top of the shot
        if MESHCAT:
            scene_in_view(page, ROBOT_MESHES)  # the robot and the table drawn, not the grid
        page.screenshot(path=str(DOCS / f"gui-{name}.png"), full_page=True)


def shot_at(page, name: str, selector: str):
    """docs/gui-<name>.png of the window scrolled to ``selector`` (what the user sees
    there, the sticky 3D view and map included), when IROPRO_WEB_SCREENSHOTS=1."""
    if os.environ.get("IROPRO_WEB_SCREENSHOTS") == "1":
        page.evaluate(f"document.querySelector({selector!r}).scrollIntoView()")
        if MESHCAT:
            scene_in_view(page, ROBOT_MESHES)
        page.wait_for_timeout(200)
        page.screenshot(path=str(DOCS / f"gui-{name}.png"))


def no_message(page):
    box = page.locator("#message")
    if box.is_visible() and "info" not in (box.get_attribute("class") or ""):
        raise AssertionError(f"the page shows an error: {box.inner_text()}")


def jog(ui: Clicks, size: str, button: str, times: int = 1):
    ui.select("#step-size", size)
    axis, sign = button[:-1], "1" if button[-1] == "+" else "-1"
    for _ in range(times):
        ui.click(f"[data-jog='{axis}'][data-sign='{sign}']")
        ui.page.wait_for_function("!document.querySelector('[data-jog]').disabled")
        no_message(ui.page)


def above(ui: Clicks, landmark: str):
    ui.select("#above", landmark)
    ui.click("#go-above")
    ui.page.wait_for_function("!document.querySelector('#go-above').disabled")
    no_message(ui.page)


def teach_move(ui: Clicks, base: str, name: str = "move", shots: bool = True):
    """New action: detect, demonstrate with the jog buttons, finish; on the conditions."""
    page = ui.page
    ui.click("#new-action")
    ready(page)
    ui.click("#detect")
    page.wait_for_selector("#landmarks li")
    assert "BASE1" in page.inner_text("#landmarks")
    assert page.locator("#map svg text", has_text="base1").count() == 1
    if shots:
        shot(page, "new-action-perception")
    ui.click("#start-demo")
    page.wait_for_selector("#demo-controls:not([hidden])")
    above(ui, base)  # the suction cup 10 cm above the block, pointing down
    jog(ui, "0.1", "z-")  # down onto its top
    ui.click("#save-pose")
    page.wait_for_selector("#demo-steps li")
    assert f"relative to {base.upper()}" in page.inner_text("#demo-steps")
    ui.click("[data-grip='on']")
    page.wait_for_selector("#demo-steps li:nth-child(2)")
    jog(ui, "0.1", "z+")  # lift it
    above(ui, "posb")
    jog(ui, "0.05", "z-")
    ui.click("#save-pose")
    page.wait_for_selector("#demo-steps li:nth-child(3)")
    assert "relative to position B" in page.inner_text("#demo-steps")
    ui.click("[data-grip='off']")
    page.wait_for_selector("#demo-steps li:nth-child(4)")
    if shots:
        shot(page, "new-action-demonstration")
    ui.fill("#action-name", name)
    ui.click("#finish-demo button[type=submit]")
    page.wait_for_selector("#preconditions li")
    no_message(page)


def new_problem(ui: Clicks, name: str, goals: list[tuple[str, str]], scene: str | None = None):
    page = ui.page
    ui.click("nav a:has-text('Problems')")
    ready(page)
    ui.fill("#problem-name", name)
    ui.click("#create-problem button[type=submit]")
    page.wait_for_url(re.compile(r"/problems/\d+$"))
    ready(page)
    shot(page, "problem-new")
    if scene is not None:
        ui.select("#scene", scene)
        ui.click("#reset-scene")
        page.wait_for_function("!document.querySelector('#reset-scene').disabled")
        no_message(page)
    ui.click("#detect")
    page.wait_for_selector("#init li:not(.empty)")
    for thing, support in goals:
        ui.select("#add-goal select[aria-label='Add goal: what']", "on")
        ui.select("#add-goal select[data-arg='0']", thing)
        ui.select("#add-goal select[data-arg='1']", support)
        ui.click("#add-goal button[type=submit]")
        page.wait_for_selector(f"#goals li:has-text('{thing.upper()}')")


UNLABELLED = """() => [...document.querySelectorAll('button, select, input')]
  .filter((e) => !(e.getAttribute('aria-label') || e.textContent.trim()
    || (e.id && document.querySelector(`label[for="${e.id}"]`)) || e.closest('label')))
  .map((e) => e.outerHTML)"""


def all_labelled(page):
    """Every control has a name a screen reader can say."""
    assert page.evaluate(UNLABELLED) == []


def plan(ui: Clicks) -> list[str]:
    page = ui.page
    ui.click("#plan")
    page.wait_for_selector("#plan-steps li, #no-plan")
    return [li.inner_text() for li in page.locator("#plan-steps li").all()]


def run_task1(browser, data: Path, screenshots: bool = True) -> dict:
    """Study task 1 through the page; returns clicks and wall time (for bench/web.py)."""
    server = Server(data, "task1", symbolic=not FULL_SIM, meshcat=MESHCAT and FULL_SIM)
    started = time.perf_counter()
    try:
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.set_default_timeout(120_000)  # a loaded 2-core machine: motions take time
        page.on("dialog", lambda d: d.accept())
        ui = Clicks(page)
        page.goto(server.url)
        ready(page)
        shot(page, "home-empty")
        ui.fill("#domain-title", "Study")
        ui.click("#create-domain button[type=submit]")
        page.wait_for_url(re.compile(r"/domains/\d+/actions$"))
        ready(page)
        assert page.locator("#no-actions").is_visible()  # the empty state says what to do
        shot(page, "actions-empty")
        teach_move(ui, "base1")
        conditions = page.inner_text("#preconditions")
        assert "BASE (obj) is on POSITION (from)" in conditions
        assert "nothing is on POSITION (to)" in conditions
        assert "move(BASE, POSITION, POSITION)" in page.inner_text("#signature")
        shot(page, "new-action-conditions")
        ui.click("nav a:has-text('Actions')")
        ready(page)
        assert "move(BASE, POSITION, POSITION)" in page.inner_text("#actions")
        shot(page, "actions")
        ui.click("#actions a:has-text('Edit')")
        ready(page)
        assert "Baxter can do it when" in page.inner_text("#editor")
        shot(page, "action-edit")
        ui.click("nav a:has-text('Actions')")
        ready(page)
        # the study's problem: the task-1 table again (base1 on C), goal base1 on M
        new_problem(ui, "task1", [("base1", "posm")], scene="task1")
        steps = plan(ui)
        assert steps == [
            "move BASE1 from position C onto position M, with the suction gripper"
        ]
        assert "Planning took" in page.inner_text("#plan-time")
        shot(page, "problem-plan")
        shot_at(page, "problem-plan-column", "#p3")
        ui.click("#execute")
        if FULL_SIM:  # (a symbolic step is over too soon to look at)
            page.wait_for_selector("#plan-steps li[aria-current='step']")
            assert page.is_visible("#stop")
            # a page that reconnects mid-execution picks it up from the snapshot
            page.reload()
            ready(page)
            page.wait_for_selector("#plan-steps li[aria-current='step']")
            assert page.is_visible("#stop")
        page.wait_for_selector("#goal-result", timeout=240_000)
        result = page.inner_text("#goal-result")
        assert "The goal is reached" in result
        assert "✓ BASE1 is on position M" in page.inner_text("#check")
        assert "✓ verified" in page.inner_text("#plan-steps")
        shot(page, "problem-executed")
        wall = time.perf_counter() - started
        ui.click("nav a:has-text('Review')")
        ready(page)
        if MESHCAT:  # the review page's 3D view has the robot and table, not only the grid
            scene_in_view(page, ROBOT_MESHES)
        shot(page, "review")
        page.close()
        return {"clicks": ui.count, "wall_s": wall}
    finally:
        assert server.stop() == 0  # a clean exit on SIGTERM


def test_study_task1_entirely_through_the_page(browser, tmp_path):
    result = run_task1(browser, tmp_path)
    assert result["clicks"] > 0


def test_task3_fix_wrong_plan_review_hint_add_condition(browser, tmp_path):
    """Task 3: swap two BASEs. Taught without "nothing is on the target" the plan swaps
    them through each other; the hint says to add (clear ?to); with it the plan uses M."""
    server = Server(tmp_path, "task1", symbolic=True)
    try:
        page = browser.new_page(viewport={"width": 820, "height": 1100})  # tablet width
        page.set_default_timeout(60_000)
        page.on("dialog", lambda d: d.accept())
        ui = Clicks(page)
        page.goto(server.url)
        ready(page)
        all_labelled(page)
        # by keyboard alone: the title field is the first control after the menus
        for _ in range(20):
            page.keyboard.press("Tab")
            if page.evaluate("document.activeElement.id") == "domain-title":
                break
        assert page.evaluate("document.activeElement.id") == "domain-title"
        page.keyboard.type("Task 3")
        page.keyboard.press("Enter")
        page.wait_for_url(re.compile(r"/domains/\d+/actions$"))
        ready(page)
        all_labelled(page)
        teach_move(ui, "base1", shots=False)
        all_labelled(page)
        # the user dropped the target condition (as some study users did)
        ui.click("button[aria-label='Remove: nothing is on POSITION (to)']")
        page.wait_for_selector("#version:has-text('removed condition')")
        ui.click("nav a:has-text('Problems')")
        ready(page)
        ui.fill("#problem-name", "task3")
        ui.click("#create-problem button[type=submit]")
        page.wait_for_url(re.compile(r"/problems/\d+$"))
        ready(page)
        ui.select("#scene", "task3")
        ui.click("#reset-scene")
        page.wait_for_function("!document.querySelector('#reset-scene').disabled")
        ui.click("#detect")
        page.wait_for_selector("#init li:has-text('BASE2')")
        for thing, support in (("base1", "posa"), ("base2", "posb")):
            ui.select("#add-goal select[data-arg='0']", thing)
            ui.select("#add-goal select[data-arg='1']", support)
            ui.click("#add-goal button[type=submit]")
            page.wait_for_selector(f"#goals li:has-text('{thing.upper()}')")
        all_labelled(page)
        wrong = plan(ui)
        assert len(wrong) == 2  # through each other: a BASE onto the other's place
        assert "two things cannot be on one support" in page.inner_text("#plan-hints")
        ui.click("a:has-text('Review the domain')")
        ready(page)
        hint = page.locator("#hints li", has_text="two things cannot be on one support")
        assert hint.count() == 1
        assert "(clear ?to)" in hint.inner_text()
        shot(page, "review-hint")
        ui.click("#hints li a:has-text('Change move')")
        ready(page)
        ui.select("#add-condition-pred", "clear")
        ui.select("#add-condition select[data-arg='0']", "?to")
        ui.click("#add-condition button[type=submit]")
        page.wait_for_selector("#preconditions li:has-text('nothing is on POSITION (to)')")
        shot(page, "action-condition-added")
        ui.click("nav a:has-text('Problems')")
        ready(page)
        ui.click("#problems a:has-text('task3')")
        ready(page)
        right = plan(ui)
        assert page.locator("#plan-hints").count() == 0
        assert len(right) == 3 and all("position M" in s for s in (right[0] + right[2],))
        # Stop is in the top bar while the plan executes, and stops it
        ui.click("#execute")
        page.wait_for_selector("#stop:not([hidden])")
        ui.click("#stop")
        page.wait_for_selector("#exec-state:has-text('stopped')")
        page.wait_for_selector("#stop", state="hidden")
        # Home: copy the domain, then delete the copy (after the confirmation)
        ui.click("nav a:has-text('Home')")
        ready(page)
        ui.click("button[aria-label='Copy Task 3']")
        page.wait_for_selector("#domains a:has-text('Task 3 (copy)')")
        ui.click("button[aria-label='Delete Task 3 (copy)']")
        page.wait_for_selector("#domains a:has-text('Task 3 (copy)')", state="detached")
        assert page.locator("#domains a", has_text="Task 3").count() == 1
        page.close()
    finally:
        assert server.stop() == 0
