"""Pointer tracks: the MCAP format (:mod:`.format`), reading any MCAP file whole or cut
(:mod:`.mcap_reader`), and writing tracks the way an operator moves (:mod:`.generator`)."""

from app.session.sources import PointerSample
from app.tracks.format import read_track, write_track

__all__ = ["PointerSample", "read_track", "write_track"]
