// circumnav monitor page: plain JS + SVG, no external assets (these machines may have no internet).
// The server pushes the swarm's view over a websocket; this file only draws it.
// Frame: ENU metres (x east, y north); the SVG's y axis points down, so y is flipped on the way.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const PALETTE = ["#58a6ff", "#f78166", "#7ee787", "#d2a8ff", "#ffa657", "#79c0ff", "#ff7b72", "#e3b341"];
const NO_ROOT_COLOUR = "#8a94a6";
const TRAIL_POINTS = 1500;
const TRAIL_S = 150; // vehicle seconds of trail shown behind each aircraft
// Draw at most this often: the server pushes at 10 Hz, and a busy machine (or a software-raster
// headless browser) must never queue renders behind each other.
const RENDER_PERIOD_MS = 200;

const trails = new Map(); // id -> [[x, y], ...]
let view = null;
let frame = null; // {cx, cy, span}: the ENU window shown, eased toward the content's bounds
let hovered = null;

const $ = (id) => document.getElementById(id);

function el(name, attrs, parent) {
  const node = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function fmt(value, digits) {
  return value === null || value === undefined || !Number.isFinite(value) ? "–" : value.toFixed(digits);
}

function colourOf(view, aircraft) {
  const leaders = view.aircraft.filter((a) => a.role === "leader").map((a) => a.id);
  for (const o of view.orbits) if (!leaders.includes(o.leader)) leaders.push(o.leader);
  leaders.sort((a, b) => a - b);
  const k = leaders.indexOf(aircraft.root_leader);
  return k < 0 ? NO_ROOT_COLOUR : PALETTE[k % PALETTE.length];
}

// -- the ENU window ---------------------------------------------------------------------------

function contentBounds(view) {
  let xs = [], ys = [];
  for (const a of view.aircraft) { xs.push(a.x); ys.push(a.y); }
  if (view.target) { xs.push(view.target.x); ys.push(view.target.y); }
  for (const o of view.orbits) { xs.push(o.x - o.r, o.x + o.r); ys.push(o.y - o.r, o.y + o.r); }
  for (const a of view.aircraft) {
    if (a.radius_expected !== null && view.target) {
      xs.push(view.target.x - a.radius_expected, view.target.x + a.radius_expected);
      ys.push(view.target.y - a.radius_expected, view.target.y + a.radius_expected);
    }
  }
  if (!xs.length) return null;
  const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
  return { cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, span: Math.max(x1 - x0, y1 - y0, 20) * 1.15 };
}

function updateFrame(view) {
  const want = contentBounds(view);
  if (!want) return;
  if (!frame) { frame = want; return; }
  // Snap when anything would leave the picture; otherwise shrink and pan gently (no jitter at 10 Hz).
  const inside = Math.abs(want.cx - frame.cx) + want.span / 2 <= frame.span / 2 &&
    Math.abs(want.cy - frame.cy) + want.span / 2 <= frame.span / 2;
  const k = inside ? 0.08 : 1;
  frame = {
    cx: frame.cx + (want.cx - frame.cx) * k,
    cy: frame.cy + (want.cy - frame.cy) * k,
    span: inside ? frame.span + (want.span - frame.span) * k : Math.max(want.span, frame.span),
  };
}

function projector() {
  const svg = $("map");
  const w = svg.clientWidth || 800, h = svg.clientHeight || 600;
  const scale = Math.min(w, h) / frame.span;
  return {
    w, h, scale,
    x: (x) => w / 2 + (x - frame.cx) * scale,
    y: (y) => h / 2 - (y - frame.cy) * scale,
    ex: (sx) => frame.cx + (sx - w / 2) / scale,
    ny: (sy) => frame.cy - (sy - h / 2) / scale,
  };
}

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
  const e0 = Math.ceil(P.ex(0) / step) * step, e1 = P.ex(P.w);
  for (let e = e0; e <= e1; e += step) {
    el("line", { x1: P.x(e), x2: P.x(e), y1: 0, y2: P.h }, g);
    el("text", { x: P.x(e) + 3, y: 12 }, g).textContent = `${Math.round(e)} m E`;
  }
  const n0 = Math.ceil(P.ny(P.h) / step) * step, n1 = P.ny(0);
  for (let n = n0; n <= n1; n += step) {
    el("line", { x1: 0, x2: P.w, y1: P.y(n), y2: P.y(n) }, g);
    el("text", { x: 4, y: P.y(n) - 3 }, g).textContent = `${Math.round(n)} m N`;
  }
}

function drawCircles(view, P) {
  const orbits = $("orbits"), expected = $("expected");
  orbits.replaceChildren();
  expected.replaceChildren();
  for (const o of view.orbits) {
    const colour = colourOf(view, { root_leader: o.leader });
    el("circle", { class: "orbit", "data-leader": o.leader, cx: P.x(o.x), cy: P.y(o.y), r: o.r * P.scale,
      fill: "none", stroke: colour, "stroke-width": 2.5, "stroke-opacity": 0.9 }, orbits);
  }
  if (view.fence_radius_m) // about the ENU origin; not fitted into the window (it is usually far wider)
    el("circle", { class: "fence", cx: P.x(0), cy: P.y(0), r: view.fence_radius_m * P.scale, fill: "none",
      stroke: "#e5534b", "stroke-width": 1.5, "stroke-dasharray": "2 5", "stroke-opacity": 0.8 }, orbits);
  if (!view.target) return;
  for (const a of view.aircraft) {
    if (a.role !== "follower" || a.radius_expected === null) continue;
    el("circle", { class: "expected-radius", "data-id": a.id, cx: P.x(view.target.x), cy: P.y(view.target.y),
      r: a.radius_expected * P.scale, fill: "none", stroke: colourOf(view, a), "stroke-width": 1,
      "stroke-dasharray": "4 4", "stroke-opacity": 0.6 }, expected);
  }
}

function drawTarget(view, P) {
  const g = $("target");
  g.replaceChildren();
  if (!view.target) return;
  const x = P.x(view.target.x), y = P.y(view.target.y);
  el("circle", { cx: x, cy: y, r: 6, fill: "none", stroke: "#ff7b72", "stroke-width": 2 }, g);
  el("path", { d: `M ${x - 10} ${y} H ${x + 10} M ${x} ${y - 10} V ${y + 10}`, stroke: "#ff7b72" }, g);
  el("text", { x: x + 9, y: y + 14, fill: "#ff7b72" }, g).textContent =
    view.target.source === "scenario" ? "target" : "target (estimated)";
}

const trailLines = new Map(); // id -> {line, key}: a polyline per aircraft, rewritten only when it changed

function drawTrails(view, P) {
  const g = $("trails");
  const seen = new Set();
  for (const a of view.aircraft) {
    const t = trails.get(a.id);
    if (!t || t.length < 2) continue;
    seen.add(a.id);
    let entry = trailLines.get(a.id);
    if (!entry) {
      entry = { line: el("polyline", { class: "trail", "data-id": a.id, fill: "none", "stroke-width": 1.2 }, g), key: "" };
      trailLines.set(a.id, entry);
    }
    const key = `${t.length}|${t[t.length - 1]}|${frame.cx}|${frame.cy}|${frame.span}|${P.w}|${P.h}`;
    if (key !== entry.key) {
      entry.line.setAttribute("points", t.map(([x, y]) => `${P.x(x).toFixed(1)},${P.y(y).toFixed(1)}`).join(" "));
      entry.key = key;
    }
    entry.line.setAttribute("stroke", colourOf(view, a));
    entry.line.setAttribute("stroke-opacity", a.stale ? 0.2 : 0.45);
  }
  for (const [id, entry] of trailLines) if (!seen.has(id)) { entry.line.remove(); trailLines.delete(id); }
}

function drawEdges(view, P) {
  const g = $("edges");
  g.replaceChildren();
  const byId = new Map(view.aircraft.map((a) => [a.id, a]));
  for (const a of view.aircraft) {
    const j = a.out_neighbour === null ? null : byId.get(a.out_neighbour);
    if (!j) continue;
    const x1 = P.x(a.x), y1 = P.y(a.y), x2 = P.x(j.x), y2 = P.y(j.y);
    const d = Math.hypot(x2 - x1, y2 - y1);
    if (d < 20) continue;
    const k = 11 / d; // stop short of the markers
    el("line", { class: "edge", "data-from": a.id, "data-to": j.id,
      x1: x1 + (x2 - x1) * k, y1: y1 + (y2 - y1) * k, x2: x2 - (x2 - x1) * k, y2: y2 - (y2 - y1) * k,
      stroke: "#8a94a6", "stroke-width": 1.2, "stroke-dasharray": "6 3", "marker-end": "url(#arrow)" }, g);
  }
}

// Markers and rows persist across updates (moved, not re-created), so hover and selection survive.
const markers = new Map(); // id -> {g, body, ring, alarm, label, sx, sy}
const rows = new Map(); // id -> <tr>

function marker(id) {
  let m = markers.get(id);
  if (m) return m;
  const g = el("g", { class: "aircraft", "data-id": id }, $("aircraft-layer"));
  m = {
    g,
    body: el("path", { d: "M 10 0 L -7 6 L -4 0 L -7 -6 Z", stroke: "#0f1420", "stroke-width": 1 }, g),
    ring: el("circle", { r: 11, fill: "none", "stroke-width": 1.5 }, g),
    alarm: el("circle", { r: 15, fill: "none", stroke: "#e5534b", "stroke-width": 1.5, "stroke-dasharray": "3 2" }, g),
    label: el("text", { x: 12, y: -10 }, g),
  };
  markers.set(id, m);
  return m;
}

function drawAircraft(view, P) {
  const seen = new Set();
  for (const a of view.aircraft) {
    seen.add(a.id);
    const m = marker(a.id);
    const colour = a.stale ? NO_ROOT_COLOUR : colourOf(view, a);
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
    m.alarm.style.display = a.alerts.some((x) => x !== "stale") ? "" : "none";
    m.label.textContent = `${a.id}${a.stale ? " (stale)" : ""}`;
  }
  for (const [id, m] of markers) if (!seen.has(id)) { m.g.remove(); markers.delete(id); }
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

function showTooltip() {
  const tip = $("tooltip");
  const a = view && hovered !== null ? view.aircraft.find((x) => x.id === hovered) : null;
  if (!a || !frame) { tip.hidden = true; return; }
  const P = projector();
  tip.textContent =
    `aircraft ${a.id} (${a.role})\n` +
    `E ${fmt(a.x, 1)} m  N ${fmt(a.y, 1)} m\n` +
    `lat ${fmt(a.lat, 6)}°  lon ${fmt(a.lon, 6)}°\n` +
    `alt ${fmt(a.alt, 1)} m AMSL  speed ${fmt(a.speed, 1)} m/s\n` +
    `course ${fmt(((90 - (a.gamma * 180) / Math.PI) % 360 + 360) % 360, 0)}°`;
  tip.dataset.id = a.id;
  tip.style.left = `${P.x(a.x) + 18}px`;
  tip.style.top = `${P.y(a.y) + 10}px`;
  tip.hidden = false;
}

const COLUMNS = ["id", "role", "mode", "out", "root", "radius", "error", "rate", "heard", "alerts"];

function row(id) {
  let tr = rows.get(id);
  if (tr) return tr;
  tr = document.createElement("tr");
  tr.dataset.id = id;
  for (const name of COLUMNS) {
    const td = document.createElement("td");
    td.className = `col-${name}`;
    tr.appendChild(td);
  }
  rows.set(id, tr);
  return tr;
}

function drawTable(view) {
  const body = document.querySelector("#aircraft-table tbody");
  const seen = new Set();
  for (const a of view.aircraft) {
    seen.add(a.id);
    const tr = row(a.id);
    tr.dataset.role = a.role;
    tr.dataset.stale = a.stale;
    tr.className = a.stale ? "stale" : "";
    const rate = `${fmt(a.turn_rate, 3)} <span class="sub">(${fmt(a.turn_rate_expected, 3)})</span>`;
    const radius = `${fmt(a.radius, 1)} <span class="sub">(${fmt(a.radius_expected, 1)})</span>`;
    const alerts = a.alerts.map((x) => `<span class="alert alert-${x.replace(/ /g, "-")}">${x}</span>`).join("");
    const cells = [
      `<span class="idcell"><i style="background:${colourOf(view, a)}"></i>${a.id}</span>`,
      a.role, a.mode ?? "–", a.out_neighbour ?? "–", a.root_leader ?? "–", radius,
      fmt(a.radius_error, 1), rate, `${fmt(a.last_heard_s, 1)} s`, alerts,
    ];
    cells.forEach((html, k) => {
      const td = tr.children[k];
      if (td.innerHTML !== String(html)) td.innerHTML = html;
    });
    body.appendChild(tr); // appending an attached row moves it: rows stay in id order
  }
  for (const [id, tr] of rows) if (!seen.has(id)) { tr.remove(); rows.delete(id); }
  const missing = view.not_heard || [];
  $("not-heard").textContent = missing.length
    ? `In the scenario, not heard yet: ${missing.map((m) => `${m.id} (${m.role})`).join(", ")}` : "";
  $("stale-after").textContent = view.stale_after_s;
}

function drawHeader(view) {
  const bus = view.bus || {};
  $("swarm-name").textContent = bus.swarm ? `swarm ${bus.swarm}` : "";
  $("scenario-name").textContent = view.scenario ? `scenario ${view.scenario}` : "no scenario: expectations from the messages";
  const status = $("bus-status");
  status.dataset.state = bus.state === "connected" ? "connected" : "connecting";
  status.textContent = bus.state === "connected"
    ? `bus: ${bus.alive} alive, newest ${fmt(bus.newest_message_s, 1)} s ago` : "bus: waiting for the router…";
  $("bus-detail").textContent = bus.state === "connected"
    ? `${(bus.endpoints || []).join(", ")}  received ${bus.received}, dropped ${bus.dropped}` : bus.detail || "";
}

function render() {
  if (!view) return;
  updateFrame(view);
  drawHeader(view);
  drawTable(view);
  if (!frame) return;
  const P = projector();
  drawGrid(P);
  drawCircles(view, P);
  drawTrails(view, P);
  drawEdges(view, P);
  drawTarget(view, P);
  drawAircraft(view, P);
  showTooltip();
}

function addTrailPoints(view) {
  // A new point only once the aircraft has moved a visible distance; points older than TRAIL_S
  // of the aircraft's own (vehicle) time fall off. A clock that steps back is a restart: new trail.
  const minStep = frame ? frame.span / 500 : 0;
  for (const a of view.aircraft) {
    if (a.stale) continue;
    let t = trails.get(a.id);
    if (!t) trails.set(a.id, (t = []));
    const last = t[t.length - 1];
    if (last && a.time_s < last[2] - 1) t.length = 0;
    if (!t.length || Math.hypot(a.x - t[t.length - 1][0], a.y - t[t.length - 1][1]) > minStep) t.push([a.x, a.y, a.time_s]);
    let old = 0;
    while (old < t.length && t[old][2] < a.time_s - TRAIL_S) old++;
    if (t.length - old > TRAIL_POINTS) old = t.length - TRAIL_POINTS;
    if (old) t.splice(0, old);
  }
}

// When the page first had k aircraft on screen (ms since navigation): how long a person waits.
window.monitorFirstShown = {};
let renderTimer = null;
let lastRender = -Infinity;

function scheduleRender() {
  if (renderTimer !== null) return;
  const wait = Math.max(0, RENDER_PERIOD_MS - (performance.now() - lastRender));
  renderTimer = setTimeout(() => {
    requestAnimationFrame(() => {
      renderTimer = null;
      lastRender = performance.now();
      render();
      if (view && !(view.aircraft.length in window.monitorFirstShown))
        window.monitorFirstShown[view.aircraft.length] = performance.now();
    });
  }, wait);
}

// -- the websocket: reconnects by itself when the monitor restarts ------------------------------

function receive(msg) {
  if (msg.type === "hello") {
    performance.mark("monitor:hello");
    trails.clear();
    for (const [id, pts] of Object.entries(msg.trails)) trails.set(Number(id), pts.slice(-TRAIL_POINTS));
  }
  view = msg.view;
  addTrailPoints(view);
  scheduleRender();
}

function connect() {
  const page = $("page-status");
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.onopen = () => {
    page.dataset.state = "connected";
    page.textContent = "page: live";
    performance.mark("monitor:ws-open");
  };
  ws.onmessage = (event) => receive(JSON.parse(event.data));
  ws.onclose = () => {
    page.dataset.state = "lost";
    page.textContent = "page: monitor unreachable, retrying…";
    setTimeout(connect, 1000);
  };
}

// Hover picks the aircraft nearest the pointer (markers move under a still pointer).
$("map").addEventListener("mousemove", (event) => {
  if (!frame) return;
  const P = projector(), r = $("map").getBoundingClientRect();
  const sx = event.clientX - r.left, sy = event.clientY - r.top;
  $("cursor").textContent = `E ${P.ex(sx).toFixed(0)} m  N ${P.ny(sy).toFixed(0)} m`;
  hovered = nearestAircraft(sx, sy);
  showTooltip();
});
$("map").addEventListener("mouseleave", () => { hovered = null; showTooltip(); });
window.addEventListener("resize", scheduleRender);
// The view embedded in the page (a hello as the websocket would send it): drawn before the
// websocket is even open, which on a busy machine can take a while.
const initial = JSON.parse($("initial-view").textContent);
if (initial) receive(initial);
connect();
