"""Web GUI latency on localhost; prints one JSON line.

Against ``iropro gui --no-meshcat`` over the full simulation (the Drake workcell):
p50/p95 of the main API calls (reads, edits, goal rows, snapshot; the planner and the
robot's motion excluded), the detect round trip (render + perception, queued to the
simulation thread), page load to interactive (``body[data-ready]``, set once the page
has filled itself from the API), SSE latency (server emit -> the page's handler), and
the clicks and wall time of the study-task-1 browser test (tests/test_web_browser.py),
and the idle server's CPU (share of one core the server process uses while nothing
happens, with no page open and with one page open; issue 18's targets: <= 1 % and <= 5 %).

    .venv/bin/python bench/web.py [--rounds N] [--idle-only] [--idle-s S]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import httpx

from iropro_drake.robots import robot

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_web_browser import Server, launch, ready, run_task1  # noqa: E402


def percentiles(samples: list[float]) -> dict[str, float]:
    ordered = sorted(samples)
    p95 = ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))]
    return {"p50_ms": round(statistics.median(ordered) * 1000, 2), "p95_ms": round(p95 * 1000, 2)}


def timed(http: httpx.Client, method: str, url: str, **kw) -> tuple[float, httpx.Response]:
    started = time.perf_counter()
    response = http.request(method, url, **kw)
    elapsed = time.perf_counter() - started
    response.raise_for_status()
    return elapsed, response


def teach(http: httpx.Client, domain_id: int) -> dict:
    cup_arm = robot().arm_with("suction")  # the default robot's (the GUI's workcell)
    http.post("/api/demo/start", json={"arm": cup_arm}).raise_for_status()
    for call, body in (
        ("move_above", {"landmark": "base1", "height": 0.1}),
        ("jog", {"axis": "z", "step": -0.1}),
        ("save_pose", None),
        ("gripper", {"action": "on"}),
        ("jog", {"axis": "z", "step": 0.1}),
        ("move_above", {"landmark": "posb", "height": 0.1}),
        ("jog", {"axis": "z", "step": -0.05}),
        ("save_pose", None),
        ("gripper", {"action": "off"}),
    ):
        http.post(f"/api/demo/{call}", json=body).raise_for_status()
    finished = http.post("/api/demo/finish", json={"domain_id": domain_id, "name": "move"})
    finished.raise_for_status()
    return finished.json()


def api_latency(server: Server, rounds: int) -> dict:
    calls: dict[str, list[float]] = {}
    with httpx.Client(base_url=server.url, timeout=120) as http:
        domain = http.post("/api/domains", json={"title": "Bench"}).json()
        action = teach(http, domain["id"])
        problem = http.post(f"/api/domains/{domain['id']}/problems", json={"name": "bench"}).json()
        http.post(f"/api/problems/{problem['id']}/detect").raise_for_status()
        edit = f"/api/actions/{action['id']}/edits"
        plan = [
            ("GET domains", "GET", "/api/domains", {}),
            ("GET actions", "GET", f"/api/domains/{domain['id']}/actions", {}),
            ("GET action", "GET", f"/api/actions/{action['id']}", {}),
            ("GET problem", "GET", f"/api/problems/{problem['id']}", {}),
            ("GET snapshot", "GET", "/api/snapshot", {}),
            ("GET review", "GET", f"/api/domains/{domain['id']}/review", {}),
            (
                "POST edit (add condition)",
                "POST",
                edit,
                {"json": {"op": "add_precondition", "literal": "(clear ?obj)"}},
            ),
            ("POST undo", "POST", f"/api/actions/{action['id']}/undo", {}),
            (
                "PATCH goals",
                "PATCH",
                f"/api/problems/{problem['id']}",
                {"json": {"goals": ["(on base1 posm)"]}},
            ),
            ("POST detect (sim thread)", "POST", "/api/scene/detect", {}),
        ]
        for _ in range(rounds):
            for label, method, url, kw in plan:
                elapsed, _ = timed(http, method, url, **kw)
                calls.setdefault(label, []).append(elapsed)
    summary = {label: percentiles(samples) for label, samples in calls.items()}
    main = [s for label, samples in calls.items() if "detect" not in label for s in samples]
    return {
        "calls": summary,
        "all_main": percentiles(main),
        "domain_id": domain["id"],
        "action_id": action["id"],
        "problem_id": problem["id"],
    }


def page_and_sse(server: Server, ids: dict, rounds: int) -> dict:
    from playwright.sync_api import sync_playwright

    pages = {
        "home": "/",
        "actions": f"/domains/{ids['domain_id']}/actions",
        "action": f"/actions/{ids['action_id']}",
        "problem": f"/problems/{ids['problem_id']}",
        "review": f"/domains/{ids['domain_id']}/review",
    }
    load: dict[str, list[float]] = {}
    with sync_playwright() as p:
        browser = launch(p)
        page = browser.new_page()
        for _ in range(rounds):
            for name, path in pages.items():
                started = time.perf_counter()
                page.goto(server.url + path)
                ready(page)
                load.setdefault(name, []).append(time.perf_counter() - started)
        page.goto(server.url + pages["problem"])
        ready(page)
        page.wait_for_function("window.iropro && window.iropro.snapshot")
        latencies = []
        with httpx.Client(base_url=server.url, timeout=60) as http:
            for _ in range(rounds):
                before = page.evaluate("window.iropro.events.length")
                http.post("/api/scene/detect").raise_for_status()
                page.wait_for_function(
                    f"window.iropro.events.length > {before} && "
                    "window.iropro.events.slice(-1)[0].kind === 'progress' && "
                    "window.iropro.events.slice(-1)[0].data.state === 'done'"
                )
                events = page.evaluate(f"window.iropro.events.slice({before})")
                latencies += [e["received"] - e["wall"] for e in events]
        browser.close()
    every = [s for samples in load.values() for s in samples]
    return {
        "page_interactive": {**percentiles(every), **{k: percentiles(v) for k, v in load.items()}},
        "sse": percentiles(latencies),
    }


def machine() -> str:
    return f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores".strip()


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (all its threads) so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def core_share(pid: int, seconds: float) -> float:
    """Percent of one core the process used over ``seconds`` of wall time."""
    cpu, wall = cpu_seconds(pid), time.monotonic()
    time.sleep(seconds)
    return round(100 * (cpu_seconds(pid) - cpu) / (time.monotonic() - wall), 2)


def idle_cpu(server: Server, seconds: float) -> dict:
    """The server at rest: first with no page open, then with the problem page open (its
    event stream connected; DOM only, no 3D canvas), each after a settling moment."""
    from playwright.sync_api import sync_playwright

    pid = server.process.pid
    time.sleep(3.0)  # the start-up's commands settle
    alone = core_share(pid, seconds)
    with sync_playwright() as p:
        browser = launch(p)
        page = browser.new_page()
        page.goto(server.url + "/")
        ready(page)
        time.sleep(3.0)
        with_page = core_share(pid, seconds)
        browser.close()
    return {"no_page_pct_core": alone, "one_page_pct_core": with_page, "window_s": seconds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=20)
    parser.add_argument("--idle-only", action="store_true", help="only the idle CPU figures")
    parser.add_argument("--idle-s", type=float, default=10.0, help="each idle window (s)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as data:
        server = Server(Path(data), "task1", symbolic=False)
        try:
            idle = idle_cpu(server, args.idle_s)
        finally:
            server.stop()
    if args.idle_only:
        print(json.dumps({"bench": "web", "machine": machine(), "idle_cpu": idle}))
        return
    with tempfile.TemporaryDirectory() as data:
        server = Server(Path(data), "task1", symbolic=False)
        try:
            api = api_latency(server, args.rounds)
            browser_figures = page_and_sse(server, api, max(3, args.rounds // 4))
        finally:
            server.stop()
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as data, sync_playwright() as p:
        browser = launch(p)
        task1 = run_task1(browser, Path(data))
        browser.close()
    result = {
        "bench": "web",
        "machine": machine(),
        "workcell": "full simulation (Drake), no Meshcat",
        "api": {"all_main": api["all_main"], **api["calls"]},
        **browser_figures,
        "task1_browser": {"clicks": task1["clicks"], "wall_s": round(task1["wall_s"], 1)},
        "idle_cpu": idle,
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
