"""Render a :class:`~.document.Document` as one self-contained HTML page.

Images are embedded as base64 PNG data URIs, styles are inline, and the page needs
nothing from the network. A tiny script marks ``<body data-images-ok="N/M">`` once
the page has loaded, so a headless browser can tell that every image decoded.
"""

from __future__ import annotations

import base64
from html import escape
from pathlib import Path

from .document import Document, Figure, Html, Pre, Table, Text, cell

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;max-width:1180px;margin:0 auto;
padding:0 18px 60px;color:#1b1b1b;line-height:1.45}
h1{font-size:1.6em;margin:.8em 0 .2em}h2{font-size:1.3em;margin-top:1.8em;border-bottom:2px solid #c33;
padding-bottom:.15em}nav ul{columns:2;font-size:.95em;list-style:none;padding-left:1em}
figure{margin:1.2em 0;text-align:center}figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.92em;color:#333;text-align:left;max-width:1000px;margin:.4em auto}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}th,td{border:1px solid #ccc;padding:3px 8px;
text-align:right}th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
caption{caption-side:top;text-align:left;font-size:.92em;padding:.3em 0;color:#333}
.warning{background:#fff2cc;border:2px solid #e0a800;padding:.7em 1em;font-weight:600}
.verdict{background:#e8f2ff;border-left:5px solid #2a6fdb;padding:.7em 1em}
pre{background:#f7f7f7;border:1px solid #ddd;padding:.6em;overflow-x:auto;font-size:.85em}
.scroll{max-height:420px;overflow-y:auto;display:inline-block}
"""

CHECK_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) { if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++; }
  document.body.setAttribute('data-images-ok', ok + '/' + imgs.length);
});
"""


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _block(block, figure_no: list[int]) -> str:
    if isinstance(block, Text):
        if block.kind == "p":
            return f"<p>{escape(block.text)}</p>"
        label = {"warning": "Warning:", "verdict": "Verdict:"}.get(block.kind, "")
        return f'<p class="{block.kind}"><b>{label}</b> {escape(block.text)}</p>'
    if isinstance(block, Figure):
        figure_no[0] += 1
        name = escape(Path(block.path).name)
        return (f'<figure id="fig-{figure_no[0]}"><img src="{_data_uri(block.path)}" alt="{name}">'
                f"<figcaption><b>{escape(name)}.</b> {escape(block.caption)}</figcaption></figure>")
    if isinstance(block, Table):
        head = "".join(f"<th>{escape(c)}</th>" for c in block.columns)
        body = "".join("<tr>" + "".join(f"<td>{escape(cell(v))}</td>" for v in row) + "</tr>"
                       for row in block.rows)
        wrap = ' class="scroll"' if len(block.rows) > 20 else ""
        return (f"<div{wrap}><table><caption>{escape(block.caption)}</caption><thead><tr>{head}</tr></thead>"
                f"<tbody>{body}</tbody></table></div>")
    if isinstance(block, Pre):
        return f"<pre>{escape(block.text)}</pre>"
    if isinstance(block, Html):
        return block.html
    raise TypeError(f"unknown block {type(block).__name__}")


def render_html(doc: Document) -> str:
    """The page as a string."""
    figure_no = [0]
    nav = "".join(f'<li><a href="#{s.id}">{escape(s.title)}</a></li>' for s in doc.sections)
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{escape(doc.title)}</title><style>{STYLE}</style>",
        f"<script>{CHECK_SCRIPT}</script></head><body>",
        f"<h1>{escape(doc.title)}</h1>",
    ]
    parts += [_block(b, figure_no) for b in doc.banner]
    parts.append(f"<nav><ul>{nav}</ul></nav>")
    for section in doc.sections:
        parts.append(f'<section id="{section.id}"><h2>{escape(section.title)}</h2>')
        parts += [_block(b, figure_no) for b in section.blocks]
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts)
