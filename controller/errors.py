"""Exceptions of the controller package; each message says what to do about it."""


class ControllerError(Exception):
    """Base class of every error raised by ``controller``."""


class ModelError(ControllerError):
    """The robot description cannot be used (missing frame, wrong joint count, bad file)."""


class ConfigError(ControllerError):
    """A configuration value is out of its documented range."""
