"""Where a robot's model file and meshes are: the project's assets, or an installed package.

A description names its file either relative to ``assets/`` (the biped) or as a ROS
package URI, ``package://NAME/path``, shipped by an installed Python distribution (the G1
and the Talos: ``example-robot-data``). The URI is resolved through the distribution's own
list of files (``importlib.metadata``), so nothing is downloaded and no folder of a
particular environment is written anywhere.
"""

from __future__ import annotations

import functools
import importlib.metadata
import pathlib
import re

from app.errors import AppError
from app.paths import ASSETS

PACKAGE_URI = re.compile(r"package://([^/]+)/")


class RobotFileError(AppError):
    """A robot's model file or its meshes cannot be found."""


@functools.cache
def _package_folder(distribution: str, package: str, rest: str) -> pathlib.Path:
    try:
        dist = importlib.metadata.distribution(distribution)
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotFileError(
            f"the Python package {distribution!r} is not installed: run `make .venv/bin/biped-teleop` "
            "(it is a pinned dependency of the project)"
        ) from exc
    tail = f"{package}/{rest}"
    for f in dist.files or ():
        if f.as_posix().endswith(tail):
            path = pathlib.Path(str(dist.locate_file(f)))
            return path.parents[len(pathlib.PurePosixPath(rest).parts) - 1]
    raise RobotFileError(f"{distribution} {dist.version} has no file {tail}: check the description's model file")


def resolve_model_file(file: str, distribution: str | None) -> tuple[pathlib.Path, tuple[pathlib.Path, ...]]:
    """The model file's path and the folders its ``package://`` URIs resolve in.

    ``file``: a path relative to the project's ``assets/`` folder (``distribution`` None),
    or ``package://NAME/path`` inside the installed ``distribution``."""
    m = PACKAGE_URI.match(file)
    if m is None:
        if distribution is not None:
            raise RobotFileError(f"{file!r}: a file of the package {distribution!r} is written package://NAME/path")
        path = ASSETS / file
        if not path.is_file():
            raise RobotFileError(f"robot file {path} not found")
        return path, ()
    if distribution is None:
        raise RobotFileError(f"{file!r}: name the Python distribution that ships it (model.distribution)")
    package, rest = m.group(1), file[m.end() :]
    folder = _package_folder(distribution, package, rest)
    return folder / rest, (folder.parent,)


def resolve_uris(text: str, package_dirs: tuple[pathlib.Path, ...]) -> str:
    """``text`` (a URDF) with every ``package://NAME/`` replaced by the folder holding NAME."""

    def folder(m: re.Match[str]) -> str:
        for d in package_dirs:
            if (d / m.group(1)).is_dir():
                return f"{d / m.group(1)}/"
        raise RobotFileError(f"no folder for {m.group(0)} in {[str(d) for d in package_dirs]}")

    return PACKAGE_URI.sub(folder, text)
