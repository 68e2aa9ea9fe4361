"""Prefect tasks: thin wrappers that add caching and MLflow logging around the tiangou library.

Importing this package first sets the project-local defaults for Prefect and MLflow
(:func:`tasks.settings.configure_environment`), before Prefect itself is imported.
"""

import sys
import time

#: platform module -> when this process imported it [s since the epoch] (the "import" audit event fires
#: once per module, when it is first loaded): a module whose source is newer than this runs old code
#: (flows.runners.check_worker_code asks long-lived Dask workers)
IMPORTED_AT: dict[str, float] = {}


def _record_import(event: str, args: tuple) -> None:
    if event == "import" and args and isinstance(args[0], str) and args[0].split(".")[0] in ("tiangou", "tasks", "flows"):
        IMPORTED_AT.setdefault(args[0], time.time())


sys.addaudithook(_record_import)

from tasks.settings import configure_environment  # noqa: E402 - after the hook, so its imports are timed too

configure_environment()
