"""The OpenAPI schema says what the API does: error bodies are `{"detail": "..."}`, every 4xx an
operation can answer is declared, the upload form has its request body, OPTIONS and 405 answers carry
the right `Allow`, and schemathesis with every check passes against a live server, on loopback and
with the token a server off loopback requires."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from console_fixtures import client, live_server, make_client, scripted  # noqa: F401 (fixtures)

from server.app import create_app
from server.settings import Settings

CONFIG = Path(__file__).with_name("schemathesis.toml")


def test_error_bodies_are_declared_as_they_are_sent(client):  # noqa: F811
    schema = client.get("/openapi.json").json()
    assert "HTTPValidationError" not in schema["components"]["schemas"]
    for path, item in schema["paths"].items():
        for method, operation in item.items():
            assert "400" in operation["responses"], (method, path)
            for code, response in operation["responses"].items():
                if code.startswith("4"):
                    ref = response["content"]["application/json"]["schema"]["$ref"]
                    assert ref.endswith("/ErrorOut"), (method, path, code)
    r = client.post("/api/missions", json={"scene": "tjunction", "seed": -1})
    assert r.status_code == 422 and list(r.json()) == ["detail"] and isinstance(r.json()["detail"], str)


def test_each_operation_declares_the_answers_it_gives(client):  # noqa: F811
    paths = client.get("/openapi.json").json()["paths"]
    declared = {(m, p): set(op["responses"]) for p, item in paths.items() for m, op in item.items()}
    assert {"401", "403", "409", "413", "422"} <= declared[("post", "/api/missions")]
    assert {"401", "403", "409", "413", "422"} <= declared[("post", "/api/scenes")]
    assert {"404", "409"} <= declared[("get", "/api/missions/{mission_id}/{filename}")]
    assert "404" in declared[("get", "/api/scenes/{name}")]
    assert {"401", "404"} <= declared[("post", "/api/missions/{mission_id}/abort")]


def test_the_upload_form_has_a_request_body(client):  # noqa: F811
    body = client.get("/openapi.json").json()["paths"]["/api/scenes"]["post"]["requestBody"]
    form = body["content"]["multipart/form-data"]["schema"]
    assert body["required"] is True and form["required"] == ["files"]
    assert form["properties"]["files"]["items"] == {"type": "string", "format": "binary"}


def test_options_and_405_name_the_methods_there_are(client):  # noqa: F811
    r = client.options("/api/scenes")
    assert r.status_code == 204 and r.headers["allow"] == "GET, OPTIONS, POST"
    r = client.delete("/api/health")
    assert r.status_code == 405 and r.headers["allow"] == "GET, OPTIONS" and "DELETE" in r.json()["detail"]
    r = client.get("/api/missions/someid/abort")
    assert r.status_code == 405 and r.headers["allow"] == "OPTIONS, POST"
    r = client.get("/api/missions/someid/secrets.txt")
    assert r.status_code == 404 and "map.ply" in r.json()["detail"]
    assert client.post("/index.html").status_code == 405  # the static files keep their own answer


def test_off_loopback_the_schema_declares_the_token(make_client):  # noqa: F811
    schema = make_client(host="0.0.0.0", token="a-token-of-twenty-chars").get("/openapi.json").json()
    assert set(schema["components"]["securitySchemes"]) == {"bearer", "header"}
    assert schema["paths"]["/api/missions"]["post"]["security"] == [{"bearer": []}, {"header": []}]
    assert "security" not in schema["paths"]["/api/missions"]["get"]


def _schemathesis(url: str, workdir: Path, *extra: str) -> tuple[int, str]:
    """Run the schemathesis command line against `url` (in `workdir`: it keeps a cache folder there)."""
    cmd = [sys.executable, "-m", "schemathesis.cli", "--config-file", str(CONFIG), "run", f"{url}/openapi.json",
           "--checks", "all", "--max-examples", "25", "--seed", "7", "--workers", "1", "--request-timeout", "20",
           *extra]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=240, cwd=workdir)
    return done.returncode, done.stdout + done.stderr


@pytest.mark.slow
@pytest.mark.parametrize("token", [None, "a-token-of-twenty-chars"], ids=["loopback", "token"])
def test_schemathesis_all_checks_pass(tmp_path, token):
    host = "127.0.0.1" if token is None else "0.0.0.0"
    settings = Settings(host=host, token=token, data_dir=tmp_path / "data", default_scene="tjunction")
    app = create_app(settings, mission_factory=scripted(steps=4))
    headers = [] if token is None else ["--header", f"Authorization: Bearer {token}"]
    t0 = time.monotonic()
    with live_server(app) as url:
        code, output = _schemathesis(url, tmp_path, *headers)
    assert code == 0, output[-6000:]
    summary = output.split("SUMMARY")[-1]
    assert " passed" in summary and "failures" not in summary, summary
    assert time.monotonic() - t0 < 150
