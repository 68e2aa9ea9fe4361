"""Prefect tasks: thin wrappers that add caching and MLflow logging around the tiangou library.

Importing this package first sets the project-local defaults for Prefect and MLflow
(:func:`tasks.settings.configure_environment`: environment variables only), before Prefect itself is
imported. It makes no folder and installs nothing: the state folder is made by what writes to it
(:func:`tasks.settings.prepare_state` before a flow imports Prefect), and the import record of long-lived
Dask workers is installed where it is read (:mod:`tasks.import_times`).
"""

from tasks.settings import configure_environment

configure_environment()
