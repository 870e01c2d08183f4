"""A written report rendered by headless Chromium: every image loads, and a missing one shows.

Needs Chromium (Debian: ``apt-get install chromium``; .ci/run installs it). Without it the
browser tests are skipped, unless ``STICKSLIP_REQUIRE_BROWSER=1`` (set by .ci/run), where
they fail: CI must not pass by skipping them. The error-path tests use a fake browser script
and always run.
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

import pytest

from helpers import require_chromium
from stickslip.report import Report
from stickslip.report.browser import BrowserError, check_rendering, find_chromium, parse_dom

TITLE = "Browser check – stick-slip"


def _write_report(directory: Path) -> Path:
    """Two real matplotlib PNGs (one with an SVG beside it), a table, a link to data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (directory / "fig").mkdir()
    for name, freq in (("cycle", 1.0), ("diagram", 2.0)):
        fig, ax = plt.subplots(figsize=(4, 3), dpi=60)
        ax.plot([i / 20 for i in range(21)], [((i * freq) % 7) / 7 for i in range(21)])
        ax.set_title(name)
        fig.savefig(directory / "fig" / f"{name}.png")
        if name == "cycle":
            fig.savefig(directory / "fig" / f"{name}.svg")
        plt.close(fig)
    (directory / "cycle.csv").write_text("t,omega_l\n0,1\n")

    r = Report(TITLE, subtitle="report infrastructure test")
    r.note("Synthetic data, not measured.")
    r.section("Figures")
    r.figure("fig/cycle.png", "A limit cycle.", svg="fig/cycle.svg")
    r.paragraph("Filler text so the second figure is far below the first screen. " * 80)
    r.figure("fig/diagram.png", "A diagram.")
    r.section("Data")
    r.table(["t [s]", "omega_l [rad/s]"], [[0.0, 1.0], [0.5, float("nan")]])
    r.links([("cycle (CSV)", "cycle.csv")])
    return r.write(directory)


def test_report_renders_with_all_images(tmp_path):
    chromium = require_chromium()
    index = _write_report(tmp_path)
    check = check_rendering(index, chromium=chromium)
    assert check.status == "ok", check
    assert check.images_loaded == check.images_total == 2
    assert check.ok and check.missing_images == ()
    assert check.title == TITLE
    assert check.dom_bytes > index.stat().st_size // 2


def test_missing_image_is_detected(tmp_path):
    chromium = require_chromium()
    index = _write_report(tmp_path)
    (tmp_path / "fig" / "diagram.png").unlink()
    check = check_rendering(index, chromium=chromium)
    assert check.status == "missing-images", check
    assert (check.images_loaded, check.images_total) == (1, 2)
    assert check.missing_images == ("fig/diagram.png",)
    assert not check.ok


def test_corrupt_image_is_detected(tmp_path):
    chromium = require_chromium()
    # the file exists (write() is satisfied) but is no image: only a browser can tell
    index = _write_report(tmp_path)
    (tmp_path / "fig" / "cycle.png").write_bytes(b"not a png")
    check = check_rendering(index, chromium=chromium)
    assert check.status == "missing-images" and check.missing_images == ("fig/cycle.png",)


# -- error paths, with a fake browser (no Chromium needed) -----------------------------------


def _fake_browser(tmp_path: Path, body: str) -> str:
    path = tmp_path / "fake-chromium"
    path.write_text(f"#!/bin/sh\n{body}\n")
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


@pytest.fixture
def page(tmp_path) -> Path:
    return Report("t").write(tmp_path)


posix_only = pytest.mark.skipif(sys.platform == "win32", reason="POSIX shell scripts")


@posix_only
def test_timeout_kills_the_browser_and_its_children(tmp_path, page):
    # the child keeps the output pipe open: without killing the whole group this would hang
    # (a hang is left to the test runner's timeout; no wall-clock assertion here)
    pids = tmp_path / "pids"
    fake = _fake_browser(tmp_path, f"echo starting >&2\nsleep 60 &\necho $$ $! > {pids}\n"
                                   "sleep 60")
    with pytest.raises(BrowserError, match=r"(?s)within 1 s and was killed.*starting"):
        check_rendering(page, timeout=1, chromium=fake)
    for pid in map(int, pids.read_text().split()):  # the browser and its child are gone
        _assert_gone(pid)


def _assert_gone(pid: int) -> None:
    """The process ``pid`` no longer runs (reaped, or a zombie of a killed group); SIGKILL is
    delivered asynchronously, so the check is repeated for a moment before it fails."""
    import time

    state = ""
    for _ in range(100):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        status = Path(f"/proc/{pid}/status")
        state = status.read_text() if status.exists() else ""
        if "State:\tZ" in state:
            return
        time.sleep(0.05)
    raise AssertionError(f"process {pid} still runs after the timeout: {state[:80]!r}")


@posix_only
def test_nonzero_exit_reports_stderr_tail(tmp_path, page):
    fake = _fake_browser(tmp_path, "echo 'ERROR:dbus/bus.cc Failed to connect to the bus' >&2\n"
                                   "echo 'real problem: cannot open display' >&2\nexit 3")
    with pytest.raises(BrowserError, match="exited with status 3") as info:
        check_rendering(page, chromium=fake)
    assert "real problem: cannot open display" in str(info.value)
    assert "dbus" not in str(info.value)  # the harmless noise is left out


@posix_only
def test_empty_output_is_an_error(tmp_path, page):
    with pytest.raises(BrowserError, match="printed no DOM"):
        check_rendering(page, chromium=_fake_browser(tmp_path, "exit 0"))


def test_missing_browser_and_missing_page(tmp_path, page, monkeypatch):
    monkeypatch.setenv("STICKSLIP_CHROMIUM", str(tmp_path / "no-such-browser"))
    assert find_chromium() is None
    with pytest.raises(BrowserError, match="Chromium not found.*STICKSLIP_CHROMIUM"):
        check_rendering(page)
    with pytest.raises(Exception, match="is not a file"):
        check_rendering(tmp_path / "nothing.html", chromium="chromium")


def test_env_var_selects_the_browser(tmp_path, monkeypatch):
    fake = _fake_browser(tmp_path, "exit 0")
    monkeypatch.setenv("STICKSLIP_CHROMIUM", fake)
    assert find_chromium() == fake


def test_parse_dom_reads_body_attributes_and_title():
    dom = ('<html><head><title> A &amp; B </title></head><body data-status="missing-images" '
           'data-images-total="3" data-images-loaded="1" data-missing-images="a.png b.png">'
           '<svg><title>not this</title></svg></body></html>')
    check = parse_dom(dom)
    assert (check.status, check.images_total, check.images_loaded) == ("missing-images", 3, 1)
    assert check.title == "A & B" and check.missing_images == ("a.png", "b.png")
    assert parse_dom("<html><body></body></html>").status == "no-status"
