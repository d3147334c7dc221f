"""BASIC (the 1981 listing, GW-BASIC, bwbasic): REM text and string literals.

A REM runs to the end of its line, so the line must not end early: only
printable ASCII stays (a newline or carriage return would start a program
line; other control characters upset the interpreters' line editors).  A
colon is kept out too: dialects differ on whether ``:`` after REM starts a
statement.  A string literal has no escape for its quote, so ``"`` becomes
``'``.
"""

from __future__ import annotations


def _ascii_line(text: str, banned: str) -> str:
    return "".join("?" if c in banned else c if " " <= c <= "~" else "?" for c in text)


def rem(text: str) -> str:
    """``text`` safe after ``REM`` on one numbered line."""
    return _ascii_line(text, ":")


def string(text: str) -> str:
    """A BASIC string literal of ``text``."""
    return '"' + _ascii_line(text, "").replace('"', "'") + '"'
