"""Exceptions of the application; each message says what to do about it."""


class AppError(Exception):
    """Base class of the application's errors."""


class TrackError(AppError):
    """A pointer track (MCAP file) cannot be read: missing, corrupt or of the wrong shape."""


class UnknownChoiceError(AppError, ValueError):
    """A name or number that does not exist (a terrain, a scenario); the message lists the choices."""
