"""pldc fit RECORDING -o SPEC.toml: recorded motion to a spec of sinusoids.

Reads a recording (recordings/), picks its markers and window, finds the
period (solve.py, period.py), puts the figure into field coordinates and writes the
spec (spec.py) with a comment block naming its source, and a report:
a table per marker, and optionally JSON (--report) and an SVG overlay of
recorded and fitted trajectories (--plot).  Every output is written
atomically, all or none.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np

from . import basis, solve
from .period import find_period, search_columns
from . import spec as S
from ..diagnostics import Diagnostic, SpecError
from ..output import Outputs
from ..spec.schema import NAME_PATTERN

DEFAULT_FIELD = (320.0, 240.0)


def add_arguments(parser: argparse.ArgumentParser, command: str) -> None:
    parser.description = "fit recorded motion (pldc CSV, marker CSV, C3D, BVH) with mean + drift + harmonics of one period and write a spec"
    parser.add_argument("recording", help="a .csv (pldc, long or wide marker CSV), .c3d or .bvh file")
    parser.add_argument("-o", "--output", required=True, help="the spec to write (.toml); '-' for standard output")
    parser.add_argument("--rate", type=_positive, metavar="HZ", help="frame rate, for files without a time column (overrides the file's)")
    parser.add_argument("--markers", metavar="A,B,...", help="fit only these markers, in this order")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--marker-set", metavar="NAME", help="map the recording's joints to a figure's markers: walker13")
    group.add_argument("--map", metavar="FILE.toml", help="a marker map of your own (see docs/fit.md)")
    parser.add_argument("--end-sites", action="store_true", help="BVH: keep the end sites as markers too")
    parser.add_argument("--frames", metavar="A:B", help="the window: frames A to B-1, counted from 0 (default: all)")
    parser.add_argument("--period", type=_positive, metavar="FRAMES", help="the period in frames (fractional allowed); default: found from the data")
    parser.add_argument("--harmonics", "-K", type=int, metavar="K", help=f"harmonics per axis (default {basis.DEFAULT_HARMONICS}; with --tolerance, the most to try)")
    parser.add_argument("--tolerance", type=_positive, metavar="T", help="per axis the smallest K whose RMS error is <= T field units")
    parser.add_argument("--up", choices=("y", "z"), help="the recording's up axis (default: y; z for C3D)")
    parser.add_argument("--scale", type=_positive, metavar="S", help="field units per recording unit (default: fit the figure into the field)")
    parser.add_argument("--field", metavar="W,H", default="320,240", help="field of the spec (default 320,240)")
    parser.add_argument("--name", metavar="NAME", help="display name (default: from the file name)")
    parser.add_argument("--report", metavar="FILE.json", help="also write the report as JSON, with the K-vs-RMS curve")
    parser.add_argument("--plot", metavar="FILE.svg", help="also write an SVG of recorded and fitted trajectories")
    parser.add_argument("--quiet", "-q", action="store_true", help="no table and no warnings")


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not v > 0 or not np.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return v


def run(args: argparse.Namespace, command: str) -> int:
    from .recordings import markers as M
    from .recordings import read

    field = _field(args.field, args.recording)
    if args.harmonics is not None and args.harmonics < 1:
        raise SpecError(Diagnostic(f"--harmonics must be at least 1, got {args.harmonics}", file=args.recording))
    if args.name is not None and not re.match(NAME_PATTERN, args.name):
        raise SpecError(Diagnostic(f"--name: '{args.name}' is not a display name (lower-case letters, digits, dashes)", file=args.recording))
    rec = read(args.recording, rate_hz=args.rate, end_sites=args.end_sites)
    if args.marker_set:
        rec = M.marker_set(rec, args.marker_set)
    elif args.map:
        rec = M.map_file(rec, args.map)
    if args.markers:
        rec = M.select(rec, [m.strip() for m in args.markers.split(",") if m.strip()])
    first, end = _window(args.frames, rec)
    result = fit_recording(rec, first, end, args, field)
    _write(args, result)
    if not args.quiet:
        _warn(result)
        stream = sys.stderr if args.output == "-" else sys.stdout
        stream.write(table(result))
    return 0


def _field(text: str, source: str) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in text.split(","))
    except ValueError:
        raise SpecError(Diagnostic(f"--field: expected W,H, got {text!r}", file=source)) from None
    if not (w > 0 and h > 0):
        raise SpecError(Diagnostic(f"--field: width and height must be positive, got {text}", file=source))
    return (w, h)


def _window(text: str | None, rec) -> tuple[int, int]:
    n = rec.frames
    if text is None:
        return 0, n
    try:
        a, b = text.split(":")
        first = int(a) if a.strip() else 0
        end = int(b) if b.strip() else n
    except ValueError:
        raise SpecError(Diagnostic(f"--frames: expected A:B (frames A to B-1, from 0), got {text!r}", file=rec.source)) from None
    if not (0 <= first < end <= n):
        raise SpecError(Diagnostic(f"--frames {first}:{end} lies outside the recording, which has frames 0:{n}", file=rec.source, hint=f"give a window within 0:{n}"))
    if end - first < 2:
        raise SpecError(Diagnostic(f"frames {first}:{end}: a window needs at least 2 frames", file=rec.source))
    return first, end


def fit_recording(rec, first: int, end: int, args, field) -> dict:
    """Everything the outputs need, as plain values and arrays."""
    xyz = rec.xyz[first:end]
    frames, markers, dims = xyz.shape
    if not np.isfinite(xyz).any():
        raise SpecError(Diagnostic(f"frames {first}:{end} hold no valid sample", file=rec.source))
    counts = np.isfinite(xyz).all(axis=2).sum(axis=0)
    empty = [m for m, c in zip(rec.markers, counts) if c < 4]
    if empty:
        raise SpecError(
            Diagnostic(f"marker '{empty[0]}' has {int(counts[rec.markers.index(empty[0])])} valid samples in frames {first}:{end}: too few to fit", file=rec.source, hint="leave it out with --markers")
        )
    k_search = args.harmonics or basis.DEFAULT_HARMONICS
    found = None
    if args.period:
        period = float(args.period)
    else:
        try:
            # Searched with the harmonics asked for: a shorter search would
            # bias the period of a motion that has more.
            found = find_period(search_columns(xyz), k_search)
        except ValueError as e:
            raise SpecError(
                Diagnostic(f"cannot find a period in frames {first}:{end} ({frames} frames): {e}", file=rec.source, hint="give it with --period FRAMES")
            ) from None
        period = found.period_frames
    top = solve.nyquist_harmonics(period)
    if args.harmonics is not None and args.harmonics > top:
        raise SpecError(Diagnostic(f"--harmonics {args.harmonics}: harmonics of a period of {period:g} frames pass the Nyquist limit beyond {top}", file=rec.source))
    k = args.harmonics if args.harmonics is not None else (None if args.tolerance else min(basis.DEFAULT_HARMONICS, top))
    if k is None:
        k = min(solve.MAX_HARMONICS, top)
    raw = xyz.reshape(frames, -1)
    pre = solve.fit(raw, period, min(k, basis.DEFAULT_HARMONICS) or 1)
    drift_frame = np.nanmean(pre.drift_per_cycle.reshape(markers, dims), axis=0) / period
    up = args.up or rec.up
    center = np.array([field[0] / 2, field[1] / 2])
    axes, offset = np.eye(dims), np.zeros(dims)
    if dims == 3:
        axes, how = S.orient(xyz, drift_frame, up)
        model = np.einsum("fmd,ed->fme", xyz, axes)
        origin, scale = S.place(model, axes @ drift_frame, field, args.scale)
        field_xyz = scale * (model - origin)
        offset = -scale * origin
    elif rec.units == "field" and args.scale is None:
        how, scale = "as recorded (pldc CSV: field units)", 1.0
        field_xyz = xyz.copy()
    else:
        how = "as recorded (x right, y up)"
        origin, scale = S.place(xyz, drift_frame, field, args.scale)
        field_xyz = scale * (xyz - origin) + center
        offset = center - scale * origin
    cols = field_xyz.reshape(frames, -1)
    common = None
    if dims == 3:
        # One drift for the whole figure: the markers travel together.
        first_fit = solve.fit(cols, period, min(k, basis.DEFAULT_HARMONICS))
        common = np.nanmean(first_fit.drift_per_cycle.reshape(markers, dims), axis=0)
        cols = cols - basis.times(frames, period)[:, None] * np.tile(common, markers)[None, :]
    unknowns = (2 if dims == 2 else 1) + 2 * k
    short = int(np.argmin(counts))
    if counts[short] < unknowns and args.tolerance is None:
        raise SpecError(
            Diagnostic(
                f"marker '{rec.markers[short]}' has {int(counts[short])} valid samples in frames {first}:{end}: too few for {k} harmonics ({unknowns} unknowns per axis)",
                file=rec.source,
                hint="give fewer --harmonics or a longer window",
            )
        )
    fitted = solve.fit(cols, period, k, args.tolerance, drift=dims == 2)
    if not (np.isfinite(fitted.mean).all() and np.isfinite(fitted.sin).all()):
        raise SpecError(Diagnostic(f"frames {first}:{end} hold too few samples to fit", file=rec.source, hint="give fewer --harmonics or a longer window"))
    t = basis.times(frames, period)
    resid = cols - fitted.evaluate(t)
    err = np.sqrt(np.nansum(resid.reshape(frames, markers, dims) ** 2, axis=2))
    err[~np.isfinite(resid.reshape(frames, markers, dims)).all(axis=2)] = np.nan
    height = S.figure_height(field_xyz)
    curve_top = max(8, int(fitted.harmonics.max()))
    curve_top = min(curve_top, top)
    curve = [_position_rms(basis.solve(cols, period, kk, dims == 2)[1], markers, dims) for kk in range(1, curve_top + 1)]
    suggestion = None
    if fitted.explained < solve.PERIODIC_EXPLAINED and rec.frames >= 48:
        # Windows of the whole recording, not of this window only.
        whole = rec.xyz
        suggestion = solve.suggest_window(search_columns(whole), whole.reshape(rec.frames, -1), min(k_search, top))
    return dict(
        rec=rec, first=first, end=end, frames=frames, dims=dims, period=period, found=found, k=k,
        tolerance=args.tolerance, fit=fitted, err=err, height=height, scale=scale, how=how, up=up,
        curve=curve, suggestion=suggestion, field=field, common=common, center=center,
        field_xyz=field_xyz, model_fit=fitted.evaluate(t) + (t[:, None] * np.tile(common, markers)[None, :] if common is not None else 0.0),
        name=args.name or S.display_name(rec.source), axes=axes, offset=offset,
    )  # fmt: skip


def _position_rms(resid: np.ndarray, markers: int, dims: int) -> float:
    """RMS of the markers' position errors (the distance, all axes at once)."""
    e2 = np.sum(resid.reshape(resid.shape[0], markers, dims) ** 2, axis=2)
    return float(np.sqrt(np.nanmean(e2)))


def _marker_rows(r: dict) -> list[dict]:
    rows = []
    fitted, h = r["fit"], r["height"] or 1.0
    dims = r["dims"]
    for m, name in enumerate(r["rec"].markers):
        e = r["err"][:, m]
        rms = float(np.sqrt(np.nanmean(e * e))) if np.isfinite(e).any() else float("nan")
        mx = float(np.nanmax(e)) if np.isfinite(e).any() else float("nan")
        rows.append(
            dict(
                marker=name,
                rms_field=rms,
                max_field=mx,
                rms_percent_height=100 * rms / h,
                max_percent_height=100 * mx / h,
                rms_recording=rms / r["scale"],
                max_recording=mx / r["scale"],
                samples=int(np.isfinite(e).sum()),
                harmonics={a: int(fitted.harmonics[m * dims + i]) for i, a in enumerate("xyz"[:dims])},
            )
        )
    return rows


def _overall(r: dict) -> tuple[float, float]:
    e = r["err"]
    return float(np.sqrt(np.nanmean(e * e))), float(np.nanmax(e))


def _units(r: dict) -> str:
    return r["rec"].units or "recording units"


def comments(r: dict) -> list[str]:
    from .._version import __version__

    rec, rms = r["rec"], _overall(r)
    p, rate = r["period"], rec.rate_hz
    how = "found from the data" if r["found"] else "given (--period)"
    k = f"K = {r['k']}" if r["tolerance"] is None else f"per axis the smallest K <= {r['k']} with RMS <= {r['tolerance']:g} (used {int(r['fit'].harmonics.min())}..{int(r['fit'].harmonics.max())})"
    return [
        f"Fitted by pldc fit {__version__}: mean + drift + harmonics of one period, least squares.",
        f"source: {Path(rec.source).name} ({rec.kind}, {rec.frames} frames at {rate:g} Hz, {rec.dims}D, {len(rec.markers)} markers)",
        f"sha256: {rec.sha256}",
        f"window: frames {r['first']}:{r['end']} (from 0, end excluded; {r['frames']} frames, {(r['frames'] - 1) / p:.4g} cycles)",
        f"period: {p:.10g} frames ({p / rate:.6g} s), {how}; the harmonics explain {100 * r['fit'].explained:.1f}% of the motion about its drift",
        f"harmonics: {k}",
        f"RMS error: {rms[0]:.6g} field units ({100 * rms[0] / (r['height'] or 1):.3g}% of the figure's height), max {rms[1]:.6g}",
        f"scale: {r['scale']:.6g} field units per {_units(r).rstrip('s') if _units(r).endswith('units') else _units(r)}; up {r['up']}; forward: {r['how']}",
        "",
    ]


def report(r: dict) -> dict:
    rms, mx = _overall(r)
    rec = r["rec"]
    out = {
        "source": Path(rec.source).name,
        "sha256": rec.sha256,
        "kind": rec.kind,
        "rate_hz": rec.rate_hz,
        "window": [r["first"], r["end"]],
        "period_frames": r["period"],
        "period_s": r["period"] / rec.rate_hz,
        "period_found": r["found"] is not None,
        "explained": r["fit"].explained,
        "periodic": r["fit"].explained >= solve.PERIODIC_EXPLAINED,
        "harmonics": r["k"],
        "tolerance": r["tolerance"],
        "scale_field_per_unit": r["scale"],
        "recording_units": _units(r),
        "figure_height_field": r["height"],
        "rms_field": rms,
        "max_field": mx,
        "rms_percent_height": 100 * rms / (r["height"] or 1),
        # Recording to field: field = scale * axes @ p + offset (then, in 3D,
        # the figure's center is added and the view applied).
        "transform": {"scale": r["scale"], "axes": r["axes"].tolist(), "offset": r["offset"].tolist(), "forward": r["how"], "up": r["up"]},
        "markers": _marker_rows(r),
        "rms_curve": [{"harmonics": i + 1, "rms_field": v} for i, v in enumerate(r["curve"])],
    }
    if r["suggestion"]:
        a, b, share = r["suggestion"]
        out["suggested_window"] = {"frames": [a, b], "explained": share}
    return out


def table(r: dict) -> str:
    rows = _marker_rows(r)
    dims = r["dims"]
    width = max(6, *(len(x["marker"]) for x in rows))
    head = f"{'marker':<{width}}  {'RMS':>9}  {'max':>9}  {'RMS %h':>7}  {'max %h':>7}  K ({'/'.join('xyz'[:dims])})"
    lines = [f"pldc fit: {Path(r['rec'].source).name}, frames {r['first']}:{r['end']}, period {r['period']:.6g} frames; errors in field units and % of the figure's height ({r['height']:.4g})", head]
    for x in rows:
        ks = "/".join(str(v) for v in x["harmonics"].values())
        lines.append(f"{x['marker']:<{width}}  {x['rms_field']:9.4g}  {x['max_field']:9.4g}  {x['rms_percent_height']:7.3g}  {x['max_percent_height']:7.3g}  {ks}")
    rms, mx = _overall(r)
    lines.append(f"{'all':<{width}}  {rms:9.4g}  {mx:9.4g}  {100 * rms / (r['height'] or 1):7.3g}  {100 * mx / (r['height'] or 1):7.3g}")
    lines.append(f"({1 / r['scale']:.4g} {_units(r)} per field unit)")
    return "\n".join(lines) + "\n"


def _warn(r: dict) -> None:
    found = r["found"]
    if found is not None and found.period_frames >= 0.999 * found.max_period_frames:
        msg = f"the period found, {found.period_frames:.6g} frames, is the longest that frames {r['first']}:{r['end']} allow ({basis.MIN_CYCLES:g} cycles in the window)"
        print(str(Diagnostic(msg, file=r["rec"].source, hint="give a longer window, or the period with --period", severity="warning")), file=sys.stderr)
    share = r["fit"].explained
    if share >= solve.PERIODIC_EXPLAINED:
        return
    msg = f"frames {r['first']}:{r['end']} do not look periodic: the harmonics explain only {100 * share:.0f}% of the motion about its drift"
    hint = None
    s = r["suggestion"]
    if s and s[2] > share:
        hint = f"try --frames {s[0]}:{s[1]} (explains {100 * s[2]:.0f}%)"
    elif s:
        hint = "no window of a half, a third or a quarter of the recording does better"
    if s and s[2] > share and (s[0], s[1]) == (r["first"], r["end"]):
        hint = None
    print(str(Diagnostic(msg, file=r["rec"].source, hint=hint, severity="warning")), file=sys.stderr)


def _write(args, r: dict) -> None:
    from ..backends.escape.toml import comment_text as one_line_text
    from .plot import svg

    parts = S.SpecParts(
        name=r["name"],
        # A title is one line: a newline in the file name is shown, not kept.
        title=f"Fitted from {one_line_text(Path(r['rec'].source).name)}",
        period_frames=r["period"],
        cycles=(r["frames"] - 1) / float(S.SIG.format(r["period"])),
        frame_rate=r["rec"].rate_hz,
        field=r["field"],
        comments=comments(r),
    )
    text = S.spec_text(parts, r["rec"].markers, r["fit"], r["dims"], r["rec"].segments, r["center"], r["common"])
    asked = [Path(p) for p in (args.report, args.plot) if p]
    with Outputs(None if args.output == "-" else Path(args.output), asked=tuple(asked)) as out:
        with out.open() as f:
            f.write(text.encode())
        if args.report:
            with out.open(Path(args.report)) as f:
                f.write((json.dumps(report(r), indent=2, allow_nan=False, default=_json_default) + "\n").encode())
        if args.plot:
            with out.open(Path(args.plot)) as f:
                f.write(svg(r).encode())


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(type(v))
