"""Where a list of manipulations acts (no numpy: the registries load without it)."""

from __future__ import annotations

from dataclasses import dataclass

from ..diagnostics import Diagnostic, SpecError, pointer


@dataclass(frozen=True)
class Context:
    """Where a list of manipulations acts.

    ``owner`` is the figure's name, or None for the display; ``at`` the path
    of its ``manipulations`` list in the spec (for diagnostics); ``center``
    the point about which linear maps act (field coordinates); ``segments``
    pairs of IR dot names (the figure's, for lifetime).
    """

    owner: str | None
    at: tuple
    center: tuple[float, float]
    frame_count: int
    samples_per_cycle: float
    field: tuple[float, float]
    segments: tuple[tuple[str, str], ...] = ()
    file: str | None = None
    # The caps a manipulation's result is counted against before it is made:
    # visible samples (frames x dots) of the display, and the dots and samples
    # of the display outside these dots (the top-level dots and earlier figures).
    max_samples: int | None = None
    other_dots: int = 0
    other_samples: int = 0

    @property
    def prefix(self) -> str:
        return "" if self.owner is None else f"{self.owner}."

    @property
    def what(self) -> str:
        return "the display" if self.owner is None else f"figure '{self.owner}'"

    def error(self, index: int, message: str, hint: str | None = None, key: str | None = None) -> SpecError:
        place = self.at + (index,) + ((key,) if key else ())
        return SpecError(Diagnostic(message, file=self.file, pointer=pointer(place), hint=hint))
