"""Write the shipped pointer tracks: the paper's biped's to ``recordings/``, every other
robot's, scaled to its size (``app.tracks.generator.Stance``), to ``recordings/NAME/``
(python scripts/make_tracks.py)."""

from app.paths import shipped_tracks
from app.robots import available_robots
from app.robots.sizes import robot_dimensions, size_scale
from app.tracks.format import write_track
from app.tracks.generator import PAPER, SHIPPED, TRACK_TERRAIN, Stance

if __name__ == "__main__":
    for robot in available_robots():
        stance = PAPER if robot == "biped" else Stance(robot_dimensions(robot).stance_width / 2, size_scale(robot))
        folder = shipped_tracks(robot)
        for name, make in SHIPPED.items():
            b = make(stance=stance)
            meta = {"generator": f"app.tracks.generator {name}", "terrain": TRACK_TERRAIN.get(name, "flat")}
            if robot != "biped":
                meta["robot"] = robot
            write_track(folder / f"{name}.mcap", b.samples, meta)
            print(f"{folder.name}/{name}.mcap: {b.t:.1f} s, {len(b.samples)} samples")
