"""``biped-teleop bench`` runs and prints its ratios, for one robot and side by side (a short
``--seconds``; a benchmark, so no speed is asserted here: what it measures depends on the
machine)."""

from __future__ import annotations

import json
import re

import pytest

from app.cli import main


def test_bench_prints_the_ratios_of_two_robots_side_by_side(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--robot", "biped,g1", "--seconds", "0.3", "--rounds", "1", "--no-latency"]) == 0
    text = capsys.readouterr().out
    for robot, dof in (("biped", 26), ("g1", 35)):
        assert f"robot         {robot} ({dof} velocity DOF), track lift_hold_right" in text
    assert re.search(r"control step  median [\d.]+ us, p99 [\d.]+ us \(sensing to u_d\) = [\d.]+ physics steps", text)
    assert re.search(r"replay        [\d.]+x realtime, \d+ % of the physics-only [\d.]+x", text)
    for part in ("model", "pdik", "references_and_modes", "estimator", "physics", "sole_wrench", "metrics"):
        assert re.search(rf"^  {part} +-?[\d.]+  ", text, re.MULTILINE), part
    table = text[text.index("side by side") :].splitlines()
    assert re.fullmatch(r"  biped +26 +[\d.]+ +[\d.]+% +1\.00", table[2])
    assert re.fullmatch(r"  g1 +35 +[\d.]+ +[\d.]+% +[\d.]+", table[3])


def test_bench_json_of_one_robot_has_its_ratios(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--seconds", "0.2", "--rounds", "1", "--no-latency", "--json"]) == 0
    *before, line = capsys.readouterr().out.splitlines()
    assert all(x.startswith("(viser)") for x in before), before  # only an earlier test's viser thread may print
    r = json.loads(line)
    assert r["robot"] == "biped" and r["fall_time_s"] is None
    ratios = r["ratios"]
    assert ratios["control_step_in_physics_steps"] == pytest.approx(
        r["control_step_us"]["median"] / r["physics_step_us"]["median"], rel=0.01
    )
    assert 0.0 < ratios["replay_fraction_of_physics_bound"] < 1.5  # replay and bound measured on the same run
    assert r["simulated_s"] == pytest.approx(0.2, abs=0.01)


def test_bench_names_an_unknown_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "--robot", "biped,atlas", "--seconds", "0.1"]) == 2
    assert "unknown robot ['atlas']" in capsys.readouterr().err
