"""Off the script, through the page (issue 18): a user's own action with low keyframes (the
claw lifts CUBE1 1 cm and slides it from C to M) after a grasp on nothing, Try it on the
table as it is, a problem on another table, a goal the rules forbid (BASE1 on CUBE1),
then one the action can do with BASE1 standing beside the way; the review and Home.

A full-page screenshot of every page reached goes to DIR; one JSON line each (the page,
its message line, its progress line). The pages are for a person to look at: what
reads badly there is the finding.

    nice -n 5 .venv/bin/python bench/offscript_walk.py DIR [--symbolic]
"""

from __future__ import annotations

import json
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from novice_walk import Walk, first_domain, landmarks  # noqa: E402
from test_web_browser import Server, launch, ready  # noqa: E402

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="offscript-"))
seen: list[dict] = []


def shot(page, name):
    path = OUT / f"{len(seen) + 1:02d}-{name}.png"
    page.screenshot(path=str(path), full_page=True)
    msg = page.locator("#message")
    said = msg.inner_text() if msg.is_visible() else ""
    seen.append({"shot": path.name, "url": page.url, "message": said,
                 "progress": page.inner_text("#progress")})
    print(json.dumps(seen[-1]), flush=True)


def attempt(fn):
    """Do what the user tries; a step that does not come is recorded, the walk goes on."""
    try:
        fn()
    except Exception as error:  # noqa: BLE001 - what the user met is the point
        print(json.dumps({"error": f"{type(error).__name__}: {error}"[:300]}), flush=True)


def goal(w: Walk, block: str, on: str):
    w.ui.select("#add-goal select[aria-label='Add goal: what']", "on")
    w.ui.select("#add-goal select[data-arg='0']", block)
    w.ui.select("#add-goal select[data-arg='1']", on)
    w.ui.click("#add-goal button[type=submit]")
    w.page.wait_for_selector("#goals li:not(.empty)")
    w.ui.click("#plan")
    w.page.wait_for_selector("#plan-steps li, #no-plan")


def slide_low(w: Walk):
    """The claw closes on nothing 10 cm above CUBE1, then grips it, lifts it 1 cm only and
    slides it 27 cm to M at that height (a pose saved on each end of the slide)."""
    page = w.page
    height = landmarks(page)["cube1"]["dims"][2]
    w.ui.click("input[name=arm][data-gripper=claw]")
    w.ui.click("#start-demo")
    page.wait_for_selector("#demo-controls:not([hidden])")
    w.grip("open", 1)
    w.above("cube1")
    w.ui.click("[data-grip='close']")  # on nothing
    page.wait_for_selector("#demo-steps li:nth-child(2)")
    page.wait_for_timeout(500)
    shot(page, "grasp-on-nothing")
    w.grip("open", 3)
    w.jog_down(0.1 + height - 0.016)
    w.save_pose(4)
    w.grip("close", 5)
    w.jog_down(0.01, sign="1")
    w.save_pose(6)
    for size, times in (("0.1", 2), ("0.05", 1), ("0.02", 1)):
        w.ui.select("#step-size", size)
        for _ in range(times):
            w.ui.click("[data-jog='y'][data-sign='-1']")
            w.wait_idle("[data-jog]")
    w.save_pose(7)
    w.jog_down(0.005)
    w.save_pose(8)
    w.grip("open", 9)
    shot(page, "demo-low-transfer")


def teach_own(w: Walk):
    page = w.page
    w.ui.click("#new-action")
    ready(page)
    w.set_table_and_detect("task2")
    page.wait_for_selector("#detect-result:has-text(' sees ')")
    page.wait_for_function("window.iropro.snapshot && window.iropro.snapshot.world")
    shot(page, "new-action-detected")
    slide_low(w)
    w.ui.fill("#action-name", "slide")
    w.ui.click("#finish-demo button[type=submit]")
    attempt(lambda: page.wait_for_selector("#preconditions li"))
    shot(page, "action-inferred")
    attempt(lambda: (w.ui.click("#try-it"),
                     page.wait_for_function("!document.querySelector('#try-it').disabled")))
    shot(page, "action-try-it")


def solve_own(w: Walk):
    """Another table (a scene: the page places blocks by hand only to show a goal; the 3D
    view's ctrl-drag moves them too), a goal the rules forbid, then one it can do."""
    page = w.page
    w.menu("Problems")
    shot(page, "problems-empty")
    w.ui.fill("#problem-name", "mine")
    w.ui.click("#create-problem button[type=submit]")
    page.wait_for_url(re.compile(r"/problems/\d+$"))
    ready(page)
    w.set_table_and_detect("task4")
    page.wait_for_selector("#init li:not(.empty)")
    shot(page, "problem-detected")
    goal(w, "base1", "cube1")  # a cube under a base
    shot(page, "forbidden-goal-plan")
    attempt(lambda: (page.click("#plan-out a"), ready(page)))
    shot(page, "forbidden-goal-review")
    page.go_back()
    ready(page)
    page.click("#goals button.danger")
    page.wait_for_selector("#goals li.empty")
    goal(w, "cube1", "posb")  # C to B, low, BASE1 on M beside the way
    shot(page, "own-goal-plan")
    if page.query_selector("#execute"):
        w.ui.click("#execute")
        attempt(lambda: page.wait_for_selector("#goal-result", timeout=300_000))
        shot(page, "own-goal-executed")


def main():
    from playwright.sync_api import sync_playwright

    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as data:
        server = Server(Path(data), "task2", symbolic="--symbolic" in sys.argv)
        try:
            with sync_playwright() as p:
                browser = launch(p)
                w = first_domain(browser, server.url, "My own blocks")
                page = w.page
                shot(page, "actions-empty")
                teach_own(w)
                solve_own(w)
                for menu in ("Review", "Home"):
                    w.menu(menu)
                    shot(page, menu.lower())
                browser.close()
        finally:
            print(json.dumps({"server_exit": server.stop(), "at": time.strftime("%H:%M:%S")}))


if __name__ == "__main__":
    main()
