"""The Zenoh documentation (docs/zenoh.md, or the README once merged) says what the code does:
its JSON Schemas are the code's, its config example parses, its ten-line client lifts a foot."""

from __future__ import annotations

import json
import re
import subprocess
import time

import pytest
import zenoh
from zenoh_harness import PYTHON, ROOT, Server, StateWatcher, modes_of, wait_until

from app.live.zenoh_state import STATE_SCHEMA
from app.session.pointers import POINTER_SCHEMA


def _doc() -> str:
    for path in (ROOT / "docs" / "zenoh.md", ROOT / "README.md"):
        if path.is_file() and "## A client in ten lines" in (text := path.read_text()):
            return text
    pytest.skip("no Zenoh documentation found")


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", _doc(), flags=re.S)


def test_the_documented_schemas_are_the_code_s():
    schemas = [json.loads(b) for b in _blocks("json") if b.lstrip().startswith('{\n  "$schema"')]
    assert POINTER_SCHEMA in schemas and STATE_SCHEMA in schemas


def test_the_documented_config_parses():
    (cfg,) = _blocks("json5")
    assert json.loads(zenoh.Config.from_json5(cfg).get_json("mode")) == "router"


def test_the_ten_line_client_lifts_the_right_foot():
    (code,) = [b for b in _blocks("python") if "declare_publisher" in b]
    assert len(code.strip().splitlines()) <= 10
    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        wait_until(watch.latest, 10, "the first state")
        t0 = time.monotonic()
        r = subprocess.run(
            [PYTHON, "-c", code.replace("tcp/127.0.0.1:7447", srv.endpoint)], capture_output=True, timeout=30
        )
        assert r.returncode == 0, r.stderr
        wait_until(lambda: watch.latest()["feet"]["right"][2] > 0.04, 5, "the right foot up")
        assert modes_of(watch.since(t0))[-3:] == ["D", "TL", "SL"]
        assert watch.latest()["pointers"]["right"]["source"] == "device:hello"
