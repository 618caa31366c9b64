"""``freqscoot explore`` in a real headless browser: the page loads, a slider moves, the plot
and the numbers follow.

Starts the server on a free loopback port, drives Debian's ``chromium`` through
``chromedriver`` (selenium), and stops the server itself (SIGTERM to its process group,
SIGKILL after a bound). The browser and its driver are required, not optional: without
them this test fails and says how to install them (``.ci/run`` does), so a CI run cannot
pass by skipping it.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from freqscoot.config import load_config
from freqscoot.metrics import metrics_json

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
CASE = "paper-2.5bar-23kmh"
#: Bounds [s]: the server executes the notebook (imports, first evaluation) before it sends
#: the page; on the shared 2-core machine that took 10-25 s under load.
START_TIMEOUT_S, PAGE_TIMEOUT_S, UPDATE_TIMEOUT_S, STOP_TIMEOUT_S = 60, 60, 30, 15


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _descendants(pid: int) -> list[int]:
    """Child processes of ``pid``, recursively (from /proc), so none outlives the test."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _listening_addresses(port: int) -> set[str]:
    """Local IPv4/IPv6 addresses (hex, as in /proc/net/tcp*) listening on ``port``."""
    out = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(":")
            if state == "0A" and int(p, 16) == port:
                out.add(addr)
    return out


def _stop(proc: subprocess.Popen) -> None:
    pids = _descendants(proc.pid)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(STOP_TIMEOUT_S)
    for pid in pids:                       # a kernel in its own session, if it outlived the server
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.fixture
def server(tmp_path):
    port = _free_port()
    env = {**os.environ, "MPLBACKEND": "Agg", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    log = open(tmp_path / "server.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "freqscoot", "explore", "--config", CASE, "--port", str(port),
                             "--save-as", str(tmp_path / "design.toml")],
                            cwd=tmp_path, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        t0 = time.monotonic()
        while True:
            if proc.poll() is not None:
                pytest.fail(f"server exited ({proc.returncode}): {(tmp_path / 'server.log').read_text()}")
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() - t0 > START_TIMEOUT_S:
                    pytest.fail(f"server not listening after {START_TIMEOUT_S} s: {(tmp_path / 'server.log').read_text()}")
                time.sleep(0.25)
        yield port
    finally:
        _stop(proc)
        log.close()


@pytest.fixture
def browser():
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.access(p, os.X_OK)]
    if missing:
        pytest.fail(f"{', '.join(missing)} not found: apt-get install -y chromium chromium-driver "
                    "(the browser test is required; .ci/run installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    with tempfile.TemporaryDirectory(prefix="freqscoot-chromium-") as profile:
        for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage", f"--user-data-dir={profile}", "--window-size=1400,1200"):
            opts.add_argument(a)
        driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        try:
            yield driver
        finally:
            driver.quit()


def test_explorer_page_follows_a_slider(server, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import WebDriverWait

    port = server
    # Loopback only: every listening socket on the port is 127.0.0.1 (hex 0100007F).
    assert _listening_addresses(port) == {"0100007F"}
    browser.set_page_load_timeout(PAGE_TIMEOUT_S + START_TIMEOUT_S)
    browser.get(f"http://127.0.0.1:{port}/")

    def metrics_text(d):
        els = d.find_elements(By.CSS_SELECTOR, ".freqscoot-metrics")
        return els[0].text if els and "Wk RMS" in els[0].text else False

    before = WebDriverWait(browser, PAGE_TIMEOUT_S).until(metrics_text)
    plot = browser.find_element(By.CSS_SELECTOR, "img.freqscoot-psd")
    WebDriverWait(browser, PAGE_TIMEOUT_S).until(lambda d: plot.get_attribute("src"))
    png_before, src_before = plot.screenshot_as_png, plot.get_attribute("src")

    # The page shows what `freqscoot metrics` says for the case...
    cfg = load_config(CASE)
    doc = metrics_json(cfg)
    assert f"Wk RMS {doc['deck']['wk_rms']:.3f} m/s²" in before

    # ... then the speed slider moves (its readout is the slider's text input) ...
    readout = browser.find_element(By.CSS_SELECTOR, ".freqscoot-speed_kmh .widget-readout")
    readout.click()
    readout.send_keys(Keys.CONTROL, "a")
    readout.send_keys("15", Keys.ENTER)

    after = WebDriverWait(browser, UPDATE_TIMEOUT_S).until(lambda d: (t := metrics_text(d)) and t != before and t)
    WebDriverWait(browser, UPDATE_TIMEOUT_S).until(lambda d: plot.get_attribute("src") != src_before)
    # ... and the numbers are those of the design at 15 km/h, the plot is another picture.
    doc15 = metrics_json(cfg.replace(speed_kmh=15.0))
    assert f"Wk RMS {doc15['deck']['wk_rms']:.3f} m/s²" in after
    assert f"{doc15['front']['dlc']:.4f}" in after
    assert doc15["deck"]["wk_rms"] != pytest.approx(doc["deck"]["wk_rms"], rel=1e-3)
    assert plot.screenshot_as_png != png_before
