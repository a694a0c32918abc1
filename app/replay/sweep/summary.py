"""The Markdown summary of a sweep: one line per group (by configuration unless the spec's
``[summary]`` says otherwise), the columns of the README's ablation table, and which runs fell::

    [summary]
    by = ["configuration"]                       # or any of configuration, track, seed, robot
    landing_error_excludes = ["careless_out_of_reach"]   # tracks that land short by design
    heading_track = "turn_in_place_90"           # a column: this track's mean final heading
                                                 # (or a list of tracks: a column each)
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from app.replay.sweep.spec import SpecError

GROUP_COLUMNS = ("configuration", "track", "seed", "robot")
OPTIONS = {"by", "landing_error_excludes", "heading_track"}


def check_summary_options(options: dict, where: str) -> None:
    unknown = sorted(set(options) - OPTIONS)
    if unknown:
        raise SpecError(
            f"{where}: [summary]: unknown key {', '.join(unknown)}; valid keys: {', '.join(sorted(OPTIONS))}"
        )
    by = options.get("by", ["configuration"])
    if not isinstance(by, list) or not by or not set(by) <= set(GROUP_COLUMNS):
        raise SpecError(f"{where}: [summary] by: a list of {', '.join(GROUP_COLUMNS)}")
    excludes = options.get("landing_error_excludes", [])
    if not isinstance(excludes, list) or not all(isinstance(t, str) for t in excludes):
        raise SpecError(f"{where}: [summary] landing_error_excludes: a list of track names")
    tracks = options.get("heading_track", "")
    if not isinstance(tracks, str) and not (isinstance(tracks, list) and all(isinstance(t, str) for t in tracks)):
        raise SpecError(f"{where}: [summary] heading_track: a track name or a list of them")


def heading_tracks(options: dict) -> list[str]:
    """The tracks of the heading columns, in order (``heading_track``: a name or a list)."""
    tracks = options.get("heading_track") or []
    return [tracks] if isinstance(tracks, str) else list(tracks)


def ok(row: dict) -> bool:
    return row.get("error") is None


def foot_up(row: dict) -> bool:
    """Ended without a fall but not in double support: a foot never landed."""
    return ok(row) and not row["fell"] and row.get("final_mode") != "D"


def group_of(row: dict, by: Iterable[str]) -> str:
    parts = [row[c] if c == "configuration" else f"{c} {row[c] if row[c] is not None else 'own'}" for c in by]
    return ", ".join(str(p) for p in parts)


def _fmt(x: float | None, digits: int, scale: float = 1.0) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{scale * x:.{digits}f}"


def _median(values: list) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.median(v)) if v else None


def _seeds(rows: list[dict]) -> str:
    seeds = sorted({r["seed"] for r in rows}, key=lambda s: (s is None, s))
    return ", ".join("own" if s is None else str(s) for s in seeds)


def _which(rows: list[dict]) -> str:
    by_track: dict[str, list[dict]] = {}
    for r in rows:
        by_track.setdefault(r["track"], []).append(r)
    return "; ".join(f"`{t}` (seeds {_seeds(rs)})" for t, rs in by_track.items())


def group_stats(rows: list[dict], options: dict) -> dict:
    """The summary line of one group of rows (errors left out of every statistic)."""
    good = [r for r in rows if ok(r)]
    excludes = set(options.get("landing_error_excludes", []))
    landings = [e for r in good if r["track"] not in excludes for e in r["landing_error_m"]]
    headings = {t: [math.degrees(r["heading_rad"]) for r in good if r["track"] == t] for t in heading_tracks(options)}
    return {
        "runs": len(rows),
        "errors": len(rows) - len(good),
        "falls": sum(r["fell"] for r in good),
        "foot_up": sum(foot_up(r) for r in good),
        "steps": sum(r["steps"] for r in good),
        "median_max_ss_zmp_error_m": _median([r["max_zmp_error_single_support_m"] for r in good]),
        "median_min_zmp_margin_m": _median([r["min_zmp_margin_m"] for r in good]),
        "p90_landing_error_m": float(np.percentile(landings, 90)) if landings else None,
        "headings_deg": {t: float(np.mean(h)) if h else None for t, h in headings.items()},
        "wall_s": sum(r.get("wall_s") or 0.0 for r in rows),
    }


def groups(rows: list[dict], options: dict) -> dict[str, list[dict]]:
    by = options.get("by", ["configuration"])
    out: dict[str, list[dict]] = {}
    for r in rows:
        out.setdefault(group_of(r, by), []).append(r)
    return out


def markdown(rows: list[dict], options: dict, header: list[str]) -> str:
    """The summary: ``header`` lines, the table, then the runs that fell, kept a foot up or failed."""
    heading = heading_tracks(options)
    cols = ["runs", "falls", "foot left up", "errors", "completed steps",
            "median of max single-support ZMP error [m]", "median of min ZMP margin [m]",
            "90th percentile of landing error [cm]"]  # fmt: skip
    cols += [f"{t} heading [deg]" for t in heading]
    by = options.get("by", ["configuration"])
    lines = [*header, "", f"| {' / '.join(by)} | {' | '.join(cols)} |", "|---" * (len(cols) + 1) + "|"]
    notes = []
    for name, rs in groups(rows, options).items():
        s = group_stats(rs, options)
        cells = [str(s["runs"]), str(s["falls"]), str(s["foot_up"]), str(s["errors"]), str(s["steps"]),
                 _fmt(s["median_max_ss_zmp_error_m"], 3), _fmt(s["median_min_zmp_margin_m"], 3),
                 _fmt(s["p90_landing_error_m"], 1, 100.0)]  # fmt: skip
        cells += [_fmt(s["headings_deg"][t], 1) for t in heading]
        lines.append(f"| {name} | {' | '.join(cells)} |")
        fell = [r for r in rs if ok(r) and r["fell"]]
        up = [r for r in rs if foot_up(r)]
        bad = [r for r in rs if not ok(r)]
        parts = [f"fell: {_which(fell)}" if fell else "", f"foot left up: {_which(up)}" if up else "",
                 f"errors: {_which(bad)}" if bad else ""]  # fmt: skip
        if any(parts):
            notes.append(f"- {name}: " + "; ".join(p for p in parts if p))
    if notes:
        lines += ["", "Which runs fell, kept a foot up or failed:", "", *notes]
    errors = sorted({r["error"] for r in rows if not ok(r)})
    if errors:
        lines += ["", "Errors (each once):", "", *(f"- {e}" for e in errors[:20])]
    return "\n".join(lines) + "\n"
