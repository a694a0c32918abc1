"""Where the project's files are: in a checkout, its top-level ``assets/`` and
``recordings/``; in an installed wheel, the same files packaged as ``app/_assets`` and
``app/_tracks``. User recordings go to ``recordings/`` of the current directory."""

from __future__ import annotations

import pathlib

_HERE = pathlib.Path(__file__).resolve().parent
ROOT = _HERE.parent
_CHECKOUT = (ROOT / "pyproject.toml").is_file() and (ROOT / "assets" / "biped.xml").is_file()
ASSETS = ROOT / "assets" if _CHECKOUT else _HERE / "_assets"
ROBOT_XML = ASSETS / "biped.xml"
RECORDINGS = ROOT / "recordings" if _CHECKOUT else _HERE / "_tracks"  # the shipped pointer tracks


def user_recordings() -> pathlib.Path:
    """Where new recordings go by default: ``recordings/`` of the current directory."""
    return pathlib.Path.cwd() / "recordings"


def shipped_tracks(robot: str = "biped") -> pathlib.Path:
    """The folder of the tracks shipped for ``robot``: ``recordings/`` for the paper's biped,
    ``recordings/NAME/`` for the others."""
    return RECORDINGS if robot == "biped" else RECORDINGS / robot


def resolve_track(name: str | pathlib.Path, robot: str | None = None) -> pathlib.Path:
    """A track's path: ``name`` as given when it exists, else the track of that name shipped
    for ``robot`` (``walk_forward_6`` or ``walk_forward_6.mcap``; None: the biped), else
    ``name`` unchanged (the reader then says it is missing)."""
    path = pathlib.Path(name)
    if path.exists():
        return path
    shipped = shipped_tracks(robot or "biped") / (path.name if path.suffix == ".mcap" else f"{path.name}.mcap")
    return shipped if shipped.is_file() else path
