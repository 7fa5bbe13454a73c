"""schemathesis against the app's OpenAPI: no 5xx, responses match their schemas.

Runs in-process over the symbolic workcell, a few examples per operation (the whole run
takes well under a minute); the SSE stream (endless by design) is left out."""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import content_type_conformance, response_schema_conformance
from web_fake import SymbolicWorkcell

from iropro_drake.web.app import create_app
from iropro_drake.web.guard import WebSettings
from iropro_drake.web.store import Store

EXAMPLES_PER_OPERATION = 6


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    store = Store(tmp_path_factory.mktemp("openapi"))
    # schemathesis's in-process client calls the server "testserver"
    settings = WebSettings(remote_names=("testserver",))
    application = create_app(lambda: SymbolicWorkcell("task1"), store, rate=20.0, settings=settings)
    application.state.sim.start()
    yield application
    application.state.sim.close()
    store.close()


@pytest.fixture(scope="module")
def seeded(app):
    """A domain with a taught action and a problem, so that small ids exist."""
    from fastapi.testclient import TestClient
    from test_web_api import problem_with_goals, teach

    client = TestClient(app)
    domain = client.post("/api/domains", json={"title": "Seed"}).json()
    teach(client, domain["id"])
    problem_with_goals(client, domain, ["(on base1 posc)"])
    return app


@pytest.fixture(scope="module")
def api_schema(seeded):
    return schemathesis.openapi.from_asgi("/openapi.json", seeded).exclude(path="/api/events")


def test_no_server_error_and_responses_match_the_schema(api_schema):
    checks = [not_a_server_error, response_schema_conformance, content_type_conformance]
    failures, tried = [], 0
    for result in api_schema.get_all_operations():
        operation = result.ok()
        tried += 1

        @given(case=operation.as_strategy())
        @settings(
            max_examples=EXAMPLES_PER_OPERATION,
            deadline=None,
            derandomize=True,
            database=None,
            suppress_health_check=list(HealthCheck),
        )
        def check(case):
            case.call_and_validate(checks=checks)

        try:
            check()
        except Exception as error:  # noqa: BLE001 - collected, reported together
            failures.append(f"{operation.label}: {str(error)[:600]}")
    assert tried >= 30
    assert not failures, "\n\n".join(failures)
