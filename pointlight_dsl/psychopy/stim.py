"""`DotStim`: frame i of a compiled display, drawn by one ElementArrayStim."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..ir import Display
from .placement import Placement, place
from .slots import SlotFrames, slot_frames

#: Dot diameter in pixels when none is given: the mp4 and svg backends' radius of 3 px.
DEFAULT_DOT_SIZE_PX = 6.0


class DotStim:
    """Draws frame ``i`` of ``display`` in ``win`` with one `visual.ElementArrayStim`.

    Every frame is evaluated once, here, before the trial (as
    `pointlight_dsl.positions` does) and converted to the stimulus's units;
    drawing a frame then only hands PsychoPy one row of positions and, when
    the set of visible dots changes, one row of opacities.  Hidden dots are
    drawn with opacity 0; dots whose visibility windows never overlap share
    an element (see `slots`), so a limited-lifetime display of thousands of
    lives costs the few dots on screen.  Memory: about 37 bytes per element
    per frame (1,000 dots for 10 s at 60 Hz: 22 MB).

    ``units`` defaults to the window's (pix, norm, height, deg or cm; deg
    and cm through ``win.monitor``, see `monitor`).  The field is centred in
    the window and scaled by ``scale_px`` pixels per field unit if given,
    else to the apparatus's ``field_width_cm`` on a calibrated monitor, else
    to fit the window (`placement`).  The apparatus is ``distance_cm`` and
    ``field_width_cm`` if given, else ``apparatus`` (the spec's
    ``[apparatus]``, an object or a dict with those keys).  ``dot_size_px`` is the diameter;
    ``color`` and ``color_space`` are PsychoPy's (default white, "rgb").
    Other keyword arguments go to ElementArrayStim.
    """

    def __init__(
        self,
        win: Any,
        display: Display,
        *,
        units: str | None = None,
        dot_size_px: float = DEFAULT_DOT_SIZE_PX,
        color: Any = (1.0, 1.0, 1.0),
        color_space: str = "rgb",
        scale_px: float | None = None,
        apparatus: Any = None,
        distance_cm: float | None = None,
        field_width_cm: float | None = None,
        fidelity: str = "exact",
        **stim_options: Any,
    ):
        from psychopy import visual

        if not (dot_size_px > 0):
            raise ValueError(f"dot_size_px must be positive, got {dot_size_px!r}")
        self.win = win
        self.display = display
        self.dot_radius_px = dot_size_px / 2
        self.placement: Placement = place(
            win, display, units, scale_px=scale_px, apparatus=apparatus, distance_cm=distance_cm, field_width_cm=field_width_cm
        )
        self.slots: SlotFrames = slot_frames(display, fidelity)
        frames, n = self.slots.frame_count, self.slots.slot_count
        # All frames in the stimulus's units at once; PsychoPy takes float64.
        self._xys = self.placement.to_units(self.slots.xy.reshape(-1, 2), win).reshape(frames, n, 2)
        size = self.placement.pixels_to_units(np.array([dot_size_px, dot_size_px]), win)
        first = 0 if frames else None
        self.stim = visual.ElementArrayStim(
            win,
            units=self.placement.units,
            nElements=n,
            elementTex=None,
            elementMask="circle",
            sizes=size,
            colors=color,
            colorSpace=color_space,
            xys=self._xys[0] if frames else np.zeros((n, 2)),
            opacities=self.slots.on[0].astype(np.float64) if frames else np.zeros(n),
            autoLog=False,
            **stim_options,
        )
        self._frame = first
        self._shown_on = 0 if frames else None  # the frame whose opacities the stim holds

    @property
    def frame_count(self) -> int:
        """Number of frames of the display (at the fidelity it was built with)."""
        return self.slots.frame_count

    @property
    def frame(self) -> int | None:
        """The frame the stimulus is set to."""
        return self._frame

    def set_frame(self, i: int) -> None:
        """Set the stimulus to frame ``i`` (0 <= i < frame_count), without drawing."""
        if not 0 <= i < self.frame_count:
            raise IndexError(f"frame {i} is out of range: the display has {self.frame_count} frames")
        if i == self._frame:
            return
        # Straight into the attributes' setters, without PsychoPy's logging.
        self.stim.setXYs(self._xys[i], log=False)
        if not np.array_equal(self.slots.on[i], self.slots.on[self._shown_on]):
            self.stim.setOpacities(self.slots.on[i].astype(np.float64), log=False)
        self._shown_on = i
        self._frame = i

    def draw(self, i: int | None = None) -> None:
        """Draw frame ``i`` (or the current frame) into the back buffer."""
        if i is not None:
            self.set_frame(i)
        self.stim.draw()

    def pixels(self, i: int) -> np.ndarray:
        """Window pixels (origin at the centre, y up) of frame ``i``'s dots, NaN where hidden: (dots, 2)."""
        out = np.full((len(self.display.dots), 2), np.nan)
        row = self.slots.dot_of[i]
        on = row >= 0
        out[row[on]] = self.placement.to_pixels(self.slots.xy[i, on])
        return out
