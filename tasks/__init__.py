"""Prefect tasks: thin wrappers that add caching and MLflow logging around the tiangou library.

Importing this package first sets the project-local defaults for Prefect and MLflow
(:func:`tasks.settings.configure_environment`), before Prefect itself is imported.
"""

from tasks.settings import configure_environment

configure_environment()
