"""The GUI under attack and under faults (issue 16): no foreign page drives the robot, no
acknowledged edit is lost, no stuck execution, every bad request a 4xx naming the field.

In-process requests use TestClient over the symbolic workcell; the concurrency, memory and
schemathesis checks run against a real server process (``tests/web_fake_server.py``)."""

from __future__ import annotations

import base64
import io
import json
import struct
import subprocess
import sys
import threading
import time
import zipfile
from pathlib import Path

import httpx
import pytest
from fastapi.testclient import TestClient
from test_web_api import BASE_URL, error, ok, problem_with_goals, serve, teach
from web_fake import SymbolicWorkcell

from iropro_drake.web.app import create_app
from iropro_drake.web.store import Store

EVIL = "http://evil.example:8000"


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    store = Store(tmp_path_factory.mktemp("guard"))
    application = create_app(lambda: SymbolicWorkcell("task1"), store, rate=8.0)
    with TestClient(application, base_url=BASE_URL):
        yield application
    store.close()


@pytest.fixture
def client(app):
    return TestClient(app, base_url=BASE_URL)


@pytest.fixture
def domain(client):
    client.post("/api/scene/reset", json={"scene": "task1"}).raise_for_status()
    return ok(client.post("/api/domains", json={"title": f"G{time.monotonic_ns()}"}), 201)


# ------------------------------------------------------------------ hosts and origins


def state_changing_routes(app) -> list[tuple[str, str]]:
    routes = [
        (method.upper(), path)
        for path, operations in app.openapi()["paths"].items()
        for method in operations
        if method != "get"
    ]
    return routes + [("GET", "/api/events"), ("GET", "/api/activity.csv")]


def test_a_rebinding_request_is_refused_on_every_state_changing_route_sse_and_csv(app):
    rebinding = TestClient(app, base_url=EVIL)  # evil.example resolves to 127.0.0.1
    routes = state_changing_routes(app)
    assert len(routes) >= 30
    before = len(ok(TestClient(app, base_url=BASE_URL).get("/api/activity?limit=10000")))
    for method, path in routes:
        path = path.replace("{", "").replace("}", "").replace("_id", "1")
        response = rebinding.request(method, path, json={}, headers={"Origin": EVIL})
        assert response.status_code == 400, (method, path, response.text)
        assert response.json()["field"] == "host"
    after = ok(TestClient(app, base_url=BASE_URL).get("/api/activity?limit=10000"))
    assert len(after) == before  # nothing was done


@pytest.mark.parametrize(
    ("base_url", "origin", "status"),
    [
        (BASE_URL, EVIL, 403),  # another site's page
        (BASE_URL, "null", 403),  # a sandboxed frame or a file:// page
        (BASE_URL, "http://127.0.0.1:9999", 403),  # another local server
        ("http://evil.example:8000", None, 400),  # no Origin, but not our name
        ("http://127.0.0.1.evil.example:8000", None, 400),
    ],
)
def test_foreign_origins_and_hosts_are_refused(app, base_url, origin, status):
    headers = {"Origin": origin} if origin else {}
    client = TestClient(app, base_url=base_url)
    response = client.post("/api/domains", json={"title": "evil"}, headers=headers)
    assert response.status_code == status, response.text
    assert client.get("/api/activity.csv", headers=headers).status_code == status
    titles = [d["title"] for d in ok(TestClient(app, base_url=BASE_URL).get("/api/domains"))]
    assert "evil" not in titles


def test_own_names_are_served_and_pages_cannot_be_framed(app):
    for url in ("http://127.0.0.1:8000", "http://localhost:8000", "http://[::1]:8000"):
        response = TestClient(app, base_url=url).get("/", headers={"Origin": url})
        assert response.status_code == 200, url
        assert response.headers["x-frame-options"] == "DENY"
        assert "frame-ancestors 'none'" in response.headers["content-security-policy"]


def test_allow_remote_adds_exactly_the_names_given(tmp_path):
    from iropro_drake.web.guard import WebSettings

    store = Store(tmp_path)
    remote = create_app(
        lambda: SymbolicWorkcell("task1"), store, settings=WebSettings(("robot.lab",))
    )
    served = TestClient(remote, base_url="http://robot.lab:8000")
    assert served.get("/api/scenes", headers={"Origin": "http://robot.lab:8000"}).status_code == 200
    assert TestClient(remote, base_url=EVIL).get("/api/scenes").status_code == 400
    store.close()


def test_gui_accepts_the_allow_remote_names_and_its_own_host_address():
    from argparse import Namespace

    from iropro_drake.web.cli import settings_of

    named = settings_of(Namespace(host="192.168.1.5", allow_remote=["robot.lab"]))
    assert named.remote_names == ("robot.lab", "192.168.1.5")
    assert "robot.lab:8000" in named.hosts(8000) and "evil.example:8000" not in named.hosts(8000)
    assert settings_of(Namespace(host="0.0.0.0", allow_remote=["fe80::1"])).hosts(80) >= {
        "[fe80::1]:80",
        "[fe80::1]",
    }


def test_exports_write_nothing(client, domain):
    before = ok(client.get("/api/activity?limit=1"))[0]["id"]
    ok(client.get(f"/api/domains/{domain['id']}/export"))
    assert client.get(f"/api/domains/{domain['id']}/export.zip").status_code == 200
    assert ok(client.get("/api/activity?limit=1"))[0]["id"] == before


# ------------------------------------------------------------------ executions


def wait_for_end(client, execution_id: int, seconds: float = 30) -> dict:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        record = ok(client.get(f"/api/executions/{execution_id}"))
        if record["status"] != "running":
            return record
        time.sleep(0.05)
    raise AssertionError(f"execution {execution_id} still running")


def test_deleting_what_executes_is_refused_and_a_new_execution_runs_after(client, domain):
    teach(client, domain["id"])
    url, problem = problem_with_goals(client, domain, ["(on base1 posc)"])
    plan = ok(client.post(f"{url}/plan"))["plan"]
    execution = ok(client.post(f"/api/plans/{plan['id']}/execute"), 202)
    error(client.delete(url), 409, "stop the execution first")
    error(client.delete(f"/api/domains/{domain['id']}"), 409, "stop the execution first")
    ok(client.post("/api/stop"))
    assert wait_for_end(client, execution["id"])["status"] == "stopped"
    atoms = [a["pddl"] for a in ok(client.post(f"{url}/detect"))["world"]["atoms"]]
    target = "posb" if "(on base1 posc)" in atoms else "posc"  # wherever the stop left it
    ok(client.patch(url, json={"goals": [f"(on base1 {target})"]}))
    plan = ok(client.post(f"{url}/plan"))["plan"]
    again = ok(client.post(f"/api/plans/{plan['id']}/execute"), 202)
    record = wait_for_end(client, again["id"])
    assert record["status"] == "done", record
    ok(client.delete(url), 204)


def test_the_recorder_never_leaves_an_execution_running(tmp_path):
    from iropro_drake.web.routes.executions import Recorder

    class Failing(Store):
        def add_event(self, execution_id, event):
            raise RuntimeError("FOREIGN KEY constraint failed")

    store = Failing(tmp_path)
    recorder = Recorder(store)
    recorder.execution_id = 41
    recorder({"kind": "step_started", "text": "", "data": {}})
    assert recorder.execution_id is None
    store.close()


def test_a_demo_step_with_a_verb_the_gripper_has_not_is_a_4xx(client):
    # Both workcells refuse it in the DemoRecorder they share, before anything moves
    # (tests/test_workcell_contract.py; tests/test_web_sim.py through the real one).
    ok(client.post("/api/demo/start", json={"arm": "right"}))
    body = error(client.post("/api/demo/gripper", json={"action": "open"}), 422, "action")
    assert body["field"] == "action" and "suction does on or off" in body["detail"]
    assert ok(client.get("/api/demo/steps")) == []  # nothing recorded
    ok(client.post("/api/demo/cancel"))


# ------------------------------------------------------------------ each former 500


def test_undo_after_rename_and_copy_onto_the_old_name_is_a_409(client, domain):
    action = teach(client, domain["id"])
    url = f"/api/actions/{action['id']}"
    ok(client.post(f"{url}/edits", json={"op": "rename", "name": "shift"}))
    ok(client.post(f"{url}/copy", json={"name": "move"}), 201)
    body = error(client.post(f"{url}/undo"), 409, "move")
    assert body["field"] == "name"
    body = error(client.post(f"{url}/copy", json={"name": "move"}), 409, "already an action")
    assert body["field"] == "name"


def exported(client, domain) -> dict[str, str]:
    return ok(client.get(f"/api/domains/{domain['id']}/export"))["files"]


def test_bad_imports_are_4xx_naming_the_field(client, domain):
    teach(client, domain["id"])
    problem_with_goals(client, domain, ["(on base1 posc)"])
    files = exported(client, domain)
    document = json.loads(files["actions.json"])
    first = document["problems"][0]
    bad_documents = {
        "actions": {**document, "actions": 5},
        "problems": {**document, "problems": [1]},
        "base": {**document, "base": 5},
        "landmarks": {**document, "problems": [{**first, "landmarks": [1]}]},
        "roles": {**document, "actions": [{**document["actions"][0], "roles": 5}]},
        "title": {**document, "title": {"a": 1}},
    }
    for field, bad in bad_documents.items():
        body = {"files": {**files, "actions.json": json.dumps(bad)}, "title": f"bad {field}"}
        error(client.post("/api/domains/import", json=body), 422, "actions.json", field)
    twice = {**files, "problems/p2.pddl": files["problems/p1.pddl"]}
    error(client.post("/api/domains/import", json={"files": twice, "title": "T2"}), 409, "p1")
    long = files["domain.pddl"].replace("(:action move", "(:action " + "m" * 10_000)
    error(client.post("/api/domains/import", json={"files": {"domain.pddl": long}}), 422, "name")
    titles = [d["title"] for d in ok(client.get("/api/domains"))]
    assert not any(t.startswith("bad ") or t == "T2" for t in titles)


def test_titles_differing_only_in_case_in_any_script_clash(client):
    ok(client.post("/api/domains", json={"title": "ÉCOLE"}), 201)  # SQLite: lower() is "École"
    for title in ("école", "ÉCOLE", "École"):
        assert error(client.post("/api/domains", json={"title": title}), 409)["field"] == "title"


def test_control_characters_and_direction_overrides_are_refused_in_titles(client):
    for title in ("a\x7fb", "a\u0085b", "gpj\u202eexe", "x\u2066y"):
        body = error(client.post("/api/domains", json={"title": title}), 422)
        assert body["field"] == "title", body


def test_a_problem_is_created_only_with_known_goal_predicates(client, domain):
    url = f"/api/domains/{domain['id']}/problems"
    error(client.post(url, json={"name": "p", "goals": ["(nosuch a b)"]}), 422, "goals")
    error(client.post(url, json={"name": "p", "goals": ["(on a)"]}), 422, "goals")
    ok(client.post(url, json={"name": "p", "goals": ["(on base1 posc)"]}), 201)


def test_ids_are_never_reused(client):
    first = ok(client.post("/api/domains", json={"title": "Once"}), 201)
    ok(client.delete(f"/api/domains/{first['id']}"), 204)
    second = ok(client.post("/api/domains", json={"title": "Once"}), 201)
    assert second["id"] > first["id"]


def test_a_plain_pddl_domain_imports_without_actions_json(client):
    from iropro_drake.web.actions import base_pddl

    push = """(:action push :parameters (?obj - base ?from - position ?to - position)
      :precondition (and (on ?obj ?from) (clear ?to))
      :effect (and (on ?obj ?to) (clear ?from) (not (on ?obj ?from)) (not (clear ?to))))"""
    text = base_pddl().rstrip()[:-1] + push + ")"  # written by hand: no "; program:" line
    body = {"files": {"domain.pddl": text}, "title": "Plain PDDL"}
    imported = ok(client.post("/api/domains/import", json=body), 201)
    actions = ok(client.get(f"/api/domains/{imported['id']}/actions"))
    assert [a["name"] for a in actions] == ["push"] and not actions[0]["executable"]


def test_unparseable_json_is_a_documented_400(client, app):
    response = client.post(
        "/api/domains", content=b"{not json", headers={"Content-Type": "application/json"}
    )
    assert response.status_code == 400, response.text
    assert response.json()["field"] == "body"
    documented = app.openapi()["paths"]["/api/domains"]["post"]["responses"]
    assert {"400", "413", "422"} <= set(documented)


def test_activity_csv_cells_cannot_start_a_formula(client):
    ok(client.post("/api/domains", json={"title": '=HYPERLINK("http://evil.example")'}), 201)
    rows = client.get("/api/activity.csv").text.splitlines()
    assert any("'=HYPERLINK" in row for row in rows)
    assert not any(',"=HYPERLINK' in row or ",=HYPERLINK" in row for row in rows)


# ------------------------------------------------------------------ sizes


def bomb(member_mb: int = 200) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        with archive.open("domain.pddl", "w", force_zip64=True) as member:
            zeros = b"\0" * (1 << 20)
            for _ in range(member_mb):
                member.write(zeros)
    return buffer.getvalue()


def understated(size: int = 3_000_000, declared: int = 1000) -> bytes:
    """A zip whose member declares ``declared`` bytes but holds ``size``."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("domain.pddl", b"(" * size)
    raw = bytearray(buffer.getvalue())
    local, central = raw.find(b"PK\x03\x04"), raw.find(b"PK\x01\x02")
    struct.pack_into("<I", raw, local + 22, declared)
    struct.pack_into("<I", raw, central + 24, declared)
    return bytes(raw)


def test_a_zip_member_declaring_too_much_is_refused_unread(monkeypatch):
    from iropro_drake.errors import UserInputError
    from iropro_drake.web.routes.domains import unzip

    big, lying = (base64.b64encode(z).decode() for z in (bomb(3), understated()))
    opened, real_open = [], zipfile.ZipFile.open

    def spy(self, name, *args, **kwargs):
        opened.append(name)
        return real_open(self, name, *args, **kwargs)

    monkeypatch.setattr(zipfile.ZipFile, "open", spy)
    with pytest.raises(UserInputError, match="larger than 2 MB"):
        unzip(big)
    assert opened == []  # refused on its declared size, never decompressed
    with pytest.raises(UserInputError, match="zip_base64"):  # holds more than it declares
        unzip(lying)


def peak_rss_growth_mb(pid: int, send) -> float:
    """Reset the process's peak RSS, do ``send()``, and return how far the peak rose."""
    status = Path(f"/proc/{pid}/status")

    def field(name: str) -> int:
        line = next(x for x in status.read_text().splitlines() if x.startswith(name))
        return int(line.split()[1])  # kB

    Path(f"/proc/{pid}/clear_refs").write_text("5")
    before = field("VmRSS:")
    send()
    return (field("VmHWM:") - before) / 1024


def test_a_zip_bomb_and_oversized_bodies_are_refused_with_bounded_memory(tmp_path):
    server = serve(tmp_path)
    payload = {"zip_base64": base64.b64encode(bomb()).decode(), "title": "Bomb"}
    results: list[int] = []

    def post(**kwargs):
        try:
            results.append(httpx.post(f"{server.url}/api/domains/import", timeout=60, **kwargs))
        except httpx.HTTPError as failure:  # the server may close before reading it all
            results.append(failure)

    def chunks():
        piece = b" " * (1 << 20)
        yield b'{"files": {"domain.pddl": "'
        for _ in range(20):
            yield piece

    try:
        growth = peak_rss_growth_mb(server.process.pid, lambda: post(json=payload))
        assert results[-1].status_code == 422 and "zip_base64" in results[-1].json()["detail"]
        big = b'{"files": {"domain.pddl": "' + b" " * (9 << 20) + b'"}}'
        growth = max(growth, peak_rss_growth_mb(server.process.pid, lambda: post(content=big)))
        assert results[-1].status_code == 413, results[-1]
        growth = max(growth, peak_rss_growth_mb(server.process.pid, lambda: post(content=chunks())))
        assert not isinstance(results[-1], httpx.Response) or results[-1].status_code == 413
        assert growth < 50, f"peak RSS rose {growth:.0f} MB"
        assert httpx.get(f"{server.url}/api/domains").json() == []
    finally:
        assert server.stop() == 0


# ------------------------------------------------------------------ damaged database


def damaged(tmp_path: Path, how: str) -> Path:
    store = Store(tmp_path)
    for i in range(300):
        store.create_domain(f"Domain {i} " + "x" * 60, "(define (domain d))")
    store.close()
    path = tmp_path / "iropro.sqlite3"
    data = bytearray(path.read_bytes())
    if how == "truncated":
        data = data[: len(data) // 2 + 100]
    else:
        middle = len(data) // 2 // 4096 * 4096
        data[middle : middle + 4096] = bytes(range(256)) * 16
    path.write_bytes(bytes(data))
    return path


@pytest.mark.parametrize("how", ["truncated", "corrupted"])
def test_a_damaged_database_is_one_line_and_exit_2(tmp_path, how):
    from iropro_drake.web.store.schema import DamagedDatabase

    path = damaged(tmp_path, how)
    with pytest.raises(DamagedDatabase, match="move the file away"):
        Store(tmp_path)
    run = subprocess.run(
        [sys.executable, "-m", "iropro_drake.cli", "gui", "--data", str(tmp_path)]
        + ["--no-meshcat", "--port", "1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "damaged" in lines[0], run.stderr
    assert "iRoPro GUI:" not in run.stdout  # never a server that half-works


# ------------------------------------------------------------------ a real server, in parallel


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    """One server process for the parallel requests and schemathesis."""
    server = serve(tmp_path_factory.mktemp("served"))
    yield server
    assert server.stop() == 0


def served_action(http: httpx.Client) -> tuple[dict, dict]:
    ok(http.post("/api/scene/reset", json={"scene": "task1"}))  # base1 back on C
    domain = ok(http.post("/api/domains", json={"title": f"P{time.monotonic_ns()}"}), 201)
    return domain, teach(http, domain["id"])


LITERALS = [f"({p} {t})" for p in ("clear", "flat", "thin") for t in ("?to", "?from", "?obj")]


# Under load (2 shared cores) nine parallel edits queue for seconds each: a client that
# gave up at 60 s while the server still saved made an unacknowledged version (a flake).
# Every request is waited for until it is answered, and every answer is counted.
PARALLEL_TIMEOUT_S = 300


def test_parallel_edits_on_a_real_server_lose_nothing_acknowledged(served):
    server = served
    with httpx.Client(base_url=server.url, timeout=PARALLEL_TIMEOUT_S) as http:
        _, action = served_action(http)
        url = f"/api/actions/{action['id']}"
        start, codes, acked, failures = threading.Barrier(len(LITERALS)), [], [], []

        def edit(literal: str) -> None:
            try:
                with httpx.Client(base_url=server.url, timeout=PARALLEL_TIMEOUT_S) as own:
                    start.wait()
                    body = {"op": "add_precondition", "literal": literal}
                    response = own.post(f"{url}/edits", json=body)
            except Exception as error:  # noqa: BLE001 - reported below, not lost in the thread
                failures.append(f"{literal}: {error!r}")
                return
            codes.append(response.status_code)
            if response.status_code == 200:
                acked.append(literal)

        threads = [threading.Thread(target=edit, args=(lit,)) for lit in LITERALS]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(PARALLEL_TIMEOUT_S + 30)
        assert not [t for t in threads if t.is_alive()] and not failures, failures
        assert len(codes) == len(LITERALS)  # every request answered
        assert set(codes) <= {200, 409, 422} and acked, codes
        final = ok(http.get(url))
        pre = set(final["document"]["model"]["preconditions"])
        assert set(acked) <= pre, (acked, pre)
        versions = [h["version"] for h in final["history"]]
        assert versions == list(range(1, len(acked) + 2))
        notes = [h["note"] for h in final["history"][1:]]
        assert sorted(notes) == sorted(f"added condition {lit}" for lit in acked)


def test_two_executes_at_once_start_exactly_one(served):
    server = served
    with httpx.Client(base_url=server.url, timeout=60) as http:
        domain, _ = served_action(http)
        url, _ = problem_with_goals(http, domain, ["(on base1 posc)"])
        plan = ok(http.post(f"{url}/plan"))["plan"]
        start, responses = threading.Barrier(2), []

        def execute() -> None:
            with httpx.Client(base_url=server.url, timeout=60) as own:
                start.wait()
                responses.append(own.post(f"/api/plans/{plan['id']}/execute"))

        threads = [threading.Thread(target=execute) for _ in range(2)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(60)
        codes = sorted(r.status_code for r in responses)
        assert codes == [202, 409], [r.text for r in responses]
        started = next(r.json() for r in responses if r.status_code == 202)
        record = wait_for_end(http, started["id"])
        assert record["status"] == "done"
        kinds = [e["kind"] for e in record["events"]]
        assert kinds.count("execution_started") == 1 and kinds[-1] == "execution_done"
        assert http.get(f"/api/executions/{started['id'] + 1}").status_code == 404
        executes = [a for a in ok(http.get("/api/activity")) if a["what"] == "execute"]
        assert len(executes) == 1


# ------------------------------------------------------------------ schemathesis, all checks

SCHEMATHESIS_CONFIG = """
# A 422 is this API's answer to a well-formed request the model refuses (a goal naming no
# predicate, a demonstration not started): the schema cannot say those rules.
[checks.positive_data_acceptance]
expected-statuses = ["2xx", "404", "409", "422"]
"""


def test_schemathesis_all_checks_on_the_running_server(served, tmp_path):
    server = served
    with httpx.Client(base_url=server.url, timeout=60) as http:
        domain, _ = served_action(http)
        url, _ = problem_with_goals(http, domain, ["(on base1 posc)"])
        ok(http.post(f"{url}/plan"))
    (tmp_path / "schemathesis.toml").write_text(SCHEMATHESIS_CONFIG)
    command = [Path(sys.executable).with_name("st"), "run", f"{server.url}/openapi.json"]
    command += ["--checks", "all", "--exclude-path", "/api/events", "--max-examples", "5"]
    command += ["--phases", "examples,coverage,fuzzing", "--generation-deterministic"]
    command += ["--request-timeout", "30", "--no-color"]
    run = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-6000:]
    assert "Server error" not in run.stdout
