"""The evaluation as a user opens it: the HTML report in headless Chromium, and the evaluation in the MLflow UI.

The report is the one `tiangou evaluate` writes for the committed command-following policy; every figure in
it must load. The MLflow UI test runs the real evaluate flow against a real ``mlflow server``, opens the
flow's parent run, finds the evaluation run nested under it and previews its figures.
"""

from __future__ import annotations

import pytest

from tests.browser.helpers import (
    assert_png_artifacts_load,
    body_text,
    wait_for,
    wait_for_text,
    wait_images_loaded,
)
from tests.evaluate.conftest import BUNDLE, TINY_EVALUATE, register_bundle

FIGURES = ["fig12_forward_tracking", "fig13_turn_tracking", "fig14_fr_hip", "fig15_body", "fig16_mobility",
           "fig17_load_and_turn", "fig_robustness"]


def test_report_opens_and_every_figure_loads(browser, tmp_path):
    from tiangou.config import load_config
    from tiangou.evaluate.suite import evaluate_bundle, write_outputs

    cfg = load_config(overrides=TINY_EVALUATE)
    ev = evaluate_bundle(BUNDLE.read_bytes(), cfg)
    files = write_outputs(ev, cfg.evaluate, tmp_path, title="Report under test")
    browser.get(files["report"].as_uri())
    text = wait_for_text(browser, "Report under test", "Summary beside the paper", "Command tracking")
    images = wait_images_loaded(browser, min_count=len(FIGURES))
    assert len(images) == len(FIGURES) and all(src.startswith("data:image/png;base64,") for src, _ in images)
    assert all(w == 720 for _, w in images), images  # 8 in × 90 dpi: every PNG decoded whole
    assert "1.233" in text and ("pass" in text or "fail" in text)


@pytest.mark.server
def test_mlflow_ui_shows_the_evaluation_under_the_flow(browser, mlflow_ui, monkeypatch, tmp_path):
    from flows.evaluate import evaluate_flow
    from tasks.tracking import client, ui_link
    from tests.browser.test_mlflow_ui import _expand, _run_link

    monkeypatch.setenv("MLFLOW_TRACKING_URI", mlflow_ui)
    version = register_bundle(BUNDLE.read_bytes(), tmp_path / "policy", experiment="tiangou-ui-evaluate")["version"]
    out = evaluate_flow(None, [*TINY_EVALUATE, "evaluate.robustness.enabled=false"], version=int(version))
    parent, child = out["parent_run_id"], out["candidate"]["mlflow_run_id"]
    exp = client().get_run(parent).info.experiment_id

    browser.get(ui_link(exp, base=mlflow_ui))
    wait_for(browser, lambda d: _run_link(d, parent), message="the evaluate flow's parent run is not in the runs table")
    assert "Send your first trace" not in body_text(browser)
    _expand(browser, parent)
    wait_for(browser, lambda d: _run_link(d, child), message="the evaluation run is not nested under the flow's run")

    browser.get(ui_link(exp, parent, mlflow_ui))
    wait_for_text(browser, f"evaluate:v{version}", "Child runs", f"evaluate:candidate v{version}")
    for name in ("fig12_forward_tracking", "fig14_fr_hip", "fig17_load_and_turn"):
        browser.get("about:blank")  # a fresh load per figure: a hash change alone keeps the previous preview
        widths = assert_png_artifacts_load(browser, mlflow_ui, exp, child, [f"figures/{name}.png"])
        assert widths[f"figures/{name}.png"] == 720
