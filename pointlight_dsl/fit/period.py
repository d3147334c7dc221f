"""The period search of `pldc fit`: one fundamental shared by all columns.

See `find_period`: a harmonic-sum spectrum for the coarse search, then
golden-section and Gauss-Newton steps on the exact residual for a
sub-frame value, then a test of the period's fractions.  Arrays only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .basis import DEFAULT_HARMONICS, MIN_CYCLES, design, explained_share, rss, solve, times, trend_residual


@dataclass(frozen=True)
class PeriodSearch:
    period_frames: float
    coarse_period_frames: float
    explained: float  # share explained by the K-harmonic fit at the period found
    min_period_frames: float
    max_period_frames: float


def spectrum(y: np.ndarray, pad: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Power of all columns summed, at frequencies in cycles per frame.

    Each column has its mean and drift removed first; gaps are filled by
    linear interpolation for this coarse look only (the refinement uses
    the exact masked fit).  Zero padding to ``pad`` times the length gives
    a fine grid to read harmonics from.
    """
    r = trend_residual(y)
    frames = r.shape[0]
    idx = np.arange(frames)
    for j in range(r.shape[1]):
        bad = ~np.isfinite(r[:, j])
        if bad.all():
            r[:, j] = 0.0
        elif bad.any():
            r[bad, j] = np.interp(idx[bad], idx[~bad], r[~bad, j])
    n = 1 << max(4, int(math.ceil(math.log2(max(frames, 2) * pad))))
    power = (np.abs(np.fft.rfft(r, n=n, axis=0)) ** 2).sum(axis=1)
    return np.fft.rfftfreq(n), power


def harmonic_score(freqs: np.ndarray, power: np.ndarray, f0: np.ndarray, harmonics: int) -> np.ndarray:
    """Sum of the power at k * f0, k = 1..K, below Nyquist (linear interpolation)."""
    score = np.zeros_like(f0)
    for k in range(1, harmonics + 1):
        fk = k * f0
        score += np.where(fk < 0.5, np.interp(fk, freqs, power), 0.0)
    return score


def search_columns(xyz: np.ndarray) -> np.ndarray:
    """The columns the period search looks at, from (frames, markers, dims).

    With three markers or more, the motion about their common centre (the
    figure's articulation): a walker's translation need not be periodic
    (people speed up and slow down), and its slow wander would otherwise
    pull the search towards long periods.  Fewer markers, or markers that
    move rigidly together, are searched as they are.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    frames = xyz.shape[0]
    raw = xyz.reshape(frames, -1)
    if xyz.shape[1] < 3:
        return raw
    with np.errstate(invalid="ignore"):
        rel = (xyz - np.nanmean(xyz, axis=1, keepdims=True)).reshape(frames, -1)
    rel = np.where(np.isfinite(raw), rel, np.nan)
    base_raw, base_rel = trend_residual(raw), trend_residual(rel)
    if np.nansum(base_rel**2) < 1e-2 * np.nansum(base_raw**2):
        return raw
    return rel


def find_period(
    y: np.ndarray,
    harmonics: int = DEFAULT_HARMONICS,
    min_period_frames: float | None = None,
    max_period_frames: float | None = None,
) -> PeriodSearch:
    """The one fundamental period (frames, fractional) that best explains y.

    1. Coarse: a harmonic-sum spectrum over candidate fundamentals between
       the bounds (default 2K + 1 frames, at least 4, to a third of the
       window: at least three cycles, or a period is hardly evidenced).
    2. Golden-section search of the K-harmonic residual over two spectral
       bins either side of it, then Gauss-Newton steps on the residual
       vector (variable projection), which reach the exact period of exact
       data to rounding.
    3. A period's multiples explain all that it does, so the maximum may be
       a multiple of the true period: P/m (m = 2..6) is taken instead when
       the longer period's extra harmonics explain no more than noise would.

    Data without gaps are first reduced to their principal components
    (mean and drift removed; components below 1e-12 of the variance left
    out), which leaves every residual as it was and makes each step cheap.
    """
    y = np.asarray(y, dtype=np.float64)
    frames = y.shape[0]
    # A period shorter than 2K + 1 frames cannot carry K harmonics below Nyquist.
    lo = float(min_period_frames) if min_period_frames else max(4.0, 2.0 * harmonics + 1)
    hi = float(max_period_frames) if max_period_frames else frames / MIN_CYCLES
    if hi <= lo:
        raise ValueError(f"no room for a period between {lo:g} and {hi:g} frames")
    y = _reduce(y)
    # The coarse look needs only the components that carry nearly all of
    # the variance (they come first); the refinement uses them all.
    freqs, power = spectrum(_leading(y, 0.999))
    df = freqs[1]
    f0 = np.arange(1.0 / hi, 1.0 / lo + df / 4, df / 4)
    score = harmonic_score(freqs, power, f0, harmonics)
    best = score.max()
    if best <= 0:
        raise ValueError("the recording does not move")
    peak = int(np.argmax(score))
    coarse = 1.0 / f0[peak]
    p = _refine(y, coarse, df, harmonics, lo, hi)
    best_rss = rss(y, p, harmonics)
    valid = int(np.isfinite(y).sum())
    dof = max(valid - y.shape[1] * (2 + 2 * harmonics), 1)
    noise = best_rss / dof
    scale = float(np.nansum(y * y))
    chosen = p
    for m in range(2, 7):
        if p / m < lo:
            break
        # Only a multiple whose spectrum holds most of the score is worth refining.
        if harmonic_score(freqs, power, np.array([m / p]), harmonics)[0] < 0.5 * best:
            continue
        q = _refine(y, p / m, df, harmonics, lo, hi)
        extra = y.shape[1] * 2 * (harmonics - harmonics // m)
        if rss(y, q, harmonics) <= best_rss + 3 * extra * noise + 1e-12 * scale:
            chosen = q
    p = chosen
    resid = solve(y, p, harmonics)[1]
    return PeriodSearch(p, coarse, explained_share(y, resid, p), lo, hi)


def _reduce(y: np.ndarray) -> np.ndarray:
    """Columns with the same residual sums of squares at every period, fewer if they can be.

    Mean and drift removed (the design holds both, so no residual
    changes), then the principal components that carry the variance.
    """
    if not np.isfinite(y).all() or y.shape[1] <= 2:
        return y
    r = trend_residual(y)
    u, sv, _ = np.linalg.svd(r, full_matrices=False)
    energy = sv * sv
    total = energy.sum()
    if total <= 0:
        return r
    keep = max(1, int(np.searchsorted(np.cumsum(energy) / total, 1 - 1e-12) + 1))
    return u[:, :keep] * sv[:keep]


def _leading(y: np.ndarray, share: float) -> np.ndarray:
    """The first columns of principal components that hold ``share`` of the variance."""
    if not np.isfinite(y).all():
        return y
    energy = np.einsum("ij,ij->j", y, y)
    total = energy.sum()
    if total <= 0 or np.any(np.diff(energy) > 1e-9 * total):
        return y  # not components in order of energy: keep them all
    return y[:, : int(np.searchsorted(np.cumsum(energy) / total, share) + 1)]


def _rss_fast(y: np.ndarray, period_frames: float, harmonics: int) -> float:
    """RSS as |y|^2 - |Q'y|^2: cheap, exact enough away from a perfect fit."""
    if not np.isfinite(y).all():
        return rss(y, period_frames, harmonics)
    a, _, _ = design(times(y.shape[0], period_frames), harmonics)
    q, _ = np.linalg.qr(a)
    qty = q.T @ y
    return max(float(np.einsum("ij,ij->", y, y) - np.einsum("ij,ij->", qty, qty)), 0.0)


def _refine(y: np.ndarray, coarse: float, df: float, harmonics: int, lo: float, hi: float) -> float:
    """Golden-section search around a coarse period, then Gauss-Newton."""
    step = coarse * coarse * df  # one spectral bin, in frames of period
    a, b = max(lo, coarse - 2 * step), min(hi, coarse + 2 * step)
    p = _golden(lambda q: _rss_fast(y, q, harmonics), a, b, tol=1e-2 * max(step, 1e-3))
    return min(max(_gauss_newton(y, p, harmonics), a), b)


def _golden(f, a: float, b: float, tol: float) -> float:
    g = (math.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return c if fc < fd else d


def _gauss_newton(y: np.ndarray, p: float, harmonics: int, steps: int = 8) -> float:
    def residual(q: float) -> np.ndarray:
        r = solve(y, q, harmonics)[1]
        return np.where(np.isfinite(r), r, 0.0).ravel()

    r = residual(p)
    cost = float(r @ r)
    for _ in range(steps):
        h = max(1e-6 * p, 1e-9)
        jac = (residual(p + h) - r) / h
        jj = float(jac @ jac)
        if jj <= 0:
            break
        q = p - float(jac @ r) / jj
        rq = residual(q)
        cq = float(rq @ rq)
        if not cq < cost:
            break
        moved = abs(q - p)
        p, r, cost = q, rq, cq
        if moved <= 1e-12 * p:
            break
    return p
