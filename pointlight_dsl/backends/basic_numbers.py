"""The numbers in the basic backend's programs and decks.

Every number the backend writes must read back as exactly the value meant:
GW-BASIC (PC-BASIC) holds Microsoft Binary Format single precision and
converts some 7-digit literals one unit off, bwbasic holds float64 and reads
with strtod, and a deck answer must give import-basic back the same IR.  So
the literals are written here, one function per reader, and a display whose
numbers single precision cannot hold is refused before a program is made.
"""

from __future__ import annotations

import math

import numpy as np

from ..diagnostics import Diagnostic, SpecError
from ..ir import Display

# Largest magnitude Microsoft Binary Format single precision holds.
_MBF_MAX = 1.7014118e38


def deck_number(x: float) -> str:
    """A number as a deck answer: whole numbers bare, others in shortest round-trip form."""
    x = float(x)
    if x == int(x) and abs(x) < 2**53:
        return str(int(x))
    return repr(x).upper()


def single_number(x: float) -> str:
    """A literal that PC-BASIC reads as exactly float32(x).

    PC-BASIC's own decimal-to-single conversion is off by one unit in the
    last place for some 7-digit literals; a literal with more digits is read
    as a double first, and the exact value of the float32 (which a double
    holds) then converts without rounding.  So write that value in full.
    """
    f = float(np.float32(x))
    if f == int(f) and abs(f) < 2**24:
        return str(int(f))
    return repr(f).upper()


def double_number(x: float) -> str:
    """A literal that bwbasic (float64, strtod) reads as exactly x."""
    return deck_number(x)


def check_single(display: Display, spec_path: str) -> None:
    """Refuse a display with a number beyond BASIC's single precision (or not finite)."""
    values = [display.samples_per_cycle, display.cycles]
    for dot in display.dots:
        values += list(dot.center)
        values += [v for comps in dot.axes for c in comps for v in (c.freq, c.amp, 2 * c.phase_cycles)]
    for v in values:
        if not math.isfinite(v) or abs(v) > _MBF_MAX:
            raise SpecError(
                Diagnostic(
                    f"{v!r} is beyond BASIC's single precision (magnitude at most {_MBF_MAX:.7g})",
                    file=spec_path,
                    hint="use --dialect bwbasic, whose numbers are float64",
                )
            )
