"""The ``PREFIX/state`` message: the robot's state as the live server publishes it (JSON)."""

from __future__ import annotations

import time

from app.session.pointers import SIDE_NAME

STATE_SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "State",
    "description": "The simulated robot, published on PREFIX/state at 50 Hz; world frame, metres, radians.",
    "type": "object",
    "$defs": {
        "xy": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "xyz": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "pointer": {
            "type": "object",
            "properties": {
                "source": {"type": "string", "description": '"browser" or "device:NAME": who drives this foot'},
                "position": {"oneOf": [{"$ref": "#/$defs/xyz"}, {"type": "null"}]},
                "yaw": {"type": ["number", "null"]},
                "age_s": {"type": ["number", "null"], "description": "since the last accepted sample [s]"},
                "stale": {"type": "boolean", "description": "no sample for 0.2 s: the last target holds"},
            },
        },
        "device": {
            "type": "object",
            "properties": {
                "alive": {"type": "boolean", "description": "its liveliness token is there"},
                "sides": {"type": "array", "items": {"enum": ["left", "right"]}, "description": "it has sent for"},
                "drives": {"type": "array", "items": {"enum": ["left", "right"]}, "description": "it drives now"},
                "last_sample_age_s": {"type": ["number", "null"], "description": "since its last sample arrived [s]"},
                "stale": {"type": "boolean", "description": "no sample from it for 0.2 s"},
                "accepted": {"type": "integer"},
                "refused": {"type": "integer"},
                "latency_s": {
                    "type": ["number", "null"],
                    "description": "arrival minus stamp of its newest sample [s]; null without stamps or a sane clock",
                },
                "clock_offset_s": {
                    "type": ["number", "null"],
                    "description": "the smallest arrival minus stamp of the last 5 s [s]: the clocks' offset plus "
                    "the fastest delivery",
                },
                "clock_sane": {
                    "type": ["boolean", "null"],
                    "description": "clock_offset_s within -0.05..1 s: its clock keeps this machine's time",
                },
                "rejected": {
                    "type": "object",
                    "additionalProperties": {"type": "integer"},
                    "description": "its refused (or clamped) samples by reason",
                },
            },
        },
    },
    "properties": {
        "t": {"type": "number", "description": "simulation time [s]"},
        "seq": {"type": "integer", "description": "counts the state messages of this server"},
        "stamp": {"type": "number", "description": "server's wall clock (Unix time) [s]"},
        "mode": {"enum": ["D", "TL", "TR", "SL", "SR"], "description": "the mode of Fig. 4"},
        "status": {"type": "string"},
        "fallen": {"type": "boolean"},
        "fall_reason": {"type": "string"},
        "paused": {"type": "boolean"},
        "zmp": {"$ref": "#/$defs/xy"},
        "zmp_ref": {"$ref": "#/$defs/xy"},
        "com": {"$ref": "#/$defs/xyz"},
        "feet": {
            "type": "object",
            "properties": {"left": {"$ref": "#/$defs/xyz"}, "right": {"$ref": "#/$defs/xyz"}},
            "description": "true sole centres",
        },
        "headings": {
            "type": "object",
            "properties": {"left": {"type": "number"}, "right": {"type": "number"}},
            "description": "true sole headings about z [rad]",
        },
        "targets": {
            "type": "object",
            "description": "pointers as the controller applied them (null before the first)",
            "properties": {"left": {"type": ["array", "null"]}, "right": {"type": ["array", "null"]}},
        },
        "pointers": {
            "type": "object",
            "properties": {"left": {"$ref": "#/$defs/pointer"}, "right": {"$ref": "#/$defs/pointer"}},
        },
        "joints": {"type": "object", "additionalProperties": {"type": "number"}, "description": "angles [rad]"},
        "realtime_factor": {"type": "number"},
        "steps": {"type": "integer", "description": "landings so far"},
        "landing_error_m": {
            "type": ["number", "null"],
            "description": "the last landing's horizontal distance from its pointer [m] (null before the first)",
        },
        "capture": {
            "type": ["object", "null"],
            "description": "the capture point (x, y) [m] (true COM), its signed distance to the support polygon "
            "margin_m [m] (negative: outside) and then the step that would catch the robot: side, position "
            "(x, y) [m], yaw [rad] (else null)",
        },
        "push_force": {"type": "array", "description": "the push acting on the base now, world frame [N]"},
        "swing_wait": {
            "enum": ["", "target", "heading"],
            "description": "what the lifted foot waits for in the air before it lands: its target (its pointer was "
            "lowered before the foot was over it), its heading, or nothing",
        },
        "rejected": {
            "type": "object",
            "additionalProperties": {"type": "integer"},
            "description": "running count of refused (or clamped) pointer samples by reason",
        },
        "devices": {
            "type": "object",
            "description": "the devices seen (a device gone stays 30 s), by name",
            "additionalProperties": {"$ref": "#/$defs/device"},
        },
    },
    "required": ["t", "mode", "fallen", "zmp", "zmp_ref", "com", "feet", "pointers", "joints", "realtime_factor"],
}


def _r(a, nd: int = 5) -> list[float]:
    return [round(float(v), nd) for v in a]


def _capture(c) -> dict | None:
    """The capture point, its margin to the support polygon and the catching step, if any."""
    if c is None:
        return None
    step = None if c.step is None else {"side": SIDE_NAME[c.step.side], "position": _r(c.step.position),
                                        "yaw": round(c.step.yaw, 5)}  # fmt: skip
    return {"point": _r(c.point), "margin_m": round(c.margin, 4), "step": step}


def state_message(
    snap, pointers: dict, rejected: dict, devices: dict, seq: int = 0, landing_error: float | None = None
) -> dict:
    """The ``PREFIX/state`` JSON object of one :class:`~app.live.runner.Snapshot`."""
    return {
        "t": round(snap.t, 4),
        "seq": seq,
        "stamp": round(time.time(), 4),
        "mode": snap.mode,
        "status": snap.status,
        "fallen": bool(snap.fell),
        "fall_reason": snap.fall_reason,
        "paused": bool(snap.paused),
        "zmp": _r(snap.zmp),
        "zmp_ref": _r(snap.zmp_ref),
        "com": _r(snap.com),
        "feet": {SIDE_NAME[s]: _r(p) for s, p in snap.feet.items()},
        "headings": {SIDE_NAME[s]: round(float(y), 5) for s, y in snap.feet_yaw.items()},
        "targets": {SIDE_NAME[s]: None if p is None else _r(p) for s, p in snap.targets.items()},
        "pointers": pointers,
        "joints": {k: round(float(v), 5) for k, v in snap.joints.items()},
        "realtime_factor": round(float(snap.realtime_factor), 3),
        "steps": int(snap.steps),
        "landing_error_m": None if landing_error is None else round(float(landing_error), 4),
        "capture": _capture(snap.capture),
        "push_force": [round(float(f), 3) for f in snap.push_force],
        "swing_wait": snap.swing_wait,
        "rejected": rejected,
        "devices": devices,
    }
