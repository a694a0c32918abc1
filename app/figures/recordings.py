"""Paper-style figures of recordings: ZMP in its support polygon, COM, swing foot, modes.

``biped-teleop plot A.mcap [B.mcap] --out DIR`` draws one recording, or two overlaid for an
A/B comparison (the same session with the body rotator on and off, say: record once, then
``replay A.mcap --set body_rotator=false --out B.mcap``). The figures are drawn from the
recorded ``/state``; a plain pointer track (no ``/state``) is re-simulated first.
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from app.errors import TrackError
from app.recorder.recorder import RecordingError
from app.recorder.state import STATE_TOPIC
from app.session.pointers import CHANNEL, SIDE_OF_CHANNEL

MODE_COLOURS = {"D": "#bbbbbb", "TL": "#9ecae1", "TR": "#fdae6b", "SL": "#3182bd", "SR": "#e6550d"}
EVENT_COLOURS = {"e_DTL": "tab:purple", "e_DTR": "tab:purple", "e_TS": "tab:red", "e_SDL": "tab:green"}
EVENT_COLOURS["e_SDR"] = "tab:green"
LEGEND = {"fontsize": 6, "loc": "upper left", "bbox_to_anchor": (1.005, 1.0), "borderaxespad": 0.0}
RUN_COLOURS = (("tab:blue", "black", "tab:orange"), ("tab:red", "dimgray", "tab:green"))


@dataclass
class Run:
    """The time series of one recording."""

    label: str
    t: np.ndarray
    zmp: np.ndarray  # (n, 2)
    zmp_ref: np.ndarray
    ct_zmp: np.ndarray
    com: np.ndarray  # (n, 3)
    foot: dict[str, np.ndarray]  # "l"/"r" -> (n, 3)
    swing_ref: np.ndarray
    support: np.ndarray  # (n, 4): x_min, x_max, y_min, y_max
    mode: list[str]
    events: list[tuple[float, str]]
    pointers: dict[str, tuple[np.ndarray, np.ndarray]]  # side -> (times, positions (k, 3))
    truncated: bool = False


def _xy(msgs: list[dict], key: str, comps: str) -> np.ndarray:
    return np.array([[m[key][c] for c in comps] for m in msgs])


def _states_by_replay(path: pathlib.Path, robot: str | None = None) -> list[bytes]:
    """A plain track has no /state: re-simulate it and encode the states as a recording would."""
    from app.recorder.state import StateEncoder
    from app.replay.loading import SETTLE_S, load_recording
    from app.session.loop import Session

    cfg, source, _ = load_recording(path, robot=robot)
    session = Session(source, cfg)
    enc = StateEncoder(session)
    out: list[bytes] = []
    session.listeners.append(lambda s, o: out.append(enc.encode(s, o)))
    session.run_until(source.duration + SETTLE_S, stop_after_fall=SETTLE_S)
    return out


def load_run(path: str | pathlib.Path, label: str | None = None, robot: str | None = None) -> Run:
    """The time series of a recording (or of a track re-simulated on ``robot``, None: its
    own); :class:`TrackError` if bad."""
    from app.tracks.mcap_reader import read_mcap

    path = pathlib.Path(path)
    contents = read_mcap(path, topics={STATE_TOPIC, *CHANNEL.values()})
    raw = [d for _, d in contents.messages.get(STATE_TOPIC, [])]
    if not raw:
        if not any(c.topic in SIDE_OF_CHANNEL for c in contents.channels.values()):
            raise TrackError(f"{path}: neither {STATE_TOPIC} nor a pointer channel: nothing to plot")
        raw = _states_by_replay(path, robot)
    try:
        msgs = [json.loads(d) for d in raw]
        t = np.array([m["t"] for m in msgs])
        run = Run(
            label=label or path.stem,
            t=t,
            zmp=_xy(msgs, "zmp", "xy"),
            zmp_ref=_xy(msgs, "zmp_ref", "xy"),
            ct_zmp=_xy(msgs, "ct_zmp", "xy"),
            com=_xy(msgs, "com", "xyz"),
            foot={"l": _xy(msgs, "foot_l", "xyz"), "r": _xy(msgs, "foot_r", "xyz")},
            swing_ref=_xy(msgs, "swing_ref", "xyz"),
            support=np.array([[m["support"][k] for k in ("x_min", "x_max", "y_min", "y_max")] for m in msgs]),
            mode=[m["mode"] for m in msgs],
            events=[(m["t"], m["event"]) for m in msgs if m.get("event")],
            pointers={},
            truncated=contents.truncated,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise TrackError(f"{path}: its {STATE_TOPIC} messages are not of the recorded form ({exc!r:.80})") from None
    for topic, side in SIDE_OF_CHANNEL.items():
        pts = []
        for ns, data in contents.messages.get(topic, []):
            try:
                pts.append((ns * 1e-9, json.loads(data)["position"]))
            except (ValueError, KeyError, TypeError):
                continue
        if pts:
            run.pointers[side] = (np.array([p[0] for p in pts]), np.array([p[1] for p in pts], dtype=float))
    return run


def _events(ax, run: Run) -> None:
    top = ax.get_ylim()[1]
    for t, e in run.events:
        if e in EVENT_COLOURS:
            ax.axvline(t, color=EVENT_COLOURS[e], lw=0.6, ls=":")
            ax.text(t, top, e, rotation=90, va="top", ha="right", fontsize=6, color=EVENT_COLOURS[e])


def _save(fig, path: pathlib.Path) -> pathlib.Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _title(runs: list[Run], what: str) -> str:
    names = " vs ".join(f"{r.label}{' (cut)' if r.truncated else ''}" for r in runs)
    return f"{what}: {names}"


def plot_zmp(runs: list[Run], path: pathlib.Path) -> pathlib.Path:
    """ZMP (measured), reference ZMP and COM in the support polygon's extents, x and y; and
    the ZMP error |r - r_ref| (the body rotator's figure of merit)."""
    fig, axes = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
    for k, run in enumerate(runs):
        c_zmp, c_ref, c_com = RUN_COLOURS[k]
        ls = "-" if k == 0 else "--"
        tag = f" ({run.label})" if len(runs) > 1 else ""
        for ax, axis in ((axes[0], 0), (axes[1], 1)):
            lo, hi = run.support[:, 2 * axis], run.support[:, 2 * axis + 1]
            if k == 0:
                ax.fill_between(run.t, lo, hi, color="tab:red", alpha=0.12, step="post", label="support polygon" + tag)
            else:
                ax.plot(run.t, lo, color="tab:red", lw=0.7, ls=ls, label="support polygon" + tag)
                ax.plot(run.t, hi, color="tab:red", lw=0.7, ls=ls)
            ax.plot(run.t, run.zmp[:, axis], color=c_zmp, lw=0.7, ls=ls, label="ZMP r" + tag)
            ax.plot(run.t, run.zmp_ref[:, axis], color=c_ref, lw=0.9, ls=ls, label="r_ref" + tag)
            ax.plot(run.t, run.com[:, axis], color=c_com, lw=1.2, ls=ls, label="COM" + tag)
        err = np.linalg.norm(run.zmp - run.zmp_ref, axis=1)
        single = np.array([m in ("SL", "SR") for m in run.mode])
        rms = float(np.sqrt(np.mean(err[single] ** 2))) if single.any() else float("nan")
        label = f"|r - r_ref|{tag}, RMS in SL/SR {rms * 100:.2f} cm"
        axes[2].plot(run.t, err * 100, color=c_zmp, lw=0.7, ls=ls, label=label)
    axes[0].set_ylabel("x (forward) [m]")
    axes[1].set_ylabel("y (left) [m]")
    axes[2].set_ylabel("ZMP error [cm]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.legend(**LEGEND)
    _events(axes[0], runs[0])
    fig.suptitle(_title(runs, "ZMP, reference ZMP and COM in the support polygon"), fontsize=10)
    return _save(fig, path)


def plot_com(runs: list[Run], path: pathlib.Path) -> pathlib.Path:
    fig, axes = plt.subplots(3, 1, figsize=(11, 7), sharex=True)
    for k, run in enumerate(runs):
        ls = "-" if k == 0 else "--"
        for i, ax in enumerate(axes):
            ax.plot(run.t, run.com[:, i], color=RUN_COLOURS[k][2], lw=1.1, ls=ls, label=f"COM ({run.label})")
            if i < 2:
                ax.plot(run.t, run.ct_zmp[:, i], color=RUN_COLOURS[k][0], lw=0.6, ls=ls, label=f"CT-ZMP ({run.label})")
    for ax, name in zip(axes, ("x (forward) [m]", "y (left) [m]", "z (height) [m]"), strict=True):
        ax.set_ylabel(name)
        ax.legend(**LEGEND)
    axes[-1].set_xlabel("t [s]")
    _events(axes[0], runs[0])
    fig.suptitle(_title(runs, "Centre of mass and cart-table ZMP"), fontsize=10)
    return _save(fig, path)


def plot_feet(runs: list[Run], path: pathlib.Path) -> pathlib.Path:
    """Both soles (x, y, z) with the operator's pointers (as applied) and the swing target."""
    fig, axes = plt.subplots(3, 1, figsize=(11, 7.5), sharex=True)
    colours = {"l": "tab:blue", "r": "tab:red"}
    for k, run in enumerate(runs):
        ls = "-" if k == 0 else "--"
        single = np.array([m in ("SL", "SR") for m in run.mode])
        for i, ax in enumerate(axes):
            for side in ("l", "r"):
                label = f"{'left' if side == 'l' else 'right'} sole ({run.label})"
                y = run.foot[side][:, i]
                ax.plot(run.t, y, color=colours[side], lw=1.1, ls=ls, alpha=1.0 - 0.4 * k, label=label)
            if k == 0:
                ref = np.where(single, run.swing_ref[:, i], np.nan)
                ax.plot(run.t, ref, color="black", lw=0.8, ls=":", label="swing target p_S_ref")
                for side, (pt, pp) in run.pointers.items():
                    tt = np.append(pt, run.t[-1]) if len(run.t) else pt
                    vv = np.append(pp[:, i], pp[-1, i])
                    ax.step(tt, vv, where="post", color=colours[side], lw=0.6, alpha=0.5, label=f"pointer {side}")
    for ax, name in zip(axes, ("x (forward) [m]", "y (left) [m]", "z (height) [m]"), strict=True):
        ax.set_ylabel(name)
        ax.legend(**LEGEND)
    axes[-1].set_xlabel("t [s]")
    _events(axes[0], runs[0])
    fig.suptitle(_title(runs, "Soles, pointers and swing target"), fontsize=10)
    return _save(fig, path)


def plot_modes(runs: list[Run], path: pathlib.Path) -> pathlib.Path:
    fig, ax = plt.subplots(figsize=(11, 1.2 + 0.6 * len(runs)))
    for k, run in enumerate(runs):
        y = len(runs) - 1 - k
        start = 0
        for i in range(1, len(run.mode) + 1):
            if i == len(run.mode) or run.mode[i] != run.mode[start]:
                t0 = run.t[start]
                t1 = run.t[i] if i < len(run.t) else run.t[-1] + (run.t[1] - run.t[0] if len(run.t) > 1 else 0.005)
                m = run.mode[start]
                ax.barh(y, t1 - t0, left=t0, height=0.6, color=MODE_COLOURS.get(m, "white"), edgecolor="none")
                if t1 - t0 > 0.15:
                    ax.text((t0 + t1) / 2, y, m, ha="center", va="center", fontsize=7)
                start = i
    ax.set_yticks(range(len(runs)), [r.label for r in reversed(runs)], fontsize=8)
    ax.set_xlabel("t [s]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in MODE_COLOURS.values()]
    ax.legend(handles, list(MODE_COLOURS), fontsize=7, ncol=5, loc="upper right", bbox_to_anchor=(1, 1.45))
    ax.set_title(_title(runs, "Modes (Fig. 4)"), fontsize=10, loc="left")
    return _save(fig, path)


def plot_recordings(
    files: list[str | pathlib.Path],
    out: str | pathlib.Path,
    labels: list[str] | None = None,
    robot: str | None = None,
) -> list[pathlib.Path]:
    """Write zmp.png, com.png, feet.png and modes.png of one or two recordings to ``out``."""
    files = list(files)
    labels = list(labels or [])
    runs = []
    for i, f in enumerate(files):
        label = labels[i] if i < len(labels) else None
        if label is None and len(files) == 2 and pathlib.Path(files[0]).stem == pathlib.Path(files[1]).stem:
            label = "AB"[i]
        runs.append(load_run(f, label, robot))
    out = pathlib.Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RecordingError(f"cannot write figures to {out}: {exc.strerror or exc}") from None
    return [
        plot_zmp(runs, out / "zmp.png"),
        plot_com(runs, out / "com.png"),
        plot_feet(runs, out / "feet.png"),
        plot_modes(runs, out / "modes.png"),
    ]
