"""The MLflow UI as a user meets it, in headless Chromium against a real ``mlflow server``.

A flow's runs are recorded through the platform's tracking helpers (tasks/tracking.py): a parent run with
its stage summary as description → an ``ablation`` stage run with two cells and an ``evaluate`` stage run
with a PNG figure. The UI must open the experiment on its runs table, show the stage runs (and the cells
under theirs) when the parent row is expanded, render the description on the parent's page, and preview
the figure on the stage run's artifacts page.
"""

from __future__ import annotations

import pytest

from tests.browser.helpers import assert_png_artifacts_load, body_text, wait_for, wait_for_text

pytestmark = pytest.mark.server

EXPERIMENT = "tiangou-ui"


def record_flow(tmp_path) -> dict[str, str]:
    """A tiny flow's runs: parent → ablation (2 cells), evaluate (figures/tracking.png); their ids."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tasks.tracking import stage_run, stage_summary_markdown, tracked_run

    ids: dict[str, str] = {}
    with tracked_run(EXPERIMENT, "transfer:tiny", config={"run": {"seed": 1}}) as parent:
        ids["parent"] = parent.run_id
        with stage_run(EXPERIMENT, "ablation", parent.run_id) as stage:
            ids["ablation"] = stage.run_id
            for variant in ("ik", "car"):
                with tracked_run(EXPERIMENT, f"Trot:{variant}", parent_run_id=stage.run_id,
                                 tags={"stage": "retarget", "variant": variant}) as cell:
                    cell.log_metrics({"foot_slip": 0.1})
                    ids[variant] = cell.run_id
        with stage_run(EXPERIMENT, "evaluate", parent.run_id) as stage:
            ids["evaluate"] = stage.run_id
            fig, ax = plt.subplots(figsize=(3.2, 2.4), dpi=100)
            ax.plot([0, 1, 2], [0.0, 0.5, 0.2])
            fig.savefig(tmp_path / "tracking.png")
            plt.close(fig)
            stage.log_artifact(tmp_path / "tracking.png", "figures")
        parent.set_description(stage_summary_markdown([
            {"stage": "ablation", "cached": False, "skipped": False, "seconds": 1.5, "metrics": {"cells": 2}},
            {"stage": "evaluate", "cached": False, "skipped": False, "seconds": 0.5, "metrics": {"return": 0.8}}]))
    return ids


def _run_link(driver, run_id: str) -> list:
    from selenium.webdriver.common.by import By

    return [a for a in driver.find_elements(By.CSS_SELECTOR, f'a[href*="/runs/{run_id}"]') if a.is_displayed()]


def _expand(driver, run_id: str) -> None:
    """Click the expander in the run-name cell of run ``run_id``'s row of the runs table."""
    from selenium.webdriver.common.by import By

    button = wait_for(driver, lambda d: d.find_elements(
        By.XPATH, f"//a[contains(@href, '/runs/{run_id}')]/ancestor::div[@role='gridcell']//button"),
        message=f"no expander on the row of run {run_id}")[0]
    button.click()


def test_ui_opens_runs_table_nests_stage_runs_and_shows_figures(browser, mlflow_ui, monkeypatch, tmp_path):
    from selenium.webdriver.common.by import By

    from tasks.tracking import EXPERIMENT_KIND, EXPERIMENT_KIND_TAG, UI_QUERY, client, ui_link

    monkeypatch.setenv("MLFLOW_TRACKING_URI", mlflow_ui)
    ids = record_flow(tmp_path)
    exp = client().get_experiment_by_name(EXPERIMENT)
    assert exp.tags[EXPERIMENT_KIND_TAG] == EXPERIMENT_KIND

    # the experiment's page (as a click in the experiments list opens it) in the Model-training view is its
    # runs table, not the GenAI "Send your first trace" page
    browser.get(f"{mlflow_ui}/#/experiments/{exp.experiment_id}?{UI_QUERY}")
    wait_for(browser, lambda d: "/runs" in d.current_url and _run_link(d, ids["parent"]),
             message="the experiment did not open on its runs table")
    assert "Send your first trace" not in body_text(browser)
    # the platform's links open the runs table, showing the parent run only until it is expanded
    browser.get(ui_link(exp.experiment_id, base=mlflow_ui))
    wait_for(browser, lambda d: _run_link(d, ids["parent"]), message="parent run not in the runs table")
    assert not _run_link(browser, ids["ablation"])
    _expand(browser, ids["parent"])
    wait_for(browser, lambda d: _run_link(d, ids["ablation"]) and _run_link(d, ids["evaluate"]),
             message="stage runs not shown under the expanded parent")
    assert not _run_link(browser, ids["ik"])  # the cells hang under their stage, not under the parent
    _expand(browser, ids["ablation"])
    wait_for(browser, lambda d: _run_link(d, ids["ik"]) and _run_link(d, ids["car"]),
             message="cells not shown under the expanded ablation stage")

    # the parent's page: its stage runs and its description (the stage summary as a Markdown table)
    browser.get(ui_link(exp.experiment_id, ids["parent"], mlflow_ui))
    wait_for_text(browser, "transfer:tiny", "Child runs", "ablation", "evaluate")
    wait_for(browser, lambda d: d.find_elements(By.XPATH, "//table[.//th[normalize-space()='stage']]"
                                                          "//td[normalize-space()='evaluate']"),
             message="the stage summary is not rendered as the run's description")

    # the evaluate stage's figure is listed and its preview loads
    widths = assert_png_artifacts_load(browser, mlflow_ui, exp.experiment_id, ids["evaluate"], ["figures/tracking.png"])
    assert widths == {"figures/tracking.png": 320}
