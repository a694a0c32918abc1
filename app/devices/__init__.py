"""Pointer devices over Zenoh (``biped-teleop device ...``): a track player, a keyboard, a SpaceMouse."""
