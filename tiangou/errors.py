"""The exception hierarchy of the platform.

Every error a user can cause by bad input derives from :class:`TiangouError`, so the CLI can print
its message and exit non-zero without a traceback.
"""


class TiangouError(Exception):
    """Base class of every user-facing error."""


class ConfigError(TiangouError):
    """A configuration file or override is wrong; the message names the file and key."""


class RobotSpecError(ConfigError):
    """A robot description (YAML or URDF) is wrong; the message names the file and field."""


class DataError(TiangouError):
    """An input data file is malformed; the message names the file, column or field, and row."""


class TrainingDiverged(TiangouError):
    """A training run produced NaN or inf in its losses or actions."""


class DeployError(TiangouError):
    """A policy push failed or was rejected, or a deploy input (key, bundle, registry entry) is wrong."""
