// The map's window onto the ENU plane: pure functions, no DOM (the browser test calls them too).
// A frame is {cx, cy, scale}: the ENU point (m) at the centre of the map and pixels per metre.
// It changes only when the operator asks (fit, fence + home, wheel, drag, +/-) or once at start:
// nothing here re-scales by itself.
"use strict";

const Viewport = (() => {
  const MIN_SPAN_M = 400; // a fit never shows less than this: one aircraft alone is not a 20 m view
  const MARGIN = 1.25; // 25 % around what is fitted: a fast aircraft on its way out stays in view a while
  const MIN_SCALE = 1e-4, MAX_SCALE = 50; // px per metre: 10 000 km to 2 cm per pixel

  // Bounds {x0, x1, y0, y1} of points [[x, y]] and circles [[x, y, r]]; null if there are none.
  function bounds(points, circles) {
    const xs = [], ys = [];
    for (const [x, y] of points) { xs.push(x); ys.push(y); }
    for (const [x, y, r] of circles) { xs.push(x - r, x + r); ys.push(y - r, y + r); }
    const ok = xs.every(Number.isFinite) && ys.every(Number.isFinite);
    if (!xs.length || !ok) return null;
    return { x0: Math.min(...xs), x1: Math.max(...xs), y0: Math.min(...ys), y1: Math.max(...ys) };
  }

  // The frame that shows bounds b whole in a w x h pixel map.
  function fit(b, w, h) {
    const spanX = Math.max(b.x1 - b.x0, MIN_SPAN_M) * MARGIN, spanY = Math.max(b.y1 - b.y0, MIN_SPAN_M) * MARGIN;
    return { cx: (b.x0 + b.x1) / 2, cy: (b.y0 + b.y1) / 2, scale: clampScale(Math.min(w / spanX, h / spanY)) };
  }

  function clampScale(s) { return Math.min(MAX_SCALE, Math.max(MIN_SCALE, s)); }

  // Screen <-> ENU for a frame in a w x h map (screen y points down, north up).
  function projector(f, w, h) {
    return {
      w, h, scale: f.scale,
      x: (x) => w / 2 + (x - f.cx) * f.scale,
      y: (y) => h / 2 - (y - f.cy) * f.scale,
      ex: (sx) => f.cx + (sx - w / 2) / f.scale,
      ny: (sy) => f.cy - (sy - h / 2) / f.scale,
    };
  }

  // Zoom by `factor` keeping the ENU point under screen (sx, sy) where it is.
  function zoomAt(f, factor, sx, sy, w, h) {
    const P = projector(f, w, h), ex = P.ex(sx), ny = P.ny(sy);
    const scale = clampScale(f.scale * factor);
    return { cx: ex - (sx - w / 2) / scale, cy: ny + (sy - h / 2) / scale, scale };
  }

  // Move the picture by (dx, dy) screen pixels (a drag).
  function pan(f, dx, dy) {
    return { cx: f.cx - dx / f.scale, cy: f.cy + dy / f.scale, scale: f.scale };
  }

  // How many of the points [[x, y]] are outside the map (to tell the operator to press fit).
  function outside(f, w, h, points) {
    const P = projector(f, w, h);
    return points.filter(([x, y]) => { const sx = P.x(x), sy = P.y(y); return sx < 0 || sx > w || sy < 0 || sy > h; }).length;
  }

  // A round length for a scale bar about `px` pixels long: [metres, pixels].
  function scaleBar(f, px) {
    const raw = px / f.scale, p = Math.pow(10, Math.floor(Math.log10(raw)));
    const m = [5, 2, 1].map((k) => k * p).find((v) => v <= raw) || p;
    return [m, m * f.scale];
  }

  return { MIN_SPAN_M, bounds, fit, projector, zoomAt, pan, outside, scaleBar };
})();
if (typeof module !== "undefined") module.exports = Viewport;
