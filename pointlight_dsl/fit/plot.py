"""The SVG of `pldc fit --plot`: recorded and fitted trajectories overlaid.

Seen as the fitted spec shows them (3D figures at azimuth 0, elevation 0),
in field coordinates with y up; recorded samples in grey, the fit in
colour, one path per marker.  Hand-written SVG: same input, same bytes.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2")


def _paths(xy: np.ndarray, height: float) -> str:
    """SVG path data, a new subpath after each gap."""
    out, pen = [], "M"
    for x, y in xy:
        if not (np.isfinite(x) and np.isfinite(y)):
            pen = "M"
            continue
        out.append(f"{pen}{x:.3f},{height - y:.3f}")
        pen = "L"
    return " ".join(out)


def svg(r: dict) -> str:
    w, h = r["field"]
    dims = r["dims"]
    offset = r["center"] if dims == 3 else np.zeros(2)
    recorded = r["field_xyz"][..., :2] + offset
    fitted = r["model_fit"].reshape(r["frames"], -1, dims)[..., :2] + offset
    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w:g} {h:g}" width="{3 * w:g}" height="{3 * h:g}">',
        f"<title>{escape(Path(r['rec'].source).name)}: recorded (grey) and fitted (colour), frames {r['first']}:{r['end']}</title>",
        f'<rect width="{w:g}" height="{h:g}" fill="white" stroke="#ccc" stroke-width="0.5"/>',
    ]
    for m, name in enumerate(r["rec"].markers):
        colour = COLOURS[m % len(COLOURS)]
        parts.append(f'<g id="{escape(name)}"><title>{escape(name)}</title>')
        parts.append(f'<path d="{_paths(recorded[:, m], h)}" fill="none" stroke="#999" stroke-width="0.6"/>')
        parts.append(f'<path d="{_paths(fitted[:, m], h)}" fill="none" stroke="{colour}" stroke-width="0.4"/>')
        parts.append("</g>")
    parts.append("</svg>")
    return "\n".join(parts) + "\n"
