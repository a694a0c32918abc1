"""Figures of the scenarios, labelled like the paper's so they can be held next to it.

The paper's x is this project's lateral y and its y our forward x (ERRATA.md); each
figure says which of ours it shows.
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from app.session.telemetry import Telemetry
from controller.config import BodyRotator

HALF = (BodyRotator.foot_length / 2.0, BodyRotator.foot_width / 2.0)  # sole half length, width [m]
EVENT_STYLE = {"e_DTL": "tab:purple", "e_DTR": "tab:purple", "e_TS": "tab:red", "e_SDL": "tab:green"}
EVENT_STYLE["e_SDR"] = "tab:green"


def _support_extent(tel: Telemetry, axis: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = [], []
    for mode, soles in zip(tel.mode, tel.soles, strict=True):
        feet = ["l"] if mode == "SL" else ["r"] if mode == "SR" else ["l", "r"]
        c = np.array([soles[f][axis] for f in feet])
        lo.append(c.min() - HALF[axis])
        hi.append(c.max() + HALF[axis])
    return np.array(lo), np.array(hi)


def _events(ax, tel: Telemetry, names: tuple[str, ...] = ("e_DTL", "e_DTR", "e_TS", "e_SDL", "e_SDR")) -> None:
    for t, e in tel.events:
        if e in names:
            ax.axvline(t, color=EVENT_STYLE[e], lw=0.8, ls="--")
            ax.text(t, ax.get_ylim()[1], e, rotation=90, va="top", ha="right", fontsize=7, color=EVENT_STYLE[e])


def _save(fig, path: pathlib.Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_scenario1(tel: Telemetry, path: pathlib.Path) -> None:
    a = tel.arrays()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, axis, label in ((axes[0], 0, "x (forward) [m]"), (axes[1], 1, "y (left) [m]")):
        lo, hi = _support_extent(tel, axis)
        ax.fill_between(a["t"], lo, hi, color="tab:red", alpha=0.15, hatch="//", label="support polygon")
        ax.plot(a["t"], a["zmp"][:, axis], lw=0.8, label="ZMP r")
        ax.plot(a["t"], a["zmp_ref"][:, axis], "k--", lw=1, label="reference ZMP r_ref")
        ax.plot(a["t"], a["com"][:, axis], lw=1.2, label="COM p_G")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7, loc="upper left")
    axes[1].set_xlabel("t [s]")
    fig.suptitle("Scenario 1 (Fig. 8): ZMP, reference ZMP, COM and support polygon")
    _save(fig, path)


def _lateral_panels(
    runs: dict[str, Telemetry], path: pathlib.Path, title: str, events: tuple[str, ...], ct_zmp: bool
) -> None:
    """One panel per run: measured ZMP, its reference, (CT-ZMP) and COM along y."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (name, tel) in zip(axes, runs.items(), strict=True):
        a = tel.arrays()
        ax.plot(a["t"], a["zmp"][:, 1], lw=0.8, label="r (measured ZMP)")
        ax.plot(a["t"], a["zmp_ref"][:, 1], "k--", lw=1, label="r_ref")
        if ct_zmp:
            ax.plot(a["t"], a["ct_zmp"][:, 1], lw=1, label="CT-ZMP (26)")
        ax.plot(a["t"], a["com"][:, 1], lw=1.2, label="COM")
        ax.set_ylabel("y (paper's x) [m]")
        ax.set_title(name, fontsize=9)
        _events(ax, tel, events)
    axes[0].legend(fontsize=7, loc="lower left")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    _save(fig, path)


def plot_scenario2(runs: dict[str, Telemetry], path: pathlib.Path) -> None:
    named = {name.replace("_", " "): tel for name, tel in runs.items()}
    _lateral_panels(named, path, "Scenario 2 (Fig. 10): lifting one foot", ("e_DTL", "e_TS"), ct_zmp=True)


def plot_scenario3(runs: dict[str, Telemetry], path: pathlib.Path) -> None:
    named = {f"e_DTR at about {name}": tel for name, tel in runs.items()}
    title = "Scenario 3 (Fig. 12): switching the support foot SL -> D -> TR -> SR"
    _lateral_panels(named, path, title, ("e_SDL", "e_DTR", "e_TS"), ct_zmp=False)


def plot_scenario4(runs: dict[str, Telemetry], axis: int, path: pathlib.Path) -> None:
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    name = "xy"[axis]
    for key, tel in runs.items():
        a = tel.arrays()
        foot = np.array([p["r"][axis] for p in tel.soles])
        axes[0].plot(a["t"], foot, lw=1.2, label=f"p_S ({key.replace('_', ' ')})")
        axes[1].plot(a["t"], a["zmp"][:, axis], lw=0.8, label=f"r ({key.replace('_', ' ')})")
    tel = next(iter(runs.values()))
    a = tel.arrays()
    axes[0].plot(a["t"], a["swing_ref"][:, axis], "k--", lw=1, label="p_S_ref")
    lo, hi = _support_extent(tel, axis)
    axes[1].plot(a["t"], lo, "r", lw=1, label="support polygon")
    axes[1].plot(a["t"], hi, "r", lw=1)
    axes[0].set_ylabel(f"swing foot {name} [m]")
    axes[1].set_ylabel(f"ZMP {name} [m]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Scenario 4 (Fig. 14): fast swing along {name}, body rotator on and off")
    _save(fig, path)


def render_frames(session, times, size: tuple[int, int] = (360, 300), distance: float = 2.4):
    """Advance ``session`` to each of ``times`` and yield an RGB frame of the robot (MuJoCo
    offscreen, OSMesa: set ``MUJOCO_GL=osmesa`` before mujoco is imported). Raises when no
    OpenGL context can be made."""
    import mujoco

    renderer = mujoco.Renderer(session.sim.model, *size)
    cam = mujoco.MjvCamera()
    try:
        for t in times:
            session.run_until(t, stop_after_fall=None)
            cam.lookat[:] = [float(session.sim.com()[0]), 0.0, 0.62]
            cam.distance, cam.azimuth, cam.elevation = distance, 138.0, -11.0
            renderer.update_scene(session.sim.data, cam)
            yield renderer.render().copy()
    finally:
        renderer.close()


def snapshots(session, times: list[float], path: pathlib.Path) -> bool:
    """The robot at ``times`` side by side; False when no OpenGL is available
    (``apt-get install libosmesa6``): the other figures are written all the same."""
    try:
        frames = list(render_frames(session, times))
    except Exception:
        return False
    fig, axes = plt.subplots(1, len(frames), figsize=(2.2 * len(frames), 2.8))
    for ax, img, t in zip(np.atleast_1d(axes), frames, times, strict=True):
        ax.imshow(img)
        ax.set_axis_off()
        ax.set_title(f"t = {t:.1f} s", fontsize=8)
    _save(fig, path)
    return True
