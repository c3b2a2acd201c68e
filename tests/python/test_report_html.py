"""report.html in a real browser: Debian's headless Chromium, driven by Playwright.

A small comparison (1 scenario x 3 controllers x 2 gain sets, 8 s runs) writes
report.md and report.html; the page is opened with every network request
refused and recorded, and checked for: no console errors, no request beyond
the file, every figure drawn (pixels of each controller's colour in the
screenshot of the summary chart, non-background pixels and one SVG trace per
data trace in every figure), a controller switch that hides and shows it,
hover, the zoom buttons, and the same tables and findings as report.md.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import tempfile
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from conftest import optional

CONTROLLERS = ["fixed", "adaptive-exact", "computed-torque"]
CHROMIUM = "/usr/bin/chromium"
# As root on this machine Chromium needs --no-sandbox; the rest keeps it off the network and quiet.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def report(tmp_path_factory, scenarios) -> Path:
    optional("plotly", "report")
    optional("markdown_it", "report")
    optional("shapely", "report")
    from backstep.compare import load_comparison, run_comparison

    d = tmp_path_factory.mktemp("report")
    config = d / "small.yaml"
    config.write_text(f"title: Browser check\n"
                      f"scenarios: [{scenarios / 'circular.yaml'}]\n"
                      f"controllers: [{', '.join(CONTROLLERS)}]\n"
                      f"gain_sets:\n  paper: {{}}\n  detuned: {{controller.gains.k_y: 5, controller.gains.k_theta: 2}}\n"
                      f"overrides: {{duration: 8}}\n")
    out = d / "out"
    run_comparison(load_comparison(str(config)), str(out), jobs=1, echo=lambda s: None, html=True)
    return out


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href", "data", "srcset"):
            if key in a and a[key] is not None:
                self.refs.append((tag, key, a[key]))


def test_self_contained(report):
    text = (report / "report.html").read_text(encoding="utf-8")
    refs = _Refs()
    refs.feed(text)
    tags = {tag for tag, _, _ in refs.refs}
    assert "link" not in tags and "iframe" not in tags
    for tag, key, value in refs.refs:
        if tag == "a" and key == "href":  # links: in-page anchors, or files beside the report
            assert value.startswith("#") or (report / value).is_file(), value
        else:  # everything the page loads is inside it
            assert value.startswith("data:"), (tag, key, value[:80])
    assert text.count("<script") == text.count("</script>") >= 3
    assert re.search(r"<script>\s*/\*\*\s*\* plotly\.js v\d", text), "plotly.js is inlined"


def _markdown_tables(md: str):
    tables, current = [], None
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if all(re.fullmatch(r":?-+:?", c) for c in cells):
                continue
            if current is None:
                current = []
                tables.append(current)
            current.append([_plain(c) for c in cells])
        else:
            current = None
    return tables


def _plain(markdown: str) -> str:
    return re.sub(r"\s+", " ", markdown.replace("\\|", "|").replace("`", "").replace("**", "")).strip()


def _markdown_findings(md: str):
    section = md.split("\n## Findings\n", 1)[1].split("\n## ", 1)[0]
    return [_plain(re.sub(r"^\s*- ", "", line)) for line in section.splitlines() if re.match(r"^\s*- ", line)]


@pytest.fixture(scope="module")
def page(report):
    if not os.access(CHROMIUM, os.X_OK):
        if os.environ.get("BACKSTEP_TEST_STRICT") == "1":
            pytest.fail(f"{CHROMIUM} is missing: `make browser` installs Debian's chromium")
        pytest.skip(f"{CHROMIUM} is not installed (Debian package chromium; `make browser`)")
    sync_api = optional("playwright.sync_api", "test")
    profile = tempfile.mkdtemp(prefix="backstep-chromium-")  # a fresh --user-data-dir
    url = (report / "report.html").as_uri()
    requests, messages = [], []
    with sync_api.sync_playwright() as p:
        # executable_path: Debian's Chromium; Playwright never downloads a browser here.
        context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True,
                                                       args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 900})
        try:
            def route(r):
                if r.request.url == url:
                    r.continue_()
                else:
                    requests.append(r.request.url)
                    r.abort()

            context.route("**/*", route)
            pg = context.new_page()
            pg.set_default_timeout(10000)
            pg.on("console", lambda m: messages.append((m.type, m.text)))
            pg.on("pageerror", lambda e: messages.append(("pageerror", str(e))))
            pg.goto(url)
            pg.wait_for_selector(".bs-plot.on[data-state=rendered]", timeout=30000)
            pg.requests, pg.messages = requests, messages
            yield pg
        finally:
            context.close()
            shutil.rmtree(profile, ignore_errors=True)


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int32)


def _count_colour(img: np.ndarray, hex_colour: str, tol: int = 40) -> int:
    rgb = np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)])
    return int((np.abs(img - rgb).sum(axis=2) <= tol).sum())


def _drawn_fraction(img: np.ndarray) -> float:
    return float((img.sum(axis=2) < 3 * 235).mean())  # not white, nor the faint grid


def _colours():
    from backstep.figures import controller_color

    return {c: controller_color(c, CONTROLLERS) for c in CONTROLLERS}


def test_summary_chart_shows_every_controller_and_a_switch_hides_one(page):
    chart = page.locator(".bs-plot").first
    colours = _colours()
    before = _pixels(chart.screenshot())
    counts = {c: _count_colour(before, col) for c, col in colours.items()}
    assert all(n > 2000 for n in counts.values()), counts  # solid bars of every controller
    page.locator(".bs-toggle input[data-controller='adaptive-exact']").uncheck()
    page.wait_for_timeout(300)
    hidden = _pixels(chart.screenshot())
    assert _count_colour(hidden, colours["adaptive-exact"]) < 0.02 * counts["adaptive-exact"]
    assert _count_colour(hidden, colours["fixed"]) > 0.9 * counts["fixed"]
    page.locator(".bs-toggle input[data-controller='adaptive-exact']").check()
    page.wait_for_timeout(300)
    shown = _pixels(chart.screenshot())
    assert _count_colour(shown, colours["adaptive-exact"]) > 0.9 * counts["adaptive-exact"]
    page.screenshot(path=str(Path(tempfile.gettempdir()) / "backstep-report-top.png"))


def test_every_figure_is_drawn(page):
    page.evaluate("window.backstepReport.renderAll()")
    page.wait_for_function("[...document.querySelectorAll('.bs-plot')].every(d => d.dataset.state === 'rendered')",
                           timeout=30000)
    stats = page.evaluate("""() => [...document.querySelectorAll('.bs-plot')].map(d => ({
        stem: d.dataset.stem, traces: d.data.length,
        drawn: d.querySelectorAll('.scatterlayer .trace, .barlayer .trace').length,
        longest: Math.max(0, ...[...d.querySelectorAll('.scatterlayer path.js-line')].map(p =>
            (p.getAttribute('d') || '').split(/[ML]/).length))}))""")
    assert len(stats) == 1 + 2 * 7  # the summary chart, and 7 figures for each scenario x gain set
    assert sorted({s["stem"] for s in stats}) == sorted(
        ["summary_iae", "fig1_path", "fig2_states", "fig3_errors", "fig4_velocities", "fig5_velocity_errors",
         "fig6_torques", "fig7_gains"])
    for s in stats:
        assert s["traces"] > 0 and s["drawn"] == s["traces"], s
        if s["stem"] != "summary_iae":
            assert s["longest"] > 20, s  # lines through many samples, not empty paths
    # Each scenario's figures, shown in turn as a reader clicks the tabs: a picture, not a blank.
    figure = page.locator(".bs-figure").nth(1)
    figure.scroll_into_view_if_needed()
    for k in range(7):
        figure.locator(".bs-tab").nth(k).click()
        img = _pixels(figure.locator(".bs-plot.on").screenshot())
        assert _drawn_fraction(img) > 0.02, k


def test_hover_and_zoom(page):
    figure = page.locator(".bs-figure").nth(1)  # circular, paper gains
    figure.scroll_into_view_if_needed()
    figure.locator(".bs-tab").nth(2).click()  # tracking errors
    plot = figure.locator(".bs-plot.on")
    box = plot.locator(".nsewdrag").first.bounding_box()
    page.mouse.move(box["x"] + 0.3 * box["width"], box["y"] + 0.5 * box["height"])
    page.wait_for_selector(".bs-plot.on .hoverlayer .legend", timeout=5000)
    hover = plot.locator(".hoverlayer").text_content()
    assert "t = " in hover and all(c in hover for c in CONTROLLERS), hover
    label = plot.locator(".updatemenu-button").nth(1).text_content()
    end = float(re.search(r"first ([\d.]+) s", label).group(1))
    plot.locator(".updatemenu-button").nth(1).click()
    page.wait_for_timeout(300)
    lo, hi = plot.evaluate("d => d.layout.xaxis.range")
    assert lo == 0 and hi == pytest.approx(end, rel=0.01)
    plot.locator(".updatemenu-button").nth(0).click()
    page.wait_for_timeout(300)
    assert plot.evaluate("d => d.layout.xaxis.range[1]") > 7.5  # the whole 8 s run again


def test_same_tables_and_findings_as_the_markdown(page, report):
    md = (report / "report.md").read_text(encoding="utf-8")
    html_tables = page.evaluate("""() => [...document.querySelectorAll('main table')].map(t =>
        [...t.querySelectorAll('tr')].map(r => [...r.children].map(c => c.textContent.replace(/\\s+/g, ' ').trim())))""")
    md_tables = _markdown_tables(md)
    assert len(md_tables) >= 2 + 2 * 2 + 1 and html_tables == md_tables
    html_findings = page.evaluate("""() => {
        const h = document.getElementById('findings'); const out = [];
        for (let el = h.nextElementSibling; el && el.tagName !== 'H2'; el = el.nextElementSibling)
            el.querySelectorAll('li').forEach(li => out.push([...li.childNodes].filter(n => n.nodeName !== 'UL')
                .map(n => n.textContent).join('').replace(/\\s+/g, ' ').trim()));
        return out; }""")
    assert html_findings == _markdown_findings(md) and len(html_findings) > 10, html_findings


def test_no_console_errors_and_no_network(page):
    # Last: after every figure was drawn, hovered and zoomed.
    assert [m for m in page.messages if m[0] in ("error", "pageerror", "warning")] == []
    assert page.requests == []
