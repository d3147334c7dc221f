"""What a build did: built, skipped, removed, failed, and how it ended."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..diagnostics import Diagnostic, count_by_kind
from .plan import MANIFEST_NAME


@dataclass
class BuildReport:
    built: list[str] = field(default_factory=list)  # primary outputs, relative to OUTDIR
    skipped: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)  # files of specs that are gone
    failed: list[str] = field(default_factory=list)  # "spec (backend)"
    errors: list[Diagnostic] = field(default_factory=list)
    warnings: list[Diagnostic] = field(default_factory=list)
    # Warnings of each kind held back by build(warnings="kind"): counted in a
    # kept one's "N more like it", and in the summary.
    collapsed: dict[str, int] = field(default_factory=dict)
    internal: list[str] = field(default_factory=list)
    seconds: float = 0.0
    interrupted: str | None = None  # "SIGINT" (Ctrl-C) or "SIGTERM": queued jobs were dropped
    not_run: int = 0  # jobs that never finished because of the interruption

    @property
    def status(self) -> int:
        """Exit status: 130/143 interrupted, 1 an internal error, 2 a bad spec or option, 0 all built."""
        if self.interrupted:
            return 143 if self.interrupted == "SIGTERM" else 130
        return 1 if self.internal else 2 if self.failed else 0

    def summary(self) -> str:
        parts = [f"{len(self.built)} built", f"{len(self.skipped)} up to date"]
        if self.removed:
            parts.append(f"{len(self.removed)} removed")
        parts.append(f"{len(self.failed)} failed")
        parts.append(count_by_kind(self.warnings, self.collapsed))
        if self.interrupted:
            parts.append(f"{self.not_run} not built")
            return f"pldc build: interrupted: {', '.join(parts)}; what was built is in place and recorded in {MANIFEST_NAME} ({self.seconds:.1f} s)"
        return f"pldc build: {', '.join(parts)} ({self.seconds:.1f} s)"
