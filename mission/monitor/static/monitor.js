// circumnav monitor page: plain JS + SVG, no external assets (these machines may have no internet).
// The server pushes the swarm's view over a websocket; this file only draws it. Colours, alerts
// and events come computed in the view (mission/monitor/*.py); the window onto the map is
// viewport.js. Frame: ENU metres (x east, y north); the SVG's y axis points down.
"use strict";

const TRAIL_POINTS = 1500;
const TRAIL_S = 150; // vehicle seconds of trail shown behind each aircraft
// Draw at most this often: the server pushes at 10 Hz, and a busy machine (or a software-raster
// headless browser) must never queue renders behind each other.
const RENDER_PERIOD_MS = 200;

const trails = new Map(); // id -> [[x, y, t], ...]
let view = null;
let frame = null; // {cx, cy, scale}: set once by the first fit, then only by the operator
let hovered = null;

// -- the window: fitted once, then the operator's ----------------------------------------------

function mapSize() {
  const svg = $("map");
  return [svg.clientWidth || 800, svg.clientHeight || 600];
}

function swarmBounds(v) {
  const points = v.aircraft.map((a) => [a.x, a.y]);
  if (v.target) points.push([v.target.x, v.target.y]);
  const circles = v.orbits.map((o) => [o.x, o.y, o.r]);
  // Each aircraft's expected circle and the circle it is on now about the target: a swarm that
  // circles the target stays inside the fitted view while it flies.
  if (v.target) {
    for (const a of v.aircraft) {
      if (a.radius_expected !== null) circles.push([v.target.x, v.target.y, a.radius_expected]);
      if (a.radius !== null) circles.push([v.target.x, v.target.y, a.radius]);
    }
  }
  return Viewport.bounds(points, circles);
}

function fenceBounds(v) {
  const points = [[0, 0], ...v.aircraft.map((a) => [a.x, a.y])];
  const circles = v.fence_radius_m ? [[0, 0, v.fence_radius_m]] : [];
  return Viewport.bounds(points, circles);
}

function fitTo(b) {
  if (!b) return;
  const [w, h] = mapSize();
  frame = Viewport.fit(b, w, h);
  scheduleRender();
}

function projector() {
  const [w, h] = mapSize();
  return Viewport.projector(frame, w, h);
}

function showTooltip() {
  const tip = $("tooltip");
  const a = view && hovered !== null ? view.aircraft.find((x) => x.id === hovered) : null;
  if (!a || !frame) { tip.hidden = true; return; }
  const P = projector();
  const above = view.origin_alt_m === null ? "" : `  (${fmt(a.alt - view.origin_alt_m, 0)} m above home)`;
  tip.textContent =
    `aircraft ${a.id} (${a.role})  vehicle t ${fmt(a.time_s, 1)} s\n` +
    `E ${fmt(a.x, 1)} m  N ${fmt(a.y, 1)} m\n` +
    `lat ${fmt(a.lat, 6)}°  lon ${fmt(a.lon, 6)}°\n` +
    `alt ${fmt(a.alt, 1)} m AMSL${above}\nairspeed ${fmt(a.speed, 1)} m/s  ` +
    `course ${fmt(((90 - (a.gamma * 180) / Math.PI) % 360 + 360) % 360, 0)}°` +
    (a.alerts.length ? `\n${a.alerts.map((x) => x.text).join("\n")}` : "");
  tip.dataset.id = a.id;
  tip.style.left = `${Math.min(P.x(a.x) + 18, P.w - 260)}px`;
  tip.style.top = `${Math.min(P.y(a.y) + 10, P.h - 130)}px`;
  tip.hidden = false;
}

window.monitorRenders = 0; // how many times the page has drawn (tests wait on it, not on the clock)

function render() {
  if (!view) return;
  window.monitorRenders += 1;
  if (!frame) fitTo(swarmBounds(view)); // once, at start; afterwards only the operator moves it
  // The map's size is read before anything is written: one layout per render, not one per read.
  const P = frame && projector();
  drawHeader(view);
  drawTable(view);
  drawEvents(view);
  if (!P) return;
  drawGrid(P);
  drawCircles(view, P);
  drawTrails(view, P);
  drawEdges(view, P);
  drawTarget(view, P);
  drawAircraft(view, P);
  drawWind(view, P);
  showTooltip();
}

function addTrailPoints(v) {
  // A new point only once the aircraft has moved a visible distance; points older than TRAIL_S
  // of the aircraft's own (vehicle) time fall off. A clock that steps back is a restart: new trail.
  const minStep = frame ? 1 / frame.scale : 0;
  for (const a of v.aircraft) {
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
  renderTimer = setTimeout(() => requestAnimationFrame(renderNow), wait);
}

function renderNow() {
  renderTimer = null;
  lastRender = performance.now();
  render();
  if (view && !(view.aircraft.length in window.monitorFirstShown))
    window.monitorFirstShown[view.aircraft.length] = performance.now();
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

// -- the operator's controls: fit, fence + home, zoom (wheel, +/-), pan (drag) -----------------

function zoomBy(factor, sx, sy) {
  if (!frame) return;
  const [w, h] = mapSize();
  frame = Viewport.zoomAt(frame, factor, sx ?? w / 2, sy ?? h / 2, w, h);
  scheduleRender();
}

$("fit").addEventListener("click", () => view && fitTo(swarmBounds(view)));
$("fit-fence").addEventListener("click", () => view && fitTo(fenceBounds(view)));
$("zoom-in").addEventListener("click", () => zoomBy(1.5));
$("zoom-out").addEventListener("click", () => zoomBy(1 / 1.5));
$("map").addEventListener("wheel", (event) => {
  event.preventDefault();
  const r = $("map").getBoundingClientRect();
  zoomBy(Math.exp(-event.deltaY / 500), event.clientX - r.left, event.clientY - r.top);
}, { passive: false });

let drag = null;
$("map").addEventListener("pointerdown", (event) => {
  if (!frame) return;
  drag = { x: event.clientX, y: event.clientY };
  $("map").setPointerCapture(event.pointerId);
  $("map").classList.add("dragging");
});
$("map").addEventListener("pointerup", (event) => {
  drag = null;
  $("map").releasePointerCapture(event.pointerId);
  $("map").classList.remove("dragging");
});

// Hover picks the aircraft nearest the pointer (markers move under a still pointer).
$("map").addEventListener("pointermove", (event) => {
  if (!frame) return;
  if (drag) {
    frame = Viewport.pan(frame, event.clientX - drag.x, event.clientY - drag.y);
    drag = { x: event.clientX, y: event.clientY };
    scheduleRender();
    return;
  }
  const P = projector(), r = $("map").getBoundingClientRect();
  const sx = event.clientX - r.left, sy = event.clientY - r.top;
  $("cursor").textContent = `E ${P.ex(sx).toFixed(0)} m  N ${P.ny(sy).toFixed(0)} m`;
  hovered = nearestAircraft(sx, sy);
  showTooltip();
});
$("map").addEventListener("mouseleave", () => { hovered = null; showTooltip(); });
window.addEventListener("resize", scheduleRender);
// For the tests and the curious: the current window onto the map.
window.monitorFrame = () => frame && { ...frame };
// The view embedded in the page (a hello as the websocket would send it): drawn before the
// websocket is even open, which on a busy machine can take a while.
// It is drawn at once, not on the next animation frame: on a starved machine the first frame
// waits for the whole page's first layout and paint.
const initial = JSON.parse($("initial-view").textContent);
if (initial) {
  receive(initial);
  clearTimeout(renderTimer);
  renderNow();
}
connect();
