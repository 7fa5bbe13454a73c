"""The eight study tasks through the page only, as a new user would (issue 18's walk).

One sitting in headless chromium (Playwright, Debian's /usr/bin/chromium) against
``iropro gui --no-meshcat`` (the full Drake simulation; ``--symbolic``: the symbolic
workcell, instant motion) with the page's own controls: new action by demonstration
(Detect, Move above, the jog buttons, Save pose, the gripper), the action editor (types,
conditions), problems (Load scene, Detect, goal rows, Plan, Execute, the goal seen). Per
task: clicks and choices, screens (pages loaded), minutes from the activity log (first to
last entry the task wrote) and wall time; one JSON line each, then a summary line. A
screenshot of each task's last screen goes to ``--shots`` (default a temporary folder).

    nice -n 5 .venv/bin/python bench/novice_walk.py [--symbolic] [--shots DIR] [--tasks 1,2]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_web_browser import Clicks, Server, launch, no_message, ready  # noqa: E402

STEPS = (0.1, 0.05, 0.02, 0.01, 0.005)  # the page's jog step sizes (m), largest first
CLAW_TIP_ABOVE_BOTTOM_M = 0.016  # where a person puts the claw's tips on a block
PLACE_GAP_M = 0.003


class Walk:
    """The user's page, with what they did counted."""

    def __init__(self, page, url: str):
        self.page, self.url, self.ui = page, url, Clicks(page)
        self.screens = 0
        page.on("framenavigated", lambda f: f == page.main_frame and self._screen())

    def _screen(self):
        self.screens += 1

    def menu(self, name: str):
        self.ui.click(f"nav a:has-text('{name}')")
        ready(self.page)

    def set_table_and_detect(self, scene: str):
        """Load ``scene`` onto the table (as the user sets it up), then press Detect."""
        self.ui.select("#scene", scene)
        self.ui.click("#reset-scene")
        self.wait_idle("#reset-scene")
        self.ui.click("#detect")

    def wait_idle(self, selector: str):
        self.page.wait_for_function(f"!document.querySelector({selector!r}).disabled")
        no_message(self.page)

    def jog_down(self, metres: float, sign: str = "-1"):
        """Jog by ``metres`` with the fewest presses of the page's step sizes."""
        left = round(metres, 3)
        for step in STEPS:
            presses = int(left // step + 1e-9)
            if presses:
                self.ui.select("#step-size", str(step))
            for _ in range(presses):
                self.ui.click(f"[data-jog='z'][data-sign='{sign}']")
                self.wait_idle("[data-jog]")
            left = round(left - presses * step, 3)

    def above(self, landmark: str):
        self.ui.select("#above", landmark)
        self.ui.click("#go-above")
        self.wait_idle("#go-above")

    def save_pose(self, count: int):
        self.ui.click("#save-pose")
        self.page.wait_for_selector(f"#demo-steps li:nth-child({count})")

    def grip(self, action: str, count: int):
        self.ui.click(f"[data-grip='{action}']")
        self.page.wait_for_selector(f"#demo-steps li:nth-child({count})")


def first_domain(browser, url: str, title: str) -> Walk:
    """A new page at Home, a domain named ``title`` made there: its Actions page."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.set_default_timeout(300_000)
    page.on("dialog", lambda d: d.accept())
    w = Walk(page, url)
    page.goto(url)
    ready(page)
    w.ui.fill("#domain-title", title)
    w.ui.click("#create-domain button[type=submit]")
    page.wait_for_url(re.compile(r"/domains/\d+/actions$"))
    ready(page)
    return w


def landmarks(page) -> dict:
    return {lm["name"]: lm for lm in page.evaluate("window.iropro.snapshot.world.landmarks")}


def teach(w: Walk, scene: str, gripper: str, block: str, target: str, name: str):
    """New action by demonstration: load the table, detect, pick ``block``, place it on
    ``target`` with the jog buttons (the tool 10 cm above each, then down), finish."""
    page = w.page
    w.menu("Actions")
    w.ui.click("#new-action")
    ready(page)
    w.set_table_and_detect(scene)
    page.wait_for_selector("#detect-result:has-text(' sees ')")
    page.wait_for_function("window.iropro.snapshot && window.iropro.snapshot.world")
    height = landmarks(page)[block]["dims"][2]
    arm = f"input[name=arm][data-gripper={gripper}]"  # the arm that carries the gripper
    if not page.query_selector(arm):  # a robot with another gripper: its first arm's
        gripper = page.get_attribute("input[name=arm]", "data-gripper")
        arm = f"input[name=arm][data-gripper={gripper}]"
    if not page.is_checked(arm):
        w.ui.click(arm)
    w.ui.click("#start-demo")
    page.wait_for_selector("#demo-controls:not([hidden])")
    claw = gripper == "claw"
    grip, release = ("close", "open") if claw else ("on", "off")
    steps = 0
    if claw:
        w.grip("open", steps := steps + 1)
    # the tool comes 10 cm above the block's top; down to the grasp
    w.above(block)
    w.jog_down(0.1 + (height - CLAW_TIP_ABOVE_BOTTOM_M if claw else 0.0))
    w.save_pose(steps := steps + 1)
    w.grip(grip, steps := steps + 1)
    w.jog_down(0.1, sign="1")
    w.above(target)
    lift = CLAW_TIP_ABOVE_BOTTOM_M if claw else height
    w.jog_down(0.1 - lift - PLACE_GAP_M)
    w.save_pose(steps := steps + 1)
    w.grip(release, steps := steps + 1)
    w.ui.fill("#action-name", name)
    w.ui.click("#finish-demo button[type=submit]")
    page.wait_for_selector("#preconditions li")
    no_message(page)


def edit(w: Walk, action: str, types: dict[str, str], conditions: list[list[str]]):
    """The action's editor: parameter types, then conditions (predicate, arguments)."""
    page = w.page
    w.menu("Actions")
    w.ui.click(f"a[aria-label='Edit {action}']")
    ready(page)
    for parameter, type_name in types.items():
        before = page.inner_text("#version")
        w.ui.select(f"#type-{parameter}", type_name)
        page.wait_for_function(
            f"document.querySelector('#version').innerText !== {before!r}"
        )
        no_message(page)
    for predicate, *args in conditions:
        before = page.inner_text("#version")
        add_fact(w, "#add-condition", "#add-condition-pred", predicate, args)
        page.wait_for_function(
            f"document.querySelector('#version').innerText !== {before!r}"
        )
        no_message(page)


def add_fact(w: Walk, form: str, what: str, predicate: str, args) -> None:
    """Fill a condition or goal form: its predicate (the ``what`` select), each argument
    in order, then submit."""
    w.ui.select(what, predicate)
    for i, arg in enumerate(args):
        w.ui.select(f"{form} select[data-arg='{i}']", arg)
    w.ui.click(f"{form} button[type=submit]")


def solve(w: Walk, name: str, scene: str, goals: list[list[str]], timeout_ms: int) -> dict:
    """New problem: load the table, detect, goal rows, plan, execute, the goal seen."""
    page = w.page
    w.menu("Problems")
    w.ui.fill("#problem-name", name)
    w.ui.click("#create-problem button[type=submit]")
    page.wait_for_url(re.compile(r"/problems/\d+$"))
    ready(page)
    w.set_table_and_detect(scene)
    page.wait_for_selector("#init li:not(.empty)")
    for predicate, *args in goals:
        rows = page.locator("#goals li:not(.empty)").count()
        add_fact(w, "#add-goal", "#add-goal select[aria-label='Add goal: what']", predicate, args)
        page.wait_for_function(
            f"document.querySelectorAll('#goals li:not(.empty)').length > {rows}"
        )
    w.ui.click("#plan")
    page.wait_for_selector("#plan-steps li, #no-plan")
    steps = [li.inner_text() for li in page.locator("#plan-steps li").all()]
    if not steps:
        return {"plan": [], "reached": False, "said": page.inner_text("#plan-out")}
    w.ui.click("#execute")
    page.wait_for_selector("#goal-result", timeout=timeout_ms)
    return {
        "plan": [re.sub(r"\s+(running…|done|✓ verified)$", "", s) for s in steps],
        "reached": "The goal is reached" in page.inner_text("#goal-result"),
        "said": page.inner_text("#execution"),
    }


TASKS = {
    "1": [("teach", "task1", "suction", "base1", "posb", "move"),
          ("solve", "task1", [["on", "base1", "posm"]])],
    "2": [("solve", "task2", [["on", "base1", "posa"]])],
    "3": [("solve", "task3", [["on", "base1", "posa"], ["on", "base2", "posb"]])],
    "4": [("edit", "move", {"obj": "obj", "from": "element", "to": "element"},
           [["clear", "?obj"]]),
          ("solve", "task4", [["on", "cube1", "base1"]])],
    "5": [("edit", "move", {}, [["stackable", "?obj", "?to"]]),
          ("solve", "task5", [["clear", "posa"]])],
    "6": [("teach", "task6", "claw", "roof1", "posm", "claw_move"),
          ("solve", "task6", [["on", "roof1", "posm"]])],
    "7": [("edit", "claw_move", {"from": "element", "to": "element"},
           [["clear", "?obj"], ["stackable", "?obj", "?to"]]),
          ("solve", "task7", [["on", "roof1", "cube1"]])],
    "8": [("solve", "task8", [["on", "cube1", "base1"], ["on", "roof1", "cube1"]])],
}


def activity_minutes(http: httpx.Client, after_id: int) -> tuple[float, int, int]:
    """Minutes between the first and last activity entries after ``after_id``."""
    rows = [r for r in http.get("/api/activity?limit=10000").json() if r["id"] > after_id]
    if not rows:
        return 0.0, after_id, 0
    times = [datetime.fromisoformat(str(r["at"])) for r in rows]
    span = (max(times) - min(times)).total_seconds() / 60
    return round(span, 2), max(r["id"] for r in rows), len(rows)


def run_task(w: Walk, number: str, timeout_ms: int) -> dict:
    out: dict = {}
    for step in TASKS[number]:
        if step[0] == "teach":
            teach(w, *step[1:])
        elif step[0] == "edit":
            edit(w, *step[1:])
        else:
            out = solve(w, f"task{number}", step[1], step[2], timeout_ms)
    return out


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--symbolic", action="store_true", help="the symbolic workcell")
    parser.add_argument("--shots", type=Path, default=None, help="screenshots folder")
    parser.add_argument("--tasks", default=",".join(TASKS), help="e.g. 1,2,3 (in order)")
    parser.add_argument("--robot", default=None, help="the served robot (iropro gui --robot)")
    parser.add_argument("--meshcat", action="store_true", help="with the 3D view")
    args = parser.parse_args()
    shots = args.shots or Path(tempfile.mkdtemp(prefix="novice-"))
    shots.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    results, started = [], time.perf_counter()
    with tempfile.TemporaryDirectory() as data:
        server = Server(Path(data), "task1", symbolic=args.symbolic, meshcat=args.meshcat,
                        robot=args.robot)
        try:
            with sync_playwright() as p, httpx.Client(base_url=server.url, timeout=60) as http:
                browser = launch(p)
                w = first_domain(browser, server.url, "Study")
                page = w.page
                last_id = 0
                for number in args.tasks.split(","):
                    clicks, screens, t0 = w.ui.count, w.screens, time.perf_counter()
                    record = {"task": number, "load_before": load()}
                    try:
                        record |= run_task(w, number, 900_000)
                        record["ok"] = bool(record.get("reached"))
                    except Exception as error:  # noqa: BLE001 - recorded; the walk goes on
                        record |= {"ok": False, "error": f"{type(error).__name__}: {error}"[:400]}
                    page.screenshot(path=str(shots / f"task{number}.png"), full_page=True)
                    minutes, last_id, entries = activity_minutes(http, last_id)
                    record |= {
                        "clicks": w.ui.count - clicks,
                        "screens": w.screens - screens,
                        "activity_minutes": minutes,
                        "activity_entries": entries,
                        "wall_minutes": round((time.perf_counter() - t0) / 60, 2),
                        "load_after": load(),
                    }
                    results.append(record)
                    print(json.dumps(record), flush=True)
                browser.close()
        finally:
            code = server.stop()
    print(json.dumps({
        "summary": "novice walk", "symbolic": args.symbolic, "server_exit": code,
        "tasks_ok": sum(r["ok"] for r in results), "tasks": len(results),
        "clicks": sum(r["clicks"] for r in results),
        "activity_minutes": round(sum(r["activity_minutes"] for r in results), 2),
        "wall_minutes": round((time.perf_counter() - started) / 60, 2),
        "shots": str(shots), "cores": os.cpu_count(),
    }), flush=True)


if __name__ == "__main__":
    main()
