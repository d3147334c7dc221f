/* looks.js: dots drawn by the rule of docs/format.md §10, the same arithmetic as
 * backends/shapes.py (float64 throughout), so that a canvas frame and a lossless
 * mp4 frame of the same display agree to the grey level.
 *
 * w is the disc's or square's exact pixel coverage (closed form) or the
 * Gaussian at the pixel's centre, exp(-x^2/2s^2) * exp(-y^2/2s^2), cut at 4
 * sigma; w goes to steps of 1/steps, halves up; the largest w wins; the value
 * is background + (dot - background) * w in the blend space (cd/m2 with a
 * monitor model, then the grey level whose L(v) is nearest, ties the lower;
 * else pixel values, halves up).  Pixels are the canvas's device pixels.
 */
(function (root) {
  "use strict";

  function edgeArea(t, r) {
    return 0.5 * (t * Math.sqrt(Math.max(r * r - t * t, 0)) + r * r * Math.asin(Math.min(Math.max(t / r, -1), 1)));
  }

  /* Signed area of the disc of radius r at the origin inside [0, x] x [0, y]. */
  function quadrant(x, y, r) {
    const sx = Math.sign(x), sy = Math.sign(y);
    x = Math.min(Math.abs(x), r);
    y = Math.min(Math.abs(y), r);
    const xc = Math.sqrt(Math.max(r * r - y * y, 0));
    const a = Math.min(x, xc);
    return sx * sy * (y * a + Math.max(edgeArea(x, r) - edgeArea(a, r), 0));
  }

  function nearestLevel(levels, v) {
    let lo = 0, hi = 256; // first index with levels[i] >= v, as numpy's searchsorted
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (levels[mid] < v) lo = mid + 1; else hi = mid;
    }
    const up = Math.min(Math.max(lo, 1), 255), down = up - 1;
    return Math.abs(levels[up] - v) < Math.abs(v - levels[down]) ? up : down;
  }

  function table(L) {
    const n = L.styles.length, steps = L.steps, out = new Uint8Array((steps + 1) * n * 3);
    for (let q = 0; q <= steps; q++) {
      const w = q / steps;
      for (let s = 0; s < n; s++) {
        for (let c = 0; c < 3; c++) {
          const bg = L.background[c], v = bg + (L.styles[s].dot[c] - bg) * w;
          out[(q * n + s) * 3 + c] = L.levels ? nearestLevel(L.levels, v) : Math.floor(v + 0.5);
        }
      }
    }
    return out;
  }

  /* A painter for one canvas: draw(xy, shown, map, ratio) puts a frame on ctx. */
  function painter(ctx, L, styleOfDot) {
    const tab = table(L), n = L.styles.length, steps = L.steps;
    let W = 0, H = 0, img = null, acc = null, touched = new Int32Array(1 << 16), count = 0;
    function size(w, h) {
      W = w; H = h;
      img = ctx.createImageData(W, H);
      acc = new Int32Array(W * H);
      const d = img.data;
      for (let i = 0; i < W * H; i++) { d[4 * i] = tab[0]; d[4 * i + 1] = tab[1]; d[4 * i + 2] = tab[2]; d[4 * i + 3] = 255; }
      count = 0;
    }
    let ex = new Float64Array(64), ey = new Float64Array(64);
    function dot(s, cx, cy, scale) {
      const st = L.styles[s], size = st.unit === "px" ? st.size : st.size * scale;
      const gauss = st.shape === "gaussian", disc = st.shape === "disc";
      const reach = gauss ? size * L.cut : size;
      const k = Math.ceil(2 * reach) + 2;
      const x0 = Math.floor(Math.min(Math.max(cx, -reach - 2), W + reach + 2) - reach);
      const y0 = Math.floor(Math.min(Math.max(cy, -reach - 2), H + reach + 2) - reach);
      const c0 = Math.max(x0, 0), c1 = Math.min(x0 + k, W), r0 = Math.max(y0, 0), r1 = Math.min(y0 + k, H);
      if (c0 >= c1 || r0 >= r1) return;
      const s2 = size * size, two = 2 * s2, cut2 = L.cut * L.cut * s2;
      if (gauss) {
        // exp(-x^2/2s^2) * exp(-y^2/2s^2), as shapes.coverage: one exp a column and a row.
        if (ex.length < k) { ex = new Float64Array(2 * k); ey = new Float64Array(2 * k); }
        for (let col = c0; col < c1; col++) { const d = (col - cx) + 0.5; ex[col - c0] = Math.exp(-(d * d) / two); }
        for (let row = r0; row < r1; row++) { const d = (row - cy) + 0.5; ey[row - r0] = Math.exp(-(d * d) / two); }
      }
      for (let row = r0; row < r1; row++) {
        const dy0 = row - cy, dy1 = (row + 1) - cy, ddy = (dy0 + 0.5) * (dy0 + 0.5), eyr = gauss ? ey[row - r0] : 0;
        const base = row * W;
        for (let col = c0; col < c1; col++) {
          const dx0 = col - cx;
          let w;
          if (gauss) {
            const ddx = (dx0 + 0.5) * (dx0 + 0.5);
            if (ddx + ddy > cut2) continue;
            w = ex[col - c0] * eyr;
          } else if (disc) {
            const dx1 = (col + 1) - cx;
            w = quadrant(dx1, dy1, size) - quadrant(dx0, dy1, size) - quadrant(dx1, dy0, size) + quadrant(dx0, dy0, size);
            w = Math.min(Math.max(w, 0), 1);
          } else {
            const dx1 = (col + 1) - cx;
            w = Math.min(Math.max(Math.min(dx1, size) - Math.max(dx0, -size), 0), 1) * Math.min(Math.max(Math.min(dy1, size) - Math.max(dy0, -size), 0), 1);
          }
          const q = Math.floor(w * steps + 0.5);
          if (q === 0) continue;
          const i = base + col, key = q * n + s, old = acc[i];
          if (old === 0) {
            if (count === touched.length) { const t = new Int32Array(2 * count); t.set(touched); touched = t; }
            touched[count++] = i;
            acc[i] = key;
          } else if (key > old) acc[i] = key;
        }
      }
    }
    return function draw(xy, shown, map, ratio) {
      const w = ctx.canvas.width, h = ctx.canvas.height;
      if (w !== W || h !== H) size(w, h);
      const d = img.data;
      for (let j = 0; j < count; j++) { const i = touched[j]; d[4 * i] = tab[0]; d[4 * i + 1] = tab[1]; d[4 * i + 2] = tab[2]; }
      count = 0;
      const scale = map.scale * ratio, fh = map.fieldHeight;
      for (let k = 0; k < shown.length; k++) {
        if (!shown[k]) continue;
        // As raster.PixelMapping at the device's size: ox + s*x, oy + s*(height - y).
        const cx = (map.ox * ratio) + scale * xy[2 * k], cy = (map.oy * ratio) + scale * (fh - xy[2 * k + 1]);
        dot(styleOfDot ? styleOfDot[k] : 0, cx, cy, scale);
      }
      for (let j = 0; j < count; j++) {
        const i = touched[j], t = acc[i] * 3;
        d[4 * i] = tab[t]; d[4 * i + 1] = tab[t + 1]; d[4 * i + 2] = tab[t + 2];
        acc[i] = 0;
      }
      ctx.putImageData(img, 0, 0);
    };
  }

  /* With the page's options holding `looks`, Pointlight.draw paints by them
   * (player.js is unchanged: a page without [appearance] has no looks.js). */
  function install(P, L) {
    const painters = new WeakMap();
    P.draw = function (ctx, model, map, xy, shown) {
      let paint = painters.get(ctx);
      if (!paint || paint.width !== ctx.canvas.width || paint.height !== ctx.canvas.height) {
        paint = { draw: painter(ctx, L, L.style_of_dot), width: ctx.canvas.width, height: ctx.canvas.height };
        painters.set(ctx, paint);
      }
      const all = shown || new Uint8Array(model.dotCount).fill(1);
      paint.draw(xy, all, map, (typeof window !== "undefined" && window.devicePixelRatio) || 1);
    };
  }

  root.PointlightLooks = { painter: painter, table: table, quadrant: quadrant, install: install };
  if (typeof document !== "undefined" && root.Pointlight) {
    const el = document.getElementById("pointlight-options");
    const opts = el ? JSON.parse(el.textContent) : null;
    if (opts && opts.looks) install(root.Pointlight, opts.looks);
  }
})(typeof window !== "undefined" ? window : globalThis);
