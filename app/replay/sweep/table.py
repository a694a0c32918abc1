"""The table of a sweep: one row per run, to Parquet (typed, lists as lists) and CSV (lists
as JSON text)."""

from __future__ import annotations

import csv
import json
import pathlib

import pyarrow as pa
import pyarrow.parquet as pq

_LIST = pa.list_(pa.float64())
# column -> type, in the table's order
COLUMNS: dict[str, pa.DataType] = {
    "configuration": pa.string(),
    "config_key": pa.string(),
    "preset": pa.string(),
    "settings": pa.string(),  # the --set list, space-separated
    "track": pa.string(),
    "seed": pa.int64(),  # null: the file's own
    "robot": pa.string(),
    "fell": pa.bool_(),
    "fall_time_s": pa.float64(),
    "fall_reason": pa.string(),
    "steps": pa.int64(),  # touchdowns (e_SDL/e_SDR)
    "final_mode": pa.string(),  # D: both feet down at the end
    "time_to_lift_s": _LIST,  # e_DTL/e_DTR to e_TS, per step
    "landing_error_m": _LIST,  # landed sole vs pointer, per step
    "landing_yaw_error_rad": _LIST,
    "min_zmp_margin_m": pa.float64(),  # load-cell ZMP inside the true support polygon (null: never measured)
    "max_zmp_error_single_support_m": pa.float64(),  # |r - r_ref| in single support
    "heading_rad": pa.float64(),  # the torso's heading at the end
    "swing_obstacle_contacts": pa.int64(),
    "sole_riser_contacts": pa.int64(),
    "rejected_messages": pa.int64(),
    "duration_s": pa.float64(),  # simulated
    "final_state_sha256": pa.string(),  # = replay's final_state_sha256
    "wall_s": pa.float64(),
    "cpu_s": pa.float64(),  # CPU time of the run: its wall time on an otherwise idle core
    "host": pa.string(),
    "error": pa.string(),  # null: the run ended; else what it raised
    "run_key": pa.string(),
    "track_sha256": pa.string(),
    "track_file": pa.string(),
    "robot_sha256": pa.string(),
    "code_version": pa.string(),
    "command": pa.string(),  # the replay command that gives the same final state
}
SCHEMA = pa.schema(list(COLUMNS.items()))


def write_parquet(rows: list[dict], path: pathlib.Path) -> None:
    table = pa.Table.from_pylist([{c: r.get(c) for c in COLUMNS} for r in rows], schema=SCHEMA)
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)


def write_csv(rows: list[dict], path: pathlib.Path) -> None:
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([json.dumps(v) if isinstance(v, list) else ("" if v is None else v) for v in
                        (r.get(c) for c in COLUMNS)])  # fmt: skip
    tmp.replace(path)


def read_parquet(path: pathlib.Path) -> list[dict]:
    return pq.read_table(path).to_pylist()
