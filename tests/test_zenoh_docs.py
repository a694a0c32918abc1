"""The Zenoh documentation (docs/zenoh.md, or the README once merged) says what the code does:
its JSON Schemas are the code's, its ten-line client lifts a foot, and its TLS and
user/password set-up, run for real, lets only a device with credentials drive."""

from __future__ import annotations

import json
import re
import subprocess
import time

import pytest
import zenoh
from zenoh_harness import ENV, PYTHON, ROOT, Server, StateWatcher, free_port, modes_of, wait_until

from app.live.zenoh_config import check_listen_auth, open_session, zenoh_config
from app.live.zenoh_state import STATE_SCHEMA
from app.session.pointers import POINTER_SCHEMA

pytestmark = pytest.mark.serial  # a live server in realtime, a network: the realtime lane (scripts/test.sh)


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


def _file(name: str) -> str:
    """The JSON5 block of the page that starts with ``// NAME``."""
    (block,) = [b for b in _blocks("json5") if b.startswith(f"// {name}\n")]
    return block


def test_the_documented_configs_parse():
    for name in ("zenoh-server.json5", "zenoh-device.json5"):
        assert zenoh.Config.from_json5(_file(name)).get_json("transport/auth/usrpwd") != "null"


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


def test_the_documented_tls_and_user_password_set_up(tmp_path, monkeypatch):
    """docs/zenoh.md's certificates (openssl), files and commands, on loopback: a device without
    the password, or with a wrong one, gets nothing through; the device of the page drives."""
    (certs,) = [b for b in _blocks("sh") if b.startswith("HOST=")]
    made = subprocess.run(["bash", "-e", "-c", certs.replace("HOST=192.168.1.10", "HOST=127.0.0.1")], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)  # fmt: skip
    assert made.returncode == 0, made.stderr
    port = free_port()
    endpoint = f"tls/127.0.0.1:{port}"
    device_cfg = _file("zenoh-device.json5")
    files = {
        "zenoh-server.json5": _file("zenoh-server.json5").replace("tls/0.0.0.0:7447", endpoint),
        "zenoh-device.json5": device_cfg,
        "no-password.json5": '{transport: {link: {tls: {root_ca_certificate: "ca.crt"}}}}',
        "wrong-password.json5": device_cfg.replace("change-this-password", "guessed-password"),
    }
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)  # the files name each other relative to the folder, as the page says
    assert check_listen_auth(zenoh_config(["tls/0.0.0.0:7447"], config_file="zenoh-server.json5")) == []
    lines = [x for b in _blocks("sh") for x in b.splitlines()]
    (serve_line,) = [x for x in lines if x.startswith("biped-teleop serve --zenoh-config")]
    command = serve_line.split("#")[0].split()[1:]  # serve --zenoh-config zenoh-server.json5
    server = subprocess.Popen([PYTHON, "-m", "app.cli", *command, "--port", "0"], cwd=tmp_path, env=ENV,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    lift = str(ROOT / "recordings" / "lift_hold_right.mcap")

    def play(config: str, name: str, wait: str = "10") -> subprocess.CompletedProcess:
        args = ["play", lift, "--until", "3.0", "--connect", endpoint, "--zenoh-config", config, "--name", name]
        return subprocess.run([PYTHON, "-m", "app.cli", "device", *args, "--wait", wait], cwd=tmp_path, env=ENV,
                              capture_output=True, text=True, timeout=60)  # fmt: skip

    try:
        wait_until(lambda: "open http" in server.stdout.readline(), 60, "serve to start")
        states: list[dict] = []
        watcher = open_session(zenoh_config(connect=[endpoint], config_file="zenoh-device.json5", default_listen=[],
                                            mode="client"))  # fmt: skip
        sub = watcher.declare_subscriber("biped/state", lambda s: states.append(json.loads(s.payload.to_bytes())))
        wait_until(lambda: states, 15, "the state, to a session with the page's credentials")
        for config in ("no-password.json5", "wrong-password.json5"):
            r = play(config, "intruder", wait="2")
            assert r.returncode == 2 and "nothing answers" in r.stderr, (config, r.stderr)
        assert {m["mode"] for m in states} == {"D"} and "intruder" not in states[-1]["devices"]
        assert states[-1]["rejected"] == {}  # nothing got through to be refused
        t0 = len(states)
        r = play("zenoh-device.json5", "bench-b")
        assert r.returncode == 0, r.stderr
        assert modes_of(states[t0:])[:3] == ["D", "TL", "SL"], modes_of(states[t0:])
        assert states[-1]["pointers"]["right"]["source"] == "device:bench-b"
        sub.undeclare()
        watcher.close()
    finally:
        server.terminate()
        server.wait(30)
