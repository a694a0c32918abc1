"""The direct dependencies of pyproject.toml (and its test extra) without their version bounds,
one per line, for ``uv pip install --override`` (``make test-latest``); with ``--compare
uv.lock``, which of them the environment has at another version than the lock pins."""

from __future__ import annotations

import argparse
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def direct_dependencies() -> list[str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = project["dependencies"] + [r for extra in project["optional-dependencies"].values() for r in extra]
    return sorted({re.match(r"[A-Za-z0-9._-]+", r).group(0).lower() for r in reqs})


def locked_versions(lock: Path) -> dict[str, str]:
    packages = tomllib.loads(lock.read_text())["package"]
    return {p["name"]: p["version"] for p in packages if "version" in p}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--compare", type=Path, metavar="UV_LOCK", help="print the versions that differ from this lock")
    args = ap.parse_args()
    names = direct_dependencies()
    if args.compare is None:
        print("\n".join(names))
        return 0
    locked = locked_versions(args.compare)
    newer = []
    for name in names:
        here = metadata.version(name)
        if locked.get(name) != here:
            newer.append(f"{name} {locked.get(name, '-')} -> {here}")
    print("test-latest: newer than uv.lock: " + (", ".join(newer) if newer else "nothing (the lock is current)"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
