"""Replay: a recording or track back into a session (:mod:`.loading`), headless replay and ``--verify``, ``--set``."""
