"""A plain `pip install .` (a wheel, not editable) works: the robot file and the shipped
tracks travel inside the package, and the commands run from any folder."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import sysconfig
import urllib.request

import pytest
from browser import wait_for

from app.live.server import free_port
from app.paths import ROOT


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> pathlib.Path:
    """A fresh venv with the project's wheel; the dependencies are borrowed from this venv
    through a path entry (no download), the project itself only from the wheel."""
    tmp = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT), "-w", str(tmp)], check=True)
    wheel = next(tmp.glob("biped_teleop-*.whl"))
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    site = next((venv / "lib").glob("python3*/site-packages"))
    purelib = sysconfig.get_paths()["purelib"]  # addsitedir: its .pth files too (pin's cmeel prefix)
    (site / "zz_borrowed_deps.pth").write_text(f"import site; site.addsitedir({purelib!r})\n")
    subprocess.run([venv / "bin" / "pip", "install", "-q", "--no-deps", str(wheel)], check=True)
    return venv


def run(venv: pathlib.Path, *args: str, cwd: pathlib.Path) -> subprocess.CompletedProcess:
    return subprocess.run([venv / "bin" / "biped-teleop", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_the_wheel_has_the_robot_and_the_tracks(installed, tmp_path):
    where = subprocess.run(
        [installed / "bin" / "python", "-c", "import app.paths as p; print(p.__file__, p.ROBOT_XML, p.RECORDINGS)"],
        capture_output=True, text=True, cwd=tmp_path, check=True,
    ).stdout.split()  # fmt: skip
    assert all(str(installed) in w for w in where), where  # the package, not the checkout
    info = run(installed, "info", "--json", cwd=tmp_path)
    assert info.returncode == 0, info.stderr
    assert json.loads(info.stdout)["mass_kg"] == pytest.approx(65.0, abs=0.5)
    walk = run(installed, "replay", "walk_forward_6", "--json", cwd=tmp_path)
    assert walk.returncode == 0, walk.stderr
    summary = json.loads(walk.stdout.splitlines()[-1])
    assert summary["steps"] == 6 and not summary["fell"]


def test_the_installed_app_serves_the_page(installed, tmp_path):
    port = free_port()
    command = [installed / "bin" / "biped-teleop", "serve", "--port", str(port), "--no-zenoh"]
    proc = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = wait_for(lambda: "open http" in (x := proc.stdout.readline()) and x, 120, "serve to start")
        url = line.split("open ", 1)[1].split()[0]  # http://127.0.0.1:PORT/?token=...
        assert url.startswith(f"http://127.0.0.1:{port}/?token=")
        assert urllib.request.urlopen(url, timeout=10).status == 200
    finally:
        proc.terminate()
        assert proc.wait(timeout=30) == 0
