"""A headless Chromium, to look at the web map as a user's browser shows it.

The web map (:mod:`roadss.workflows.web_map`) is tested, timed and photographed in a real
browser: Chromium and ChromeDriver from the system's packages (Debian's ``chromium`` and
``chromium-driver``, which ``.ci/run`` installs), driven by Selenium. The browser starts with a
new empty profile and without its background services (updates, sync, safe browsing), which
would otherwise try the network at every start; its console and network events are logged so
that a test can tell an error or a request.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

__all__ = ["BrowserMissing", "chromium", "find_chromium"]

_BROWSERS = ("chromium", "chromium-browser", "google-chrome")
_DRIVERS = ("chromedriver",)
_FLAGS = (
    "--headless=new",
    "--no-sandbox",  # as root in a container, Chromium's sandbox cannot start
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
)


class BrowserMissing(RuntimeError):
    """No Chromium, ChromeDriver or Selenium on this machine (the message says which)."""


def _which(names, variable):
    given = os.environ.get(variable)
    if given:
        return given if Path(given).exists() else None
    for name in names:
        found = shutil.which(name)
        if found:
            return found
    return None


def find_chromium() -> tuple:
    """The Chromium and ChromeDriver executables, from the environment or the PATH.

    ``ROADSS_CHROMIUM`` and ``ROADSS_CHROMEDRIVER`` name them where they are not on the PATH.

    Returns
    -------
    (str, str)
        The browser and its driver.

    Raises
    ------
    BrowserMissing
        Naming what is missing and how to install it.
    """
    browser = _which(_BROWSERS, "ROADSS_CHROMIUM")
    driver = _which(_DRIVERS, "ROADSS_CHROMEDRIVER")
    if browser is None or driver is None:
        missing = " and ".join(
            name for name, path in (("chromium", browser), ("chromedriver", driver)) if not path
        )
        raise BrowserMissing(
            f"no {missing} on this machine (Debian: apt-get install chromium chromium-driver; "
            "or set ROADSS_CHROMIUM and ROADSS_CHROMEDRIVER)"
        )
    return browser, driver


@contextmanager
def chromium(width: int = 1200, height: int = 800):
    """A headless Chromium driven by Selenium, closed on exit.

    Parameters
    ----------
    width, height : int
        The window's size [CSS px].

    Yields
    ------
    selenium.webdriver.Chrome
        The driver, logging the console (``driver.get_log("browser")``) and the network
        events (``driver.get_log("performance")``).

    Raises
    ------
    BrowserMissing
        If Selenium, Chromium or ChromeDriver is missing.
    """
    try:  # optional: only the web map's tests, benchmark and screenshots need a browser
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise BrowserMissing("selenium is not installed (pip install selenium)") from None
    browser, driver_path = find_chromium()
    os.environ.setdefault("SE_AVOID_STATS", "true")  # Selenium would report usage online
    profile = tempfile.mkdtemp(prefix="roadss-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for flag in _FLAGS + (f"--window-size={width},{height}", f"--user-data-dir={profile}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
