"""The checks between the web server and the app: every request, every page message.

:class:`PageGate` gives each HTTP request and websocket handshake the verdict of
:class:`~app.live.access.Access`; a refused one gets a short 403 page, is counted by reason
and logged once per origin and reason, and never reaches the app (nor the control lock).
Each message of an accepted websocket passes only within the page's budget (150 a second;
a page sends at most about 75: its camera at 50 Hz, a drag at 20 Hz) and when
:func:`~app.live.page_messages.check` finds it is one the page offered; the others are
dropped before viser decodes them, and counted. A page over its budget is not read from for
a second (:meth:`PageGate.backoff`): its flood waits in TCP, on its side, and costs the server
next to nothing.
The gate knows no viser: :mod:`app.live.viser_hook` puts it in front of the server.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from app.live.access import REASONS, REFUSED_PAGE, SECURITY_HEADERS, WATCH, Access, is_watch_path, parse_origin
from app.live.page_messages import Page, Refusal, check

log = logging.getLogger("biped.page")
RATE = 150.0  # messages a page may send per second, on average (a page sends at most about 75)
BURST = 300.0  # and at once
PENALTY_S = 1.0  # a page over its budget is not read from for this long [s]
MAX_LOGGED = 50  # distinct (reason, detail) pairs logged of each kind of refusal; beyond, only counted


@dataclass
class Refusals:
    """Refused requests and messages, counted by reason; each (what, reason, detail) is logged
    once, at most :data:`MAX_LOGGED` of each ``what`` (a crafted stream varies its details)."""

    say: Callable[[str], None] = log.warning
    counts: Counter = field(default_factory=Counter)
    _logged: set = field(default_factory=set)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, what: str, reason: str, detail: str) -> None:
        detail = detail[:200].encode("unicode_escape").decode()  # nothing a page sent breaks a log line
        with self._lock:
            self.counts[reason] += 1
            logged = sum(1 for k in self._logged if k[0] == what)
            if (what, reason, detail) in self._logged or logged > MAX_LOGGED:
                return
            self._logged.add((what, reason, detail))
        more = " (further refusals of this kind are only counted)" if logged == MAX_LOGGED else ""
        self.say(f"refused {what} ({reason}): {detail}{more}")

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def by_reason(self) -> dict[str, int]:
        with self._lock:
            return dict(self.counts)


@dataclass
class Connection:
    """One accepted websocket: its role, the origin its page named, its message budget."""

    role: str
    origin: str | None
    budget: float = BURST
    last: float = field(default_factory=time.monotonic)
    received: int = 0  # messages read from it
    client_id: int | None = None  # viser's id of it, once known


@dataclass(frozen=True)
class Answer:
    """What to answer an HTTP request: ``serve`` the page at ``path`` with ``headers``
    added, or (``serve`` False) ``status`` with ``body``."""

    serve: bool
    path: str = "/"
    status: int = 200
    headers: dict[str, str] = field(default_factory=dict)
    body: bytes = b""


class PageGate:
    """The verdicts of ``access`` on requests, and the page's messages checked against ``page``
    (what it offers; set by whoever serves the page, before the first message). ``share``:
    a page may ask for a public share URL (``serve --share``)."""

    def __init__(self, access: Access, share: bool = False, clock: Callable[[], float] = time.monotonic) -> None:
        self.access, self.share, self.clock = access, share, clock
        self.refusals = Refusals()
        self.page: Page | None = None

    # ------------------------------------------------------------------ requests
    def http(self, path: str, headers) -> Answer:
        """The answer to a plain HTTP request (the page and whatever it loads)."""
        verdict = self.access.decide(path, headers, websocket=False)
        if verdict.role is None:
            self.refusals.add("the page", verdict.reason, verdict.detail)
            body = REFUSED_PAGE.format(reason=REASONS.get(verdict.reason, verdict.reason)).encode()
            return Answer(False, status=403, headers={**SECURITY_HEADERS, "Content-Type": "text/html; charset=utf-8"},
                          body=body)  # fmt: skip
        headers = dict(SECURITY_HEADERS)
        if verdict.cookie is not None:
            headers["Set-Cookie"] = verdict.cookie
        return Answer(True, path="/" if is_watch_path(path) else path, headers=headers)  # one page, two links

    def websocket(self, path: str, headers) -> Connection | None:
        """The accepted connection of a websocket handshake, or None (refused, counted)."""
        verdict = self.access.decide(path, headers, websocket=True)
        if verdict.role is None:
            self.refusals.add("a websocket", verdict.reason, verdict.detail)
            return None
        return Connection(verdict.role, verdict.origin, last=self.clock())

    # ------------------------------------------------------------------ messages
    def refuse(self, conn: Connection, data: bytes | str) -> Refusal | None:
        """None when a message of ``conn`` goes on to viser; else why not (counted, logged once)."""
        now = self.clock()
        conn.received += 1
        conn.budget = min(BURST, conn.budget + (now - conn.last) * RATE)
        conn.last = now
        if conn.budget < 1.0:  # over its budget: nothing more is read from it for PENALTY_S
            conn.budget = min(conn.budget, -PENALTY_S * RATE)
            refusal = Refusal("too many messages", f"more than {RATE:g} a second from one page")
        elif self.page is None:
            refusal = Refusal("not offered", "a message before the page was built")
        else:
            conn.budget -= 1.0
            refusal = check(data, conn.role, conn.client_id, self.page)
        if refusal is not None:
            self.refusals.add("a page message", refusal.reason, refusal.detail)
        return refusal

    def backoff(self, conn: Connection) -> float:
        """How long to read nothing more from ``conn`` [s]: until its budget holds a message again.
        Meanwhile TCP holds what it sends (websockets stops reading the socket)."""
        return max(0.0, (1.0 - conn.budget) / RATE)

    def allow_share(self, url: str) -> None:
        """Let in the pages of a public share URL viser opened (``serve --share``); they still
        need the token, so the link to give out is logged."""
        origin = url.rstrip("/")
        if self.share and parse_origin(origin) is not None:
            self.access = dataclasses.replace(self.access, allow_origins=(*self.access.allow_origins, origin))
            log.warning("public share link (anyone with it drives): %s", self.access.url(base=origin))

    def watch_link(self, conn: Connection | None) -> str:
        """The watch-only link as the page of ``conn`` names this server (its origin)."""
        base = conn.origin if conn is not None and conn.origin and parse_origin(conn.origin) else None
        return self.access.url(WATCH, base=base.rstrip("/") if base else None)
