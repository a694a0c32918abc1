"""The rules of the page's access (origins, hosts, tokens, roles), of its messages (what the
page offered) and of Zenoh beyond loopback, as pure functions: no server, no network."""

from __future__ import annotations

import math

import msgspec
import pytest
from websockets.datastructures import Headers

from app.live.access import DRIVE, TOKEN_ENV, WATCH, Access, AccessError, Tokens, parse_origin
from app.live.page_gate import PageGate
from app.live.page_messages import Offer, Page, check
from app.live.zenoh_config import ZenohError, beyond_loopback, check_listen_auth, zenoh_config

TOKEN = "a" * 16 + "-secret_TOKEN"
PORT = 8123


def decide(access: Access, path: str = "/", websocket: bool = True, **headers: str):
    h = Headers({"Host": f"127.0.0.1:{PORT}"})
    for k, v in headers.items():
        h[k.replace("_", "-")] = v
    if "Host" in headers:
        del h["Host"]
        h["Host"] = headers["Host"]
    return access.decide(path, h, websocket)


@pytest.fixture
def access() -> Access:
    return Access("127.0.0.1", PORT, Tokens(TOKEN))


# ---------------------------------------------------------------------------------------- origins and hosts
@pytest.mark.parametrize("origin", [f"http://127.0.0.1:{PORT}", f"http://localhost:{PORT}", f"http://[::1]:{PORT}"])
def test_localhost_and_127_0_0_1_are_one_origin(access, origin):
    assert decide(access, f"/?token={TOKEN}", Origin=origin).role == DRIVE
    assert decide(access, f"/?token={TOKEN}", Origin=origin, Host=f"localhost:{PORT}").role == DRIVE


@pytest.mark.parametrize(
    "origin",
    [
        "http://evil.example.com",
        f"http://127.0.0.2:{PORT}",  # another loopback address is another site
        f"http://127.0.0.1:{PORT + 1}",  # another port of this machine
        "null",  # a sandboxed iframe, a file:// page
        f"http://127.0.0.1:{PORT}/path",
    ],
)
def test_another_origin_is_refused_even_with_the_token(access, origin):
    v = decide(access, f"/?token={TOKEN}", Origin=origin)
    assert v.role is None and v.reason == "origin" and v.detail == origin


def test_allow_origin_names_another_origin_and_its_host():
    a = Access("127.0.0.1", PORT, Tokens(TOKEN), ("https://robot.lab.example",))
    assert decide(a, f"/?token={TOKEN}", Origin="https://robot.lab.example").role == DRIVE  # a proxy keeping our Host
    proxied = decide(a, f"/?token={TOKEN}", Origin="https://robot.lab.example", Host="robot.lab.example")
    assert proxied.role == DRIVE  # a proxy passing its own Host on
    assert decide(a, f"/?token={TOKEN}", Origin="https://other.lab.example").reason == "origin"
    with pytest.raises(AccessError, match="SCHEME://HOST"):
        Access("127.0.0.1", PORT, Tokens(TOKEN), ("robot.lab.example",))


def test_a_host_header_of_another_name_is_refused(access):
    # a DNS name rebound to 127.0.0.1: its page is "same-origin" to the browser, not to us
    v = decide(access, f"/?token={TOKEN}", Origin=f"http://rebound.example:{PORT}", Host=f"rebound.example:{PORT}")
    assert v.role is None and v.reason == "host"
    assert decide(access, f"/?token={TOKEN}", websocket=False, Host=f"rebound.example:{PORT}").reason == "host"


def test_a_server_on_every_interface_takes_any_host_but_its_own_origin_only():
    a = Access("0.0.0.0", PORT, Tokens(TOKEN))
    lan = f"192.168.1.10:{PORT}"
    assert decide(a, f"/?token={TOKEN}", Origin=f"http://{lan}", Host=lan).role == DRIVE
    assert decide(a, f"/?token={TOKEN}", Origin="http://evil.example.com", Host=lan).reason == "origin"
    assert decide(a, "/", Origin=f"http://{lan}", Host=lan).reason == "no token"


# ---------------------------------------------------------------------------------------- tokens and roles
def test_no_token_wrong_token_and_where_a_token_may_be(access):
    assert decide(access, "/").reason == "no token"
    assert decide(access, "/?token=" + "b" * 20).reason == "wrong token"
    assert decide(access, "/", Authorization=f"token {TOKEN}").role == DRIVE  # a program, as Jupyter takes it
    assert decide(access, "/", Cookie=f"other=1; biped-teleop-{PORT}={TOKEN}").role == DRIVE
    assert decide(access, "/", Cookie=f"biped-teleop-{PORT + 1}={TOKEN}").reason == "no token"  # another server's
    assert decide(access, f"/?token={TOKEN[:-1]}").reason == "wrong token"


def test_the_watch_token_and_path_only_watch(access):
    watch = access.tokens.watch
    assert watch and watch != TOKEN and Tokens(TOKEN).watch == watch  # derived: a fixed --token keeps its link
    assert decide(access, f"/?token={watch}").role == WATCH
    assert decide(access, f"/watch?token={TOKEN}").role == WATCH  # the watch page never drives
    assert decide(access, "/watch", Cookie=f"biped-teleop-{PORT}-watch={watch}").role == WATCH
    assert decide(access, "/", Cookie=f"biped-teleop-{PORT}-watch={watch}; biped-teleop-{PORT}={TOKEN}").role == DRIVE
    assert access.url(WATCH) == f"http://127.0.0.1:{PORT}/watch?token={watch}"


def test_a_page_loaded_with_its_token_sets_a_strict_http_only_cookie(access):
    v = decide(access, f"/?token={TOKEN}", websocket=False)
    assert v.role == DRIVE
    assert v.cookie == f"biped-teleop-{PORT}={TOKEN}; Path=/; HttpOnly; SameSite=Strict"
    w = decide(access, f"/watch?token={access.tokens.watch}", websocket=False)
    assert w.role == WATCH and w.cookie.startswith(f"biped-teleop-{PORT}-watch={access.tokens.watch};")
    assert decide(access, "/", websocket=False, Cookie=f"biped-teleop-{PORT}={TOKEN}").cookie is None


def test_token_options():
    assert Tokens.from_options(None, False, {TOKEN_ENV: TOKEN}).drive == TOKEN
    assert Tokens.from_options(TOKEN + "x", False, {TOKEN_ENV: TOKEN}).drive == TOKEN + "x"
    a, b = Tokens.from_options(None, False, {}), Tokens.from_options(None, False, {TOKEN_ENV: ""})
    assert a.drive != b.drive and len(a.drive) >= 32  # random each start
    assert Tokens.from_options(None, True, {}).drive is None
    with pytest.raises(AccessError, match="16 to 128"):
        Tokens("short")
    with pytest.raises(AccessError, match="16 to 128"):
        Tokens("x" * 16 + "&admin=1")
    with pytest.raises(AccessError, match="contradict"):
        Tokens.from_options(TOKEN, True, {})


def test_no_token_is_for_loopback_only():
    open_ = Access("127.0.0.1", PORT, Tokens(None))
    assert decide(open_, "/").role == DRIVE and decide(open_, "/watch").role == WATCH
    assert decide(open_, "/", Origin="http://evil.example.com").reason == "origin"  # the origin check stays
    with pytest.raises(AccessError, match="this machine only"):
        Access("0.0.0.0", PORT, Tokens(None))


def test_origins_parse_strictly():
    assert parse_origin("http://LOCALHOST:80") == ("http", "loopback", 80)
    assert parse_origin("https://robot.lab.example") == ("https", "robot.lab.example", 443)
    for bad in ("", "null", "file://", "javascript:alert(1)", "http://a b", "http://host:99999999"):
        assert parse_origin(bad) is None, bad


# ---------------------------------------------------------------------------------------- page messages
WIDGETS = {
    "pause": Offer("button"),
    "take": Offer("button", enabled=False),
    "rotator": Offer("checkbox"),
    "terrain": Offer("dropdown", options=("flat", "stairs")),
    "speed": Offer("slider", low=0.25, high=4.0),
}
PAGE = Page(lambda _cid, uuid: WIDGETS.get(uuid), lambda: {"/pointer/right"})


def gui(uuid: str, **updates) -> bytes:
    return msgspec.msgpack.encode({"type": "GuiUpdateMessage", "uuid": uuid, "updates": updates})


def reason(data: bytes, role: str = DRIVE, page: Page = PAGE) -> str | None:
    r = check(data, role, 0, page)
    return None if r is None else r.reason


def test_widget_values_pass_only_as_offered():
    assert reason(gui("pause", value=True)) is None
    assert reason(gui("terrain", value="stairs")) is None
    assert reason(gui("speed", value=2.5)) is None and reason(gui("speed", value=4)) is None
    assert reason(gui("terrain", value="../../etc/passwd")) == "not offered"
    assert reason(gui("terrain", value="/etc/passwd")) == "not offered"
    assert reason(gui("terrain", options=["x"], value="x")) == "not offered"  # a page sends values only
    assert reason(gui("take", value=True)) == "not offered"  # disabled (or hidden)
    assert reason(gui("nowhere", value=True)) == "not offered"
    assert reason(gui("speed", value=1000.0)) == "out of range"  # refused, not clamped
    assert reason(gui("speed", value=0.3)) is None  # off its steps, as its number field may send
    assert reason(gui("speed", value=0.2)) == "out of range"
    for bad in (math.nan, math.inf, "fast", True, None, [1.0]):
        assert reason(gui("speed", value=bad)) == "malformed", bad
    assert reason(gui("rotator", value="yes")) == "malformed"
    assert reason(gui("pause", value=False)) == "malformed"


def test_messages_of_other_kinds_shapes_and_sizes():
    drag = {"type": "TransformControlsUpdateMessage", "name": "/pointer/right", "owner": "",
            "position": [0.0, -0.16, 0.2], "wxyz": [1.0, 0.0, 0.0, 0.0]}  # fmt: skip
    assert reason(msgspec.msgpack.encode(drag)) is None
    assert reason(msgspec.msgpack.encode(drag), role=WATCH) == "watch-only"
    assert reason(gui("pause", value=True), role=WATCH) == "watch-only"
    assert reason(msgspec.msgpack.encode({**drag, "name": "/robot/torso"})) == "not offered"
    assert reason(msgspec.msgpack.encode({**drag, "position": [math.nan, 0, 0]})) == "malformed"
    assert reason(msgspec.msgpack.encode({**drag, "wxyz": [0.0, 0.0, 0.0, 0.0]})) == "malformed"
    assert reason(msgspec.msgpack.encode({**drag, "extra": 1})) == "malformed"
    for kind in ("FileTransferStartUpload", "RunJavascriptMessage", "ScenePointerMessage", "GuiButtonHoldMessage"):
        assert reason(msgspec.msgpack.encode({"type": kind})) == "not offered", kind
    assert reason(msgspec.msgpack.encode({"type": "ShareUrlRequest"})) == "not offered"
    sharing = Page(PAGE.widget, PAGE.gizmos, share=True)  # serve --share
    assert reason(msgspec.msgpack.encode({"type": "ShareUrlRequest"}), page=sharing) is None
    for junk in (b"", b"\xc1", msgspec.msgpack.encode([1, 2]), msgspec.msgpack.encode({"no": "type"})):
        assert reason(junk) == "malformed", junk
    assert check("text", DRIVE, 0, PAGE).reason == "malformed"
    assert reason(gui("pause", value="x" * 70_000)) == "too large"


# ---------------------------------------------------------------------------------------- Zenoh beyond loopback
def test_loopback_endpoints():
    for e in ("tcp/127.0.0.1:7447", "tcp/127.0.0.2:7447", "tcp/[::1]:7447", "tcp/localhost:7447",
              "unixsock-stream//tmp/zenoh.sock"):  # fmt: skip
        assert not beyond_loopback(e), e
    for e in ("tcp/0.0.0.0:7447", "tcp/[::]:7447", "tls/192.168.1.10:7447", "udp/10.0.0.1:7447", "tcp/robot:7447"):
        assert beyond_loopback(e), e


def test_zenoh_beyond_loopback_needs_authentication(tmp_path):
    with pytest.raises(ZenohError, match="with no authentication: give --zenoh-config") as exc:
        check_listen_auth(zenoh_config(["tcp/0.0.0.0:7447"]))
    assert "\n" not in str(exc.value) and "--zenoh-insecure" in str(exc.value)
    assert check_listen_auth(zenoh_config(["tcp/0.0.0.0:7447"]), insecure=True) == ["tcp/0.0.0.0:7447"]
    assert check_listen_auth(zenoh_config(["tcp/127.0.0.1:7447"])) == []
    users = tmp_path / "users.txt"
    users.write_text("device:s3cret\n")
    cfg = tmp_path / "auth.json5"
    cfg.write_text(f'{{transport: {{auth: {{usrpwd: {{dictionary_file: "{users}"}}}}}}}}')
    assert check_listen_auth(zenoh_config(["tcp/0.0.0.0:7447"], config_file=str(cfg))) == []
    users.unlink()
    with pytest.raises(ZenohError, match="cannot read the Zenoh user/password file"):
        check_listen_auth(zenoh_config(["tcp/0.0.0.0:7447"], config_file=str(cfg)))
    tls = tmp_path / "tls.json5"  # TLS alone encrypts, but lets anyone in
    tls.write_text('{transport: {link: {tls: {root_ca_certificate: "ca.crt", listen_certificate: "s.crt", '
                   'listen_private_key: "s.key"}}}}')  # fmt: skip
    with pytest.raises(ZenohError, match="TLS without client certificates"):
        check_listen_auth(zenoh_config(["tls/0.0.0.0:7447"], config_file=str(tls)))
    mtls = tmp_path / "mtls.json5"
    mtls.write_text(tls.read_text().replace('"s.key"', '"s.key", enable_mtls: true'))
    assert check_listen_auth(zenoh_config(["tls/0.0.0.0:7447"], config_file=str(mtls))) == []
    with pytest.raises(ZenohError):  # client certificates on TLS only: a plain TCP endpoint beside it is open
        check_listen_auth(zenoh_config(["tls/0.0.0.0:7447", "tcp/0.0.0.0:7448"], config_file=str(mtls)))


def test_a_public_share_url_lets_its_pages_in_only_with_share_and_the_token():
    url, host = "https://abc123.share.viser.studio", "abc123.share.viser.studio"
    for share in (False, True):
        gate = PageGate(Access("127.0.0.1", PORT, Tokens(TOKEN)), share=share)
        gate.allow_share(url)  # what viser's tunnel answered, once open
        ok = gate.websocket(f"/?token={TOKEN}", Headers({"Host": host, "Origin": url}))
        assert (ok is not None) == share
        assert gate.websocket("/", Headers({"Host": host, "Origin": url})) is None  # the token, still
