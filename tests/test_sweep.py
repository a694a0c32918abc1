"""`biped-teleop sweep` on a real Dask cluster: a scheduler and two workers over TCP on
127.0.0.1, started once for the module as a lab starts one (`dask scheduler`, `dask worker`).

Every run replays a short generated track with the real simulator and controller; each row's
final state hash is compared with `biped-teleop replay` of its own command."""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import shlex
import signal
import subprocess
import sys
import threading
import time

import pyarrow.parquet as pq
import pytest

from app.cli import main
from app.replay.sweep.sweep import run_sweep

# (not serial: a cluster computes, nothing here runs against the wall clock)

DASK = pathlib.Path(sys.executable).parent / "dask"
SPEC = """
seeds = {seeds}

[[generated]]
generator = "lift_and_hold"
args = {{ hold = {hold} }}

[[generated]]
generator = "steps_in_place"
args = {{ n = 1 }}

[[configuration]]
name = "default"
{more}
"""
NO_ROTATOR = """
[[configuration]]
name = "no rotator"
set = { body_rotator = false }
"""


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """The address of a scheduler with two single-threaded workers (each under its nanny)."""
    from dask.distributed import Client

    tmp = tmp_path_factory.mktemp("cluster")
    file = tmp / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": (tmp / "cluster.log").open("w")}
    scheduler = [DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", file]
    procs = [subprocess.Popen(scheduler, **quiet)]
    wait_for(file.is_file, 60, "the scheduler file")
    worker = [DASK, "worker", "--scheduler-file", file, "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"]
    procs += [subprocess.Popen([*worker, "--death-timeout", "60"], **quiet) for _ in range(2)]
    address = json.loads(file.read_text())["address"]
    assert address.startswith("tcp://127.0.0.1:")
    with Client(address, timeout="30s") as client:
        client.wait_for_workers(2, timeout=120)
    yield address
    for p in procs[::-1]:
        p.terminate()
    for p in procs:
        with contextlib.suppress(subprocess.TimeoutExpired):
            p.wait(timeout=20)
        if p.poll() is None:
            p.kill()


def write_spec(folder: pathlib.Path, seeds: list[int], hold: float = 0.3, more: str = "") -> pathlib.Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "spec.toml"
    path.write_text(SPEC.format(seeds=seeds, hold=hold, more=more))
    return path


def sweep_json(capsys, *args: str) -> tuple[int, dict]:
    code = main(["sweep", *args, "--json"])
    return code, json.loads(capsys.readouterr().out.splitlines()[-1])


def cache_keys(out: pathlib.Path) -> list[str]:
    return [json.loads(line)["run_key"] for line in (out / "cache.jsonl").read_text().splitlines()]


def start_sweep(spec: pathlib.Path, out: pathlib.Path, *args: str) -> subprocess.Popen:
    command = [sys.executable, "-m", "app.cli", "sweep", str(spec), "--out", str(out), "--json", *args]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_sweep_of_eight_runs_gives_the_final_states_of_replay(scheduler, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = write_spec(tmp_path, [0, 1], more=NO_ROTATOR)
    code, outcome = sweep_json(capsys, str(spec), "--address", scheduler, "--out", "out")
    assert code == 0 and outcome["runs"] == 8 and outcome["ran"] == 8 and outcome["errors"] == 0, outcome
    rows = pq.read_table("out/runs.parquet").to_pylist()
    assert len(rows) == 8 and len({r["run_key"] for r in rows}) == 8
    assert {(r["configuration"], r["seed"]) for r in rows} == {
        (c, s) for c in ("default", "no rotator") for s in (0, 1)
    }
    assert all(r["error"] is None and r["steps"] >= 1 and not r["fell"] for r in rows), rows
    csv_lines = pathlib.Path("out/runs.csv").read_text().splitlines()
    assert len(csv_lines) == 9 and csv_lines[0].startswith("configuration,config_key")
    summary = pathlib.Path("out/summary.md").read_text()
    for name in ("default", "no rotator"):
        line = next(x for x in summary.splitlines() if x.startswith(f"| {name} |"))
        assert line.split(" | ")[1:3] == ["4", str(sum(r["fell"] for r in rows if r["configuration"] == name))]
    assert all(pathlib.Path(f).stat().st_size > 10_000 for f in outcome["files"] if f.endswith(".png"))
    for row in rows:  # each row is replay of its own command, bit for bit
        assert main([*shlex.split(row["command"])[1:], "--json"]) == 0
        assert json.loads(capsys.readouterr().out.splitlines()[-1])["final_state_sha256"] == row["final_state_sha256"]
    by = {(r["track"], r["seed"], r["configuration"]): r["final_state_sha256"] for r in rows}
    assert all(by[(t, s, "default")] != by[(t, s, "no rotator")] for t, s, _ in by)  # the setting was applied
    code, again = sweep_json(capsys, str(spec), "--address", scheduler, "--out", "out")
    assert code == 0 and again["ran"] == 0 and again["cached"] == 8
    assert len(cache_keys(pathlib.Path("out"))) == 8


def test_a_worker_killed_mid_sweep_leaves_the_table_complete(scheduler, tmp_path):
    from dask.distributed import Client

    spec, out = write_spec(tmp_path, [2, 3, 4, 5], hold=1.0), tmp_path / "out"
    result: dict = {}
    sweep = threading.Thread(target=lambda: result.update(outcome=run_sweep(spec, out, scheduler, progress=False)))
    sweep.start()
    with Client(scheduler, timeout="30s") as client:

        def running() -> list[str]:
            return [w for w, keys in client.processing().items() if any("biped-sweep-run" in k for k in keys)]

        busy = wait_for(running, 120, "a run on a worker")
        os.kill(client.run(os.getpid)[busy[0]], signal.SIGKILL)  # mid-run: its nanny starts a new worker
        sweep.join(timeout=300)
        client.wait_for_workers(2, timeout=120)  # the next test has its two workers again
    assert not sweep.is_alive()
    outcome = result["outcome"]
    assert outcome.ran == 8 and outcome.errors == 0
    keys = cache_keys(out)
    assert len(keys) == 8 and len(set(keys)) == 8  # no run kept twice
    rows = pq.read_table(out / "runs.parquet").to_pylist()
    assert sorted(r["run_key"] for r in rows) == sorted(keys)
    assert all(r["error"] is None and r["final_state_sha256"] for r in rows)


def test_an_interrupted_sweep_resumes_without_running_a_finished_run_again(scheduler, tmp_path, capsys):
    spec, out = write_spec(tmp_path, [6, 7, 8, 9], hold=2.0), tmp_path / "out"
    proc = start_sweep(spec, out, "--address", scheduler)
    try:
        wait_for(lambda: (out / "cache.jsonl").is_file() and len(cache_keys(out)) >= 2, 240, "two finished runs")
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "the same command resumes" in stderr
    before = (out / "cache.jsonl").read_bytes()
    done = len(cache_keys(out))
    assert 2 <= done < 8
    # resumed on the default engine, a local cluster (of two workers here): the same spec, unchanged
    code, outcome = sweep_json(capsys, str(spec), "--out", str(out), "--workers", "2")
    assert code == 0 and outcome["cached"] == done and outcome["ran"] == 8 - done, outcome
    keys = cache_keys(out)
    assert len(keys) == 8 and len(set(keys)) == 8
    assert (out / "cache.jsonl").read_bytes().startswith(before)  # the finished rows untouched
    assert len(pq.read_table(out / "runs.parquet")) == 8


def test_a_run_that_raises_is_a_row_with_its_error(scheduler, tmp_path, capsys):
    (tmp_path / "broken.mcap").write_bytes(b"\x89MCAP0\r\n this is not a recording")
    spec = write_spec(tmp_path, [0])
    spec.write_text(spec.read_text().replace("seeds = [0]", 'seeds = [0]\ntracks = ["broken.mcap"]'))
    out = tmp_path / "out"
    code, outcome = sweep_json(capsys, str(spec), "--address", scheduler, "--out", str(out))
    assert code == 1 and outcome["runs"] == 3 and outcome["errors"] == 1, outcome
    rows = {r["track"]: r for r in pq.read_table(out / "runs.parquet").to_pylist()}
    assert rows["broken"]["error"].startswith("TrackError") and rows["broken"]["final_state_sha256"] is None
    assert all(r["error"] is None and r["steps"] >= 1 for t, r in rows.items() if t != "broken")
    assert "errors: `broken` (seeds 0)" in (out / "summary.md").read_text()
