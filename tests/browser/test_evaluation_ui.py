"""The evaluation as a user opens it: the HTML report in headless Chromium, and the evaluation in the MLflow UI.

The report is the one `tiangou evaluate` writes for the committed command-following policy; every figure in
it must load. The MLflow UI test runs the real evaluate flow against a real ``mlflow server``, opens the
flow's parent run, finds the evaluation run nested under it and previews its figures.
"""

from __future__ import annotations

import pytest

from tests.browser.helpers import (
    artifact_page,
    assert_png_artifacts_load,
    assert_video_plays,
    body_text,
    wait_for,
    wait_for_text,
    wait_images_loaded,
)
from tests.evaluate.conftest import BUNDLE, TINY_EVALUATE, register_bundle


def walk_seconds(e) -> dict[str, float]:
    """Each filmed walk's length [s] (standing start included) under the ``evaluate`` section ``e``."""
    return {"sequence": e.start_s + e.sequence_seconds, "load_mid_walk": e.start_s + e.mobility.seconds,
            "push": e.start_s + e.robustness.seconds, "sequence_mujoco": e.start_s + e.sequence_seconds}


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
    # every video of the report loads, lasts its walk and plays
    from selenium.webdriver.common.by import By

    videos = browser.find_elements(By.CSS_SELECTOR, "video[data-walk]")
    seconds = walk_seconds(cfg.evaluate)
    assert sorted(v.get_attribute("data-walk") for v in videos) == sorted(seconds)
    for v in videos:
        st = assert_video_plays(browser, v, seconds[v.get_attribute("data-walk")], 0.5 / cfg.evaluate.video.fps + 0.02)
        panels = 2 if v.get_attribute("data-walk") == "sequence" else 1
        assert (st["width"], st["height"]) == (panels * cfg.evaluate.video.width, cfg.evaluate.video.height)


@pytest.mark.server
def test_mlflow_ui_shows_the_evaluation_under_the_flow(browser, mlflow_ui, monkeypatch, tmp_path):
    from flows.evaluate import evaluate_flow
    from tasks.tracking import client, ui_link
    from tests.browser.test_mlflow_ui import _expand, _run_link

    monkeypatch.setenv("MLFLOW_TRACKING_URI", mlflow_ui)
    version = register_bundle(BUNDLE.read_bytes(), tmp_path / "policy", experiment="tiangou-ui-evaluate")["version"]
    out = evaluate_flow(None, [*TINY_EVALUATE, "evaluate.robustness.enabled=false"], version=int(version))
    from tiangou.config import load_config

    seconds = walk_seconds(load_config(overrides=TINY_EVALUATE).evaluate)
    assert sorted(out["candidate"]["videos"]) == sorted(f"videos/{n}.webm" for n in ("sequence", "load_mid_walk",
                                                                                       "sequence_mujoco"))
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

    # the videos in the MLflow UI's artifact view: listed, previewed in its player, lasting the walk, playing
    from selenium.webdriver.common.by import By

    for path in out["candidate"]["videos"]:
        browser.get("about:blank")
        browser.get(artifact_page(mlflow_ui, exp, child, path))
        name = path.rsplit("/", 1)[-1]
        wait_for(browser, lambda d, n=name: d.find_elements(
            By.CSS_SELECTOR, f'[data-testid="artifact-tree-node"][artifact-name="{n}"]'),
            message=f"{path} not listed among the artifacts")
        player = wait_for(browser, lambda d: d.find_elements(By.CSS_SELECTOR, 'video[aria-label="video"]'),
                          message=f"no video player for {path}")[0]
        fps = load_config(overrides=TINY_EVALUATE).evaluate.video.fps
        assert_video_plays(browser, player, seconds[name.removesuffix(".webm")], 0.5 / fps + 0.02)
