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

function alertHtml(x) {
  return `<span class="alert alert-${x.kind.replace(/ /g, "-")}" data-level="${x.level}" title="${x.text}">${x.text}</span>`;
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
    const path = a.role === "leader" ? "–" : `${a.out_neighbour ?? "–"} <span class="sub">→ ${a.root_leader ?? "–"}</span>`;
    const cells = [
      `<span class="idcell"><i style="background:${colourOf(a)}"></i><b>${a.id}</b> <span class="sub">${a.role === "leader" ? "L" : "F"}</span></span>`,
      a.mode ?? "–", fmt(a.alt, 0), fmt(a.speed, 1),
      `${fmt(a.radius, 0)} <span class="sub">(${fmt(a.radius_expected, 0)})</span>`, fmt(a.radius_error, 0),
      `${fmt(a.turn_rate, 3)} <span class="sub">(${fmt(a.turn_rate_expected, 3)})</span>`, path,
      fmt(a.last_heard_s, 1), a.alerts.map(alertHtml).join(""),
    ];
    cells.forEach((html, k) => {
      const td = tr.children[k];
      if (td.innerHTML !== String(html)) td.innerHTML = html;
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
    li.innerHTML = `<span class="t">${e.utc}${e.vehicle_s === null ? "" : ` T+${e.vehicle_s.toFixed(1)}`}</span>`;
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
