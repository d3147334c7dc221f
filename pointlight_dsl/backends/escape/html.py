"""HTML: text and attribute values.

Both escape ``&``, ``<``, ``>``, ``"`` and ``'``: the same text is safe
between tags and inside a quoted attribute.  Control characters other than
tab and newline, which HTML forbids in text, become U+FFFD.
"""

from __future__ import annotations

import html as _html


def _clean(value: str) -> str:
    return "".join("\ufffd" if (ord(c) < 0x20 and c not in "\t\n") or 0x7F <= ord(c) < 0xA0 else c for c in value)


def text(value: str) -> str:
    """``value`` between tags."""
    return _html.escape(_clean(value), quote=True)


def attribute(value: str) -> str:
    """``value`` inside a double-quoted attribute."""
    return _html.escape(_clean(value), quote=True)
