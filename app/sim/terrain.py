"""Terrains as data: a list of boxes added to the world of the robot's MJCF file.

``flat`` is the bare floor; ``scenario1`` is the paper's course of Fig. 7: two blocks, a
low one and a high one behind it, 9 cm in front of the left toe and reaching 1 cm into the
right foot's lane, so that "the right foot was moved right-forward and the left foot was lifted
high to avoid the obstacles" (Sec. V-B). ``stairs``: three steps of 8 cm, each 0.35 m deep,
up to a landing 0.24 m high and 0.35 m deep, and three down the other side, 1 m wide; the
first riser is 5 cm in front of the toes of the standing robot (x = 0.20 m).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

from app.errors import UnknownChoiceError


@dataclass(frozen=True)
class Block:
    """An axis-aligned box on the floor: centre x, y [m], half sizes [m], colour."""

    name: str
    x: float
    y: float
    half: tuple[float, float, float]
    rgba: tuple[float, float, float, float] = (0.6, 0.25, 0.2, 1.0)


STAIR_RISE, STAIR_DEPTH, STAIR_START = 0.08, 0.35, 0.20  # [m]


def _stairs() -> tuple[Block, ...]:
    """Boxes standing on the floor: treads at 0.08, 0.16, the landing at 0.24, then 0.16, 0.08."""
    levels = (1, 2, 3, 2, 1)
    out = []
    for i, k in enumerate(levels):
        h = k * STAIR_RISE
        shade = 0.45 + 0.1 * k
        out.append(
            Block(
                f"stair_{i}",
                STAIR_START + (i + 0.5) * STAIR_DEPTH,
                0.0,
                (STAIR_DEPTH / 2, 0.5, h / 2),
                (shade, shade, 0.5, 1.0),
            )
        )
    return tuple(out)


TERRAINS: dict[str, tuple[Block, ...]] = {
    "flat": (),
    "scenario1": (
        Block("block_low", 0.2475, 0.15, (0.0075, 0.20, 0.02), (0.55, 0.22, 0.18, 1.0)),
        Block("block_high", 0.2625, 0.15, (0.0075, 0.20, 0.04), (0.95, 0.55, 0.15, 1.0)),
    ),
    "stairs": _stairs(),
}


def scaled(block: Block, scale: float) -> Block:
    """``block`` for a robot ``scale`` times the paper's: every length times ``scale``."""
    if scale == 1.0:
        return block
    half = tuple(h * scale for h in block.half)
    return Block(block.name, block.x * scale, block.y * scale, half, block.rgba)  # type: ignore[arg-type]


def add_terrain(spec: mujoco.MjSpec, name: str, scale: float = 1.0) -> tuple[Block, ...]:
    """Add the blocks of terrain ``name`` to ``spec``'s world, every length times ``scale``
    (the robot's size against the paper's, :func:`app.robots.sizes.size_scale`: the stairs of
    a smaller robot are lower and shallower); returns them."""
    if name not in TERRAINS:
        raise UnknownChoiceError(f"unknown terrain {name!r}: choose one of {sorted(TERRAINS)}")
    blocks = tuple(scaled(b, scale) for b in TERRAINS[name])
    for b in blocks:
        spec.worldbody.add_geom(
            name=b.name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(b.half),
            pos=[b.x, b.y, b.half[2]],
            rgba=list(b.rgba),
            contype=1,
            conaffinity=2,
        )
    return blocks
