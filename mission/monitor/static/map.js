// The map of the monitor page: SVG drawing of the grid, circles, tracks, edges and markers.
// Loaded before monitor.js, which owns the state (view, frame, trails) these functions draw.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const STALE_COLOUR = "#9aa4b6";

const $ = (id) => document.getElementById(id);

function el(name, attrs, parent) {
  const node = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function fmt(value, digits) {
  if (value === null || value === undefined || !Number.isFinite(value)) return "–";
  const text = value.toFixed(digits);
  return Number(text) === 0 ? (0).toFixed(digits) : text; // no "-0"
}

const colourOf = (a) => (a.stale ? STALE_COLOUR : a.colour || STALE_COLOUR);
function niceStep(span) {
  const raw = span / 6, p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

// -- drawing ----------------------------------------------------------------------------------

function drawGrid(P) {
  const g = $("grid");
  g.replaceChildren();
  g.setAttribute("class", "grid");
  const step = niceStep(P.w / P.scale);
  for (let e = Math.ceil(P.ex(0) / step) * step; e <= P.ex(P.w); e += step) {
    el("line", { x1: P.x(e), x2: P.x(e), y1: 0, y2: P.h }, g);
    el("text", { x: P.x(e) + 3, y: 48 }, g).textContent = `${Math.round(e)} m E`; // under the toolbar
  }
  for (let n = Math.ceil(P.ny(P.h) / step) * step; n <= P.ny(0); n += step) {
    el("line", { x1: 0, x2: P.w, y1: P.y(n), y2: P.y(n) }, g);
    el("text", { x: P.w - 4, y: P.y(n) - 3, "text-anchor": "end" }, g).textContent = `${Math.round(n)} m N`;
  }
  const [metres, px] = Viewport.scaleBar(frame, 120);
  const bar = $("scale-bar");
  bar.style.width = `${px.toFixed(0)}px`;
  bar.textContent = metres >= 1000 ? `${metres / 1000} km` : `${metres} m`;
}

// Labels of the circles at the top of each, centred over its line; where two would touch, the
// wider circle's label moves up to clear the one below (concentric circles can be 10 px apart).
const LABEL_GAP_PX = 13;

function circleLabels(g, P, circles) {
  circles.sort((a, b) => a.r - b.r);
  let above = Infinity;
  for (const c of circles) {
    const y = Math.min(P.y(c.y + c.r) + 4, above - LABEL_GAP_PX);
    above = y;
    el("text", { class: c.cls, "data-id": c.id, "text-anchor": "middle", fill: c.colour, x: P.x(c.x), y }, g)
      .textContent = c.text;
  }
}

function drawCircles(v, P) {
  const orbits = $("orbits"), expected = $("expected");
  orbits.replaceChildren();
  expected.replaceChildren();
  const labels = [];
  for (const o of v.orbits) {
    el("circle", { class: "orbit", "data-leader": o.leader, cx: P.x(o.x), cy: P.y(o.y), r: o.r * P.scale,
      fill: "none", stroke: o.colour, "stroke-width": 2.5, "stroke-opacity": 0.9 }, orbits);
    labels.push({ ...o, id: o.leader, cls: "orbit-label", text: `${o.leader} orbit ${o.r.toFixed(0)} m ${o.direction > 0 ? "CCW" : "CW"}` });
  }
  if (v.fence_radius_m) { // about home (the ENU origin), like ArduPilot's FENCE_RADIUS
    el("circle", { class: "fence", cx: P.x(0), cy: P.y(0), r: v.fence_radius_m * P.scale, fill: "none",
      stroke: "#ff7b72", "stroke-width": 1.5, "stroke-dasharray": "2 5", "stroke-opacity": 0.85 }, orbits);
    el("text", { x: P.x(0) + 4, y: P.y(v.fence_radius_m) - 4, fill: "#ff7b72" }, orbits).textContent = `fence ${v.fence_radius_m.toFixed(0)} m`;
  }
  if (v.target) {
    for (const a of v.aircraft) {
      if (a.role !== "follower" || a.radius_expected === null) continue;
      el("circle", { class: "expected-radius", "data-id": a.id, cx: P.x(v.target.x), cy: P.y(v.target.y),
        r: a.radius_expected * P.scale, fill: "none", stroke: colourOf(a), "stroke-width": 1.2,
        "stroke-dasharray": "5 4", "stroke-opacity": 0.8 }, expected);
      labels.push({ x: v.target.x, y: v.target.y, r: a.radius_expected, id: a.id, colour: colourOf(a),
        cls: "expected-label", text: `${a.id}: ${a.radius_expected.toFixed(0)} m` });
    }
  }
  circleLabels(expected, P, labels);
}

function drawTarget(v, P) {
  const g = $("target"), home = $("home");
  g.replaceChildren();
  home.replaceChildren();
  const hx = P.x(0), hy = P.y(0);
  el("rect", { class: "home", x: hx - 5, y: hy - 5, width: 10, height: 10, fill: "none", stroke: "#e6e9ef", "stroke-width": 2 }, home);
  el("text", { x: hx + 8, y: hy - 7 }, home).textContent = "home";
  if (!v.target) return;
  const x = P.x(v.target.x), y = P.y(v.target.y);
  el("circle", { cx: x, cy: y, r: 6, fill: "none", stroke: "#ff7b72", "stroke-width": 2 }, g);
  el("path", { d: `M ${x - 10} ${y} H ${x + 10} M ${x} ${y - 10} V ${y + 10}`, stroke: "#ff7b72" }, g);
  el("text", { x: x + 9, y: y + 14, fill: "#ff7b72" }, g).textContent =
    v.target.source === "scenario" ? "target" : "target (estimated)";
}

function drawWind(v, P) {
  // The scenario's wind, in the map's lower-left corner: the arrow points where it blows, the
  // label says where it comes from (as the scenario and METAR give it). North is up on the map.
  const g = $("wind");
  g.replaceChildren();
  if (!v.wind || !(v.wind.speed_mps > 0)) return;
  const to = ((v.wind.from_deg + 180) * Math.PI) / 180, len = 26, cx = 48, cy = P.h - 62;
  const dx = Math.sin(to) * len, dy = -Math.cos(to) * len;
  el("line", { class: "wind-arrow", x1: cx - dx, y1: cy - dy, x2: cx + dx, y2: cy + dy, stroke: "#9aa4b6",
    "stroke-width": 2.5, "marker-end": "url(#arrow)" }, g);
  const turbulence = v.wind.turbulence && v.wind.turbulence !== "none" ? `, ${v.wind.turbulence} turbulence` : "";
  el("text", { class: "wind-label", x: 12, y: cy + len + 16, fill: "#9aa4b6" }, g).textContent =
    `wind ${v.wind.speed_mps} m/s from ${Math.round(v.wind.from_deg)}°${turbulence}`;
}

const trailLines = new Map(); // id -> {line, label, key}: rewritten only when it changed

function drawTrails(v, P) {
  const g = $("trails");
  const seen = new Set();
  for (const a of v.aircraft) {
    const t = trails.get(a.id);
    if (!t || t.length < 2) continue;
    seen.add(a.id);
    let entry = trailLines.get(a.id);
    if (!entry) {
      entry = { line: el("polyline", { class: "trail", "data-id": a.id, fill: "none", "stroke-width": 1.5 }, g),
        label: el("text", { class: "trail-label", "data-id": a.id }, g), key: "" };
      trailLines.set(a.id, entry);
    }
    const key = `${t.length}|${t[t.length - 1]}|${frame.cx}|${frame.cy}|${frame.scale}|${P.w}|${P.h}`;
    if (key !== entry.key) {
      entry.line.setAttribute("points", t.map(([x, y]) => `${P.x(x).toFixed(1)},${P.y(y).toFixed(1)}`).join(" "));
      // the track's label at its oldest point: which track is whose where tracks cross
      entry.label.setAttribute("x", P.x(t[0][0]) + 3);
      entry.label.setAttribute("y", P.y(t[0][1]) + 12);
      entry.key = key;
    }
    entry.label.textContent = a.id;
    entry.label.setAttribute("fill", colourOf(a));
    entry.line.setAttribute("stroke", colourOf(a));
    entry.line.setAttribute("stroke-opacity", a.stale ? 0.3 : 0.6);
  }
  for (const [id, entry] of trailLines) if (!seen.has(id)) { entry.line.remove(); entry.label.remove(); trailLines.delete(id); }
}

function drawEdges(v, P) {
  const g = $("edges");
  g.replaceChildren();
  const byId = new Map(v.aircraft.map((a) => [a.id, a]));
  for (const a of v.aircraft) {
    const j = a.out_neighbour === null ? null : byId.get(a.out_neighbour);
    if (!j) continue;
    const x1 = P.x(a.x), y1 = P.y(a.y), x2 = P.x(j.x), y2 = P.y(j.y);
    const d = Math.hypot(x2 - x1, y2 - y1);
    if (d < 26) continue;
    const k = 13 / d; // stop short of the markers
    el("line", { class: "edge", "data-from": a.id, "data-to": j.id,
      x1: x1 + (x2 - x1) * k, y1: y1 + (y2 - y1) * k, x2: x2 - (x2 - x1) * k, y2: y2 - (y2 - y1) * k,
      stroke: "#9aa4b6", "stroke-width": 1, "stroke-dasharray": "6 3", "stroke-opacity": 0.8, "marker-end": "url(#arrow)" }, g);
  }
}

// Markers persist across updates (moved, not re-created), so hover and selection survive.
const markers = new Map(); // id -> {g, body, ring, alarm, label, sx, sy}

function marker(id) {
  let m = markers.get(id);
  if (m) return m;
  const g = el("g", { class: "aircraft", "data-id": id }, $("aircraft-layer"));
  m = {
    g,
    body: el("path", { d: "M 11 0 L -7 7 L -4 0 L -7 -7 Z", stroke: "#10151f", "stroke-width": 1.2 }, g),
    ring: el("circle", { r: 12, fill: "none", "stroke-width": 1.5 }, g),
    alarm: el("circle", { class: "alarm", r: 16, fill: "none", stroke: "#ff7b72", "stroke-width": 2, "stroke-dasharray": "3 2" }, g),
    label: el("text", { class: "aircraft-label", x: 13, y: -11 }, g),
  };
  markers.set(id, m);
  return m;
}

function drawAircraft(v, P) {
  const seen = new Set();
  for (const a of v.aircraft) {
    seen.add(a.id);
    const m = marker(a.id);
    const colour = colourOf(a);
    m.g.setAttribute("class", `aircraft${a.stale ? " stale" : ""}`);
    m.g.setAttribute("data-role", a.role);
    m.g.setAttribute("data-x", a.x);
    m.g.setAttribute("data-y", a.y);
    m.sx = P.x(a.x);
    m.sy = P.y(a.y);
    m.g.setAttribute("transform", `translate(${m.sx.toFixed(1)} ${m.sy.toFixed(1)})`);
    // Heading gamma is CCW from east; with y flipped on screen it is a clockwise SVG rotation of -gamma.
    m.body.setAttribute("transform", `rotate(${((-a.gamma * 180) / Math.PI).toFixed(1)})`);
    m.body.setAttribute("fill", colour);
    m.ring.setAttribute("stroke", colour);
    m.ring.style.display = a.role === "leader" ? "" : "none";
    m.alarm.style.display = a.alerts.some((x) => x.level === "bad" && x.kind !== "stale") ? "" : "none";
    m.label.setAttribute("fill", colour);
    m.label.textContent = `${a.id}${a.stale ? " (stale)" : ""}`;
  }
  for (const [id, m] of markers) if (!seen.has(id)) { m.g.remove(); markers.delete(id); }
  const out = Viewport.outside(frame, P.w, P.h, v.aircraft.map((a) => [a.x, a.y]));
  $("outside").textContent = out ? `${out} aircraft outside the view: press fit` : "";
}

function nearestAircraft(sx, sy) {
  // Where the markers are drawn, not where the newest message puts them: what the pointer is on.
  let best = null, bestD = 18; // px
  for (const [id, m] of markers) {
    const d = Math.hypot(m.sx - sx, m.sy - sy);
    if (d < bestD) { best = id; bestD = d; }
  }
  return best;
}
