"""Prefect flows composing the tasks, and the ``tiangou`` CLI on top of them (:mod:`flows.cli`).

Importing the package prepares what every flow and command needs before it loads Prefect or a
configuration: importing :mod:`tasks` sets the Prefect/MLflow defaults, :func:`tasks.settings.prepare_state`
makes the state folder (Prefect makes its home there when it is imported), and the flow-level sections
(``run``, ``transfer``, ``sweep``, ``compare``) are registered with the configuration loader.
"""

from flows.sections import register_flow_sections
from tasks.settings import prepare_state

prepare_state()
register_flow_sections()
