"""report.html: report.md as one self-contained page with interactive plots.

The page is made from the Markdown text report.md holds (so it has the same
tables, findings and settings, whatever sections report.py writes), rendered
by markdown-it-py. An image of the Markdown is replaced by interactive plotly
figures when ``plots`` names its path (the summary chart, each scenario's
seven figures as tabs); any other image is inlined as a data: URI. plotly.js
and the figures' data are inlined too: the file opens with no network.

At the top of the page a switch per controller shows or hides it in every
plot (a click on a legend entry does the same in one figure). Figures are
drawn when they scroll into view, so the page opens fast.

Needs plotly and markdown-it-py (``pip install 'backstep[report]'``).
"""

from __future__ import annotations

import base64
import html
import json
import mimetypes
import os
import re
from typing import Any, Dict, List, Optional, Sequence, Tuple

from .figures import controller_color

__all__ = ["render_html", "write_html", "Plots"]

#: image path in the Markdown -> the figures that replace it: (id stem, tab label, plotly figure JSON).
Plots = Dict[str, Sequence[Tuple[str, str, str]]]


def _dependencies() -> Tuple[Any, str]:
    try:
        from markdown_it import MarkdownIt
        from plotly.offline import get_plotlyjs
    except ImportError as e:
        raise ImportError(f"report.html needs plotly and markdown-it-py ({e.name} is not installed): "
                          f"pip install 'backstep[report]'", name=e.name) from None
    return MarkdownIt, get_plotlyjs()


def _slug(text: str, taken: Dict[str, int]) -> str:
    base = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"
    n = taken.get(base, 0)
    taken[base] = n + 1
    return base if n == 0 else f"{base}-{n}"


def _script_json(text: str) -> str:
    # Inside <script> the only sequence to avoid is "</"; "\/" is the same JSON string.
    return text.replace("</", "<\\/")


_IMAGE_TYPES = {"image/png", "image/jpeg", "image/svg+xml", "image/gif", "image/webp"}


def _data_uri(path: str) -> Optional[str]:
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return None
    mime = mimetypes.guess_type(path)[0] or "application/octet-stream"
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


class _Page:
    """Markdown tokens -> HTML body, with images swapped for plots; collects figure JSON and headings."""

    def __init__(self, markdown_it: Any, plots: Plots, base_dir: str):
        self.md = markdown_it("commonmark", {"html": False}).enable(["table", "strikethrough"])
        self.plots = plots
        self.base_dir = base_dir
        self.figures: List[Tuple[str, str]] = []  # (element id, JSON)
        self.headings: List[Tuple[int, str, str]] = []  # (level, id, text)
        self.used: List[str] = []  # the plot keys that found their image

    def _plot_block(self, key: str) -> str:
        figs = self.plots[key]
        self.used.append(key)
        tabs, panels = [], []
        for i, (stem, label, fig_json) in enumerate(figs):
            fid = f"fig-{len(self.figures)}"
            self.figures.append((fid, fig_json))
            on = " on" if i == 0 else ""
            tabs.append(f'<button type="button" class="bs-tab{on}" data-tab="{i}" aria-selected="{str(i == 0).lower()}"'
                        f'>{html.escape(label)}</button>')
            panels.append(f'<div class="bs-plot{on}" data-fig="{fid}" data-stem="{html.escape(stem)}" '
                          f'role="img" aria-label="{html.escape(label)}"></div>')
        bar = f'<div class="bs-tabs" role="tablist">{"".join(tabs)}</div>' if len(figs) > 1 else ""
        return f'<figure class="bs-figure">{bar}{"".join(panels)}</figure>\n'

    def _links_replaced(self, inline: Any) -> bool:
        """An inline of links to images only, each beside an image that plots replace: the
        "Figures: [1 x-y path](dir/fig1_path.png) ..." line, which the tabs stand for."""
        dirs = {os.path.dirname(k) for k in self.plots} - {""}
        hrefs = [str(c.attrGet("href")) for c in inline.children or [] if c.type == "link_open"]
        return bool(hrefs) and all(mimetypes.guess_type(h)[0] in _IMAGE_TYPES and os.path.dirname(h) in dirs
                                   for h in hrefs)

    def body(self, text: str) -> str:
        tokens = self.md.parse(text)
        taken: Dict[str, int] = {}
        out = []
        i = 0
        while i < len(tokens):
            tok = tokens[i]
            if (tok.type == "paragraph_open" and i + 2 < len(tokens) and tokens[i + 2].type == "paragraph_close"
                    and self._links_replaced(tokens[i + 1])):
                i += 3
                continue
            # A paragraph holding only an image that has plots: the plots instead of the paragraph.
            if (tok.type == "paragraph_open" and i + 2 < len(tokens) and tokens[i + 2].type == "paragraph_close"
                    and tokens[i + 1].children and len(tokens[i + 1].children) == 1
                    and tokens[i + 1].children[0].type == "image"
                    and tokens[i + 1].children[0].attrGet("src") in self.plots):
                out.append(("html", self._plot_block(str(tokens[i + 1].children[0].attrGet("src")))))
                i += 3
                continue
            if tok.type == "heading_open":
                text_of = tokens[i + 1].content
                hid = _slug(re.sub(r"[`*]", "", text_of), taken)
                tok.attrSet("id", hid)
                self.headings.append((int(tok.tag[1]), hid, re.sub(r"[`*]", "", text_of)))
            if tok.type == "inline":
                for child in tok.children or []:
                    if child.type == "image":
                        src = str(child.attrGet("src") or "")
                        if not re.match(r"^[a-z]+:", src):
                            uri = _data_uri(os.path.join(self.base_dir, src))
                            if uri:
                                child.attrSet("src", uri)
            out.append(("tok", tok))
            i += 1
        parts: List[str] = []
        run: List[Any] = []
        for kind, item in out + [("html", "")]:
            if kind == "tok":
                run.append(item)
                continue
            if run:
                parts.append(self.md.renderer.render(run, self.md.options, {}))
                run = []
            parts.append(item)
        return "".join(parts)


def render_html(markdown_text: str, plots: Plots, controllers: Sequence[str], base_dir: str = ".",
                title: Optional[str] = None) -> str:
    """The page: ``markdown_text`` as HTML, the images named in ``plots`` replaced by their figures,
    a switch per controller (``controllers``, in the figures' colour order)."""
    markdown_it, plotly_js = _dependencies()
    page = _Page(markdown_it, plots, base_dir)
    body = page.body(markdown_text)
    if title is None:
        title = next((t for level, _, t in page.headings if level == 1), "Report")
    toggles = "".join(
        f'<label class="bs-toggle" style="--c:{controller_color(c, controllers)}"><input type="checkbox" checked '
        f'data-controller="{html.escape(c)}"><span>{html.escape(c)}</span></label>' for c in controllers)
    nav = "".join(f'<a href="#{hid}">{html.escape(text)}</a>' for level, hid, text in page.headings if level == 2)
    data = "\n".join(f'<script type="application/json" id="{fid}">{_script_json(j)}</script>'
                     for fid, j in page.figures)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="backstep (python -m backstep compare)">
<title>{html.escape(title)}</title>
<style>{_CSS}</style>
<script>{plotly_js}</script>
</head>
<body>
<header class="bs-bar">
<div class="bs-controllers" aria-label="show or hide a controller in every plot"><span class="bs-label">controllers</span>{toggles}</div>
<nav class="bs-nav">{nav}</nav>
</header>
<main class="bs-main">
{body}
</main>
{data}
<script>{_JS}</script>
</body>
</html>
"""


def write_html(markdown_text: str, plots: Plots, controllers: Sequence[str], path: str,
               title: Optional[str] = None) -> None:
    """render_html() into ``path``; images are looked up relative to its directory."""
    text = render_html(markdown_text, plots, controllers, base_dir=os.path.dirname(os.path.abspath(path)),
                       title=title)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


_CSS = """
:root { --fg: #1d2125; --muted: #5b6470; --line: #d9dde2; --bg-alt: #f6f7f9; --accent: #1f77b4; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); background: #fff; font: 15px/1.5 "DejaVu Sans", "Liberation Sans", Arial,
       sans-serif; }
.bs-bar { position: sticky; top: 0; z-index: 10; background: rgba(255,255,255,.96); border-bottom: 1px solid
          var(--line); padding: 6px 18px; display: flex; flex-wrap: wrap; gap: 6px 18px; align-items: center; }
.bs-label { color: var(--muted); font-size: 13px; margin-right: 4px; }
.bs-controllers { display: flex; flex-wrap: wrap; gap: 6px; align-items: center; }
.bs-toggle { display: inline-flex; align-items: center; gap: 5px; border: 1px solid var(--line);
             border-radius: 14px; padding: 1px 10px 1px 6px; font-size: 13px; cursor: pointer; user-select: none; }
.bs-toggle input { accent-color: var(--c); margin: 0; }
.bs-toggle span::before { content: ""; display: inline-block; width: 18px; height: 3px; background: var(--c);
                          vertical-align: middle; margin-right: 5px; }
.bs-toggle:has(input:not(:checked)) { opacity: .45; }
.bs-nav { display: flex; flex-wrap: wrap; gap: 2px 12px; font-size: 13px; }
.bs-nav a { color: var(--accent); text-decoration: none; }
.bs-main { max-width: 1180px; margin: 0 auto; padding: 8px 22px 60px; }
h1 { font-size: 26px; margin: 18px 0 8px; }
h2 { font-size: 21px; margin: 34px 0 8px; padding-top: 8px; border-top: 2px solid var(--line); }
h3 { font-size: 17px; margin: 26px 0 6px; }
h1, h2, h3 { scroll-margin-top: 70px; }
code { font: 13px/1.3 "DejaVu Sans Mono", "Liberation Mono", monospace; background: var(--bg-alt);
       padding: 1px 4px; border-radius: 3px; }
table { border-collapse: collapse; margin: 8px 0 14px; font-size: 13px; display: block; overflow-x: auto;
        max-width: 100%; }
th, td { border: 1px solid var(--line); padding: 3px 8px; white-space: nowrap; }
th { background: var(--bg-alt); font-weight: 600; }
tbody tr:nth-child(even) { background: #fbfbfc; }
li { margin: 2px 0; }
img { max-width: 100%; }
.bs-figure { margin: 10px 0 16px; border: 1px solid var(--line); border-radius: 6px; padding: 6px; }
.bs-tabs { display: flex; flex-wrap: wrap; gap: 4px; margin-bottom: 4px; }
.bs-tab { font: inherit; font-size: 13px; border: 1px solid var(--line); background: var(--bg-alt);
          border-radius: 4px; padding: 2px 10px; cursor: pointer; }
.bs-tab.on { background: var(--accent); border-color: var(--accent); color: #fff; }
.bs-plot { display: none; min-height: 420px; width: 100%; }
.bs-plot.on { display: block; }
"""

_JS = r"""
(function () {
  "use strict";
  var hidden = new Set();  // controllers switched off
  var CONFIG = {responsive: true, displaylogo: false, modeBarButtonsToRemove: ["select2d", "lasso2d"]};

  // The traces of a drawn figure whose visibility differs from the switches.
  function changes(div) {
    var idx = [], vis = [];
    (div.data || []).forEach(function (t, i) {
      if (!t.legendgroup || t.legendgroup === "reference") return;
      var want = hidden.has(t.legendgroup) ? "legendonly" : true;
      var now = t.visible === undefined ? true : t.visible;
      if (want !== now) { idx.push(i); vis.push(want); }
    });
    return {idx: idx, vis: vis};
  }

  function render(div) {
    if (div.dataset.state) return div._bsDone || Promise.resolve();
    div.dataset.state = "rendering";
    var fig = JSON.parse(document.getElementById(div.dataset.fig).textContent);
    fig.data.forEach(function (t) {
      if (t.legendgroup && hidden.has(t.legendgroup)) t.visible = "legendonly";
    });
    div._bsDone = Plotly.newPlot(div, fig.data, fig.layout, CONFIG).then(function () {
      div.dataset.state = "rendered";
    });
    return div._bsDone;
  }

  var observer = new IntersectionObserver(function (entries) {
    entries.forEach(function (e) {
      if (e.isIntersecting) { observer.unobserve(e.target); render(e.target); }
    });
  }, {rootMargin: "600px 0px"});
  document.querySelectorAll(".bs-plot").forEach(function (div) { observer.observe(div); });

  document.querySelectorAll(".bs-figure").forEach(function (figure) {
    var tabs = figure.querySelectorAll(".bs-tab"), plots = figure.querySelectorAll(".bs-plot");
    tabs.forEach(function (tab) {
      tab.addEventListener("click", function () {
        var k = Number(tab.dataset.tab);
        tabs.forEach(function (t, i) { t.classList.toggle("on", i === k); t.setAttribute("aria-selected", i === k); });
        plots.forEach(function (p, i) { p.classList.toggle("on", i === k); });
        var shown = plots[k];
        if (shown.dataset.state === "rendered") Plotly.Plots.resize(shown); else render(shown);
      });
    });
  });

  function applyAll() {
    document.querySelectorAll(".bs-plot").forEach(function (div) {
      if (div.dataset.state !== "rendered") return;
      var d = changes(div);
      if (d.idx.length) Plotly.restyle(div, {visible: d.vis}, d.idx);
    });
  }
  document.querySelectorAll(".bs-toggle input").forEach(function (box) {
    box.addEventListener("change", function () {
      if (box.checked) hidden.delete(box.dataset.controller); else hidden.add(box.dataset.controller);
      applyAll();
    });
  });

  // For scripts and tests: draw every figure now (those in hidden tabs too).
  window.backstepReport = {
    renderAll: function () {
      return Promise.all(Array.prototype.map.call(document.querySelectorAll(".bs-plot"), render));
    },
    hidden: hidden
  };
})();
"""
