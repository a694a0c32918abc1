"""Finished runs by run key: one JSON line per row, appended and synced as each run ends.

A sweep stopped anywhere (Ctrl-C, a lost worker, a killed client) leaves every finished row
on disk; at worst a half-written last line, which :meth:`RunCache.load` skips. A row whose
run failed for the cluster's sake (a worker lost too often) is not kept: the next sweep
runs it again. Rows that raised in the run itself are kept: the same inputs raise again.
"""

from __future__ import annotations

import json
import math
import os
import pathlib


def _finite(value):
    """JSON has no NaN or infinity: those become None (a margin never measured)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


class RunCache:
    """The rows of finished runs of one output folder, by run key."""

    def __init__(self, path: pathlib.Path) -> None:
        self.path = pathlib.Path(path)
        self.rows: dict[str, dict] = {}
        self.skipped_lines = 0
        self.load()

    def load(self) -> None:
        if not self.path.is_file():
            return
        with self.path.open(encoding="utf-8", errors="replace") as f:
            for line in f:
                try:
                    row = json.loads(line)
                    self.rows.setdefault(row["run_key"], row)
                except (json.JSONDecodeError, KeyError, TypeError):
                    self.skipped_lines += 1  # a line cut by a stop mid-write

    def __contains__(self, key: str) -> bool:
        return key in self.rows

    def add(self, row: dict) -> None:
        """Keep ``row`` on disk before anything else happens (flushed and synced)."""
        if row["run_key"] in self.rows:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = json.dumps({k: _finite(v) for k, v in row.items()}, allow_nan=False) + "\n"
        with self.path.open("a", encoding="utf-8") as f:
            if f.tell() > 0 and not self._ends_with_newline():
                f.write("\n")  # a line cut by an earlier stop stays alone
            f.write(line)
            f.flush()
            os.fsync(f.fileno())
        self.rows[row["run_key"]] = row

    def _ends_with_newline(self) -> bool:
        with self.path.open("rb") as f:
            f.seek(-1, os.SEEK_END)
            return f.read(1) == b"\n"
