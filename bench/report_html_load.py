"""How heavy report.html is: its size by part, and how long headless Chromium takes to draw it.

    .venv/bin/python bench/report_html_load.py out/paper/report.html [--repeat 3]

Opens the page in Debian's Chromium (/usr/bin/chromium, through Playwright, a fresh
profile, every request but the file refused) as tests/python/test_report_html.py does,
and reports, as medians over --repeat page loads: the time from navigation to the first
figure drawn (the figures are drawn as they scroll into view), and the time
window.backstepReport.renderAll() then takes to draw every other figure. Wall time:
run it with the CPU lock held (flock /tmp/backstep-cpu.lock ...) on a quiet machine.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def sizes(text: str) -> dict:
    """Bytes of the page, of the inlined plotly.js and of the figures' JSON."""
    plotly = max((len(m.group(0).encode()) for m in re.finditer(r"<script>\s*/\*\*\s*\* plotly\.js.*?</script>",
                                                                   text, re.S)), default=0)
    figures = sum(len(m.group(0).encode()) for m in
                  re.finditer(r'<script type="application/json"[^>]*>.*?</script>', text, re.S))
    return {"page": len(text.encode()), "plotly.js": plotly, "figures": figures,
            "count": text.count('class="bs-plot')}


def load_once(p, url: str) -> tuple:
    profile = tempfile.mkdtemp(prefix="backstep-chromium-")
    context = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, headless=True,
                                                   args=CHROMIUM_ARGS, viewport={"width": 1280, "height": 900})
    try:
        context.route("**/*", lambda r: r.continue_() if r.request.url == url else r.abort())
        page = context.new_page()
        t0 = time.perf_counter()
        page.goto(url)
        page.wait_for_selector(".bs-plot.on[data-state=rendered]", timeout=120000)
        first = time.perf_counter() - t0
        t1 = time.perf_counter()
        page.evaluate("window.backstepReport.renderAll()")
        rest = time.perf_counter() - t1
        return first, rest
    finally:
        context.close()
        shutil.rmtree(profile, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("report", type=Path, help="a report.html (e.g. out/paper/report.html after make demo)")
    ap.add_argument("--repeat", type=int, default=3, help="page loads (default: %(default)s)")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    s = sizes(args.report.read_text(encoding="utf-8"))
    print(f"{args.report}: {s['page'] / 1e6:.1f} MB (plotly.js {s['plotly.js'] / 1e6:.1f} MB, "
          f"the {s['count']} figures {s['figures'] / 1e6:.1f} MB)")
    url = args.report.resolve().as_uri()
    with sync_playwright() as p:
        runs = [load_once(p, url) for _ in range(max(1, args.repeat))]
    print(f"headless Chromium, median of {len(runs)}: first figure drawn {statistics.median(r[0] for r in runs):.2f} s "
          f"after navigation, every other one {statistics.median(r[1] for r in runs):.2f} s more")


if __name__ == "__main__":
    main()
