"""The API describes itself truly: a bounded schemathesis run against a live server (every
route, generated valid and invalid requests) finds no 500, no undocumented status code, no
response outside its schema; resumed event streams end cleanly; ``/docs`` needs no network."""

from __future__ import annotations

import itertools

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode

from tests.server.api_fixtures import SCENE, ThreadedServer, parse_sse, wait_for
from workbench.server.api import Settings, create_app
from workbench.server.kinds import builtin_kinds
from workbench.server.limits import Limits

CASES_PER_OPERATION = 20  # per operation and mode: 24 operations x 2 modes, ~750 cases in well under a minute
OPERATIONS = 24
MODES = (GenerationMode.POSITIVE, GenerationMode.NEGATIVE)
# A schema-valid scene can still name a robot that does not exist or a joint outside its
# limits (422 by design), and an id in a path can name no resource (404): the checks that
# expect every schema-valid request to succeed do not apply.
SEMANTIC = [schemathesis.checks.positive_data_acceptance]


@pytest.fixture(scope="module")
def live_server(tmp_path_factory):
    limits = Limits(max_time_limit_s=1.0, max_bench_runs=2, max_queued_per_client=1000)
    app = create_app(Settings(data_dir=tmp_path_factory.mktemp("openapi"), max_concurrent_jobs=1,
                              max_queued_jobs=1000, warmup=False, gui_port=1, worker_niceness=19, limits=limits))
    with ThreadedServer(app) as server:
        yield server


@pytest.fixture(scope="module")
def live_schema(live_server):
    return schemathesis.openapi.from_url(f"{live_server.url}/api/openapi.json")


def test_every_route_answers_as_documented(live_schema):
    """Each operation in turn (schemathesis' pytest plugin does not follow pytest 9 yet)."""
    cases_run = []
    operations = [result.ok() for result in live_schema.get_all_operations()]
    for operation, mode in itertools.product(operations, MODES):

        @given(case=operation.as_strategy(generation_mode=mode))
        @settings(max_examples=CASES_PER_OPERATION, deadline=None, derandomize=True, database=None,
                  suppress_health_check=list(HealthCheck))
        def answers_as_documented(case):
            cases_run.append(case.operation.label)
            case.call_and_validate(timeout=30, excluded_checks=SEMANTIC)

        try:
            answers_as_documented()
        except Unsatisfiable:
            assert mode is GenerationMode.NEGATIVE  # an operation without inputs has no invalid requests
    assert len(set(cases_run)) == len(operations) == OPERATIONS and len(cases_run) >= OPERATIONS * 20, len(cases_run)
    print(f"schemathesis: {len(cases_run)} cases over {len(set(cases_run))} operations")


def test_resumed_streams_end_cleanly(live_server):
    with httpx.Client(base_url=live_server.url, timeout=30) as http:
        job = http.post("/api/jobs", json={"kind": "plan", "scene": SCENE, "params": {"time_limit": 1.0}}).json()["id"]
        wait_for(lambda: http.get(f"/api/jobs/{job}").json()["state"] == "succeeded", timeout=120)
        for after in ("-1", "2", str(2**62), "99999999999999999999999", "junk"):
            with http.stream("GET", f"/api/jobs/{job}/events", headers={"Last-Event-ID": after}) as stream:
                assert stream.status_code == 200
                events = parse_sse(stream.iter_lines())  # a broken chunked body raises here
            assert all(e["id"] > int(after) for e in events) if after.lstrip("-").isdigit() else events
        assert http.get(f"/api/jobs/{job}/events", params={"after": 2**63}).status_code == 422


def test_docs_load_their_assets_from_this_server(live_server):
    with httpx.Client(base_url=live_server.url, timeout=10) as http:
        page = http.get("/docs").text
        assert "/docs-assets/swagger-ui-bundle.js" in page and "cdn" not in page.lower()
        assert http.get("/docs-assets/swagger-ui-bundle.js").status_code == 200
        document = http.get("/api/openapi.json").json()
        assert document["components"]["schemas"]["JobCreate"]["properties"]["kind"]["enum"] == list(builtin_kinds())
        assert "Scene" in document["components"]["schemas"]
        assert set(document["paths"]["/api/jobs/{job_id}/cancel"]["post"]["responses"]) >= {"202", "404", "409"}
