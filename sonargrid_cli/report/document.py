"""The report as data: sections of paragraphs, figures, tables and preformatted text.

:mod:`.html` and :mod:`.markdown` render the same document, so the page and
``summary.md`` never disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Text:
    text: str
    kind: str = "p"  # 'p' a paragraph, 'warning' a prominent notice, 'verdict' the answer


@dataclass(frozen=True)
class Figure:
    path: Path
    caption: str


@dataclass(frozen=True)
class Table:
    caption: str
    columns: tuple[str, ...]
    rows: tuple[tuple, ...]


@dataclass(frozen=True)
class Pre:
    text: str


@dataclass(frozen=True)
class Html:
    """A piece of the page made elsewhere (the explorer), with ``text`` for ``summary.md``."""

    html: str
    text: str


@dataclass
class Section:
    id: str
    title: str
    blocks: list = field(default_factory=list)

    def add(self, block) -> "Section":
        self.blocks.append(block)
        return self


@dataclass
class Document:
    title: str
    sections: list[Section] = field(default_factory=list)
    banner: list[Text] = field(default_factory=list)

    def figures(self) -> list[Figure]:
        return [b for s in self.sections for b in s.blocks if isinstance(b, Figure)]


def cell(value) -> str:
    """How a table cell is printed: 5 significant digits, '–' for missing."""
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        return f"{value:.5g}"
    return str(value)
