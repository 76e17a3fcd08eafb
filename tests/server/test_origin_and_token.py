"""The second round of access checks: an Origin must name this server's host *and port*; a
request with two Host headers is refused; a token of white space guards nothing and is refused."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError

from tests.server.api_fixtures import TEST_KINDS
from tests.server.test_access_and_limits import settings_for
from workbench.cli import main
from workbench.server.access import Access, origin_matches
from workbench.server.api import Settings, create_app


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(settings_for(tmp_path_factory.mktemp("origin")), TEST_KINDS),
                    base_url="http://testserver:8000") as test_client:
        yield test_client


@pytest.mark.parametrize("origin", ["http://testserver:8080", "http://testserver",
                                    "http://testserver:8000.evil", "file://", "null"])
def test_an_origin_of_the_same_host_on_another_port_may_not_post(client, origin):
    refused = client.post("/api/jobs/0123456789abcdef/cancel", headers={"origin": origin})
    assert refused.status_code == 403 and "cross-site" in refused.json()["detail"]


def test_the_servers_own_origin_may_post(client):
    reached = client.post("/api/jobs/0123456789abcdef/cancel", headers={"origin": "http://testserver:8000"})
    assert reached.status_code == 404  # the route answered: no such job


def test_two_host_headers_are_refused(client):
    refused = client.get("/api/jobs", headers=[("host", "testserver:8000"), ("host", "evil.example")])
    assert refused.status_code == 400


def test_origin_rule():
    assert origin_matches("http://127.0.0.1:8080", "127.0.0.1:8080")
    assert origin_matches("http://localhost", "localhost:80") and origin_matches("https://a.lan", "a.lan")
    assert origin_matches("http://[::1]:8080", "[::1]:8080")
    assert not origin_matches("http://127.0.0.1:8080", "127.0.0.1:8000")
    assert not origin_matches("http://[::1]:8080", "[::1]:8000")
    assert not origin_matches("javascript:alert(1)", "127.0.0.1")


@pytest.mark.parametrize("token", [" " * 16, "\t" * 20, "sixteen-chars-but with-a-space", "token-with-a-newline\n"])
def test_a_token_of_white_space_is_refused(token):
    with pytest.raises(ValidationError, match="white space"):
        Settings(token=token)
    with pytest.raises(ValueError, match="white space"):
        Access.for_bind("0.0.0.0", token)


def test_serve_refuses_a_token_of_spaces(tmp_path, capsys):
    assert main(["serve", "--host", "0.0.0.0", "--token", " " * 16, "--data-dir", str(tmp_path), "--no-gui"]) == 1
    assert "white space" in capsys.readouterr().err
