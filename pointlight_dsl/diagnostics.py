"""Diagnostics: what is wrong, in which file, at which place, and a hint.

Every user-facing problem is a `Diagnostic`; a `SpecError` carries one or
more of them.  The CLI prints each as one line:

    spec.toml:/dot/2/x/0/freq: error: must be >= 0, got -1
    spec.toml:3:7: error: invalid TOML: expected '=' after a key
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Iterable, Sequence


@dataclass(frozen=True)
class Diagnostic:
    message: str
    file: str | None = None
    pointer: str | None = None  # JSON pointer into the spec, "/dot/2/x/0/freq"
    line: int | None = None  # 1-based, for syntax errors
    column: int | None = None
    hint: str | None = None  # "did you mean 'freq'?"
    severity: str = "error"  # or "warning"

    def __str__(self) -> str:
        place = self.file or "<spec>"
        if self.line is not None:
            place += f":{self.line}"
            if self.column is not None:
                place += f":{self.column}"
        if self.pointer is not None:
            place += f":{self.pointer or '/'}"
        text = f"{place}: {self.severity}: {self.message}"
        if self.hint:
            text += f"; {self.hint}"
        return cut(text)

    def in_file(self, file: str | None) -> "Diagnostic":
        from dataclasses import replace

        return replace(self, file=file)


class SpecError(Exception):
    """A bad spec, bad option or bad input file (exit status 2)."""

    def __init__(self, diagnostics: Diagnostic | Sequence[Diagnostic] | str):
        if isinstance(diagnostics, str):
            diagnostics = [Diagnostic(diagnostics)]
        elif isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("\n".join(str(d) for d in self.diagnostics))

    def in_file(self, file: str | None) -> "SpecError":
        """Attach ``file`` to the diagnostics that name none; the same error back."""
        self.diagnostics = [d if d.file else d.in_file(file) for d in self.diagnostics]
        self.args = ("\n".join(str(d) for d in self.diagnostics),)
        return self


# No diagnostic line is longer: a message quotes values and lists names, and
# one that named every dot of a figure of a million lives was 1.4 MB.
MAX_LINE = 1000


def cut(text: str, limit: int = MAX_LINE) -> str:
    """``text``, its middle cut out when it is over ``limit`` characters."""
    if len(text) <= limit:
        return text
    keep = limit - len(f" [... {len(text):,} characters cut ...] ")
    note = f" [... {len(text) - keep:,} characters cut ...] "
    return text[: keep * 3 // 4] + note + text[len(text) - (keep - keep * 3 // 4) :]


def did_you_mean(word: str, choices: Iterable[str]) -> str | None:
    """'did you mean 'x'?' for the closest choice, or None if none is close."""
    if not isinstance(word, str):
        return None
    choices = list(choices)
    close = difflib.get_close_matches(word, choices, n=1, cutoff=0.6)
    if not close:
        lowered = {c.lower(): c for c in choices}
        close = [lowered[word.lower()]] if word.lower() in lowered else []
    return f"did you mean '{close[0]}'?" if close else None


def short(value: object, limit: int = 200) -> str:
    """``repr(value)``, its middle cut out when long: a message quotes a value, not a file."""
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[: limit // 2]}...{text[-(limit // 2) :]} ({len(text):,} characters)"


def pointer(path: Iterable[object]) -> str:
    """JSON pointer (RFC 6901) for a path of keys and indices."""
    parts = [str(p).replace("~", "~0").replace("/", "~1") for p in path]
    return "".join("/" + p for p in parts)
