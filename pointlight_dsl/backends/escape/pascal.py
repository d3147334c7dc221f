"""Pascal: text inside a comment, and string literals (UCSD Pascal and Free Pascal).

A comment is closed by ``*)`` or ``}`` and, where comments nest (Free
Pascal's own modes), opened again by ``(*`` or ``{``.  Braces become
parentheses first and only then are ``(`` ``*`` and ``*`` ``)`` kept apart
by a space, so no replacement can make a delimiter out of its neighbours
(``*}`` once became ``*)``).  Only printable ASCII stays: a newline would
leave a ``//`` or ``{$`` of the text on a line of its own.
"""

from __future__ import annotations

import re


def _ascii_line(text: str) -> str:
    return "".join(c if " " <= c <= "~" else "?" for c in text)


def comment(text: str) -> str:
    """``text`` safe inside ``(* ... *)`` or ``{ ... }`` on one line."""
    text = _ascii_line(text).replace("{", "(").replace("}", ")")
    text = re.sub(r"\*(?=\))", "* ", text)
    return re.sub(r"\((?=\*)", "( ", text)


def string(text: str) -> str:
    """A Pascal string literal of ``text``: quotes doubled, one line of printable ASCII."""
    return "'" + _ascii_line(text).replace("'", "''") + "'"
