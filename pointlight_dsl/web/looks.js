/* looks.js: dots drawn by the rule of docs/format.md §10, the same arithmetic as
 * backends/shapes.py (float64 throughout; the Gaussian's exps by a recurrence,
 * good to 1e-12), so that a canvas frame and a lossless mp4 frame of the
 * same display agree to the grey level.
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

  // Rows of 2^BAND pixels: the order in which a frame's dots are drawn.
  const BAND = 4;
  function band(y, bands) {
    const b = Math.floor(y / (1 << BAND)); // far-off dots (NaN too) into the first or last band
    return b >= 0 ? Math.min(b + 1, bands - 1) : 0;
  }

  /* A painter for one canvas: draw(xy, shown, map, ratio) puts a frame on ctx.
   *
   * Kept fast enough for 1,000 Gaussian dots a frame (python bench/appearance.py):
   * the image is one Uint32Array view written a word a pixel from a packed
   * table; each dot writes its pixel whenever its key beats the key held for
   * that pixel (with one look, whenever its colour does), so the pixel ends
   * with the largest key's colour without a second pass; the previous frame's
   * runs go back to the background; the Gaussian's rows are cut to the
   * pixels whose colour shows before the loop; dots are drawn band by band
   * down the picture; nothing is allocated while drawing (the buffers grow
   * only when a bigger frame needs them). */
  function painter(ctx, L, styleOfDot) {
    const tab = table(L), n = L.styles.length, steps = L.steps, cut = L.cut;
    const lut = new Uint32Array(tab.length / 3), bytes = new Uint8Array(lut.buffer);
    for (let k = 0; k < lut.length; k++) {
      bytes[4 * k] = tab[3 * k]; bytes[4 * k + 1] = tab[3 * k + 1]; bytes[4 * k + 2] = tab[3 * k + 2]; bytes[4 * k + 3] = 255;
    }
    const bg = lut[0];
    const span = (steps + 1) * n; // keys are q * n + s < span
    // Every key below the first whose colour is not the background's may go
    // unwritten: the largest key still wins where it shows, and where the
    // largest is below that, the pixel is the background either way.  A
    // Gaussian's tail (w < 0.002 for white on black) is a quarter of its pixels.
    let shows = 0;
    while (shows < lut.length && lut[shows] === bg) shows++;
    const qShows = new Int32Array(n); // style s: the smallest q whose key shows
    for (let s = 0; s < n; s++) qShows[s] = Math.max(0, Math.ceil((shows - s) / n));
    // One style whose packed colour only rises (or only falls) with w, as
    // white on black: the largest key's colour is the largest (smallest)
    // word, and equal words are the same colour, so out itself is the key
    // and acc is neither read nor written.  (Every channel moving the same
    // way makes the word, compared as a number, move that way too.)
    let rising = n === 1, falling = n === 1;
    for (let k = 1; k < lut.length; k++) { rising = rising && lut[k] >= lut[k - 1]; falling = falling && lut[k] <= lut[k - 1]; }
    if (rising && falling) falling = false; // one colour: either
    // Past the cut, w < exp(-cut^2/2): q is at most qCut there (give or take the
    // products' 1e-12), so when every style's first showing q is above that,
    // a key that shows is inside the cut and the squares need not be tested.
    const qCut = Math.floor(Math.exp(-cut * cut / 2) * steps + 0.5);
    const inCut = qShows.every((q) => q >= qCut + 2);
    let W = 0, H = 0, img = null, out = null, acc = null, stamp = 0;
    let bx0 = 0, bx1 = 0, by0 = 0, by1 = 0; // the box of the dots drawn so far this frame
    // Runs [start, end) of flat pixel indices written this frame and the last: the last frame's go back to the background.
    let runs = new Int32Array(1 << 14), nRuns = 0, undo = new Int32Array(1 << 14), nUndo = 0;
    let px = new Float64Array(0), py = new Float64Array(0), order = new Int32Array(0), start = new Int32Array(0);
    let ex = new Float64Array(64), ey = new Float64Array(64), xx = new Float64Array(64), yy = new Float64Array(64);
    function size(w, h) {
      W = w; H = h;
      img = ctx.createImageData(W, H);
      out = new Uint32Array(img.data.buffer);
      out.fill(bg);
      acc = new Int32Array(W * H);
      bx0 = 0; bx1 = W; by0 = 0; by1 = H; // a new image: all of it the first time
      nRuns = nUndo = 0;
      stamp = 0;
    }
    function room(rows) {
      if (2 * (nRuns + rows) > runs.length) { const t = new Int32Array(2 * runs.length + 2 * rows); t.set(runs); runs = t; }
      return runs;
    }
    /* The Gaussian at pixel centres, exp(-x^2/2s^2) * exp(-y^2/2s^2) (one exp a
     * column and a row, as shapes._gaussian_patches), 0 where x^2 + y^2 > (cut s)^2. */
    function gauss(s, size, cx, cy, c0, c1, r0, r1, acc, out, stamp, runs) {
      const two = 2 * (size * size), cut2 = cut * cut * (size * size), kc = c1 - c0, qs = qShows[s];
      if (ex.length < kc || ey.length < r1 - r0) {
        const m = 2 * Math.max(kc, r1 - r0);
        ex = new Float64Array(m); ey = new Float64Array(m); xx = new Float64Array(m); yy = new Float64Array(m);
      }
      const ex_ = ex, ey_ = ey, xx_ = xx, yy_ = yy;
      let r = 2 * nRuns;
      // exp(-(d + 1)^2 / 2s^2) = exp(-d^2 / 2s^2) * exp(-(2d + 1) / 2s^2), and that factor
      // shrinks by exp(-1/s^2) a step: four exps a dot, not one a column and a row.  The
      // products drift from Math.exp by under 1e-13 relative at a sigma of a few px (2e-12
      // at 32 px): w moves to another 1/steps step, a pixel one grey level, about once in
      // 1e9 pixels (none in 2.6 million tried).
      // The squares for the cut stay exact, as shapes.py computes them.
      const c = Math.exp(-2 / two);
      let d = (c0 - cx) + 0.5, e = Math.exp(-(d * d) / two), f = Math.exp(-(2 * d + 1) / two);
      let top = 0; // the row's largest factor: a row whose largest key does not show is skipped whole
      for (let j = 0; j < kc; j++) { d = ((c0 + j) - cx) + 0.5; xx_[j] = d * d; ex_[j] = e; if (e > top) top = e; e *= f; f *= c; }
      d = (r0 - cy) + 0.5; e = Math.exp(-(d * d) / two); f = Math.exp(-(2 * d + 1) / two);
      for (let j = 0; j < r1 - r0; j++) { d = ((r0 + j) - cy) + 0.5; yy_[j] = d * d; ey_[j] = e; e *= f; f *= c; }
      for (let row = r0; row < r1; row++) {
        // steps is a power of two (4096): scaling the row's factor first changes no bit of (ex * ey) * steps.
        const ddy = yy_[row - r0], eys = ey_[row - r0] * steps, base = row * W + c0;
        // x^2 falls then rises along a row: the pixels inside the cut are one run.
        if (((top * eys + 0.5) | 0) < qs) continue;
        let a = 0, b = kc;
        if (!inCut) {
          while (a < b && xx_[a] + ddy > cut2) a++;
          while (b > a && xx_[b - 1] + ddy > cut2) b--;
        }
        // ex rises then falls along the row too: the keys that show are one run inside it.
        while (a < b && ((ex_[a] * eys + 0.5) | 0) < qs) a++;
        while (b > a && ((ex_[b - 1] * eys + 0.5) | 0) < qs) b--;
        if (a === b) continue;
        runs[r++] = base + a; runs[r++] = base + b;
        // |0 is floor here: the value is at least 0.5.
        if (rising) {
          for (let j = a, i = base + a; j < b; j++, i++) { const v = lut[(ex_[j] * eys + 0.5) | 0]; if (v > out[i]) out[i] = v; }
        } else if (falling) {
          for (let j = a, i = base + a; j < b; j++, i++) { const v = lut[(ex_[j] * eys + 0.5) | 0]; if (v < out[i]) out[i] = v; }
        } else {
          for (let j = a; j < b; j++) {
            const key = ((ex_[j] * eys + 0.5) | 0) * n + s, i = base + j;
            if (key + stamp > acc[i]) { acc[i] = key + stamp; out[i] = lut[key]; }
          }
        }
      }
      nRuns = r >> 1;
    }
    /* Discs and squares: the pixel's exact area inside the shape, as shapes.coverage. */
    function area(s, disc, size, cx, cy, c0, c1, r0, r1, acc, out, stamp, runs) {
      let r = 2 * nRuns;
      for (let row = r0; row < r1; row++) {
        const dy0 = row - cy, dy1 = (row + 1) - cy, base = row * W;
        runs[r++] = base + c0; runs[r++] = base + c1;
        for (let col = c0; col < c1; col++) {
          const dx0 = col - cx, dx1 = (col + 1) - cx;
          let w;
          if (disc) {
            w = quadrant(dx1, dy1, size) - quadrant(dx0, dy1, size) - quadrant(dx1, dy0, size) + quadrant(dx0, dy0, size);
            w = Math.min(Math.max(w, 0), 1);
          } else {
            w = Math.min(Math.max(Math.min(dx1, size) - Math.max(dx0, -size), 0), 1) * Math.min(Math.max(Math.min(dy1, size) - Math.max(dy0, -size), 0), 1);
          }
          const q = Math.floor(w * steps + 0.5);
          if (q === 0) continue;
          const key = q * n + s, i = base + col;
          if (rising) { if (lut[key] > out[i]) out[i] = lut[key]; } else if (falling) { if (lut[key] < out[i]) out[i] = lut[key]; }
          else if (key + stamp > acc[i]) { acc[i] = key + stamp; out[i] = lut[key]; }
        }
      }
      nRuns = r >> 1;
    }
    function dot(s, cx, cy, scale) {
      const st = L.styles[s], size = st.unit === "px" ? st.size : st.size * scale;
      const gaussian = st.shape === "gaussian";
      const reach = gaussian ? size * cut : size;
      const k = Math.ceil(2 * reach) + 2;
      // A far-off dot stays off the picture, as shapes.ShapeRenderer clips it.
      const x0 = Math.floor(Math.min(Math.max(cx, -reach - 2), W + reach + 2) - reach);
      const y0 = Math.floor(Math.min(Math.max(cy, -reach - 2), H + reach + 2) - reach);
      const c0 = Math.max(x0, 0), c1 = Math.min(x0 + k, W), r0 = Math.max(y0, 0), r1 = Math.min(y0 + k, H);
      if (c0 >= c1 || r0 >= r1) return;
      const runs = room(r1 - r0);
      if (c0 < bx0) bx0 = c0;
      if (c1 > bx1) bx1 = c1;
      if (r0 < by0) by0 = r0;
      if (r1 > by1) by1 = r1;
      if (gaussian) gauss(s, size, cx, cy, c0, c1, r0, r1, acc, out, stamp, runs);
      else area(s, st.shape === "disc", size, cx, cy, c0, c1, r0, r1, acc, out, stamp, runs);
    }
    return function draw(xy, shown, map, ratio) {
      const w = ctx.canvas.width, h = ctx.canvas.height;
      if (w !== W || h !== H) size(w, h);
      // Undo the previous frame: its runs back to the background.
      for (let r = 0; r < 2 * nUndo; r += 2) {
        for (let i = undo[r], e = undo[r + 1]; i < e; i++) out[i] = bg;
      }
      nRuns = 0;
      // The box that holds this frame's dots and the last's: all that putImageData must copy.
      const lx0 = bx0, lx1 = bx1, ly0 = by0, ly1 = by1;
      bx0 = W; bx1 = 0; by0 = H; by1 = 0;
      // acc holds stamp + key: a pixel's key from an earlier frame is below this frame's stamp, so acc needs no clearing.
      stamp += span;
      if (stamp > 0x3fffffff - span) { acc.fill(0); stamp = span; }
      const scale = map.scale * ratio, fh = map.fieldHeight, m = shown.length;
      if (px.length < m) { px = new Float64Array(m); py = new Float64Array(m); order = new Int32Array(m); }
      const bands = (H >> BAND) + 2;
      if (start.length < bands + 1) start = new Int32Array(bands + 1);
      start.fill(0, 0, bands + 1);
      for (let k = 0; k < m; k++) {
        if (!shown[k]) continue;
        // As raster.PixelMapping at the device's size: ox + s*x, oy + s*(height - y).
        px[k] = (map.ox * ratio) + scale * xy[2 * k]; py[k] = (map.oy * ratio) + scale * (fh - xy[2 * k + 1]);
        start[band(py[k], bands) + 1]++;
      }
      // Dots drawn band by band down the picture (a counting sort): the
      // largest key wins whatever the order, and in this one a frame's
      // writes sweep its memory once instead of jumping across it a dot at
      // a time (for 1,000 dots the pixels' cache misses were most of the time).
      for (let b = 0; b < bands; b++) start[b + 1] += start[b];
      for (let k = 0; k < m; k++) if (shown[k]) order[start[band(py[k], bands)]++] = k;
      for (let j = 0, shownCount = start[bands - 1]; j < shownCount; j++) {
        const k = order[j];
        dot(styleOfDot ? styleOfDot[k] : 0, px[k], py[k], scale);
      }
      const t = undo; undo = runs; runs = t; nUndo = nRuns;
      const x0 = Math.min(bx0, lx0), x1 = Math.max(bx1, lx1), y0 = Math.min(by0, ly0), y1 = Math.max(by1, ly1);
      if (x0 < x1 && y0 < y1) ctx.putImageData(img, 0, 0, x0, y0, x1 - x0, y1 - y0);
    };
  }

  // shapes.W_STEPS and shapes.GAUSS_CUT, for looks made here from an IR (the html backend sends its own).
  const STEPS = 4096, CUT = 4;

  /* L(v) for v = 0..255 of an IR's monitor, as ir.Monitor.levels. */
  function monitorLevels(m) {
    const out = [];
    for (let v = 0; v < 256; v++) {
      let L = null;
      if (m.lut) {
        L = m.lut[m.lut.length - 1][1];
        for (let k = 0; k + 1 < m.lut.length; k++) {
          const v0 = m.lut[k][0], l0 = m.lut[k][1], v1 = m.lut[k + 1][0], l1 = m.lut[k + 1][1];
          if (v <= v1) { L = l0 + (l1 - l0) * (v - v0) / (v1 - v0); break; }
        }
      } else L = m.black_cd_m2 + (m.white_cd_m2 - m.black_cd_m2) * Math.pow(v / 255, m.gamma);
      out.push(L);
    }
    return out;
  }

  /* The looks of an IR object (as `pldc ir` prints it), resolved as
   * shapes.looks resolves them: the options (shape, size [value, "field" or
   * "px"], colour [r, g, b], background, luminance, background_luminance;
   * null: not given) over each dot's appearance (already merged with its
   * figure's and the display's), over the defaults (a disc of
   * o.defaultSize, white on black).  Throws an Error saying what is wrong. */
  function fromIR(ir, o, scalePx) {
    const d = ir.display, base = d.appearance || {}, m = d.monitor || null;
    const given = (v) => v !== null && v !== undefined;
    const bg = o.background || base.background || [0, 0, 0];
    const bgLum = given(o.background_luminance) ? o.background_luminance : (o.background ? null : (given(base.background_luminance_cd_m2) ? base.background_luminance_cd_m2 : null));
    const one = (a) => {
      const shape = o.shape || a.shape || "disc";
      const [size, unit] = given(o.size) ? o.size : given(a.size) ? [a.size, a.size_unit || "field"] : o.defaultSize;
      const px = unit === "px" ? size : size * scalePx;
      if (!(px > 0 && px <= 32)) throw new Error("pointlight: the dot size must be more than 0 and at most 32 pixels on this canvas, got " + px + " px");
      if (o.colour) return { shape: shape, size: size, unit: unit, colour: o.colour, lum: null };
      if (given(o.luminance)) return { shape: shape, size: size, unit: unit, colour: [255, 255, 255], lum: o.luminance };
      return { shape: shape, size: size, unit: unit, colour: a.color || [255, 255, 255], lum: given(a.luminance_cd_m2) ? a.luminance_cd_m2 : null };
    };
    const styles = [], index = new Map(), of = [];
    for (const dot of ir.dots) {
      const look = one(dot.appearance || base), key = JSON.stringify(look);
      if (!index.has(key)) { index.set(key, styles.length); styles.push(look); }
      of.push(index.get(key));
    }
    if (!styles.length) styles.push(one(base));
    const wanted = styles.filter((s) => s.lum !== null).map((s) => s.lum).concat(bgLum !== null ? [bgLum] : []);
    if (wanted.length && !m) throw new Error("pointlight: a luminance needs the monitor model: add black_cd_m2, white_cd_m2 and gamma (or a measured lut) to the spec's [apparatus]");
    const levels = m ? monitorLevels(m) : null;
    for (const v of wanted) {
      if (v < levels[0] || v > levels[255]) throw new Error("pointlight: " + v + " cd/m2 is beyond what the monitor reaches (" + levels[0] + " to " + levels[255] + " cd/m2)");
    }
    const space = (colour, lum) => (!m ? colour.slice() : lum !== null ? [lum, lum, lum] : colour.map((c) => levels[c]));
    return {
      steps: STEPS, cut: CUT,
      styles: styles.map((s) => ({ shape: s.shape, size: s.size, unit: s.unit, dot: space(s.colour, s.lum) })),
      style_of_dot: styles.length > 1 ? of : null,
      background: space(bg, bgLum),
      levels: levels,
    };
  }

  /* Whether an IR object asks for [appearance] anywhere (else the plain discs of pointlight.js draw it). */
  function hasAppearance(ir) {
    return !!(ir.display.appearance || ir.dots.some((d) => d.appearance));
  }

  /* The farthest a dot of these looks reaches from its centre, in device px. */
  function reachPx(L, scale) {
    let r = 0;
    for (const s of L.styles) r = Math.max(r, (s.unit === "px" ? s.size : s.size * scale) * (s.shape === "gaussian" ? L.cut : 1));
    return r;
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

  root.PointlightLooks = { painter: painter, table: table, quadrant: quadrant, install: install, fromIR: fromIR, hasAppearance: hasAppearance, reachPx: reachPx };
  if (typeof document !== "undefined" && root.Pointlight) {
    const el = document.getElementById("pointlight-options");
    const opts = el ? JSON.parse(el.textContent) : null;
    if (opts && opts.looks) install(root.Pointlight, opts.looks);
  }
})(typeof window !== "undefined" ? window : globalThis);
