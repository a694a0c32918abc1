"""Who may open the page and its websocket: its own origin, with the token in the URL.

As Jupyter does: ``serve`` makes a random token at start (or takes ``--token`` or
``$BIPED_TELEOP_TOKEN``) and prints the URL with it (``/?token=...``). The first page load
with the token sets a cookie (``HttpOnly; SameSite=Strict``), which the page's websocket
then carries: another site's page never gets it, and a page without it gets a short page
saying to open the URL ``serve`` printed. A second token, derived from the first, is the
watch-only link (``/watch?token=...``): its holder sees everything and never drives.

A websocket is accepted only from the page's own origin: the ``Origin`` a browser sends must
name the host and port the request came to (``localhost``, ``127.0.0.1`` and ``::1`` count as
one), or be one given with ``--allow-origin``; a client that sends no ``Origin`` is not a
browser page and still needs the token. The ``Host`` header must be one of the server's own
names (a page of a rebound DNS name gets nothing). Everything here is pure: it decides,
:mod:`app.live.page_gate` counts and answers.
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import re
import secrets
import urllib.parse
from dataclasses import dataclass, field

from app.errors import AppError

TOKEN_ENV = "BIPED_TELEOP_TOKEN"
DRIVE, WATCH = "drive", "watch"  # a page that may drive (when the control lock gives it control), one that only watches
WATCH_PATH = "/watch"  # the watch-only page (its websocket is at the same path)
LOOPBACK = "loopback"  # localhost, 127.0.0.1 and ::1 as one host
_LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")
_WILDCARD = ("0.0.0.0", "::", "")
_TOKEN = re.compile(r"[A-Za-z0-9_-]{16,128}")
_ORIGIN = re.compile(r"(https?)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+)(?::(\d{1,5}))?/?")
_HOST = re.compile(r"(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+)(?::(\d{1,5}))?")
_DEFAULT_PORT = {"http": 80, "https": 443}
SECURITY_HEADERS = {
    "X-Frame-Options": "DENY",  # no other site frames the page (clickjacking)
    "Content-Security-Policy": "frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",  # the token in the URL never leaves in a Referer
    "X-Content-Type-Options": "nosniff",
    "Cache-Control": "no-store",
}
REFUSED_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>biped-teleop: open the link serve printed</title></head>
<body style="font-family: sans-serif; max-width: 40em; margin: 4em auto">
<h1>This page needs its link</h1>
<p>Open the URL that <code>biped-teleop serve</code> printed when it started, with its
<code>?token=</code>. To watch without driving, open the watch-only link the operator's page shows.</p>
<p>({reason}.)</p>
</body></html>
"""


REASONS = {  # the refusal page's words for each reason
    "no token": "The link has no token",
    "wrong token": "The token is not this server's: a new one comes with every start",
    "host": "The page was asked for by a name the server does not answer to: open it by the address serve "
    "printed, or start serve with --allow-origin SCHEME://NAME:PORT",
    "origin": "A page of another site asked for it",
}


class AccessError(AppError):
    """A token or an origin option that cannot be used; the message says how to write it."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is this machine only."""
    host = host.strip("[]").lower()
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def is_watch_path(path: str) -> bool:
    """Whether ``path`` (its query aside) is the watch-only page or under it."""
    page = path.partition("?")[0].rstrip("/")
    return page == WATCH_PATH or page.startswith(WATCH_PATH + "/")


def _same_host(host: str) -> str:
    host = host.strip("[]").lower()
    return LOOPBACK if host in _LOOPBACK_NAMES else host


def parse_origin(text: str) -> tuple[str, str, int] | None:
    """``(scheme, host, port)`` of an origin such as ``http://127.0.0.1:8080`` (``localhost``,
    ``127.0.0.1`` and ``::1`` become :data:`LOOPBACK`); None for anything else (``null``, a path)."""
    m = _ORIGIN.fullmatch(text or "")
    if m is None:
        return None
    return m[1], _same_host(m[2]), int(m[3]) if m[3] else _DEFAULT_PORT[m[1]]


def parse_host(text: str) -> tuple[str, int | None] | None:
    """``(host, port)`` of a ``Host`` header (port None when it names none); None when malformed."""
    m = _HOST.fullmatch(text or "")
    return None if m is None else (_same_host(m[1]), int(m[2]) if m[2] else None)


@dataclass(frozen=True)
class Tokens:
    """The page's tokens: ``drive`` opens the page that may drive, :attr:`watch` (derived from
    it) the watch-only page. ``drive`` None: no token at all (``--no-token``, loopback only)."""

    drive: str | None

    def __post_init__(self) -> None:
        if self.drive is not None and not _TOKEN.fullmatch(self.drive):
            raise AccessError(
                "a token is 16 to 128 characters of A-Z a-z 0-9 - _ (make one with: "
                "python -c 'import secrets; print(secrets.token_urlsafe(24))')"
            )

    @classmethod
    def random(cls) -> Tokens:
        return cls(secrets.token_urlsafe(24))

    @classmethod
    def from_options(cls, token: str | None, no_token: bool, environ: dict[str, str]) -> Tokens:
        """``--no-token``, else ``--token``, else ``$BIPED_TELEOP_TOKEN``, else a random token."""
        if no_token:
            if token is not None:
                raise AccessError("--token and --no-token contradict each other: pass one")
            return cls(None)
        token = token if token is not None else environ.get(TOKEN_ENV) or None
        return cls(token) if token is not None else cls.random()

    @property
    def watch(self) -> str | None:
        if self.drive is None:
            return None
        return hmac.new(self.drive.encode(), b"biped-teleop watch-only", hashlib.sha256).hexdigest()[:32]

    def role(self, token: str) -> str | None:
        """:data:`DRIVE` or :data:`WATCH` for one of the tokens, else None (compared in constant time)."""
        if self.drive is not None and hmac.compare_digest(token.encode(), self.drive.encode()):
            return DRIVE
        if self.watch is not None and hmac.compare_digest(token.encode(), self.watch.encode()):
            return WATCH
        return None


@dataclass(frozen=True)
class Verdict:
    """What :meth:`Access.decide` says of one request: a ``role``, or None and a ``reason``
    (one of a few fixed words, for counting) with the ``detail`` that caused it (for the log)."""

    role: str | None
    reason: str = ""
    detail: str = ""
    origin: str | None = None  # the page's origin as its browser names it, when it sent one
    cookie: str | None = None  # a Set-Cookie value for a page loaded with its token in the URL


def refused(reason: str, detail: str = "") -> Verdict:
    return Verdict(None, reason, detail[:200])


@dataclass(frozen=True)
class Access:
    """The rules of one server bound to ``host``:``port``."""

    host: str
    port: int
    tokens: Tokens = field(default_factory=Tokens.random)
    allow_origins: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for origin in self.allow_origins:
            if parse_origin(origin) is None:
                raise AccessError(
                    f"--allow-origin {origin!r}: write an origin as SCHEME://HOST[:PORT], e.g. https://robot.lab.example"
                )
        if self.tokens.drive is None and not is_loopback(self.host):
            raise AccessError(f"--no-token is for a server on this machine only: not with --host {self.host}")

    # ------------------------------------------------------------------ links
    def base(self) -> str:
        host = "127.0.0.1" if self.host in _WILDCARD else self.host
        return f"http://{f'[{host}]' if ':' in host else host}:{self.port}"

    def url(self, role: str = DRIVE, base: str | None = None) -> str:
        """The page's link for ``role``, on ``base`` (default: this server's own address)."""
        token = self.tokens.drive if role == DRIVE else self.tokens.watch
        path = "/" if role == DRIVE else WATCH_PATH
        return (base or self.base()) + path + (f"?token={token}" if token else "")

    def cookie_name(self, role: str) -> str:
        """Cookies ignore ports: the name carries it, so two servers on one host keep theirs."""
        return f"biped-teleop-{self.port}" + ("" if role == DRIVE else "-watch")

    # ------------------------------------------------------------------ the decision
    def decide(self, path: str, headers, websocket: bool) -> Verdict:
        """The verdict on a request for ``path`` with ``headers`` (``get(name)``, ``get_all(name)``)."""
        host = parse_host(headers.get("Host", ""))
        if host is None or not self._own_host(host):
            return refused("host", headers.get("Host", "(none)"))
        origin_text = headers.get("Origin")
        if origin_text is not None and not self._own_origin(origin_text, host):
            return refused("origin", origin_text)
        role, query_role, query_token = self._best_token(path, headers)
        if role is None:
            presented = "token=" in path or self._cookies(headers) or headers.get("Authorization")
            return refused("wrong token" if presented else "no token", origin_text or f"Host {headers.get('Host')}")
        if is_watch_path(path):
            role = WATCH  # the watch-only page watches, whatever token it carries
        cookie = None
        if not websocket and query_role is not None:
            cookie = f"{self.cookie_name(query_role)}={query_token}; Path=/; HttpOnly; SameSite=Strict"
        return Verdict(role, origin=origin_text, cookie=cookie)

    def _own_host(self, host: tuple[str, int | None]) -> bool:
        name, port = host
        if self.host in _WILDCARD:
            return True  # every name of this machine; the token and the origin check guard it
        for scheme, oh, op in filter(None, map(parse_origin, self.allow_origins)):
            if name == oh and (port == op or (port is None and op == _DEFAULT_PORT[scheme])):
                return True
        return name == _same_host(self.host) and port == self.port

    def _own_origin(self, text: str, host: tuple[str, int | None]) -> bool:
        origin = parse_origin(text)
        if origin is None:
            return False
        if origin in {parse_origin(o) for o in self.allow_origins}:
            return True
        scheme, name, port = origin
        return (name, port) == (host[0], host[1] if host[1] is not None else _DEFAULT_PORT[scheme])

    def _cookies(self, headers) -> dict[str, str]:
        jar: dict[str, str] = {}
        for line in headers.get_all("Cookie"):
            for part in line.split(";"):
                name, _, value = part.strip().partition("=")
                jar.setdefault(name, value)
        return {r: jar[self.cookie_name(r)] for r in (DRIVE, WATCH) if self.cookie_name(r) in jar}

    def _best_token(self, path: str, headers) -> tuple[str | None, str | None, str | None]:
        """(the best role of the tokens presented, the role and value of the URL's token)."""
        if self.tokens.drive is None:
            return DRIVE, None, None
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(path).query).get("token", [])
        query_token = query[0] if query else None
        auth = headers.get("Authorization", "")
        scheme, _, value = auth.partition(" ")
        presented = [*query[:1], *([value.strip()] if scheme.lower() in ("token", "bearer") else [])]
        presented += list(self._cookies(headers).values())
        roles = {self.tokens.role(t) for t in presented}
        best = DRIVE if DRIVE in roles else WATCH if WATCH in roles else None
        query_role = self.tokens.role(query_token) if query_token is not None else None
        return best, query_role, query_token if query_role is not None else None
