"""Zenoh sessions as this project opens them: endpoints, key prefix, configuration, errors.

By default a peer that listens on ``tcp/127.0.0.1:7447`` only (loopback), with multicast
scouting and gossip off: Zenoh's own defaults listen on every interface and advertise
themselves. Listening beyond this machine needs authentication in the configuration
(:func:`check_listen_auth`: user/password, or mutual TLS) unless the risk is accepted. Every
failure becomes a :class:`ZenohError` of one line that says what to change.
"""

from __future__ import annotations

import argparse
import json
import os
import re

import zenoh

from app.errors import AppError
from app.live.access import is_loopback

DEFAULT_LISTEN = "tcp/127.0.0.1:7447"
DEFAULT_PREFIX = "biped"
DEVICE_NAME = re.compile(r"[A-Za-z0-9_.-]{1,64}")
ANONYMOUS = "anonymous"  # the device name of samples without a (valid) attachment


def device_of(sample: zenoh.Sample) -> str:
    """The sender's device name: the sample's attachment when it is one (ASCII, ``DEVICE_NAME``),
    else ``ANONYMOUS``."""
    att = sample.attachment
    if att is None or len(att) > 64:
        return ANONYMOUS
    try:
        name = att.to_bytes().decode("ascii")
    except UnicodeDecodeError:
        return ANONYMOUS
    return name if DEVICE_NAME.fullmatch(name) else ANONYMOUS


_PREFIX = re.compile(r"[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*")
_ENDPOINT = re.compile(r"(?P<proto>[a-z0-9-]+)/(?P<addr>[^?#]+)(?P<rest>[?#].*)?")
_PORTED = ("tcp", "udp", "tls", "quic", "ws")
_LOCAL = ("unixsock-stream", "unixpipe")  # endpoints no other machine reaches
_ENCRYPTED = ("tls", "quic")
HOW_TO_AUTH = (
    "give {config} a file with user/password (transport/auth/usrpwd/dictionary_file) or mutual TLS "
    "(docs/zenoh.md), or pass {insecure} to accept that anyone who reaches it drives the robot"
)


class ZenohError(AppError):
    """Zenoh cannot start as asked: a bad endpoint, a port in use, an unreadable config."""


class ZenohUnreachable(ZenohError):
    """A client's endpoints do not answer (yet)."""


# ---------------------------------------------------------------------------------------- configuration
def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    """The server's Zenoh options."""
    g = parser.add_argument_group("Zenoh (pointer devices and state)")
    g.add_argument(
        "--zenoh-listen",
        metavar="ENDPOINT",
        action="append",
        default=None,
        help=f"where devices connect (repeatable; default {DEFAULT_LISTEN}, loopback only; "
        "tcp/0.0.0.0:7447 for other machines)",
    )
    g.add_argument(
        "--zenoh-connect",
        metavar="ENDPOINT",
        action="append",
        default=[],
        help="a Zenoh router or peer to connect to (repeatable), e.g. tcp/192.168.1.10:7447",
    )
    g.add_argument("--zenoh-prefix", metavar="PREFIX", default=DEFAULT_PREFIX, help="key prefix (default biped)")
    g.add_argument(
        "--zenoh-config",
        metavar="FILE.json5",
        default=None,
        help="a Zenoh config file (router mode, TLS, user/password...); the options above override it",
    )
    g.add_argument("--no-zenoh", action="store_true", help="no Zenoh session: browser only")
    g.add_argument(
        "--zenoh-insecure",
        action="store_true",
        help="listen beyond this machine without authentication: anyone who reaches it drives (logged at start)",
    )


def _zenoh_reason(exc: BaseException) -> str:
    """Zenoh's message without its source locations and wrapping."""
    text = str(exc)
    text = re.sub(r"\s*at /\S+\.rs:\d+\.?", "", text)
    text = re.sub(r'^Json5Err\(Message \{ msg: "(.*?)".*$', r"\1", text, flags=re.S)
    return " ".join(text.split())[:300]


def check_endpoint(endpoint: str, what: str = "endpoint") -> str:
    """``endpoint`` if it looks like ``proto/host:port``, else :class:`ZenohError`."""
    m = _ENDPOINT.fullmatch(endpoint or "")
    if m is None:
        raise ZenohError(f"bad Zenoh {what} {endpoint!r}: write it as PROTOCOL/HOST:PORT, e.g. {DEFAULT_LISTEN}")
    if m["proto"] in _PORTED:
        host, _, port = m["addr"].rpartition(":")
        if not host or not port.isdigit() or not 0 <= int(port) <= 65535:
            raise ZenohError(
                f"bad Zenoh {what} {endpoint!r}: {m['proto']} needs HOST:PORT, a port 0-65535 (e.g. {DEFAULT_LISTEN})"
            )
    return endpoint


def check_prefix(prefix: str) -> str:
    if not _PREFIX.fullmatch(prefix or ""):
        raise ZenohError(f"bad Zenoh prefix {prefix!r}: use letters, digits, '_', '-', '.' and '/' (e.g. biped)")
    return prefix


def zenoh_config(
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    config_file: str | None = None,
    default_listen: list[str] | None = None,
    mode: str = "peer",
) -> zenoh.Config:
    """A Zenoh config: ``config_file`` (JSON5) if given, then the endpoints given here.

    What neither sets gets the safe defaults: ``mode`` (peer), listening on ``default_listen``
    (``[DEFAULT_LISTEN]``; ``[]`` for a device that only connects), multicast scouting
    and gossip off. Raises :class:`ZenohError` for an unreadable file or a bad endpoint.
    """
    default_listen = [DEFAULT_LISTEN] if default_listen is None else default_listen
    stock = zenoh.Config()
    if config_file is not None:
        if not os.path.isfile(config_file) or not os.access(config_file, os.R_OK):
            raise ZenohError(f"cannot read the Zenoh config {config_file}: no such readable file")
        try:
            cfg = zenoh.Config.from_file(config_file)
        except zenoh.ZError as exc:
            raise ZenohError(f"the Zenoh config {config_file} is not valid: {_zenoh_reason(exc)}") from None
    else:
        cfg = zenoh.Config()

    def unset(key: str) -> bool:
        return cfg.get_json(key) == stock.get_json(key)

    try:
        if unset("mode"):
            cfg.insert_json5("mode", json.dumps(mode))
        for key in ("scouting/multicast/enabled", "scouting/gossip/enabled"):
            if unset(key):
                cfg.insert_json5(key, "false")
        if listen:
            cfg.insert_json5("listen/endpoints", json.dumps([check_endpoint(e, "listen endpoint") for e in listen]))
        elif unset("listen/endpoints"):
            cfg.insert_json5("listen/endpoints", json.dumps(default_listen))
        if connect:
            cfg.insert_json5("connect/endpoints", json.dumps([check_endpoint(e, "connect endpoint") for e in connect]))
    except zenoh.ZError as exc:
        raise ZenohError(f"bad Zenoh endpoint: {_zenoh_reason(exc)}") from None
    return cfg


def open_session(cfg: zenoh.Config) -> zenoh.Session:
    """``zenoh.open`` with one clear line for what goes wrong (a port in use, an address not here)."""
    try:
        return zenoh.open(cfg)
    except zenoh.ZError as exc:
        reason = _zenoh_reason(exc)
        m = re.search(r"bound to (\S+?):? \[.*?(Address already in use|Cannot assign requested address)", reason)
        if m and m[2] == "Address already in use":
            raise ZenohError(
                f"Zenoh cannot listen on {m[1]}: the port is in use (another server?); "
                "choose another with --zenoh-listen, or --no-zenoh"
            ) from None
        if m:
            raise ZenohError(f"Zenoh cannot listen on {m[1]}: no such address on this machine") from None
        m = re.search(r"Unable to connect to any of \[(.*)\]", reason)
        if m:
            where = ", ".join(re.findall(r"Single\(([^)]*)\)", m[1])) or m[1]
            raise ZenohUnreachable(f"nothing answers at {where}: is the server (or router) running there?") from None
        raise ZenohError(f"Zenoh cannot start: {reason}") from None


# ---------------------------------------------------------------------------------------- authentication
def _json(cfg: zenoh.Config, key: str):
    try:
        return json.loads(cfg.get_json(key))
    except (zenoh.ZError, ValueError):
        return None


def _endpoints(cfg: zenoh.Config, key: str) -> list[str]:
    value = _json(cfg, key)
    if isinstance(value, dict):  # one list per mode
        value = [e for v in value.values() for e in (v or [])]
    return [e for e in value or [] if isinstance(e, str)]


def beyond_loopback(endpoint: str) -> bool:
    """Whether another machine can reach ``endpoint`` (anything but a loopback address or a local socket)."""
    m = _ENDPOINT.fullmatch(endpoint)
    if m is None:
        return True
    if m["proto"] in _LOCAL:
        return False
    host = m["addr"].rpartition(":")[0] if m["proto"] in _PORTED else m["addr"]
    return not is_loopback(host)


def listen_auth(cfg: zenoh.Config) -> str | None:
    """How ``cfg`` authenticates who connects to its listen endpoints: "user/password" (a
    ``transport/auth/usrpwd/dictionary_file`` of user:password lines), "mutual TLS" (every
    endpoint beyond loopback on TLS with client certificates), or None."""
    dictionary = _json(cfg, "transport/auth/usrpwd/dictionary_file")
    if isinstance(dictionary, str) and dictionary:
        if not os.path.isfile(dictionary) or not os.access(dictionary, os.R_OK):
            raise ZenohError(f"cannot read the Zenoh user/password file {dictionary} (in transport/auth/usrpwd)")
        return "user/password"
    tls = _json(cfg, "transport/link/tls") or {}
    remote = [e for e in _endpoints(cfg, "listen/endpoints") if beyond_loopback(e)]
    certified = all(tls.get(k) for k in ("root_ca_certificate", "listen_certificate", "listen_private_key"))
    if tls.get("enable_mtls") and certified and all(e.split("/", 1)[0] in _ENCRYPTED for e in remote):
        return "mutual TLS"
    return None


def check_listen_auth(
    cfg: zenoh.Config, insecure: bool = False, flags: tuple[str, str] = ("--zenoh-config", "--zenoh-insecure")
) -> list[str]:
    """The listen endpoints of ``cfg`` beyond this machine that nobody authenticates (to warn
    about at every start when ``insecure``); :class:`ZenohError` if there are any and not
    ``insecure`` (its message names the command's ``flags``: its config and insecure options)."""
    remote = [e for e in _endpoints(cfg, "listen/endpoints") if beyond_loopback(e)]
    if not remote or listen_auth(cfg) is not None:
        return []
    if insecure:
        return remote
    tls = " (TLS without client certificates encrypts, but lets anyone in)" if any(
        e.split("/", 1)[0] in _ENCRYPTED for e in remote
    ) else ""  # fmt: skip
    raise ZenohError(f"Zenoh would listen on {', '.join(remote)} (beyond this machine) with no authentication{tls}: "
                     + HOW_TO_AUTH.format(config=flags[0], insecure=flags[1]))  # fmt: skip
