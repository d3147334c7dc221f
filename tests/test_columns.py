"""columns.py: the display's numbers as arrays are the very numbers of the IR."""

import gc

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from pointlight_dsl import columns as cols
from pointlight_dsl.ir import Component, Display, Dot

finite = st.floats(-1e3, 1e3, allow_nan=False)
component = st.builds(Component, st.floats(0.1, 20), finite, st.floats(0, 0.999))
dot = st.builds(
    Dot,
    st.just("d"),
    st.tuples(finite, finite),
    st.lists(component, max_size=4).map(tuple),
    st.lists(component, max_size=4).map(tuple),
    st.tuples(finite, finite),
    st.one_of(st.none(), st.just(()), st.just(((0, 3),)), st.just(((1, 2), (5, 9)))),
)


@given(st.lists(dot, min_size=1, max_size=6))
def test_arrays_hold_the_ir_numbers(dots):
    display = Display("c", 10, 1, tuple(dots), endpoint=False)
    c = cols.columns(display)
    assert c.center.tolist() == [list(d.center) for d in dots]
    assert c.drift_per_cycle.tolist() == [list(d.drift_per_cycle) for d in dots]
    assert c.windowed.tolist() == [d.visible is not None for d in dots]
    assert list(zip(c.win_dot.tolist(), c.win_first.tolist(), c.win_end.tolist())) == [
        (j, a, b) for j, d in enumerate(dots) if d.visible is not None for a, b in d.visible
    ]
    for axis, table in enumerate(c.axes):
        comps = [d.axes[axis] for d in dots]
        assert table.reach().tolist() == [_added(abs(x.amp) for x in cs) for cs in comps]
        which = np.arange(len(dots))[::-1]
        freq, amp, phase = table.padded(which)
        for row, k in enumerate(which):
            got = list(zip(freq[row], amp[row], phase[row]))
            want = [(x.freq, x.amp, x.phase_cycles) for x in comps[k]]
            assert got[: len(want)] == want
            assert all(a == 0.0 for _, a, _ in got[len(want) :])  # padding adds exactly nothing


def _added(values) -> float:
    # Left to right, as bincount adds (sum() compensates from Python 3.12 on).
    total = 0.0
    for v in values:
        total += v
    return total


def test_gathered_once_and_dropped_with_the_display():
    display = Display("c", 10, 1, (Dot("a", (1.0, 2.0), (Component(1.0, 2.0, 0.0),)),))
    assert cols.columns(display) is cols.columns(display)
    key = id(display)
    del display
    gc.collect()
    assert key not in cols._memo
