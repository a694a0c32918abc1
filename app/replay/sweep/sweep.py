"""A sweep end to end: the spec's runs, those not cached run on the cluster, then the table,
the summary and the figures in the output folder::

    OUT/cache.jsonl        every finished run, by run key (what a resumed sweep skips)
    OUT/runs.parquet       one row per run of the spec (app.replay.sweep.table.COLUMNS)
    OUT/runs.csv           the same, lists as JSON text
    OUT/summary.md         grouped as the spec's [summary] says (by configuration)
    OUT/figures/*.png
    OUT/tracks/*.mcap      the generated tracks, replayable as they are
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import pathlib
import sys
import time

from app.paths import resolve_track
from app.recorder.metadata import versions
from app.replay.sweep.cache import RunCache
from app.replay.sweep.engine import cluster, run_all
from app.replay.sweep.generated import generate
from app.replay.sweep.run import Run, base_row, code_version, file_sha256
from app.replay.sweep.spec import Spec, SpecError, load_spec, robot_files, track_files
from app.replay.sweep.summary import markdown, ok
from app.replay.sweep.table import write_csv, write_parquet


@dataclasses.dataclass
class Outcome:
    runs: int  # rows of the spec
    distinct: int  # distinct run keys
    cached: int  # distinct keys already finished before this sweep
    ran: int  # finished in this sweep
    errors: int
    falls: int
    interrupted: bool
    wall_s: float
    out: pathlib.Path
    files: list[str]


def _shown(path: pathlib.Path) -> str:
    """A path as a user types it: a shipped track by name, else relative to the current
    folder when inside it (``resolve_track`` gives the file back)."""
    if resolve_track(path.stem) == path.resolve():
        return path.stem
    try:
        return str(path.resolve().relative_to(pathlib.Path.cwd().resolve()))
    except ValueError:
        return str(path.resolve())


def _files_sha256(paths: tuple[pathlib.Path, ...]) -> str:
    return hashlib.sha256(" ".join(file_sha256(p) for p in paths).encode()).hexdigest()


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'' if n == 1 else 's'}"


def plan(spec: Spec, out: pathlib.Path) -> list[Run]:
    """Every run of the spec, robot by robot (each with its own tracks: shipped for it or
    generated for its size), configuration by configuration, track by track, seed by seed."""
    robots, version = robot_files(), code_version()
    runs = []
    for robot in spec.robots:
        tracks = track_files(spec, robot) + generate(spec.generated, out / "tracks", spec.path, robot)
        names = [n for n, _ in tracks]
        if len(set(names)) != len(names):
            raise SpecError(
                f"sweep spec {spec.path}: a track is named twice: {sorted({n for n in names if names.count(n) > 1})}"
            )
        runs += [
            Run(
                track=name,
                track_file=_shown(path),
                track_sha256=file_sha256(path),
                configuration=c.name,
                config_key=c.key,
                preset=c.preset,
                settings=c.settings,
                seed=seed,
                robot=robot,
                robot_sha256=_files_sha256(robots[robot]),
                code_version=version,
            )
            for c in spec.configurations
            for name, path in tracks
            for seed in spec.seeds
        ]
    return runs


class Progress:
    """The progress bar: runs done of all, falls so far, errors, and the ETA of what runs now."""

    def __init__(self, total: int, done: int, falls: int, errors: int, enabled: bool, workers=None) -> None:
        from tqdm import tqdm

        self.falls, self.errors, self.workers = falls, errors, workers
        self.bar = tqdm(total=total, initial=done, unit="run", file=sys.stderr, disable=not enabled,
                        dynamic_ncols=True, mininterval=0.5, smoothing=0.05)  # fmt: skip
        self.bar.set_postfix_str(self._text(), refresh=False)

    def _text(self) -> str:
        text = f"falls {self.falls}, errors {self.errors}"
        return text if self.workers is None else f"{text}, workers {self.workers()}"

    def add(self, row: dict) -> None:
        self.falls += bool(ok(row) and row["fell"])
        self.errors += not ok(row)
        self.bar.set_postfix_str(self._text(), refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def table_rows(runs: list[Run], finished: dict[str, dict]) -> list[dict]:
    """The spec's rows that have a result: measured values by run key, names from the spec."""
    return [finished[r.key] | base_row(r) for r in runs if r.key in finished]


def write_outputs(spec: Spec, rows: list[dict], out: pathlib.Path, header: list[str], figures: bool) -> list[str]:
    out.mkdir(parents=True, exist_ok=True)
    write_parquet(rows, out / "runs.parquet")
    write_csv(rows, out / "runs.csv")
    (out / "summary.md").write_text(markdown(rows, spec.summary, header))
    files = [out / "runs.parquet", out / "runs.csv", out / "summary.md"]
    if figures and rows:
        from app.replay.sweep.figures import write_figures

        files += write_figures(rows, spec.summary, out / "figures")
    return [_shown(f) for f in files]


def run_sweep(
    spec_path: str | pathlib.Path,
    out: str | pathlib.Path | None = None,
    address: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    dry_run: bool = False,
    only: list[str] | None = None,
) -> Outcome:
    """Run the spec at ``spec_path`` (``only``: the configurations whose name has one of these
    substrings) and write its outputs; see the module docstring."""
    t0 = time.perf_counter()
    spec = load_spec(spec_path)
    if only:
        kept = tuple(c for c in spec.configurations if any(w in c.name for w in only))
        if not kept:
            raise SpecError(f"--only {','.join(only)}: no configuration of {spec.path} has that in its name")
        spec = dataclasses.replace(spec, configurations=kept)
    out = pathlib.Path(out) if out is not None else pathlib.Path("out") / "sweeps" / spec.name
    runs = plan(spec, out)
    cache = RunCache(out / "cache.jsonl")
    distinct = {r.key: r for r in runs}
    todo = [r for k, r in distinct.items() if k not in cache]
    todo.sort(key=lambda r: -resolve_track(r.track_file).stat().st_size)  # long tracks first: no long tail
    cached = len(distinct) - len(todo)
    dims = " x ".join(_count(n, what) for n, what in (
        (len(spec.configurations), "configuration"), (len({r.track for r in runs}), "track"),
        (len(spec.seeds), "seed"), (len(spec.robots), "robot")))  # fmt: skip
    print(f"sweep {spec.name}: {len(runs)} runs ({dims}), {cached} cached, {len(todo)} to run", file=sys.stderr)
    transient: dict[str, dict] = {}  # rows of runs the cluster failed: in this table, not in the cache
    ran, interrupted, engine = 0, False, "nothing (every run cached)"
    if todo and not dry_run:
        old = [cache.rows[k] for k in distinct if k in cache]
        tracks = {r.track_sha256: resolve_track(r.track_file).read_bytes() for r in todo}
        bar = None

        def on_row(row: dict, keep: bool) -> None:
            nonlocal ran
            if keep:
                cache.add(row)
                ran += 1
            else:
                transient[row["run_key"]] = row
            bar.add(row)

        try:
            with cluster(address, workers) as (client, engine):
                print(f"on {engine}", file=sys.stderr)
                falls, errors = sum(ok(r) and r["fell"] for r in old), sum(not ok(r) for r in old)
                bar = Progress(len(distinct), cached, falls, errors, progress, lambda: len(client.nthreads()))
                run_all(client, todo, tracks, on_row)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if bar is not None:
                with contextlib.suppress(OSError):  # a terminal or pipe gone with the Ctrl-C
                    bar.close()
    rows = table_rows(runs, cache.rows | transient)
    wall = time.perf_counter() - t0
    commit = versions()["git_commit"]
    header = [
        f"# Sweep `{spec.name}`",
        "",
        f"`biped-teleop sweep {_shown(spec.path)}`: {len(runs)} runs ({dims}); code version "
        f"{code_version()}{f' (commit {commit[:7]})' if commit else ''}.",
        f"This invocation: {ran} runs on {engine} in {wall:.0f} s, {cached} cached"
        + (f"; interrupted: {len(rows)} of {len(runs)} rows" if interrupted or len(rows) < len(runs) else "")
        + f". The runs' wall times add up to {sum(r.get('wall_s') or 0 for r in rows):.0f} s, their CPU times"
        f" to {sum(r.get('cpu_s') or 0 for r in rows):.0f} s.",
    ]
    figures = not interrupted and (ran > 0 or transient or not (out / "figures").is_dir())
    files = [] if dry_run else write_outputs(spec, rows, out, header, figures=bool(figures))
    return Outcome(
        runs=len(runs), distinct=len(distinct), cached=cached, ran=ran,
        errors=sum(not ok(r) for r in rows), falls=sum(ok(r) and r["fell"] for r in rows),
        interrupted=interrupted, wall_s=round(wall, 1), out=out, files=files,
    )  # fmt: skip
