"""Markdown (CommonMark; GitHub's tables): text, inline code and table cells.

Text from a spec, a design or a file name is escaped character by
character: each mark that can start markup gets its backslash (CommonMark
allows one before any ASCII punctuation) -- ``<`` (raw HTML, autolinks),
``[`` and ``]`` (links, images), ``&`` before a letter, digit or ``#`` (entities), ``*``, ``_``, ``~``
(emphasis), a backtick (code), ``#``, ``>`` and ``|`` (headings, quotes,
table cells) and the backslash itself -- and line breaks become spaces, so
that no block can start inside it.  Marks that only matter after one of
these (``(``, ``!``, ``.``) are left as they are, to keep the text readable.
Inline code is a code span whose fence is longer than any run of backticks
in the text (its content is never markup).  A table cell is text with ``|``
escaped too (it is ASCII punctuation, so already is).
"""

from __future__ import annotations

import re

_MARKUP = set("\\`*_[]<>|#~")
# `&` starts an entity only with a name or number after it: "Proffitt & Cutting" stays as it is.
_ENTITY = re.compile(r"&(?=[A-Za-z0-9#])")
_BREAKS = re.compile(r"[\r\n\u2028\u2029\u0085\x0b\x0c]+")


def _flat(text: str) -> str:
    text = _BREAKS.sub(" ", text)
    return "".join(c if c.isprintable() or c == " " else " " for c in text)


def text(value: str) -> str:
    """``value`` as literal Markdown text on one line."""
    return _ENTITY.sub(r"\\&", "".join("\\" + c if c in _MARKUP else c for c in _flat(value)))


def code(value: str) -> str:
    """``value`` as an inline code span."""
    value = _flat(value)
    if not value:
        return ""
    longest = max((len(m) for m in re.findall(r"`+", value)), default=0)
    fence = "`" * (longest + 1)
    pad = " " if value.startswith(("`", " ")) or value.endswith(("`", " ")) or longest else ""
    return f"{fence}{pad}{value}{pad}{fence}"


def cell(value: str) -> str:
    """``value`` inside a GitHub table cell (a ``|`` in it would end the cell)."""
    return text(value)


def inline(marked: str, in_cell: bool = False) -> str:
    """Text whose code is marked with backticks (`like this`): code spans and escaped text.

    Safe however the backticks pair up: every piece is either escaped text
    or a code span, so a backtick inside data can shift what is shown as
    code but never let markup through.
    """
    out = []
    for i, part in enumerate(marked.split("`")):
        if i % 2:
            span = code(part)
            out.append(span.replace("|", "\\|") if in_cell else span)
        else:
            out.append(text(part))
    return "".join(out)
