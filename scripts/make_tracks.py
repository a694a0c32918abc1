"""Write the shipped pointer tracks to ``recordings/`` (python scripts/make_tracks.py)."""

from app.paths import RECORDINGS
from app.tracks.format import write_track
from app.tracks.generator import SHIPPED, TRACK_TERRAIN

if __name__ == "__main__":
    for name, make in SHIPPED.items():
        b = make()
        meta = {"generator": f"app.tracks.generator {name}", "terrain": TRACK_TERRAIN.get(name, "flat")}
        write_track(RECORDINGS / f"{name}.mcap", b.samples, meta)
        print(f"recordings/{name}.mcap: {b.t:.1f} s, {len(b.samples)} samples")
