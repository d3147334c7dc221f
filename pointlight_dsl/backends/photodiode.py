"""The photodiode patch: a square in a corner of the screen that shows, to a
light sensor taped over it, when each new stimulus frame appears.

The rule, the same in every screen backend (mp4, html, the jsPsych plugin,
PsychoPy `play`): the patch is white while an even-numbered frame of the
running count is on screen and black while an odd one is (frame 0, the
onset, is white).  So the sensor sees the onset as the first rise and every
frame change as an edge; a frame held for several refreshes gives no edge,
a skipped one shows as an edge that comes late.  The count runs on across a
loop's seam, so a display with an odd number of frames still toggles there.
docs/timing.md shows how to measure lag and its spread with it.
"""

from __future__ import annotations

from dataclasses import dataclass

CORNERS = ("top-left", "top-right", "bottom-left", "bottom-right")
SHORT = {"tl": "top-left", "tr": "top-right", "bl": "bottom-left", "br": "bottom-right"}
DEFAULT_SIZE_PX = 40
WHITE = 255
BLACK = 0


def corner_name(text: str) -> str:
    """``tl``/``top-left`` ... as the full corner name; ValueError for anything else."""
    name = SHORT.get(text, text)
    if name not in CORNERS:
        raise ValueError(f"photodiode corner must be one of {', '.join(CORNERS)} (or tl, tr, bl, br), got {text!r}")
    return name


@dataclass(frozen=True)
class Patch:
    """A square of ``size_px`` in ``corner`` of a ``width_px`` × ``height_px`` picture (y down)."""

    corner: str
    size_px: int
    width_px: int
    height_px: int

    @property
    def box(self) -> tuple[int, int, int, int]:
        """(left, top, right, bottom) in pixels, right and bottom exclusive."""
        s = min(self.size_px, self.width_px, self.height_px)
        left = 0 if self.corner.endswith("left") else self.width_px - s
        top = 0 if self.corner.startswith("top") else self.height_px - s
        return left, top, left + s, top + s

    @staticmethod
    def level(count: int) -> int:
        """The patch's grey level while frame ``count`` of the running count is shown."""
        return WHITE if count % 2 == 0 else BLACK

    def reached_by(self, px, reach_px: float) -> bool:
        """Whether any dot (pixel positions ``px``, ..., 2; NaN where hidden) comes
        within ``reach_px`` (its radius, or its Gaussian's 4 sigma) of the patch."""
        import numpy as np

        left, top, right, bottom = self.box
        xy = np.asarray(px, dtype=np.float64).reshape(-1, 2)
        xy = xy[~np.isnan(xy).any(axis=1)]
        if len(xy) == 0:
            return False
        dx = np.maximum(np.maximum(left - xy[:, 0], xy[:, 0] - right), 0.0)
        dy = np.maximum(np.maximum(top - xy[:, 1], xy[:, 1] - bottom), 0.0)
        return bool((dx * dx + dy * dy < reach_px * reach_px).any())

    def warning(self) -> str:
        return (
            f"dots reach the photodiode patch ({self.size_px} px, {self.corner}): the sensor would see them too; "
            "choose another corner or a smaller patch"
        )


def parse(text: str | None, size_px: int | None, width_px: int, height_px: int) -> Patch | None:
    """The patch an option asks for (None: no patch)."""
    if text is None:
        return None
    size = DEFAULT_SIZE_PX if size_px is None else int(size_px)
    if size < 1:
        raise ValueError(f"photodiode size must be at least 1 pixel, got {size}")
    return Patch(corner_name(text), size, width_px, height_px)
