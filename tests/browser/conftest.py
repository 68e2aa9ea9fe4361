"""Headless Chromium (Debian's ``chromium`` and ``chromium-driver``) through selenium, and a real MLflow server.

The driver is started from the system's ``chromedriver`` by path, so selenium-manager never downloads a
browser or a driver; without them (or without selenium) the browser tests are skipped, saying what to install.
"""

from __future__ import annotations

import shutil

import pytest

from tests.server.conftest import mlflow_server_running

INSTALL = "install Debian's chromium and chromium-driver (apt-get install chromium chromium-driver)"


def _binary(*names: str) -> str | None:
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture(scope="session")
def browser():
    """A headless Chromium webdriver (one per session; 1280×900 window)."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed (it is in the dev extra: make setup)")
    chromium = _binary("chromium", "chromium-browser")
    driver_path = _binary("chromedriver")
    if chromium is None or driver_path is None:
        pytest.skip(f"no {'chromium' if chromium is None else 'chromedriver'} on PATH: {INSTALL}")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                "--window-size=1280,900", "--no-first-run", "--disable-extensions"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    driver.set_page_load_timeout(60)
    try:
        yield driver
    finally:
        driver.quit()


@pytest.fixture(scope="session")
def mlflow_ui(tmp_path_factory):
    """A real ``mlflow server --workers 1`` on 127.0.0.1 serving the UI and proxying artifacts; yields its URL."""
    yield from mlflow_server_running(tmp_path_factory.mktemp("mlflow-ui"))
