"""An operator who raises, carries and lowers a pointer in one gesture (issue 18), over
paces and seeds: falls, steps and every landing's distance to its pointer.

    python scripts/carry_at_once.py [--seeds 0-1] [--set late_before_clear=false]

One line per side step out (0, 5, 10 cm), carry and lowering time [s] and seed (the track of
``app.tracks.generator.carried_at_once``)."""

from __future__ import annotations

import argparse
import itertools

from app.replay.settings import apply_settings
from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.generator import carried_at_once
from controller import ControllerConfig

PACES = ((0.2, 0.1), (0.4, 0.2), (0.6, 0.3))  # (carry, lower) [s]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-1", help="e.g. 0-4 or 0,2")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="as replay --set")
    a = ap.parse_args()
    lo, _, hi = a.seeds.partition("-")
    seeds = list(range(int(lo), int(hi) + 1)) if hi else [int(x) for x in a.seeds.split(",")]
    print(" wide carry lower seed fell steps  landing errors [cm]")
    worst = []
    for wide, (carry, lower), seed in itertools.product((0.0, 0.05, 0.1), PACES, seeds):
        b = carried_at_once(wide, carry, lower)
        cfg = apply_settings(SessionConfig.seeded(ControllerConfig.default(), seed), a.set)
        s = Session(SampleSource(b.samples), cfg)
        s.run_until(b.t)
        m = s.metrics
        worst.append(max(m.landing_error_m, default=0.0))
        errors = " ".join(f"{100 * e:5.1f}" for e in m.landing_error_m)
        print(f"{wide:5.2f} {carry:5.2f} {lower:5.2f} {seed:4} {'yes' if m.fell else 'no':>4} {m.steps:5}  {errors}")
    over = sum(w > 0.02 for w in worst)
    print(f"{len(worst)} runs: {over} land a foot more than 2 cm from its pointer, the worst {100 * max(worst):.1f} cm")


if __name__ == "__main__":
    main()
