"""prefect.yaml, rendered and run by Prefect's own deployment code: the pull step each deployed run starts with,
the entrypoints `prefect deploy` loads, and the parameters the server checks against each flow's schema."""

from __future__ import annotations

import asyncio
import importlib
import os
from pathlib import Path

import prefect
import pytest
import yaml
from prefect.deployments.steps.core import StepExecutionError, run_steps
from prefect.flows import load_flow_from_entrypoint
from prefect.settings import PREFECT_API_URL, temporary_settings
from prefect.utilities.callables import parameter_schema
from prefect.utilities.schema_tools.validation import validate
from prefect.utilities.templating import apply_values

from tiangou.paths import PROJECT_ROOT

PREFECT_YAML = PROJECT_ROOT / "prefect.yaml"
OLD_DIRECTORY = "{{ $TIANGOU_PROJECT | default('/opt/tiangou') }}"  # the form that failed every run


@pytest.fixture(scope="module")
def config() -> dict:
    return yaml.safe_load(PREFECT_YAML.read_text())


def _run_pull(steps: list[dict]) -> dict:
    """The pull steps as a worker runs them (`run_steps`: step outputs, blocks, variables, then ``$ENV``). The
    API URL only has to be set so no temporary server starts: steps without block/variable refs never call it."""
    with temporary_settings({PREFECT_API_URL: "http://127.0.0.1:9/api"}):
        return asyncio.run(run_steps(steps, print_function=lambda *a, **k: None))


@pytest.fixture
def pull_env(monkeypatch, tmp_path):
    monkeypatch.chdir(PROJECT_ROOT)  # restored after the test: the step changes the process's folder
    monkeypatch.delenv("PREFECT__FLOW_RUN_ID", raising=False)  # no pull-step events to emit
    project = tmp_path / "project"
    project.mkdir()
    return monkeypatch, project


def test_prefect_yaml_validates_as_prefect_deploy_reads_it(config):
    from prefect.cli.deploy._models import PrefectYamlModel

    model = PrefectYamlModel.model_validate(config)
    assert [d.name for d in model.deployments] == [d["name"] for d in config["deployments"]]
    lock = (PROJECT_ROOT / "requirements.lock").read_text()
    assert f"prefect=={config['prefect-version']}\n" in lock  # the version the image and the venv run


def test_pull_step_changes_to_tiangou_project(config, pull_env):
    monkeypatch, project = pull_env
    monkeypatch.setenv("TIANGOU_PROJECT", str(project))
    out = _run_pull(config["pull"])
    assert Path(os.getcwd()).resolve() == project.resolve()
    assert Path(out["directory"]).resolve() == project.resolve()


def test_pull_step_without_tiangou_project_fails(config, pull_env):
    monkeypatch, _ = pull_env
    monkeypatch.delenv("TIANGOU_PROJECT", raising=False)
    with pytest.raises(StepExecutionError):
        _run_pull(config["pull"])
    assert Path(os.getcwd()) == PROJECT_ROOT


def test_deploy_bakes_tiangou_project_only_when_set(config, monkeypatch, tmp_path):
    """`prefect deploy` templates the pull steps with the build/push outputs and ``remove_notset=False``
    (prefect/cli/deploy/_core.py): a set ``$TIANGOU_PROJECT`` is baked in, an unset one stays for the worker."""
    monkeypatch.delenv("TIANGOU_PROJECT", raising=False)
    assert apply_values(config["pull"], {}, remove_notset=False) == config["pull"]
    monkeypatch.setenv("TIANGOU_PROJECT", str(tmp_path))
    (step,) = apply_values(config["pull"], {}, remove_notset=False)
    assert step["prefect.deployments.steps.set_working_directory"]["directory"] == str(tmp_path)


def test_old_default_filter_never_worked(pull_env):
    """Prefect's placeholders have no Jinja filters: the old form stays a literal and the run fails."""
    monkeypatch, project = pull_env
    monkeypatch.setenv("TIANGOU_PROJECT", str(project))
    step = {"prefect.deployments.steps.set_working_directory": {"directory": OLD_DIRECTORY}}
    assert apply_values([step], {}, remove_notset=False) == [step]
    with pytest.raises(StepExecutionError):
        _run_pull([step])
    assert Path(os.getcwd()) == PROJECT_ROOT


def _deployments() -> list[dict]:
    return yaml.safe_load(PREFECT_YAML.read_text())["deployments"]


@pytest.mark.parametrize("deployment", _deployments(), ids=lambda d: d["name"])
def test_deployment_entrypoint_and_parameters(deployment, monkeypatch):
    monkeypatch.chdir(PROJECT_ROOT)  # entrypoints are relative to the project (the pull step's folder)
    path, func = deployment["entrypoint"].split(":")
    assert (PROJECT_ROOT / path).is_file(), path
    module = importlib.import_module(path.removesuffix(".py").replace("/", "."))
    assert isinstance(getattr(module, func), prefect.Flow), deployment["entrypoint"]
    # as `prefect deploy` loads it (no placeholder flow standing in for an import error)
    flow = load_flow_from_entrypoint(deployment["entrypoint"], use_placeholder_flow=False)
    assert isinstance(flow, prefect.Flow)
    params = deployment.get("parameters", {})
    flow.validate_parameters(params)  # SignatureMismatchError on a name the function does not take
    schema = parameter_schema(flow).model_dump_for_openapi()
    validate(params, schema, raise_on_error=True)  # what the server enforces on each run's parameters
    assert set(params) <= set(schema["properties"])


@pytest.mark.parametrize("deployment", _deployments(), ids=lambda d: d["name"])
def test_deployment_schedules_and_pool(deployment):
    from prefect.client.schemas.schedules import CronSchedule

    compose = yaml.safe_load((PROJECT_ROOT / "docker" / "compose.yaml").read_text())["services"]
    worker = [*compose["prefect-worker"]["entrypoint"], *compose["prefect-worker"]["command"]]
    assert deployment["work_pool"]["name"] == worker[worker.index("--pool") + 1]
    for schedule in deployment.get("schedules", []):
        CronSchedule(cron=schedule["cron"], timezone=schedule.get("timezone"))
