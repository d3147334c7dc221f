"""Document -> IR: expand macros, apply dot phases, build figures, normalise, check.

Figures (models, inline groups, views) are compiled in figures.py and come
back as IR dots named ``<figure>.<marker>``, after the top-level dots.

Errors are collected, not raised at the first: a spec with three problems
gets three diagnostics.  Checks that do not stop compilation (aliasing,
dots leaving the field, a display that does not loop cleanly) come back as
warnings.
"""

from __future__ import annotations

import gc
import os
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from . import figures as figs
from .. import ir
from . import manipulate
from ..spec.apparatus import resolve_lengths
from .checks import Group, check_display
from ..columns import columns
from ..diagnostics import Diagnostic, SpecError, pointer, short
from ..spec.fastcheck import validate_document
from ..spec.limits import MAX_COMPONENTS, MAX_MACRO_CALLS, guarded
from ..spec.macros import MACROS
from ..spec.schema import MAX_ITEMS
from ..spec.calls import CallSyntaxError, angle_cycles, call_to_table, parse_calls
from ..spec.parser import Source, check_finite, parse_document, read_source, validate_macro_call

# frames x dots above this is refused before any work: 20 million samples is
# over 4 hours of 20 dots at 60 Hz, and 640 MB of positions as float64.
DEFAULT_MAX_SAMPLES = 20_000_000
MAX_SAMPLES_ENV = "PLDC_MAX_SAMPLES"
DISPLAY_MANIPULATIONS = ("display", "manipulations")


def max_samples_default() -> int:
    raw = os.environ.get(MAX_SAMPLES_ENV)
    if raw:
        try:
            return int(float(raw))
        except ValueError:
            raise SpecError(f"{MAX_SAMPLES_ENV}={raw!r} is not a number") from None
    return DEFAULT_MAX_SAMPLES


@dataclass(frozen=True)
class Compiled:
    display: ir.Display
    source: Source
    warnings: tuple[Diagnostic, ...]


def compile_file(path: str | Path, max_samples: int | None = None) -> Compiled:
    """Read, validate and compile one spec file; SpecError lists every problem."""
    # Whatever goes wrong with one spec (recursion, overflow, memory) is that
    # spec's diagnostic, so that a build or check goes on with the others.
    with guarded(str(path)):
        source = read_source(path)
        doc = parse_document(source)
        display, warnings = compile_document(doc, source.path, max_samples)
    return Compiled(display, source, tuple(warnings))


def load(path: str | Path) -> ir.Display:
    return compile_file(path).display


def load_with_source(path: str | Path) -> tuple[ir.Display, Source]:
    c = compile_file(path)
    return c.display, c.source


def compile_document(
    doc: dict[str, Any], file: str | None = None, max_samples: int | None = None
) -> tuple[ir.Display, list[Diagnostic]]:
    # Compiling allocates many small objects and makes no reference cycles,
    # so the cyclic collector is paused: with thousands of dots it would
    # otherwise rescan the whole document again and again (a third of the time).
    paused = gc.isenabled()
    gc.disable()
    try:
        return _compile_document(doc, file, max_samples)
    finally:
        if paused:
            gc.enable()


def _compile_document(
    doc: dict[str, Any], file: str | None = None, max_samples: int | None = None
) -> tuple[ir.Display, list[Diagnostic]]:
    if "pointlight_ir" in doc and "pointlight" not in doc:
        raise SpecError(Diagnostic("this is a compiled IR (the output of pldc ir), not a spec", file=file, pointer="/pointlight_ir"))
    if "pointlight_design" in doc and "pointlight" not in doc:
        raise SpecError(
            Diagnostic("this is a design (a set of conditions), not a spec", file=file, pointer="/pointlight_design", hint="pldc design FILE --out DIR writes its specs")
        )
    too_many = _count_calls(doc, file)
    if too_many:
        raise SpecError(too_many)  # too many to check one by one
    # Lengths written in degrees ("2deg") become field units by [apparatus].
    doc, length_errors = resolve_lengths(doc, file)
    errors = length_errors + _not_at(check_finite(doc, file) + validate_document(doc, file), length_errors)
    spec_dots = doc.get("dot", []) if isinstance(doc.get("dot"), list) else []
    spec_figures = doc.get("figure", []) if isinstance(doc.get("figure"), list) else []
    # Macro and model calls written as strings are checked even when the
    # schema found other problems, so that one run reports them all.
    motions = {}
    for i, spec_dot in enumerate(spec_dots):
        if isinstance(spec_dot, dict) and _is_motion(spec_dot.get("motion", [])):
            motions[i], found = _motion_tables(spec_dot.get("motion", []), ("dot", i, "motion"), file)
            errors.extend(_not_at(found, length_errors))
        if isinstance(spec_dot, dict):
            errors.extend(figs.check_windows(spec_dot.get("visible"), ("dot", i, "visible"), file))
    figure_motions, models = {}, {}
    for f, spec_fig in enumerate(spec_figures):
        if not isinstance(spec_fig, dict):
            continue
        if isinstance(spec_fig.get("model"), (str, dict)):
            table, text, found = figs.model_table(spec_fig["model"], ("figure", f, "model"), file)
            errors.extend(found)
            models[f] = (table, text)
        for j, d in enumerate(spec_fig.get("dot", []) if isinstance(spec_fig.get("dot"), list) else []):
            if isinstance(d, dict) and _is_motion(d.get("motion", [])):
                figure_motions[f, j], found = _motion_tables(d.get("motion", []), ("figure", f, "dot", j, "motion"), file)
                errors.extend(found)
        errors.extend(figs.check_figure_spec(spec_fig, f, file))
        if "manipulations" in spec_fig:
            errors.extend(manipulate.check(spec_fig["manipulations"], ("figure", f, "manipulations"), file, check_tables=False)[1])
    meant = any(d.hint in ("did you mean 'dot'?", "did you mean 'figure'?") for d in errors)  # already says what is missing
    if "dot" not in doc and "figure" not in doc and not meant:
        errors.append(Diagnostic("a display needs at least one [[dot]] or [[figure]]", file=file, pointer=""))
    display_calls = doc["display"].get("manipulations") if isinstance(doc.get("display"), dict) else None
    if display_calls is not None:
        errors.extend(manipulate.check(display_calls, DISPLAY_MANIPULATIONS, file, check_tables=False)[1])
    if errors:
        raise SpecError(sorted(errors, key=_document_order))
    meta = doc["display"]
    field = tuple(float(v) for v in meta.get("field", (320, 240)))
    v, m = meta["samples_per_cycle"], meta["cycles"]
    endpoint = meta.get("endpoint", True)
    limit = max_samples if max_samples is not None else max_samples_default()
    n_frames = ir.frame_count(v, m, endpoint)
    if n_frames * len(spec_dots) > limit and not any("visible" in d for d in spec_dots):
        _too_many(n_frames, len(spec_dots), n_frames * len(spec_dots), limit, file)
    timebase = figs.TimeBase(n_frames, float(v), limit)
    applied: tuple[ir.Manipulation, ...] = ()

    # Dots and figures share one namespace.
    dots, names, groups = [], {}, []
    for i, spec_dot in enumerate(spec_dots):
        name = spec_dot.get("name", f"dot{i + 1}")
        if name in names:
            errors.append(
                Diagnostic(
                    f"dot name '{name}' is already used by {names[name]}",
                    file=file,
                    pointer=pointer(("dot", i, "name")),
                    hint="dot names must be unique",
                )
            )
        names.setdefault(name, f"/dot/{i}")
        try:
            dots.append(_dot(spec_dot, motions[i], i, name, field, file))
            groups.append(Group(f"/dot/{i}", f"dot '{name}'", (len(dots) - 1,)))
        except SpecError as e:
            errors.extend(e.diagnostics)
    compiled_figures = []
    for f, spec_fig in enumerate(spec_figures):
        name = spec_fig["name"]
        if name in names:
            errors.append(
                Diagnostic(
                    f"figure name '{name}' is already used by {names[name]}",
                    file=file,
                    pointer=pointer(("figure", f, "name")),
                    hint="dots and figures share one namespace: rename one of them",
                )
            )
            continue
        names[name] = f"/figure/{f}"
        try:
            figure, figure3d = figs.compile_figure(
                spec_fig, f, field, file, lambda d, j, f=f: _axes(d, figure_motions.get((f, j), []), file), models.get(f)
            )
        except SpecError as e:
            errors.extend(e.diagnostics)
            continue
        viewed = figure  # the edge-on check looks at the view, before any manipulation
        figure, figure_applied = figs.manipulate_figure(figure, spec_fig, file, timebase, field, (len(dots), manipulate.shown(dots, n_frames)))
        applied += figure_applied
        compiled_figures.append((figure, figure3d, viewed))
        groups.append(Group(figure.pointer, f"figure '{name}'", tuple(range(len(dots), len(dots) + len(figure.dots)))))
        dots.extend(figure.dots)
    if errors:
        raise SpecError(errors)
    before = tuple(dots)
    dots, display_applied = figs.manipulate_display(before, tuple(f for f, _, _ in compiled_figures), meta, field, file, timebase)
    applied += display_applied
    dots = list(dots)
    if tuple(dots) != before:
        groups = _regroup(dots, groups, before)
    display = ir.normalise(
        ir.Display(
            name=meta["name"],
            title=meta.get("title"),
            reference=meta.get("reference"),
            description=meta.get("description"),
            samples_per_cycle=float(v),
            cycles=float(m),
            endpoint=endpoint,
            frame_rate_hz=float(meta.get("frame_rate", 60)),
            field=field,
            dots=tuple(dots),
            manipulations=applied,
        )
    )
    samples = sum(_frames_shown(d.visible, n_frames) for d in display.dots)
    if samples > limit:
        _too_many(n_frames, len(display.dots), samples, limit, file)
    _check_reach(display, file)
    warnings = check_display(display, file, groups)
    for _, figure3d, viewed in compiled_figures:
        edge = figs.edge_on_warning(viewed, figure3d, display, file)
        if edge is not None:
            warnings.append(edge)
    return display, warnings


def _regroup(dots: list[ir.Dot], groups: list[Group], before: tuple[ir.Dot, ...]) -> list[Group]:
    """Groups for the checks after display manipulations: a dot goes with the
    top-level dot or figure its name comes from (``w.mask3`` with figure w),
    else it is reported at /display."""
    owner: dict[str, Group] = {}
    for g in groups:
        for k in g.dots:
            name = before[k].name
            owner[name.split(".", 1)[0] if "." in name else name] = g
    members: dict[str, list[int]] = {}
    seen: dict[str, Group] = {}
    for k, d in enumerate(dots):
        g = owner.get(d.name.split(".", 1)[0] if "." in d.name else d.name)
        g = g if g is not None else Group("/display", f"dot '{d.name}'", ())
        key = g.pointer if g.pointer != "/display" else f"/display:{d.name}"
        seen.setdefault(key, g)
        members.setdefault(key, []).append(k)
    return [Group(g.pointer, g.label, tuple(members[key])) for key, g in seen.items()]


def _frames_shown(windows: tuple | None, n_frames: int) -> int:
    """Frames shown by normalised windows."""
    return n_frames if windows is None else sum(b - a for a, b in windows)


def _too_many(n_frames: int, n_dots: int, samples: int, limit: int, file: str | None) -> None:
    if samples == n_frames * n_dots:
        what = f"{n_frames:,} frames x {n_dots} dot{'s' * (n_dots != 1)} = {samples:,} samples"
    else:
        what = f"{samples:,} visible samples ({n_dots} dots over {n_frames:,} frames)"
    raise SpecError(
        Diagnostic(
            f"{what} is over the limit of {limit:,}",
            file=file,
            pointer="/display/cycles",
            hint=f"lower cycles or samples_per_cycle, or raise the limit with --max-samples or {MAX_SAMPLES_ENV}",
        )
    )


def _count_calls(doc: dict[str, Any], file: str | None) -> list[Diagnostic]:
    """Macro calls and dots are checked one by one; a spec of a million is refused first."""
    dots = doc.get("dot")
    if isinstance(dots, list) and len(dots) > MAX_ITEMS:
        return [Diagnostic(f"more than {MAX_ITEMS} dots: takes at most {MAX_ITEMS} items, got {len(dots)}", file=file, pointer="/dot")]
    total = 0
    for spec_dot in doc.get("dot", []) if isinstance(doc.get("dot"), list) else []:
        motion = spec_dot.get("motion") if isinstance(spec_dot, dict) else None
        for item in motion if isinstance(motion, list) else [motion]:
            total += item.count("(") if isinstance(item, str) else isinstance(item, dict)
    if total > MAX_MACRO_CALLS:
        return [Diagnostic(f"more than {MAX_MACRO_CALLS:,} macro calls ({total:,})", file=file, pointer="/dot")]
    return []


def _check_reach(display: ir.Display, file: str | None) -> None:
    """Every position a dot can take is a finite number: |center| + |drift| t + sum |amp|."""
    cols = columns(display)
    too_many = np.maximum(cols.axes[0].count, cols.axes[1].count) > MAX_COMPONENTS
    if too_many.any():
        i = int(np.argmax(too_many))
        raise SpecError(Diagnostic(f"dot '{display.dots[i].name}' has more than {MAX_COMPONENTS:,} components on an axis", file=file, pointer=f"/dot/{i}"))
    bad = np.zeros(len(display.dots), dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):  # inf and nan are what is looked for
        for axis, comps in enumerate(cols.axes):
            reach = np.abs(cols.center[:, axis]) + np.abs(cols.drift_per_cycle[:, axis]) * display.cycles + comps.reach()
            bad |= ~np.isfinite(reach)
            bad[comps.owner[~(np.isfinite(comps.freq) & np.isfinite(comps.phase_cycles))]] = True
    if bad.any():
        i = int(np.argmax(bad))
        raise SpecError(Diagnostic(f"dot '{display.dots[i].name}' would move to positions that are not finite numbers", file=file, pointer=f"/dot/{i}"))


def _dot(
    spec: dict[str, Any], motion: list[tuple[dict, tuple, str | None]], index: int, name: str, field: tuple[float, float], file: str | None
) -> ir.Dot:
    x, y = _axes(spec, motion, file)
    center = spec.get("center", (field[0] / 2, field[1] / 2))
    drift = spec.get("drift", (0.0, 0.0))
    visible = spec.get("visible")
    return ir.Dot(
        name,
        (float(center[0]), float(center[1])),
        tuple(x),
        tuple(y),
        (float(drift[0]), float(drift[1])),
        None if visible is None else tuple((int(a), int(b)) for a, b in visible),
    )


def _axes(spec: dict[str, Any], motion: list[tuple[dict, tuple, str | None]], file: str | None) -> tuple[list[ir.Component], list[ir.Component]]:
    """A dot's x and y components: its macros expanded, its own components, its phase applied."""
    x: list[ir.Component] = []
    y: list[ir.Component] = []
    for table, place, text in motion:
        mx, my = _expand(table, place, text, file)
        x.extend(mx)
        y.extend(my)
    for axis, out in (("x", x), ("y", y)):
        for comp in spec.get(axis, []):
            if isinstance(comp, dict):
                out.append(ir.Component(float(comp["freq"]), float(comp["amp"]), angle_cycles(comp.get("phase", 0))))
            else:
                phase = comp[2] if len(comp) > 2 else 0
                out.append(ir.Component(float(comp[0]), float(comp[1]), angle_cycles(phase)))
    # A time offset of the whole dot: x(t + shift), which moves each
    # component's phase by freq * shift.
    shift = angle_cycles(spec.get("phase", 0))
    if shift:
        x = [ir.Component(c.freq, c.amp, c.phase_cycles + c.freq * shift) for c in x]
        y = [ir.Component(c.freq, c.amp, c.phase_cycles + c.freq * shift) for c in y]
    return x, y


def _not_at(diags: list[Diagnostic], found: list[Diagnostic]) -> list[Diagnostic]:
    """``diags`` without those at a place already explained by ``found``."""
    places = {d.pointer for d in found}
    return [d for d in diags if d.pointer not in places]


def _is_motion(value: Any) -> bool:
    items = value if isinstance(value, list) else [value]
    return all(isinstance(item, (str, dict)) for item in items)


def _document_order(d: Diagnostic) -> list:
    parts = (d.pointer or "").split("/")[1:]
    return [(0, int(p), "") if p.isdigit() else (1, 0, p) for p in parts]


def _motion_tables(motion: Any, at: tuple, file: str | None) -> tuple[list[tuple[dict, tuple, str | None]], list[Diagnostic]]:
    """Each macro call of a dot's motion as (table, place, text), strings parsed.

    ``text`` is the string a call was written in, or None for a table.

    Tables were checked by the schema already; strings are parsed into
    tables and checked against the same schema here.
    """
    items = motion if isinstance(motion, list) else [motion]
    out, errors = [], []
    for j, item in enumerate(items):
        place = at + (j,) if isinstance(motion, list) else at
        if isinstance(item, dict):
            out.append((item, place, None))
            continue
        parsed = _parsed_motion(item)
        if isinstance(parsed, str):
            errors.append(Diagnostic(parsed, file=file, pointer=pointer(place)))
            continue
        for table, problems in parsed:
            errors.extend(Diagnostic(message, file=file, pointer=pointer(place), hint=hint) for message, hint in problems)
            out.append((dict(table), place, item))
    return out, errors


@lru_cache(maxsize=4096)
def _parsed_motion(item: str) -> str | tuple[tuple[dict, tuple[tuple[str, str | None], ...]], ...]:
    """A motion string's calls as (table, problems) pairs, or the message of its syntax error.

    Cached: thousands of dots often share a handful of motions.
    """
    try:
        calls = parse_calls(item)
        tables = [call_to_table(c) for c in calls]
    except CallSyntaxError as e:
        return f"in motion {short(item)}: column {e.column}: {e}"
    out = []
    for call, table in zip(calls, tables):
        problems = []
        for d in validate_macro_call(table, None, ()):
            # Point at the argument the problem is about, if it has one.
            column = _column_of(item, (d.pointer or "").lstrip("/"), call.column)
            problems.append((f"in motion {short(item)}: column {column}: {d.message}", d.hint))
        out.append((table, tuple(problems)))
    return tuple(out)


def _column_of(text: str, key: str, default: int) -> int:
    """1-based column of ``key=`` in a macro-call string (from ``default`` on)."""
    found = re.compile(rf"\b{re.escape(key)}\s*=").search(text, default - 1) if key and key != "macro" else None
    return found.start() + 1 if found else default


def _expand(table: dict, place: tuple, text: str | None, file: str | None) -> tuple[tuple[ir.Component, ...], tuple[ir.Component, ...]]:
    macro = MACROS[table["macro"]]
    kwargs = {}
    for p in macro.params:
        value = table.get(p.name, p.default)
        if p.kind == "angle":
            cycles = angle_cycles(value)
            degrees = cycles * 360
            too_low = p.exclusive_minimum is not None and not degrees > p.exclusive_minimum
            too_high = p.maximum is not None and degrees > p.maximum + 1e-9
            if too_low or too_high:
                message = f"macro '{macro.name}' parameter '{p.name}' must be {p.describe_range()}, got {short(value)}"
                if text is None:  # a table: point at the parameter
                    raise SpecError(Diagnostic(message, file=file, pointer=pointer(place + (p.name,))))
                column = _column_of(text, p.name, 1)
                raise SpecError(Diagnostic(f"in motion {short(text)}: column {column}: {message}", file=file, pointer=pointer(place)))
            value = cycles
        kwargs[p.name] = value
    try:
        # Typed, so that 5 and 5.0 (equal, and equally hashed) are not one entry.
        return _expanded(macro.name, tuple((k, type(v), v) for k, v in kwargs.items()))
    except TypeError:  # an unhashable argument: nothing to share
        return macro.expand(**kwargs)


# Expansions shared by every call with the same arguments, and the components
# they hold: bounded by count, not by calls, so that a process compiling many
# specs (a build's parent) keeps no more than this however large they are
# (4,096 squares of 1,000 components each were 600 MB).
_EXPANDED: dict[tuple, tuple] = {}
_EXPANDED_COMPONENTS = [0]
MAX_CACHED_COMPONENTS = 200_000


def _expanded(name: str, kwargs: tuple) -> tuple[tuple[ir.Component, ...], tuple[ir.Component, ...]]:
    """A macro's components, shared by every call with the same arguments
    (thousands of dots often share a handful of motions; components are frozen)."""
    key = (name, kwargs)
    hit = _EXPANDED.get(key)
    if hit is not None:
        return hit
    x, y = MACROS[name].expand(**{k: v for k, _, v in kwargs})
    out = (tuple(x), tuple(y))
    size = len(out[0]) + len(out[1])
    if _EXPANDED_COMPONENTS[0] + size > MAX_CACHED_COMPONENTS:
        _EXPANDED.clear()  # start afresh: the next spec's motions are likely others
        _EXPANDED_COMPONENTS[0] = 0
    _EXPANDED[key] = out
    _EXPANDED_COMPONENTS[0] += size
    return out
