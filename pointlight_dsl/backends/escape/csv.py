"""CSV cells a spreadsheet would run as formulas, neutralised (OWASP CSV injection).

A text cell that begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage
return is a formula to Excel, LibreOffice and Google Sheets
(``=HYPERLINK(...)``, ``@SUM(...)``, ``-2+3`` and DDE payloads).  As the
OWASP guidance says, such a cell gets a single quote in front: a spreadsheet
shows it as text, and the quote is the one visible change.  Numbers stay
numbers: a number, or a text cell that is nothing but a decimal number
(``-45``, ``+0.5``, ``-1e3``), is written as it is -- a spreadsheet reads it
as that number and runs nothing.  `row` writes a line as the csv module
does (minimal quoting, quotes doubled), except that a carriage return in a
cell is quoted too: the csv module, ending lines with ``\n``, left a bare
``\r`` unquoted, and a reader then split the row there.  docs/security.md tells a
spreadsheet user what to expect.
"""

from __future__ import annotations

import re
from typing import Any

_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r", "\uff1d", "\uff0b", "\uff0d", "\uff20")


def cell(value: Any) -> Any:
    """``value`` for a CSV cell: a text cell that starts like a formula gets a leading quote."""
    # A number's own text counts too: float("-inf") writes "-inf", a formula to a spreadsheet.
    text = value if isinstance(value, str) else None if value is None or isinstance(value, bool) else str(value)
    if text is not None and text.startswith(FORMULA_STARTS) and not _NUMBER.fullmatch(text):
        return "'" + text
    return value


def is_formula(text: str) -> bool:
    """Would a spreadsheet run this cell's text (as read back by the csv module)?"""
    return text.startswith(FORMULA_STARTS) and not _NUMBER.fullmatch(text)


def row(values) -> str:
    """One CSV line (ending in ``\n``) of ``values``, each through `cell`."""
    out = []
    for value in values:
        value = cell(value)
        text = "" if value is None else str(value)
        if any(c in text for c in ',"\r\n'):
            text = '"' + text.replace('"', '""') + '"'
        out.append(text)
    if out == [""]:
        out = ['""']  # a lone empty cell, quoted so that the line is not blank
    return ",".join(out) + "\n"
