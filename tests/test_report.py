"""coopmanip report in a real headless browser (Playwright driving the system's Chromium): a
report of every kind of folder loads offline without a console error, every plot renders, and
the numbers it shows are the saved ones (metrics.json, results.parquet, targets.json)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from coopmanip.errors import CoopmanipError
from coopmanip.experiments.campaign import statistics
from coopmanip.experiments.html_report import folder_kind, write_report

DOCS = Path(__file__).resolve().parent.parent / "docs"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI needs the system Chromium (make install puts it there)")
        pytest.skip("no system Chromium here (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """A short run of the rigid-chain law with the sensed allocation through the paper's
    saturation, and copies of the saved reproduction, comparison, campaign and targets."""
    root = tmp_path_factory.mktemp("reports")
    run = root / "run"
    res = subprocess.run(
        [sys.executable, "-m", "coopmanip.cli", "run", "paper", "--out", str(run), "--set",
         "controller={kind: rigid_chain, allocation: sensed}", "--set", "duration_s=6",
         "--set", "windows={before: {t0: 0, t1: 4}, during: {t0: 4, t1: 6}}"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    out = {"run": run}
    for kind, src in (("reproduction", DOCS / "reproduction"), ("comparison", DOCS / "comparison"),
                      ("campaign", DOCS / "campaigns" / "paper-faults"),
                      ("targets", DOCS / "targets" / "rigid-chain")):  # fmt: skip
        out[kind] = Path(shutil.copytree(src, root / kind))
    return out


def _load(browser, path):
    page = browser.new_page()
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.route(
        "**/*", lambda r: r.continue_() if r.request.url.startswith("file:") else r.abort()
    )  # offline: anything but the file itself is refused
    page.goto(path.resolve().as_uri())
    page.wait_for_load_state("load")
    return page, errors


def _cells(page):
    return {c.get_attribute("data-key"): c.get_attribute("data-value")
            for c in page.query_selector_all("td[data-key]")}  # fmt: skip


@pytest.mark.parametrize("kind", ["run", "reproduction", "comparison", "campaign", "targets"])
def test_every_kind_of_report_loads_offline_and_every_plot_renders(browser, folders, kind):
    folder = folders[kind]
    assert folder_kind(folder) == kind
    path = write_report(folder)
    page, errors = _load(browser, path)
    plots = page.query_selector_all("div.js-plotly-plot")
    expected = {"run": 4, "reproduction": 0, "comparison": 4, "campaign": 2, "targets": 0}[kind]
    assert len(plots) == expected
    for p in plots:  # plotly drew each one: an SVG with its traces
        assert p.query_selector("svg.main-svg") is not None
        assert len(p.query_selector_all("g.trace, g.hm, g.heatmaplayer image")) > 0
    assert errors == []
    page.close()


def test_the_run_report_shows_the_saved_metrics(browser, folders):
    page, _ = _load(browser, write_report(folders["run"]))
    cells = _cells(page)
    metrics = json.loads((folders["run"] / "metrics.json").read_text())
    assert len(cells) == 4 * len(metrics["windows"]) == 8
    for key, value in cells.items():
        _, w, field = key.split(".")
        assert float(value) == metrics["windows"][w][field]
    shown = page.inner_text("table.metrics")
    assert f"{metrics['windows']['during']['rms_pos_error_m'] * 1e3:.3g}" in shown
    assert "torque_saturation" in page.inner_text("body")  # the window is named
    page.close()


def test_the_campaign_report_shows_the_saved_rates(browser, folders):
    page, _ = _load(browser, write_report(folders["campaign"]))
    cells = _cells(page)
    rows = pq.read_table(folders["campaign"] / "results.parquet").to_pylist()
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    kinds = list(dict.fromkeys(r["kind"] for r in rows))
    for s in statistics(rows, ctrls, kinds):
        k = f"{s['controller']}.{s['kind']}"
        assert float(cells[f"{k}.success_rate"]) == s["success_rate"]
        assert float(cells[f"{k}.ci_low"]) == s["ci_low"]
    page.close()


def test_a_folder_without_results_is_refused(tmp_path):
    with pytest.raises(CoopmanipError, match="no saved results"):
        write_report(tmp_path)
    res = subprocess.run([sys.executable, "-m", "coopmanip.cli", "report", str(tmp_path)],
                         capture_output=True, text=True)  # fmt: skip
    assert res.returncode == 2 and "Traceback" not in res.stderr
