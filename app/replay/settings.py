"""A :class:`SessionConfig` as JSON and back, and ``--set KEY=VALUE`` changes to it.

Both work generically over the frozen dataclasses (``dataclasses.fields`` and their type
hints), so a field added to :class:`~controller.config.ControllerConfig` or
:class:`~controller.deviations.Deviations` is recorded, rebuilt and settable with no change
here. A key is a dotted path (``controller.dev.reach_clamp``), any unique tail of one
(``reach_clamp``, ``dev.reach_clamp``, ``rotator.enabled``) or one of the :data:`ALIASES`
(``body_rotator``, ``seed``, ``model_errors``, ``com_generator=preview_240``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from typing import Any

from app.errors import AppError
from app.session.loop import SessionConfig
from controller.model import ModelErrors


class SettingError(AppError, ValueError):
    """A ``--set`` key that does not exist or a value that does not fit its field."""


# ---------------------------------------------------------------------------- JSON round trip
def config_to_dict(cfg: Any) -> dict:
    """``dataclasses.asdict`` (tuples stay lists in JSON; ``from_dict`` turns them back)."""
    return dataclasses.asdict(cfg)


def config_to_json(cfg: SessionConfig) -> str:
    return json.dumps(config_to_dict(cfg), sort_keys=True)


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _strip_optional(tp: Any) -> tuple[Any, bool]:
    """(the type without ``None``, whether ``None`` is allowed)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        optional = len(args) < len(typing.get_args(tp))
        return (args[0] if len(args) == 1 else typing.Union[tuple(args)]), optional  # noqa: UP007
    return tp, False


def _convert(tp: Any, value: Any) -> Any:
    """A JSON value as the field type wants it: nested dataclasses rebuilt, lists to tuples."""
    inner, _ = _strip_optional(tp)
    if value is None:
        return None
    if dataclasses.is_dataclass(inner) and isinstance(value, dict):
        return from_dict(inner, value)
    if typing.get_origin(inner) is tuple and isinstance(value, list):
        return tuple(value)
    if inner is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def from_dict(cls: type, data: dict, notes: list[str] | None = None, prefix: str = "") -> Any:
    """Rebuild dataclass ``cls`` from ``asdict`` output. Keys this version does not know and
    fields the data lacks (they take their defaults) are listed in ``notes``."""
    hints = _hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in data.items():
        if key not in names:
            if notes is not None:
                notes.append(f"{prefix}{key} (recorded, unknown to this version: ignored)")
            continue
        inner, _ = _strip_optional(hints[key])
        if dataclasses.is_dataclass(inner) and isinstance(value, dict):
            kwargs[key] = from_dict(inner, value, notes, f"{prefix}{key}.")
        else:
            kwargs[key] = _convert(hints[key], value)
    if notes is not None:
        notes.extend(f"{prefix}{n} (not recorded: default used)" for n in sorted(names - set(data)))
    return cls(**kwargs)


def config_from_json(text: str, notes: list[str] | None = None) -> SessionConfig:
    return from_dict(SessionConfig, json.loads(text), notes)


# ---------------------------------------------------------------------------- --set
def leaf_paths(cls: type = SessionConfig, prefix: str = "") -> dict[str, Any]:
    """Every settable field as ``dotted.path -> type hint`` (nested dataclasses expanded)."""
    out: dict[str, Any] = {}
    hints = _hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        tp = hints[f.name]
        inner, _ = _strip_optional(tp)
        if dataclasses.is_dataclass(inner):
            out.update(leaf_paths(inner, f"{prefix}{f.name}."))
        else:
            out[f"{prefix}{f.name}"] = tp
    return out


ALIASES: dict[str, str] = {
    "body_rotator": "the body rotator on/off (controller.rotator.enabled)",
    "seed": "sensor-noise and model-error seed, as replay --seed (sim.seed and model_errors.seed)",
    "model_errors": "on/off: the controller's model errors (off: the exact model)",
    "com_generator": "com_shifter, preview or preview_N (preview control with N samples)",
    "terrain": "the terrain (sim.terrain)",
}

_TRUE = {"true", "on", "yes", "1"}
_FALSE = {"false", "off", "no", "0"}
_NONE = {"none", "null", "off"}


def parse_value(tp: Any, text: str, key: str) -> Any:
    """``text`` as a value of type hint ``tp``; a :class:`SettingError` says what fits."""
    inner, optional = _strip_optional(tp)
    low = text.strip().lower()
    if inner is bool:
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise SettingError(f"--set {key}={text}: expected true or false")
    if optional and low in _NONE:
        return None
    try:
        if inner is int:
            return int(text)
        if inner is float:
            v = float(text)
            if math.isnan(v):
                raise ValueError
            return v
        if typing.get_origin(inner) is tuple:
            items = [x for x in text.replace("(", "").replace(")", "").split(",") if x.strip()]
            args = typing.get_args(inner)
            elem = args[0] if args else float
            vals = tuple(elem(x) for x in items)
            if args and args[-1] is not Ellipsis and len(vals) != len(args):
                raise ValueError
            return vals
    except ValueError:
        what = {int: "an integer", float: "a number"}.get(inner, f"a comma-separated list ({inner})")
        extra = " or none" if optional else ""
        raise SettingError(f"--set {key}={text}: expected {what}{extra}") from None
    if inner is str:
        return text
    raise SettingError(f"--set {key}: fields of type {inner} cannot be set from the command line")


def _resolve(key: str, paths: dict[str, Any]) -> str:
    if key in paths:
        return key
    tail = [p for p in paths if p.endswith("." + key)]
    if len(tail) == 1:
        return tail[0]
    if len(tail) > 1:
        raise SettingError(f"--set {key}: ambiguous, say which: {', '.join(sorted(tail))}")
    raise SettingError(f"--set {key}: unknown key; valid keys: {', '.join(valid_keys())}")


def valid_keys() -> list[str]:
    """Aliases, then every field by its shortest unique name."""
    paths = leaf_paths()
    names = []
    for p in paths:
        parts = p.split(".")
        for k in range(1, len(parts) + 1):
            cand = ".".join(parts[-k:])
            if sum(q == cand or q.endswith("." + cand) for q in paths) == 1:
                names.append(cand)
                break
    return [*ALIASES, *sorted(set(names) - set(ALIASES))]


def _replace_path(obj: Any, parts: list[str], value: Any) -> Any:
    if len(parts) == 1:
        return dataclasses.replace(obj, **{parts[0]: value})
    child = getattr(obj, parts[0])
    return dataclasses.replace(obj, **{parts[0]: _replace_path(child, parts[1:], value)})


def apply_settings(cfg: SessionConfig, settings: list[str]) -> SessionConfig:
    """``cfg`` with each ``KEY=VALUE`` of ``settings`` applied in order."""
    paths = leaf_paths()
    for item in settings:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise SettingError(f"--set {item}: write KEY=VALUE, e.g. body_rotator=false or seed=3")
        if key == "body_rotator":
            cfg = _replace_path(cfg, ["controller", "rotator", "enabled"], parse_value(bool, text, key))
        elif key == "seed":
            seed = parse_value(int, text, key)
            cfg = _replace_path(_replace_path(cfg, ["sim", "seed"], seed), ["model_errors", "seed"], seed)
        elif key == "model_errors":
            on = parse_value(bool, text, key)
            me = cfg.model_errors
            me = dataclasses.replace(me, seed=cfg.sim.seed if me.seed is None else me.seed) if on else ModelErrors.off()
            cfg = dataclasses.replace(cfg, model_errors=me)
        elif key == "com_generator" and text.strip().startswith("preview_"):
            n = parse_value(int, text.strip().removeprefix("preview_"), key)
            cfg = _replace_path(cfg, ["controller", "com_generator"], "preview")
            cfg = _replace_path(cfg, ["controller", "preview_n"], n)
        else:
            path = _resolve(key, paths)
            cfg = _replace_path(cfg, path.split("."), parse_value(paths[path], text, key))
    return cfg
