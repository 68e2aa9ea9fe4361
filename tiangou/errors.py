"""The exception hierarchy of the platform.

Every error a user can cause by bad input derives from :class:`TiangouError`, so the CLI can print
its message and exit non-zero without a traceback. Keep the hierarchy at most two levels below
:class:`TiangouError` and define every class here: ``flows/cli.py`` recognises Prefect's log lines
of these errors by the class names it collects (two levels deep) when it is imported.
"""

from __future__ import annotations

from typing import Any


class TiangouError(Exception):
    """Base class of every user-facing error."""


class ConfigError(TiangouError):
    """A configuration file or override is wrong; the message names the file and key."""


class RobotSpecError(ConfigError):
    """A robot description (YAML or URDF) is wrong; the message names the file and field."""


class DataError(TiangouError):
    """An input data file is malformed; the message names the file, column or field, and row."""


class UnsafeCheckpoint(DataError):
    """A checkpoint holds pickled objects beyond tensors, state dicts, numbers and strings.

    Loading such a file would run whatever code its pickle names, so it is refused unread; the
    message names the file and the first object that is not plain data.
    """


class UnsafeRecord(TiangouError):
    """A cached stage record was not written by the platform's JSON serializer (:mod:`tasks.stage_store`)."""


class InUseError(TiangouError):
    """A state file (a BO study) is held by another writer; the message names the file and the holder."""


class TrialFailed(TiangouError):
    """An objective's verdict that its configuration failed (a BO trial, not the study, failed).

    A BO study records the trial as failed and goes on; any other exception from a trial is a bug
    or a bad setup and stops the study.
    """


class TrainingDiverged(TrialFailed):
    """A training run produced NaN or inf in its losses or actions."""


class Fell(TiangouError):
    """The simulated Go1 fell (base too low or tilted); carries the partial log.

    gait: the gait it was in; t: simulated time of the fall [s]; height: base height then [m]
    (the fall test is ``height < 0.12 m`` or ``|roll|, |pitch| > 1 rad``); log: the partial Go1 log
    (a :class:`pandas.DataFrame`, schema :mod:`tiangou.motion.go1_log`), or None.
    ``args`` stays ``(message, log)`` for callers that read the partial log as ``exc.args[1]``.
    """

    def __init__(self, gait: str, t: float, height: float, log: Any = None, reason: str = ""):
        self.gait, self.t, self.height, self.log, self.reason = str(gait), float(t), float(height), log, reason
        why = f" ({reason})" if reason else ""
        message = (f"the simulated Go1 fell in gait {self.gait!r} at t={self.t:.2f} s, base height {self.height:.3f} m"
                   f"{why}; the gait programme or the MPC settings (conf/gaits.yaml, --set gaits.…) cannot keep it up")
        super().__init__(message, log)

    def __str__(self) -> str:  # the message alone, not the tuple (message, log)
        return str(self.args[0])

    def __reduce__(self):  # picklable (Prefect and Dask ship task exceptions between processes)
        return type(self), (self.gait, self.t, self.height, self.log, self.reason)


class DeployError(TiangouError):
    """A policy push failed or was rejected, or a deploy input (key, bundle, registry entry) is wrong."""


class BundleLayoutError(DeployError):
    """A deploy bundle's policy layout is malformed or incomplete; the message names the field."""


class SafetyLimitsMismatch(DeployError):
    """A policy was trained under other command limits (:class:`tiangou.robots.safety.SafetyLimits`) than the
    robot agent enforces; the message names both values of each limit that differs."""


class EncodeError(TiangouError):
    """A video could not be encoded (the message says which file and why)."""


class RenderUnavailable(TiangouError):
    """The machine cannot render with this simulator (its message says what to install)."""


class ServiceError(TiangouError):
    """A service of the stack did not come up, or its database is unreachable (:mod:`tasks.services`)."""


class LocalServerError(TiangouError):
    """The local Prefect server did not come up (its log is named; :mod:`flows.local_server`)."""


class ExportMismatch(RuntimeError):
    """An exported policy disagrees with the PyTorch actor beyond the tolerance (a bug, not bad input: so not
    a :class:`TiangouError`)."""
