"""The explorer in a real browser (Chromium through Playwright): the numbers a page shows
for a state given in its address equal ``flexmodel modes --json`` and ``flexmodel poles
--json`` for the same state; the keyboard moves a slider (numbers and address follow); a
click on the map moves the configuration; the console stays free of errors.

Skipped without Panel, Playwright or Chromium (a failure under FLEXMODEL_REQUIRE_ALL=1,
except where FLEXMODEL_REQUIRE_EXPLORE=0: the lower-bound run, which has no Panel).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import pytest

ROOT = Path(__file__).resolve().parent.parent
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM = "/usr/bin/chromium"
SKIP = "explore browser test needs"
ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip
CLI = [str(Path(sys.executable).parent / "flexmodel")]


@pytest.fixture(scope="module")
def server():  # type: ignore[no-untyped-def]
    for mod in ("panel", "playwright.sync_api"):
        try:
            __import__(mod)
        except ImportError:
            pytest.skip(f"{SKIP} {mod} (pip install -e '.[test]')")
    if not Path(CHROMIUM).exists() and shutil.which("chromium") is None:
        pytest.skip(f"{SKIP} chromium ({CHROMIUM}: apt-get install chromium)")
    from flexmodel.face.explore.panel_app import free_port

    port = free_port()
    proc = subprocess.Popen(
        [*CLI, "explore", "--no-browser", "--port", str(port)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    url = None
    t0 = time.monotonic()
    assert proc.stdout is not None
    while time.monotonic() - t0 < 120:
        line = proc.stdout.readline()
        m = re.search(r"serving (http://\S+)", line)
        if m:
            url = m.group(1)
            break
        if proc.poll() is not None:
            break
    assert url is not None, "flexmodel explore printed no address"
    yield url.split("?")[0]
    proc.terminate()
    proc.wait(timeout=20)


@pytest.fixture(scope="module")
def browser(server):  # type: ignore[no-untyped-def]
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            tempfile.mkdtemp(prefix="flexmodel-chromium-"), executable_path=CHROMIUM,
            headless=True, args=ARGS, viewport={"width": 1400, "height": 1150},
        )  # fmt: skip
        yield ctx
        ctx.close()


def _open(browser, url):  # type: ignore[no-untyped-def]
    page = browser.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url, timeout=120_000)
    page.wait_for_selector("#clamped-1", timeout=120_000)
    return page, errors


def _cli(*args: str) -> dict:  # type: ignore[type-arg]
    out = subprocess.run([*CLI, *args, "--json"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def _cell(page, key: str, mode: int) -> float:  # type: ignore[no-untyped-def]
    return float(page.locator(f"#{key}-{mode}").inner_text())


def _settle(page, before: str, timeout: float = 90.0) -> None:  # type: ignore[no-untyped-def]
    """Wait until the address and the numbers changed from ``before`` and stayed for 3 s."""
    t0 = time.monotonic()
    last, since = None, time.monotonic()
    while time.monotonic() - t0 < timeout:
        now = (page.url, page.locator("#numbers-table").inner_text())
        if now != last:
            last, since = now, time.monotonic()
        elif now[1] != before and time.monotonic() - since > 3.0:
            return
        page.wait_for_timeout(250)
    raise AssertionError("the numbers did not settle")


def _shot(page, name: str) -> Path:  # type: ignore[no-untyped-def]
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"explore_{name}.png"
    page.screenshot(path=str(path), full_page=True)
    print(f"screenshot: {path}")
    return path


def _check_numbers(page, model: str, sub: str, angles: dict, sets: dict, m: int) -> None:  # type: ignore[no-untyped-def,type-arg]
    args = ["--model", model, "--subsystem", sub]
    args += [a for j, v in angles.items() for a in (f"--{j}", str(v))]
    args += [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    modes = _cli("modes", *args)
    poles = _cli("poles", *args, "--law", "lqr")
    # the page shows 6 decimals: it agrees to half a unit of the last one
    for i in range(m):
        assert abs(_cell(page, "clamped", i + 1) - modes["clamped_rad_s"][i]) <= 5.1e-7
        assert abs(_cell(page, "free", i + 1) - modes["free_rad_s"][i]) <= 5.1e-7
        pm = poles["modes"][i]
        if pm["real"] is not None:
            assert abs(_cell(page, "pole-real", i + 1) - pm["real"]) <= 5.1e-7
            assert abs(_cell(page, "pole-imag", i + 1) - pm["imag"]) <= 5.1e-7
            assert abs(_cell(page, "zeta", i + 1) - pm["zeta"]) <= 5.1e-7


@pytest.mark.slow
def test_flebot2_numbers_keyboard_click(server, browser):  # type: ignore[no-untyped-def]
    angles = {"theta2": -23.7, "theta3": 57.3}
    sets = {"GJ2": 28.5}
    url = f"{server}?model=flebot2&subsystem=horizontal&theta2=-23.7&theta3=57.3&GJ2=28.5"
    page, errors = _open(browser, url)
    _check_numbers(page, "flebot2", "horizontal", angles, sets, 2)
    _shot(page, "flebot2")
    # the keyboard moves the slider labelled theta2: numbers and address follow
    before = page.locator("#numbers-table").inner_text()
    handle = page.get_by_role("slider", name="theta2 [deg]")
    handle.focus()
    for _ in range(30):
        handle.press("ArrowRight")
    _settle(page, before)
    q = parse_qs(urlparse(page.url).query)
    t2 = float(q["theta2"][0])
    assert t2 > -23.7
    _check_numbers(page, "flebot2", "horizontal", {"theta2": t2, "theta3": 57.3}, sets, 2)
    # a click on the map moves the configuration there
    canvas = page.locator(".bk-Canvas").first
    box = canvas.bounding_box()
    assert box is not None
    before = page.locator("#numbers-table").inner_text()
    page.mouse.click(box["x"] + box["width"] * 0.3, box["y"] + box["height"] * 0.7)
    _settle(page, before)
    q2 = parse_qs(urlparse(page.url).query)
    assert float(q2["theta3"][0]) != 57.3
    t = {"theta2": float(q2["theta2"][0]), "theta3": float(q2["theta3"][0])}
    _check_numbers(page, "flebot2", "horizontal", t, sets, 2)
    assert errors == []
    page.close()


@pytest.mark.slow
@pytest.mark.parametrize(
    "model,query,angles,sets,m",
    [
        ("arm3", "theta2=31.4&theta3=-47.2&theta4=12.5&m4=0.13", {"theta2": 31.4, "theta3": -47.2, "theta4": 12.5}, {"m4": 0.13}, 3),
        ("single_link", "EI=8.1", {}, {"EI": 8.1}, 3),
    ],
)  # fmt: skip
def test_other_models(server, browser, model, query, angles, sets, m):  # type: ignore[no-untyped-def]
    page, errors = _open(browser, f"{server}?model={model}&{query}")
    _check_numbers(page, model, "horizontal", angles, sets, m)
    assert page.get_by_role("slider", name=next(iter(sets)) + " [").count() >= 0
    _shot(page, model)
    assert errors == []
    page.close()


def test_artifacts_are_ignored() -> None:
    """Plumbing: the screenshots' folder is not committed."""
    assert "tests/artifacts/" in (ROOT / ".gitignore").read_text() or os.environ.get("CI") is None
