"""Render a :class:`~.document.Document` as ``summary.md`` (figures linked, not embedded)."""

from __future__ import annotations

import os
from pathlib import Path

from .document import Document, Figure, Html, Pre, Table, Text, cell


def _escape(text: str) -> str:
    return str(text).replace("|", "\\|")


def _block(block, base: Path) -> str:
    if isinstance(block, Text):
        if block.kind == "warning":
            return f"> **Warning:** {block.text}"
        if block.kind == "verdict":
            return f"> **Verdict:** {block.text}"
        return block.text
    if isinstance(block, Figure):
        rel = os.path.relpath(block.path, base).replace(os.sep, "/")
        return f"![{Path(block.path).name}]({rel})\n\n*{block.caption}*"
    if isinstance(block, Table):
        head = "| " + " | ".join(_escape(c) for c in block.columns) + " |"
        rule = "|" + "|".join("---" for _ in block.columns) + "|"
        rows = ["| " + " | ".join(_escape(cell(v)) for v in row) + " |" for row in block.rows]
        return "\n".join([f"*{block.caption}*", "", head, rule, *rows])
    if isinstance(block, Pre):
        return "```\n" + block.text.rstrip() + "\n```"
    if isinstance(block, Html):
        return block.text
    raise TypeError(f"unknown block {type(block).__name__}")


def render_markdown(doc: Document, base: Path) -> str:
    """The summary as Markdown; figure links are relative to ``base`` (the report directory)."""
    out = [f"# {doc.title}", ""]
    out += [_block(b, base) + "\n" for b in doc.banner]
    for section in doc.sections:
        out += [f"## {section.title}", ""]
        out += [_block(b, base) + "\n" for b in section.blocks]
    return "\n".join(out)
