"""Markdown (CommonMark; GitHub's tables): text, inline code and table cells.

Text from a spec, a design or a file name is escaped character by
character: every ASCII punctuation mark gets its backslash (CommonMark
allows one before each), so no ``<tag>``, link, emphasis, entity or heading
can come out of it, and line breaks become spaces so that no block starts.
Inline code is a code span whose fence is longer than any run of backticks
in the text (its content is never markup).  A table cell is text with ``|``
escaped too (it is ASCII punctuation, so already is).
"""

from __future__ import annotations

import re

_PUNCTUATION = set("!\"#$%&'()*+,-./:;<=>?@[\\]^_`{|}~")
_BREAKS = re.compile(r"[\r\n\u2028\u2029\u0085\x0b\x0c]+")


def _flat(text: str) -> str:
    text = _BREAKS.sub(" ", text)
    return "".join(c if c.isprintable() or c == " " else " " for c in text)


def text(value: str) -> str:
    """``value`` as literal Markdown text on one line."""
    return "".join("\\" + c if c in _PUNCTUATION else c for c in _flat(value))


def code(value: str) -> str:
    """``value`` as an inline code span."""
    value = _flat(value)
    longest = max((len(m) for m in re.findall(r"`+", value)), default=0)
    fence = "`" * (longest + 1)
    pad = " " if value.startswith(("`", " ")) or value.endswith(("`", " ")) or longest else ""
    return f"{fence}{pad}{value}{pad}{fence}"


cell = text
