// The monitor page's panels: the header (clocks, bus), the aircraft table and the event log.
// Loaded after map.js (el, fmt, colourOf) and before monitor.js.
"use strict";

const rows = new Map(); // id -> <tr>, kept across updates

const COLUMNS = ["id", "mode", "alt", "speed", "radius", "error", "rate", "out", "heard", "alerts"];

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

// Every cell is built from nodes and textContent, never parsed HTML: a text from the bus (an
// alert, a mode, an event) can never become markup in the operator's page.
function span(className, text) {
  const s = document.createElement("span");
  if (className) s.className = className;
  s.textContent = text;
  return s;
}

function withSub(main, sub) {
  return [document.createTextNode(`${main} `), span("sub", sub)];
}

function idCell(a) {
  const box = span("idcell", "");
  const dot = document.createElement("i");
  dot.style.background = colourOf(a);
  const b = document.createElement("b");
  b.textContent = String(a.id);
  box.append(dot, b, document.createTextNode(" "), span("sub", a.role === "leader" ? "L" : "F"));
  return [box];
}

function alertNode(x) {
  const s = span(`alert alert-${String(x.kind).replace(/[^A-Za-z0-9_-]/g, "-")}`, x.text);
  s.dataset.level = x.level;
  s.title = x.text;
  return s;
}

function cellsOf(a) {
  const path = a.role === "leader" ? ["–"] : withSub(`${a.out_neighbour ?? "–"}`, `→ ${a.root_leader ?? "–"}`);
  return [
    idCell(a), [a.mode ?? "–"], [fmt(a.alt, 0)], [fmt(a.speed, 1)],
    withSub(fmt(a.radius, 0), `(${fmt(a.radius_expected, 0)})`), [fmt(a.radius_error, 0)],
    withSub(fmt(a.turn_rate, 3), `(${fmt(a.turn_rate_expected, 3)})`), path,
    [fmt(a.last_heard_s, 1)], a.alerts.map(alertNode),
  ];
}

function drawTable(v) {
  const body = document.querySelector("#aircraft-table tbody");
  const seen = new Set();
  for (const a of v.aircraft) {
    seen.add(a.id);
    const tr = row(a.id);
    tr.dataset.role = a.role;
    tr.dataset.stale = a.stale;
    tr.className = a.stale ? "stale" : "";
    cellsOf(a).forEach((parts, k) => {
      const td = tr.children[k];
      const nodes = parts.map((p) => (typeof p === "string" ? document.createTextNode(p) : p));
      // Only a changed cell is redrawn (a hovered alert keeps its tooltip); the key is its text
      // and the parts' classes, colours and levels.
      const key = JSON.stringify(nodes.map((n) => [n.textContent, n.className, n.dataset?.level]))
        + (k === 0 ? colourOf(a) : "");
      if (td.dataset.key !== key) {
        td.replaceChildren(...nodes);
        td.dataset.key = key;
      }
    });
    body.appendChild(tr); // appending an attached row moves it: rows stay in id order
  }
  for (const [id, tr] of rows) if (!seen.has(id)) { tr.remove(); rows.delete(id); }
  const missing = v.not_heard || [];
  $("not-heard").textContent = missing.length
    ? `In the scenario, not heard yet: ${missing.map((m) => `${m.id} (${m.role})`).join(", ")}` : "";
  $("stale-after").textContent = v.stale_after_s;
}

let lastEventSeq = 0;

function drawEvents(v) {
  // Only the lines not shown yet, newest on top: what the operator scrolled to stays put.
  const log = $("event-log");
  const fresh = (v.events || []).filter((e) => e.seq > lastEventSeq);
  for (const e of fresh) {
    const li = document.createElement("li");
    li.dataset.level = e.level;
    li.dataset.seq = e.seq;
    if (e.id !== null) li.dataset.id = e.id;
    li.appendChild(span("t", `${e.utc}${e.vehicle_s === null ? "" : ` T+${e.vehicle_s.toFixed(1)}`}`));
    li.appendChild(document.createTextNode(` ${e.text}`));
    log.prepend(li);
    lastEventSeq = e.seq;
  }
  while (log.children.length > 300) log.lastChild.remove();
}

function drawHeader(v) {
  const bus = v.bus || {};
  $("swarm-name").textContent = bus.swarm ? `swarm ${bus.swarm}` : "";
  $("scenario-name").textContent = v.scenario ? `scenario ${v.scenario}` : "no scenario: expectations from the messages";
  $("clock-vehicle").textContent = v.vehicle_time_s === null || v.vehicle_time_s === undefined ? "–" : `T+${v.vehicle_time_s.toFixed(1)} s`;
  $("clock-utc").textContent = v.utc ? v.utc.slice(11, 19) : "–";
  const status = $("bus-status");
  status.dataset.state = bus.state === "connected" ? "connected" : "connecting";
  status.textContent = bus.state === "connected"
    ? `bus: ${bus.alive} alive, newest ${fmt(bus.newest_message_s, 1)} s ago` : "bus: waiting for the router…";
  $("bus-detail").textContent = bus.state === "connected"
    ? `${(bus.endpoints || []).join(", ")}  received ${bus.received}, dropped ${bus.dropped}` : bus.detail || "";
}
