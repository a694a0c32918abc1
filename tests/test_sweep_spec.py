"""Sweep specs, run keys and the cache, without a cluster: the shipped specs say what the
README says, every mistake in a spec is one clear message before anything runs, and a run
key changes with everything that changes a result and with nothing else."""

from __future__ import annotations

import dataclasses
import json
import pathlib
import random

import pytest

from app.cli import main
from app.paths import ROOT
from app.replay.settings import apply_settings
from app.replay.sweep.cache import RunCache
from app.replay.sweep.generated import _arg_sets, track_name
from app.replay.sweep.run import _source_files
from app.replay.sweep.spec import load_spec
from app.replay.sweep.sweep import plan
from app.session.loop import SessionConfig
from app.tracks.generator import CARELESS_COORDINATES
from controller import ControllerConfig
from controller.deviations import Deviations


def readme_ablation_rows() -> list[str]:
    text = (ROOT / "README.md").read_text()
    table = text[text.index("| configuration | runs | falls |") :].split("\n\n")[0]
    return [line.split(" | ")[0].removeprefix("| ") for line in table.splitlines()[2:]]


def test_the_ablation_spec_has_every_row_of_the_readme_table(tmp_path):
    spec = load_spec("ablation")
    assert [c.name for c in spec.configurations] == readme_ablation_rows()
    runs = plan(spec, tmp_path)
    assert len(runs) == 37 * 11 * 5 and len({r.key for r in runs}) == len(runs)
    default, paper = ControllerConfig.default(), Deviations.none()
    for c in spec.configurations:
        cfg = apply_settings(SessionConfig(controller=ControllerConfig.paper() if c.preset else default),
                             list(c.settings)).controller  # fmt: skip
        if c.name.startswith("paper"):
            assert cfg == ControllerConfig.paper()
            continue
        changed = {
            f.name for f in dataclasses.fields(Deviations) if getattr(cfg.dev, f.name) != getattr(default.dev, f.name)
        }
        # only deviations change, each to the paper's value (or off, None, where the paper's is the default's)
        off = {f: getattr(paper, f) if getattr(paper, f) != getattr(default.dev, f) else None for f in changed}
        assert cfg == default.with_dev(**off)
        assert bool(changed) == c.name.startswith("without:"), c.name


def pointer_tracks(name: str) -> list[str]:
    spec = load_spec(name)
    assert spec.seeds == (0, 1, 2, 3, 4) and len(spec.generated) == 1
    return [track_name("pointer_held_and_brought_back", a) for a in _arg_sets(spec.generated[0], name)]


def test_the_pointer_specs_are_the_careless_pointers():
    limits = pointer_tracks("pointer_limits")
    c = CARELESS_COORDINATES
    assert len(limits) == len(set(limits)) == 250
    assert limits[0] == f"pointer_held_and_brought_back(target=({c[0]}, {c[0]}, {c[0]}), side='l')"
    assert f"pointer_held_and_brought_back(target=({c[3]}, {c[4]}, {c[2]}), side='r')" in limits
    box = pointer_tracks("pointer_box")
    r = random.Random(7)  # x, y, z, then the foot, per pointer, in the 4 x 4 x 3 m box
    drawn = [(tuple(round(r.uniform(lo, hi), 4) for lo, hi in ((-2, 2), (-2, 2), (-1, 2))), r.choice("lr"))
             for _ in range(120)]  # fmt: skip
    assert box == [f"pointer_held_and_brought_back(target={t}, side={s!r})" for t, s in drawn]


def write(tmp_path: pathlib.Path, text: str) -> pathlib.Path:
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('trakcs = ["stand_10s"]', "unknown key trakcs; valid keys: configuration, generated"),
        ('tracks = ["no_such_track"]', "track 'no_such_track' not found"),
        ('tracks = ["nowhere/*.mcap"]', "matches no .mcap file"),
        ('tracks = ["stand_10s"]\nseeds = "3"', 'seeds = [0, 1, 2] or "0-99"'),
        ('tracks = ["stand_10s"]\n[[configuration]]\nname = "x"\nset = { reach_clampp = false }', "unknown key"),
        ('tracks = ["stand_10s"]\n[[configuration]]\nname = "x"\nset = { reach_clamp = 3 }', "expected true or false"),
        ('tracks = ["stand_10s"]\n[[configuration]]\nname = "x"\nset = { seed = 3 }', "give seeds = [...] instead"),
        ('tracks = ["stand_10s"]\n[[configuration]]\nname = "x"\nset = { robot = "g1" }', "give robots = [...]"),
        ('tracks = ["stand_10s"]\n[[configuration]]\nname = "x"\nconfig = "papr"', "choose one of default, paper"),
        ('tracks = ["stand_10s"]\n[summary]\nby = ["colour"]', "[summary] by: a list of configuration"),
        ('[[generated]]\ngenerator = "walk_backward"', "generator 'walk_backward': choose a function"),
        ('[[generated]]\ngenerator = "stand"\nargs = { time = 1 }', "unexpected keyword argument 'time'"),
        ("seeds = [0]", "name some tracks"),
    ],
)
def test_a_bad_spec_is_one_message_before_anything_runs(tmp_path, capsys, text, message):
    assert main(["sweep", str(write(tmp_path, text)), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out" / "cache.jsonl").exists()


def test_an_unknown_robot_is_refused_with_one_line_naming_the_robots_there_are(tmp_path, capsys):
    spec = write(tmp_path, 'tracks = ["stand_10s"]\nrobots = ["biped", "asimo"]')
    assert main(["sweep", str(spec)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("robot 'asimo' is not available; this version runs biped, g1, talos") and "\n" not in err


def test_each_robot_gets_its_own_tracks(tmp_path):
    """A shipped track by name is the one shipped for each robot; a generated one is written
    for each robot's stance and says which robot it is for."""
    from app.replay.sweep.sweep import plan
    from app.tracks.format import read_track_metadata

    text = """tracks = ["stand_10s"]
robots = ["biped", "g1"]
[[generated]]
generator = "lift_and_hold"
args = {hold = 1.0}
"""
    runs = plan(load_spec(write(tmp_path, text)), tmp_path / "out")
    by_robot = {r: [run for run in runs if run.robot == r] for r in ("biped", "g1")}
    assert [len(v) for v in by_robot.values()] == [2, 2]
    shipped = {r: next(run.track_file for run in v if run.track == "stand_10s") for r, v in by_robot.items()}
    assert shipped["g1"].endswith("g1/stand_10s.mcap") and not shipped["biped"].endswith("g1/stand_10s.mcap")
    generated = {r: next(run for run in v if run.track != "stand_10s") for r, v in by_robot.items()}
    assert generated["biped"].track_sha256 != generated["g1"].track_sha256
    assert (
        read_track_metadata(tmp_path / "out" / "tracks" / pathlib.Path(generated["g1"].track_file).name)["robot"]
        == "g1"
    )
    assert "--robot g1" in generated["g1"].command() and "--robot" not in generated["biped"].command()


def test_a_grid_multiplies_the_configurations(tmp_path):
    spec = load_spec(write(tmp_path, """tracks = ["stand_10s"]
[[configuration]]
name = "a"
[[configuration]]
name = "b"
config = "paper"
[grid]
body_rotator = [true, false]
com_generator = ["com_shifter", "preview_240"]
"""))  # fmt: skip
    assert [c.name for c in spec.configurations][:2] == [
        "a, body_rotator=true, com_generator=com_shifter",
        "a, body_rotator=true, com_generator=preview_240",
    ]
    assert len(spec.configurations) == 8
    assert spec.configurations[-1].settings == ("body_rotator=false", "com_generator=preview_240")
    assert spec.configurations[-1].preset == "paper"


def test_the_run_key_changes_with_what_changes_a_result_and_only_that(tmp_path):
    spec = load_spec(write(tmp_path, 'tracks = ["stand_10s", "lift_hold_right"]\nseeds = [0, 1]'))
    a, b, c = plan(spec, tmp_path)[:3]  # stand seed 0, stand seed 1, lift seed 0
    assert len({a.key, b.key, c.key}) == 3
    assert dataclasses.replace(a, configuration="renamed", track="renamed", track_file="elsewhere.mcap").key == a.key
    for change in ({"settings": ("body_rotator=false",)}, {"preset": "paper"}, {"robot_sha256": "0" * 64},
                   {"code_version": "0" * 16}, {"robot": "g1"}, {"seed": None}):  # fmt: skip
        assert dataclasses.replace(a, **change).key != a.key, change
    files = {p.relative_to(ROOT).as_posix() for p in _source_files()}
    assert {"controller/controller.py", "app/session/loop.py", "app/sim/simulation.py", "app/replay/verify.py",
            "app/replay/sweep/run.py"} <= files  # fmt: skip
    assert not any(f.startswith(("app/live/", "app/figures/")) for f in files)
    assert "app/replay/sweep/summary.py" not in files


def test_the_cache_skips_a_line_cut_by_a_stop_and_keeps_each_key_once(tmp_path):
    path = tmp_path / "cache.jsonl"
    path.write_text(json.dumps({"run_key": "a", "fell": False}) + "\n" + '{"run_key": "b", "fe')
    cache = RunCache(path)
    assert list(cache.rows) == ["a"] and cache.skipped_lines == 1
    cache.add({"run_key": "c", "min_zmp_margin_m": float("inf")})
    cache.add({"run_key": "a", "fell": True})  # a key already finished is not written again
    assert len(path.read_text().splitlines()) == 3  # a, the cut line alone, c
    again = RunCache(path)
    assert list(again.rows) == ["a", "c"] and again.rows["a"]["fell"] is False
    assert again.rows["c"]["min_zmp_margin_m"] is None


def test_a_dry_run_counts_without_running(tmp_path, capsys):
    spec = write(tmp_path, 'tracks = ["stand_10s"]\nseeds = "0-2"')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--dry-run", "--json"]) == 0
    captured = capsys.readouterr()
    outcome = json.loads(captured.out.splitlines()[-1])
    assert outcome["runs"] == 3 and outcome["ran"] == 0 and outcome["files"] == []
    assert "3 runs (1 configuration x 1 track x 3 seeds x 1 robot), 0 cached, 3 to run" in captured.err
