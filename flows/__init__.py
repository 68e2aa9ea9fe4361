"""Prefect flows composing the tasks, and the ``tiangou`` CLI on top of them (:mod:`flows.cli`)."""

import tasks  # noqa: F401  (sets project-local Prefect/MLflow defaults before Prefect is imported)
