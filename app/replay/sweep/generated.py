"""Tracks a spec generates with a function of :mod:`app.tracks.generator`::

    [[generated]]
    generator = "pointer_held_and_brought_back"
    args = { side = "l" }                        # the same for every track
    [generated.grid]                             # one track per combination (in this order)
    target = { product = [[-1.0, 1.0], [0.0], [0.5, 1.0]] }   # every (x, y, z) of these
    side = ["l", "r"]

    [generated.random]                           # or: count draws of random.Random(seed)
    count = 120
    seed = 7
    target = { uniform = [[-2.0, 2.0], [-2.0, 2.0], [-1.0, 2.0]] }   # drawn in this order
    side = { choice = ["l", "r"] }

Each track is named by its call (``pointer_held_and_brought_back(target=(12.0, 100.0, 0.0),
side='l')``, drawn numbers rounded to 0.1 mm first) and written to the sweep's ``tracks/``
folder, so ``biped-teleop replay`` replays it as it is. ``terrain`` names its terrain.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import os
import pathlib
import random
from typing import Any

from app.replay.sweep.run import code_version
from app.replay.sweep.spec import SpecError
from app.tracks import generator as gen
from app.tracks.format import write_track

KEYS = {"generator", "args", "grid", "random", "terrain"}


def generators() -> dict[str, Any]:
    """The public functions of :mod:`app.tracks.generator` that return a track builder."""
    return {
        name: fn
        for name, fn in vars(gen).items()
        if inspect.isfunction(fn) and not name.startswith("_") and fn.__module__ == gen.__name__
        and "TrackBuilder" in str(inspect.signature(fn).return_annotation)
        and not any("TrackBuilder" in str(a.annotation) for a in inspect.signature(fn).parameters.values())
    }  # fmt: skip


def _tuples(v: Any) -> Any:
    """TOML lists as tuples (the generator's coordinates are tuples)."""
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def _axis(key: str, raw: Any, where: str) -> list:
    if isinstance(raw, dict) and set(raw) == {"product"} and isinstance(raw["product"], list):
        return [tuple(p) for p in itertools.product(*raw["product"])]
    if isinstance(raw, list) and raw:
        return [_tuples(v) for v in raw]
    raise SpecError(f"{where}: grid.{key}: a list of values, or {{ product = [[...], [...]] }}")


def _draw(r: random.Random, key: str, raw: Any, where: str) -> Any:
    if isinstance(raw, dict) and set(raw) == {"uniform"}:
        return tuple(round(r.uniform(lo, hi), 4) for lo, hi in raw["uniform"])
    if isinstance(raw, dict) and set(raw) == {"choice"} and raw["choice"]:
        return _tuples(r.choice(raw["choice"]))
    raise SpecError(f"{where}: random.{key}: {{ uniform = [[lo, hi], ...] }} or {{ choice = [...] }}")


def _arg_sets(entry: dict, where: str) -> list[dict]:
    fixed = {k: _tuples(v) for k, v in entry.get("args", {}).items()}
    sets = [fixed]
    grid = entry.get("grid")
    if grid:
        axes = {k: _axis(k, v, where) for k, v in grid.items()}
        sets = [{**fixed, **dict(zip(axes, combo, strict=True))} for combo in itertools.product(*axes.values())]
    rand = entry.get("random")
    if rand:
        count, seed = rand.get("count"), rand.get("seed", 0)
        if not isinstance(count, int) or count < 1 or not isinstance(seed, int):
            raise SpecError(f"{where}: random needs count = N (a positive integer) and seed = N")
        r = random.Random(seed)
        draws = {k: v for k, v in rand.items() if k not in ("count", "seed")}
        sets = [{**s, **{k: _draw(r, k, v, where) for k, v in draws.items()}} for _ in range(count) for s in sets]
    return sets


def track_name(generator: str, args: dict) -> str:
    """The call that makes the track, as Python writes it."""
    return f"{generator}({', '.join(f'{k}={v!r}' for k, v in args.items())})"


def generate(
    entries: tuple[dict, ...], folder: pathlib.Path, spec_path: pathlib.Path, robot: str = "biped"
) -> list[tuple[str, pathlib.Path]]:
    """(name, file) of every generated track for ``robot``, written to ``folder`` unless it is
    there already. A generator that takes a ``stance`` gets the robot's (its soles and size,
    :class:`app.tracks.generator.Stance`); the track then says which robot it is for."""
    from app.robots.sizes import robot_dimensions, size_scale
    from app.tracks.builder import PAPER, Stance

    known = generators()
    stance = PAPER if robot == "biped" else Stance(robot_dimensions(robot).stance_width / 2, size_scale(robot))
    out = []
    for i, entry in enumerate(entries):
        where = f"sweep spec {spec_path}: generated {i + 1}"
        unknown = sorted(set(entry) - KEYS)
        if unknown:
            raise SpecError(f"{where}: unknown key {', '.join(unknown)}; valid keys: {', '.join(sorted(KEYS))}")
        name = entry.get("generator")
        if name not in known:
            raise SpecError(
                f"{where}: generator {name!r}: choose a function of app.tracks.generator: {', '.join(known)}"
            )
        fn, terrain = known[name], str(entry.get("terrain", "flat"))
        for args in _arg_sets(entry, where):
            call = track_name(name, args)
            # named by what makes it: the call, the terrain and the code that writes it
            digest = hashlib.sha256(f"{call} {terrain} {robot} {code_version()}".encode()).hexdigest()[:16]
            path = folder / f"{name}-{digest}.mcap"
            sized = "stance" in inspect.signature(fn).parameters and "stance" not in args
            kwargs = {**args, "stance": stance} if sized else args
            try:
                inspect.signature(fn).bind(**kwargs)
                if not path.is_file():
                    tmp = path.with_suffix(f".{os.getpid()}.tmp")
                    meta = {"generator": f"app.tracks.generator {call}", "terrain": terrain}
                    if robot != "biped":
                        meta["robot"] = robot
                    write_track(tmp, fn(**kwargs).samples, meta)
                    tmp.replace(path)
            except (TypeError, ValueError, KeyError) as exc:
                raise SpecError(f"{where}: {call}: {exc} (arguments: {inspect.signature(fn)})") from None
            out.append((call, path))
    return out
