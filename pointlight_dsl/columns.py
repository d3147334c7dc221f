"""A display's numbers as flat arrays, gathered once per display.

The IR is a tree of small frozen objects, which is how people and backends
read it.  The checks and the windowed evaluator want the same numbers as
arrays; a limited-lifetime walker has 24,000 dots and a quarter of a million
components, and walking that tree once, here, rather than once per check,
is most of what compiling it costs.  Nothing here changes a number: the
arrays hold the very floats of the IR.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from itertools import chain
from operator import attrgetter

import numpy as np

from .ir import Display

_FREQ, _AMP, _PHASE = attrgetter("freq"), attrgetter("amp"), attrgetter("phase_cycles")


@dataclass(frozen=True, eq=False)
class Axis:
    """The components of every dot on one axis, dot after dot."""

    freq: np.ndarray
    amp: np.ndarray
    phase_cycles: np.ndarray
    owner: np.ndarray  # the dot each component belongs to
    count: np.ndarray  # components per dot

    def reach(self) -> np.ndarray:
        """sum |amp| per dot: how far the components can take it from its path."""
        return np.bincount(self.owner, weights=np.abs(self.amp), minlength=len(self.count))

    def padded(self, which: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(freq, amp, phase) of dots ``which`` as (len(which), k) tables, k the
        most components any of them has; padding is amp 0, which adds exactly 0.0."""
        count = self.count[which]
        k = int(count.max(initial=0))
        tables = tuple(np.zeros((len(which), k)) for _ in range(3))
        if k == 0:
            return tables
        starts = np.concatenate([[0], np.cumsum(self.count)])[which]
        rows = np.repeat(np.arange(len(which)), count)
        cols = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
        src = np.repeat(starts, count) + cols
        for table, values in zip(tables, (self.freq, self.amp, self.phase_cycles)):
            table[rows, cols] = values[src]
        return tables


@dataclass(frozen=True, eq=False)
class Columns:
    """Every dot's centre, drift, components and visibility windows as arrays."""

    center: np.ndarray  # (dots, 2)
    drift_per_cycle: np.ndarray  # (dots, 2)
    axes: tuple[Axis, Axis]
    windowed: np.ndarray  # (dots,) bool: has visibility windows
    # The windows of windowed dots, flattened: dot, first frame, end frame.
    win_dot: np.ndarray
    win_first: np.ndarray
    win_end: np.ndarray


def _axis(comps: list[tuple]) -> Axis:
    count = np.fromiter(map(len, comps), dtype=np.intp, count=len(comps))
    flat = list(chain.from_iterable(comps))
    n = len(flat)
    return Axis(
        np.fromiter(map(_FREQ, flat), dtype=np.float64, count=n),
        np.fromiter(map(_AMP, flat), dtype=np.float64, count=n),
        np.fromiter(map(_PHASE, flat), dtype=np.float64, count=n),
        np.repeat(np.arange(len(comps)), count),
        count,
    )


def _build(display: Display) -> Columns:
    dots = display.dots
    n = len(dots)
    windowed = np.fromiter((d.visible is not None for d in dots), dtype=bool, count=n)
    windows = [(j, a, b) for j, d in enumerate(dots) if d.visible is not None for a, b in d.visible]
    win = tuple(np.array(col, dtype=np.int64) for col in zip(*windows)) if windows else (np.zeros(0, np.int64),) * 3
    return Columns(
        np.array([d.center for d in dots], dtype=np.float64).reshape(n, 2),
        np.array([d.drift_per_cycle for d in dots], dtype=np.float64).reshape(n, 2),
        (_axis([d.x for d in dots]), _axis([d.y for d in dots])),
        windowed,
        *win,
    )


# One gathering per display object: the compiler's checks and the backend's
# evaluation of the same display share it.  Keyed by id, dropped when the
# display is: hashing a display would walk every component again.
_memo: dict[int, Columns] = {}


def columns(display: Display) -> Columns:
    """The display's numbers as arrays (built on first use, then kept with it)."""
    key = id(display)
    found = _memo.get(key)
    if found is None:
        found = _memo[key] = _build(display)
        weakref.finalize(display, _memo.pop, key, None)
    return found
