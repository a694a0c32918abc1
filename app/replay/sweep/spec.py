"""A sweep spec (TOML): which tracks, which configurations, which seeds and robots.

::

    tracks = ["walk_forward_6", "my_recordings/*.mcap"]   # shipped names, paths, globs
    seeds = [0, 1, 2]                                    # or "0-99"; absent: each file's own
    robots = ["biped"]

    [[configuration]]                                    # absent: one, "default"
    name = "no rotator"
    config = "paper"                                     # optional: replay --config
    set = { body_rotator = false }                       # replay --set KEY=VALUE

    [grid]                                               # every combination, on each configuration
    com_generator = ["com_shifter", "preview_240"]

Generated tracks (``[[generated]]``) are in :mod:`.generated`; ``[summary]`` in
:mod:`.summary`. Paths and globs are relative to the spec file. Every key is checked: a typo
is an error that names the valid keys, and every ``--set`` is tried before anything runs.
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import itertools
import json
import pathlib
import tomllib
from typing import Any

from app.errors import AppError
from app.paths import ROOT, resolve_track
from app.replay.settings import SettingError, apply_settings
from app.session.loop import SessionConfig

_HERE = pathlib.Path(__file__).resolve().parent
SPECS = ROOT / "specs" if (ROOT / "specs").is_dir() else _HERE.parent.parent / "_specs"  # the shipped specs
PRESETS = ("default", "paper")  # replay --config
TOP_KEYS = {"name", "tracks", "generated", "seeds", "robots", "configuration", "grid", "summary"}


class SpecError(AppError, ValueError):
    """A sweep spec that cannot be run; the message says which key and what fits."""


def robot_files() -> dict[str, tuple[pathlib.Path, ...]]:
    """The robots a run can name (``app.robots.available_robots()``), and the files each is
    built from (their hashes are in the run key): its description (``assets/robots/NAME.toml``)
    and its model file (a URDF's meshes come with the pinned package that ships it)."""
    from app.robots import available_robots, load_robot

    out = {}
    for name in available_robots():
        desc = load_robot(name)
        out[name] = (desc.source, desc.robot.model_file)
    return out


@dataclasses.dataclass(frozen=True)
class Configuration:
    """One controller configuration: a ``replay --config`` preset (None: the file's own, the
    default for a plain track) and ``replay --set`` changes, in order."""

    name: str
    preset: str | None = None
    settings: tuple[str, ...] = ()

    @property
    def key(self) -> str:
        """12 hex digits of sha256 over the preset and the settings as written."""
        text = json.dumps({"config": self.preset, "set": list(self.settings)})
        return hashlib.sha256(text.encode()).hexdigest()[:12]


@dataclasses.dataclass(frozen=True)
class Spec:
    path: pathlib.Path
    name: str
    tracks: tuple[str, ...]
    generated: tuple[dict, ...]
    seeds: tuple[int | None, ...]
    robots: tuple[str, ...]
    configurations: tuple[Configuration, ...]
    summary: dict


def find_spec(name: str | pathlib.Path) -> pathlib.Path:
    """``name`` when it is a file, else the shipped spec of that name (``ablation``)."""
    path = pathlib.Path(name)
    if path.is_file():
        return path
    shipped = SPECS / (path.name if path.suffix == ".toml" else f"{path.name}.toml")
    if shipped.is_file():
        return shipped
    known = ", ".join(sorted(p.stem for p in SPECS.glob("*.toml")))
    raise SpecError(f"sweep spec {name} not found: pass a .toml file or one of the shipped specs ({known})")


def _check_keys(table: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise SpecError(f"{where}: unknown key {', '.join(unknown)}; valid keys: {', '.join(sorted(allowed))}")


def _text(value: Any) -> str:
    """A TOML value as ``--set`` text: true/false, numbers as Python writes them (inf too)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return ",".join(_text(v) for v in value)
    return str(value)


def _settings(raw: Any, where: str) -> tuple[str, ...]:
    """``set`` as a table ``{key = value}`` or a list of ``"KEY=VALUE"`` strings."""
    if isinstance(raw, dict):
        return tuple(f"{k}={_text(v)}" for k, v in raw.items())
    if isinstance(raw, list) and all(isinstance(s, str) for s in raw):
        return tuple(s.strip() for s in raw)
    raise SpecError(f'{where}: set is a table (set = {{ body_rotator = false }}) or a list of "KEY=VALUE" strings')


def _configurations(data: dict, where: str) -> tuple[Configuration, ...]:
    base = data.get("configuration", [{"name": "default"}])
    if not isinstance(base, list) or not base:
        raise SpecError(f"{where}: [[configuration]] is a list of tables, each with a name")
    configs = []
    for i, c in enumerate(base):
        w = f"{where}: configuration {i + 1}"
        if not isinstance(c, dict) or not isinstance(c.get("name"), str):
            raise SpecError(f'{w}: give it a name (name = "...")')
        _check_keys(c, {"name", "config", "set"}, f"{w} ({c['name']})")
        preset = c.get("config")
        if preset is not None and preset not in PRESETS:
            raise SpecError(f"{w} ({c['name']}): config = {preset!r}: choose one of {', '.join(PRESETS)}")
        configs.append(Configuration(c["name"], preset, _settings(c.get("set", []), f"{w} ({c['name']})")))
    grid = data.get("grid", {})
    if not isinstance(grid, dict) or any(not isinstance(v, list) or not v for v in grid.values()):
        raise SpecError(f"{where}: [grid] maps each --set key to a list of values (body_rotator = [true, false])")
    if grid:
        combos = [tuple(f"{k}={_text(v)}" for k, v in zip(grid, values, strict=True))
                  for values in itertools.product(*grid.values())]  # fmt: skip
        lone = len(configs) == 1 and configs[0] == Configuration("default")
        configs = [
            Configuration(", ".join(combo) if lone else f"{c.name}, {', '.join(combo)}", c.preset, c.settings + combo)
            for c in configs
            for combo in combos
        ]
    names = [c.name for c in configs]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise SpecError(f"{where}: configuration names must differ: {', '.join(dup)}")
    for c in configs:
        for axis in ("seed", "robot"):  # axes of their own
            if any(s.partition("=")[0].strip() == axis for s in c.settings):
                raise SpecError(f"{where}: configuration {c.name!r} sets {axis}: give {axis}s = [...] instead")
        try:  # every key and value checked before anything runs
            apply_settings(SessionConfig(), list(c.settings))
        except SettingError as exc:
            raise SpecError(f"{where}: configuration {c.name!r}: {exc}") from None
    return tuple(configs)


def _seeds(raw: Any, where: str) -> tuple[int | None, ...]:
    if raw is None:
        return (None,)  # each file's own: a recording's recorded seed, a track's 0
    if isinstance(raw, str) and raw.count("-") == 1:
        first, last = raw.split("-")
        if first.strip().isdigit() and last.strip().isdigit() and int(first) <= int(last):
            return tuple(range(int(first), int(last) + 1))
    if isinstance(raw, list) and raw and all(isinstance(s, int) and not isinstance(s, bool) for s in raw):
        if len(set(raw)) != len(raw):
            raise SpecError(f"{where}: seeds repeat: {raw}")
        return tuple(raw)
    raise SpecError(f'{where}: seeds = [0, 1, 2] or "0-99" (absent: each file\'s own seed)')


def _robots(raw: Any, where: str) -> tuple[str, ...]:
    robots = ["biped"] if raw is None else raw
    if not isinstance(robots, list) or not robots or not all(isinstance(r, str) for r in robots):
        raise SpecError(f'{where}: robots = ["biped"]')
    known = robot_files()
    for r in robots:
        if r not in known:
            raise SpecError(f"{where}: robot {r!r} is not available; this version runs {', '.join(known)}")
    return tuple(robots)


def load_spec(path: str | pathlib.Path) -> Spec:
    """Read and check a spec file (:class:`SpecError` with the key and what fits)."""
    path = find_spec(path)
    where = f"sweep spec {path}"
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SpecError(f"{where}: not readable TOML ({exc})") from None
    _check_keys(data, TOP_KEYS, where)
    tracks = data.get("tracks", [])
    if not isinstance(tracks, list) or not all(isinstance(t, str) for t in tracks):
        raise SpecError(f'{where}: tracks = ["walk_forward_6", "recordings/*.mcap"] (names, paths or globs)')
    generated = data.get("generated", [])
    if not isinstance(generated, list) or not all(isinstance(g, dict) for g in generated):
        raise SpecError(f"{where}: [[generated]] is a list of tables (see specs/pointer_box.toml)")
    if not tracks and not generated:
        raise SpecError(f"{where}: name some tracks (tracks = [...]) or [[generated]] ones")
    summary = data.get("summary", {})
    if not isinstance(summary, dict):
        raise SpecError(f"{where}: [summary] is a table")
    from app.replay.sweep.summary import check_summary_options

    check_summary_options(summary, where)
    return Spec(
        path=path,
        name=str(data.get("name", path.stem)),
        tracks=tuple(tracks),
        generated=tuple(generated),
        seeds=_seeds(data.get("seeds"), where),
        robots=_robots(data.get("robots"), where),
        configurations=_configurations(data, where),
        summary=summary,
    )


def _has_magic(pattern: str) -> bool:
    return any(c in pattern for c in "*?[")


def track_files(spec: Spec, robot: str = "biped") -> list[tuple[str, pathlib.Path]]:
    """(name, path) of every named track: a track shipped for ``robot`` by name, a path or a
    glob (relative to the spec file). Named by file stem; two files of one stem by their path
    instead."""
    base = spec.path.parent
    found: list[pathlib.Path] = []
    for pattern in spec.tracks:
        if _has_magic(pattern):
            full = pattern if pathlib.Path(pattern).is_absolute() else str(base / pattern)
            matches = sorted(pathlib.Path(p) for p in glob.glob(full, recursive=True) if p.endswith(".mcap"))
            if not matches:
                raise SpecError(
                    f"sweep spec {spec.path}: tracks: {pattern!r} matches no .mcap file (relative to {base})"
                )
            found += matches
            continue
        path = pathlib.Path(pattern)
        path = path if path.is_absolute() or not (base / path).exists() else base / path
        path = resolve_track(path if path.exists() else pattern, robot)
        if not path.is_file():
            raise SpecError(
                f"sweep spec {spec.path}: track {pattern!r} not found (neither a file relative to {base} "
                "nor a shipped track: see recordings/)"
            )
        found.append(path)
    unique = list(dict.fromkeys(p.resolve() for p in found))
    stems = [p.stem for p in unique]
    return [(p.stem if stems.count(p.stem) == 1 else str(p), p) for p in unique]
