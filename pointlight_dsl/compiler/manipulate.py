"""A spec's manipulation calls read and applied to IR dots, in order.

    dots, records = apply(calls, dots, context)

The calls are read against the registry (spec/manipulation_calls.py), then
each runs its operation from manipulations/ops.py; the result is new IR dots
and one `ir.Manipulation` record per call (name, parameters, seed).
"""

from __future__ import annotations

from typing import Any

from .. import ir
from ..diagnostics import SpecError
from ..manipulations import MANIPULATIONS, Context, place_of


def check(calls: Any, at: tuple, file: str | None = None, check_tables: bool = True):
    """The calls as (table, text) pairs, and every problem found in them (a list of Diagnostic)."""
    from ..spec.manipulation_calls import read_calls

    return read_calls(calls, at, file, check_tables)


def apply(
    calls: Any, dots: tuple[ir.Dot, ...], context: "Context", check_tables: bool = True
) -> tuple[tuple[ir.Dot, ...], tuple[ir.Manipulation, ...]]:
    """Apply a list of manipulations in order; SpecError lists every problem."""
    from ..manipulations import ops
    from ..spec.calls import angle_cycles
    from ..spec.manipulation_calls import read_calls

    tables, errors = read_calls(calls, context.at, context.file, check_tables)
    if errors:
        raise SpecError(errors)
    dots = tuple(dots)
    records = []
    for index, (table, _text) in enumerate(tables):
        m = MANIPULATIONS[table["op"]]
        place = place_of(context.owner, index)
        kwargs: dict[str, Any] = {}
        recorded: list[tuple[str, Any]] = []
        for p in m.params:
            value = table.get(p.name, p.default)
            if p.kind == "angle":
                recorded.append((p.name, angle_cycles(value) * 360.0))
                value = angle_cycles(value)
            elif p.kind == "region" and value is not None:
                value = (float(value[0]), float(value[1]))
                recorded.append((p.name, value))
            elif p.kind == "whole" and value is None:
                raise context.error(index, f"{m.name} needs {p.name} (a count) or density (dots per deg2, like '1.5/deg2')")
            elif p.kind in ("whole", "seed"):
                value = int(value)
                if p.kind == "whole":
                    recorded.append((p.name, value))
            elif value is not None:
                recorded.append((p.name, float(value) if p.kind == "number" else value))
            kwargs["dots_" if p.name == "dots" else p.name] = value
        seed = kwargs.get("seed")
        if m.random:
            kwargs["place"] = place
        if m.name == "lifetime":
            kwargs["index"] = index
        dots = getattr(ops, m.function)(dots, context, **kwargs)
        records.append(ir.Manipulation(context.owner, m.name, place, tuple(recorded), seed))
    return dots, tuple(records)
