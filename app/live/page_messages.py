"""Every message a page sends, checked against what the page offered, before viser sees it.

A viser page sends a few kinds of message (msgpack dicts with a ``"type"``); viser itself
trusts them: it sets any property a message names (a dropdown's options, a button's
``disabled``), casts values with the widget's type and runs the callbacks. Here a message
passes only when it is one the page can send and says what the page offered:

- a camera pose: finite numbers, a sane image size;
- a widget value (``GuiUpdateMessage``): only ``value``, for a widget the page shows and
  enables, of its kind: a button's ``True``, a checkbox's bool, one of a dropdown's options,
  a slider's finite number inside its range (refused, never clamped);
- a gizmo drag: a gizmo the page has, finite pose;
- the share-URL request, only when ``serve --share`` allows it.

A watch-only page sends camera poses and nothing else. :func:`check` returns None for a
message that passes, else a :class:`Refusal` (a fixed ``reason`` to count, a ``detail`` to log,
the widget whose value the page changed).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import msgspec

from app.live.access import WATCH

MAX_BYTES = 64 * 1024  # a camera, widget or gizmo message is well under 1 kB
MAX_IMAGE_SIDE = 16384  # [px]
MAX_COORDINATE = 1e4  # [m] of a camera or gizmo pose
CAMERA = "ViewerCameraMessage"
GUI = "GuiUpdateMessage"
DRAG = ("TransformControlsUpdateMessage", "TransformControlsDragStartMessage", "TransformControlsDragEndMessage")
SHARE = ("ShareUrlRequest", "ShareUrlDisconnect")
_CAMERA_FIELDS = {"type", "wxyz", "position", "fov", "near", "far", "image_height", "image_width", "look_at",
                  "up_direction"}  # fmt: skip


@dataclass(frozen=True)
class Offer:
    """What the page offers of one widget: its ``kind`` ("button", "checkbox", "dropdown",
    "slider", "number"; anything else is not offered), whether it is shown and enabled, its
    options or its range."""

    kind: str
    enabled: bool = True
    options: tuple = ()
    low: float = -math.inf
    high: float = math.inf


@dataclass(frozen=True)
class Page:
    """What the page offers, asked while a message is checked: ``widget(client_id, uuid)``
    (None: no such widget for that page) and ``gizmos()`` (the names of its gizmos)."""

    widget: Callable[[int | None, str], Offer | None]
    gizmos: Callable[[], set[str]]
    share: bool = False


@dataclass(frozen=True)
class Refusal:
    reason: str  # "malformed", "too large", "watch-only", "not offered", "out of range", "too many messages"
    detail: str
    widget: str | None = None  # the uuid of a widget the page changed (its value is put back on that page)


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _vector(v: object, n: int, bound: float = MAX_COORDINATE) -> bool:
    return isinstance(v, list | tuple) and len(v) == n and all(_number(x) and abs(x) <= bound for x in v)


def check(data: bytes | str, role: str, client_id: int | None, page: Page) -> Refusal | None:
    """None when the raw websocket message ``data`` of a page with ``role`` passes."""
    if not isinstance(data, bytes):
        return Refusal("malformed", "a text frame (a page sends binary msgpack)")
    if len(data) > MAX_BYTES:
        return Refusal("too large", f"a message of {len(data)} bytes")
    try:
        msg = msgspec.msgpack.decode(data)
    except (msgspec.DecodeError, ValueError, TypeError):
        return Refusal("malformed", "not msgpack")
    if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
        return Refusal("malformed", "not a message (a dict with a type)")
    kind = msg["type"][:60]
    if kind == GUI:
        refusal = Refusal("watch-only", f"a watch-only page sent {kind}") if role == WATCH else None
        refusal = refusal or _widget_value(msg, client_id, page)
        uuid = msg.get("uuid")
        return None if refusal is None else dataclasses.replace(refusal, widget=uuid if isinstance(uuid, str) else None)
    if role == WATCH and kind != CAMERA:
        return Refusal("watch-only", f"a watch-only page sent {kind}")
    if kind == CAMERA:
        return _camera(msg)
    if kind in DRAG:
        return _drag(msg, kind, page)
    if kind in SHARE and page.share:
        return None if set(msg) == {"type"} else Refusal("malformed", f"{kind} with fields")
    if kind in SHARE:
        return Refusal("not offered", "a public share URL (start serve with --share to allow it)")
    return Refusal("not offered", f"{kind}: the page offers no such thing")


def _camera(msg: dict) -> Refusal | None:
    if set(msg) != _CAMERA_FIELDS:
        return Refusal("malformed", "a camera message with other fields")
    if not all(_vector(msg[k], n) for k, n in (("wxyz", 4), ("position", 3), ("look_at", 3), ("up_direction", 3))):
        return Refusal("malformed", "a camera pose that is not finite numbers")
    if not all(_number(msg[k]) and msg[k] > 0 for k in ("fov", "near", "far")) or msg["fov"] >= math.pi:
        return Refusal("malformed", "a camera with a bad field of view or clip distance")
    sides = (msg["image_height"], msg["image_width"])
    if not all(isinstance(s, int) and not isinstance(s, bool) and 0 < s <= MAX_IMAGE_SIDE for s in sides):
        return Refusal("malformed", "a camera image size that is not 1 to 16384 pixels")
    return None


def _widget_value(msg: dict, client_id: int | None, page: Page) -> Refusal | None:
    uuid, updates = msg.get("uuid"), msg.get("updates")
    if set(msg) != {"type", "uuid", "updates"} or not isinstance(uuid, str) or not isinstance(updates, dict):
        return Refusal("malformed", "a widget message of another shape")
    if set(updates) != {"value"}:
        return Refusal("not offered", f"a change of {sorted(map(str, updates))[:4]} (a page sends only values)")
    offer = page.widget(client_id, uuid[:64])
    if offer is None:
        return Refusal("not offered", "a widget the page does not have")
    if not offer.enabled:
        return Refusal("not offered", "a hidden or disabled widget")
    return _value(offer, updates["value"])


def _value(offer: Offer, v: object) -> Refusal | None:
    if offer.kind == "button":
        return None if v is True else Refusal("malformed", "a button press that is not true")
    if offer.kind == "checkbox":
        return None if isinstance(v, bool) else Refusal("malformed", "a checkbox value that is not true or false")
    if offer.kind == "dropdown":
        if isinstance(v, str) and v in offer.options:
            return None
        return Refusal("not offered", f"a choice outside the listed ones: {str(v)[:80]!r}")
    if offer.kind in ("slider", "number"):
        if not _number(v):
            return Refusal("malformed", f"a number that is not a finite number: {str(v)[:40]!r}")
        if not offer.low - 1e-9 <= v <= offer.high + 1e-9:
            return Refusal("out of range", f"{v!r} outside {offer.low:g}..{offer.high:g}")
        return None  # (off its steps is fine: the page's number field takes any value in range)
    return Refusal("not offered", f"a value for a {offer.kind} (the page offers none)")


def _drag(msg: dict, kind: str, page: Page) -> Refusal | None:
    fields = {"type", "name", "owner", "wxyz", "position"} if kind == DRAG[0] else {"type", "name", "owner"}
    if not set(msg) <= fields or not {"type", "name"} <= set(msg) or not isinstance(msg.get("owner", ""), str):
        return Refusal("malformed", f"a {kind} of another shape")
    if msg["name"] not in page.gizmos():
        return Refusal("not offered", "a gizmo the page does not have")
    if kind == DRAG[0]:
        if not (_vector(msg.get("position"), 3) and _vector(msg.get("wxyz"), 4, bound=1.01)):
            return Refusal("malformed", "a gizmo pose that is not finite numbers")
        if not 0.5 < math.sqrt(sum(x * x for x in msg["wxyz"])) < 1.5:
            return Refusal("malformed", "a gizmo orientation that is not a rotation")
    return None
