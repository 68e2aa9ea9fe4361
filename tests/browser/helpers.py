"""Waiting on a React single-page app (MLflow's UI) and checking that its images loaded.

Importable by any test that has the ``browser`` fixture (tests/browser/conftest.py)::

    from tests.browser.helpers import assert_png_artifacts_load
    assert_png_artifacts_load(browser, url, experiment_id, run_id, ["figures/fig.png"])
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

DEFAULT_TIMEOUT = 30.0


def wait_for(driver: Any, condition: Callable[[Any], Any], timeout: float = DEFAULT_TIMEOUT, message: str = "") -> Any:
    """Poll ``condition(driver)`` until it returns something truthy (returned); TimeoutException otherwise."""
    from selenium.common.exceptions import StaleElementReferenceException
    from selenium.webdriver.support.ui import WebDriverWait

    return WebDriverWait(driver, timeout, poll_frequency=0.2,
                         ignored_exceptions=(StaleElementReferenceException,)).until(condition, message)


def body_text(driver: Any) -> str:
    return driver.execute_script("return document.body ? document.body.innerText : ''")


def wait_for_text(driver: Any, *texts: str, timeout: float = DEFAULT_TIMEOUT) -> str:
    """Wait until the page's text contains every one of ``texts``; the text."""
    return wait_for(driver, lambda d: (t := body_text(d)) and all(x in t for x in texts) and t, timeout,
                    f"page never showed {texts!r} (at {driver.current_url})")


def images_loaded(driver: Any) -> list[tuple[str, int]]:
    """(src, naturalWidth) of every ``<img>`` on the page; naturalWidth 0: not loaded (yet) or broken."""
    return [(src, int(width)) for src, width in driver.execute_script(
        "return Array.from(document.images).map(i => [i.currentSrc || i.src, i.complete ? i.naturalWidth : 0])")]


def wait_images_loaded(driver: Any, min_count: int = 1, timeout: float = DEFAULT_TIMEOUT) -> list[tuple[str, int]]:
    """Wait until the page has at least ``min_count`` images and every one loaded; their (src, naturalWidth)."""
    def done(d: Any) -> list[tuple[str, int]] | None:
        images = images_loaded(d)
        return images if len(images) >= min_count and all(w > 0 for _, w in images) else None

    try:
        return wait_for(driver, done, timeout)
    except Exception as exc:
        raise AssertionError(f"images not all loaded at {driver.current_url}: "
                             f"{[(s[:80], w) for s, w in images_loaded(driver)]}") from exc


def artifact_page(base_url: str, experiment_id: str, run_id: str, path: str = "") -> str:
    """The MLflow UI's artifacts page of a run, with ``path`` selected (Model-training view)."""
    from tasks.tracking import ui_link

    return ui_link(experiment_id, run_id, base_url, "artifacts" + (f"/{path}" if path else ""))


def assert_png_artifacts_load(driver: Any, base_url: str, experiment_id: str, run_id: str, paths: Sequence[str],
                              timeout: float = DEFAULT_TIMEOUT) -> dict[str, int]:
    """Open each PNG artifact of run ``run_id`` in the MLflow UI's artifact browser; its preview's width [px].

    For each path (``figures/fig.png``) the file must be listed in the artifact tree and its preview
    image (``<img alt=path>``) must load with a non-zero natural width; then every image on the page
    must have loaded.
    """
    from selenium.webdriver.common.by import By

    widths: dict[str, int] = {}
    for path in paths:
        driver.get(artifact_page(base_url, experiment_id, run_id, path))
        name = path.rsplit("/", 1)[-1]
        wait_for(driver, lambda d, n=name: d.find_elements(
            By.CSS_SELECTOR, f'[data-testid="artifact-tree-node"][artifact-name="{n}"]'), timeout,
            f"{path} not listed among the artifacts of run {run_id}")

        def preview(d: Any, p: str = path) -> int:
            return d.execute_script(
                "const i = Array.from(document.images).find(i => i.alt === arguments[0]);"
                "return i && i.complete ? i.naturalWidth : 0;", p)

        try:
            widths[path] = wait_for(driver, preview, timeout)
        except Exception as exc:
            raise AssertionError(f"the preview of {path} (run {run_id}) never loaded: {images_loaded(driver)}") from exc
        wait_images_loaded(driver, 1, timeout)
    return widths


def video_state(driver: Any, video: Any) -> dict[str, Any]:
    """readyState, duration [s], currentTime [s], paused, error code (None) and size of a ``<video>`` element."""
    return driver.execute_script(
        "const v = arguments[0]; return {ready: v.readyState, duration: v.duration, time: v.currentTime,"
        " paused: v.paused, error: v.error ? v.error.code : null, width: v.videoWidth, height: v.videoHeight};", video)


def assert_video_plays(driver: Any, video: Any, seconds: float, tolerance: float = 0.1,
                       timeout: float = DEFAULT_TIMEOUT) -> dict[str, Any]:
    """The ``<video>`` element loads (its metadata, no decode error), lasts ``seconds`` (± ``tolerance``; a video
    holds whole frames: half a frame's period) and plays: muted, its ``currentTime`` advances past 0.3 s.
    Its last state."""
    def loaded(d: Any) -> dict[str, Any] | None:
        st = video_state(d, video)
        if st["error"] is not None:
            raise AssertionError(f"the video failed to load (MediaError {st['error']}) at {d.current_url}")
        return st if st["ready"] >= 1 and st["duration"] == st["duration"] else None  # NaN until the metadata

    try:
        st = wait_for(driver, loaded, timeout)
    except Exception as exc:
        raise AssertionError(f"the video never loaded its metadata: {video_state(driver, video)}") from exc
    assert abs(st["duration"] - seconds) <= tolerance, f"the video lasts {st['duration']} s, the walk {seconds} s"
    driver.execute_script("const v = arguments[0]; v.muted = true; window.__play_error = null;"
                          "v.play().catch(e => { window.__play_error = String(e); });", video)

    def advanced(d: Any) -> dict[str, Any] | None:
        err = d.execute_script("return window.__play_error")
        if err:
            raise AssertionError(f"play() was refused: {err}")
        s = video_state(d, video)
        return s if s["time"] > 0.3 and s["error"] is None else None

    try:
        return wait_for(driver, advanced, timeout)
    except Exception as exc:
        raise AssertionError(f"the video does not play (currentTime stays): {video_state(driver, video)}") from exc
