"""Figures of a sweep's main columns, one line per group as in the summary:
``summary.png`` (falls and feet left up; the distributions of the single-support ZMP error,
the ZMP margin and the landing error) and ``falls_by_track.png`` (falls per group and track,
for sweeps of at most 30 tracks)."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from app.replay.sweep.summary import foot_up, groups, ok

MAX_TRACKS = 30


def _box(ax, data: list[list[float]], title: str) -> None:
    ax.boxplot([d if d else [np.nan] for d in data], orientation="horizontal", widths=0.6, showfliers=True,
               flierprops={"markersize": 2})  # fmt: skip
    ax.set_title(title, fontsize=9)
    ax.grid(axis="x", alpha=0.3)


def write_figures(rows: list[dict], options: dict, folder: pathlib.Path) -> list[pathlib.Path]:
    folder.mkdir(parents=True, exist_ok=True)
    grouped = groups(rows, options)
    names = list(grouped)[::-1]  # the first group on top
    good = {n: [r for r in grouped[n] if ok(r)] for n in names}
    excludes = set(options.get("landing_error_excludes", []))
    height = 2.2 + 0.28 * len(names)
    fig, axes = plt.subplots(1, 4, figsize=(16, height), sharey=True, layout="constrained")
    y = np.arange(1, len(names) + 1)
    falls = [sum(r["fell"] for r in good[n]) for n in names]
    up = [sum(foot_up(r) for r in good[n]) for n in names]
    axes[0].barh(y, falls, color="tab:red", label="fell")
    axes[0].barh(y, up, left=falls, color="tab:orange", label="foot left up")
    axes[0].set_title("runs that fell or kept a foot up", fontsize=9)
    axes[0].legend(fontsize=7, loc="lower right")
    axes[0].set_xlim(0, max(len(grouped[n]) for n in names))
    axes[0].set_xlabel("runs", fontsize=8)
    _box(axes[1], [[r["max_zmp_error_single_support_m"] for r in good[n]] for n in names],
         "max single-support ZMP error [m]")  # fmt: skip
    _box(axes[2], [[r["min_zmp_margin_m"] for r in good[n] if r["min_zmp_margin_m"] is not None] for n in names],
         "min ZMP margin [m]")  # fmt: skip
    _box(axes[3], [[100 * e for r in good[n] if r["track"] not in excludes for e in r["landing_error_m"]]
                   for n in names], "landing error [cm]")  # fmt: skip
    if max((100 * e for r in rows if ok(r) for e in r["landing_error_m"]), default=0.0) > 20.0:
        axes[3].set_xscale("symlog", linthresh=2.0)  # a few landings metres off: the rest stays readable
    axes[0].set_yticks(y, names, fontsize=7)  # after the boxplots, which number their rows
    written = [folder / "summary.png"]
    fig.savefig(written[0], dpi=110)
    plt.close(fig)
    tracks = list(dict.fromkeys(r["track"] for r in rows))
    if 1 < len(tracks) <= MAX_TRACKS:
        share = np.array([[np.mean([r["fell"] for r in good[n] if r["track"] == t] or [np.nan]) for t in tracks]
                          for n in names])  # fmt: skip
        fig, ax = plt.subplots(figsize=(2.5 + 0.45 * len(tracks), height + 1.5), layout="constrained")
        im = ax.imshow(share, cmap="Reds", vmin=0, vmax=1, aspect="auto", origin="lower")
        ax.set_xticks(range(len(tracks)), tracks, rotation=60, ha="right", fontsize=7)
        ax.set_yticks(range(len(names)), names, fontsize=7)
        ax.set_title("share of seeds that fell", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.6)
        written.append(folder / "falls_by_track.png")
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written
