"""Where the project's files are."""

import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
ROBOT_XML = ROOT / "assets" / "biped.xml"
RECORDINGS = ROOT / "recordings"
