// Live state: Server-Sent Events, the snapshot a page (re)connects with, the progress line.

import { $, api, quiet, ROBOT } from "./util.js";
import { drawMap } from "./map.js";

export const live = { snapshot: null, handlers: [], events: [], busy: null, timer: null };
window.iropro = live; // read by the browser tests and the benchmark

export function connect() {
  const source = new EventSource("/api/events");
  source.onmessage = (message) => {
    const event = JSON.parse(message.data);
    if (event.kind === "hello") {
      applySnapshot(event.snapshot);
      return;
    }
    event.received = Date.now() / 1000;
    live.events.push(event);
    if (live.events.length > 500) live.events.shift();
    track(event);
    for (const handler of live.handlers) handler(event);
  };
  source.onerror = () => { $("#progress").textContent = "Reconnecting…"; };
  source.onopen = () => { if ($("#progress").textContent === "Reconnecting…") $("#progress").textContent = ""; };
}

const STALE = `Out of date: the table changed since ${ROBOT} last looked. Press Detect to look again.`;
const drawSeen = (s) => { if (s.world) drawMap(s.world, s.world_stale ? STALE : ""); };

function applySnapshot(snapshot) {
  live.snapshot = snapshot;
  drawSeen(snapshot);
  const ex = snapshot.execution;
  $("#stop").hidden = !(ex && ex.running);
  if (snapshot.busy) startProgress(snapshot.busy.what, snapshot.busy.started * 1000);
  else stopProgress();
  for (const handler of live.handlers) handler({ kind: "snapshot", snapshot });
}

export function startProgress(what, since = Date.now()) {
  live.busy = { what, since };
  clearInterval(live.timer);
  const show = () => {
    const seconds = ((Date.now() - live.busy.since) / 1000).toFixed(1);
    $("#progress").textContent = `${live.busy.what}… ${seconds} s`;
  };
  show();
  live.timer = setInterval(show, 200);
}

export function stopProgress(text = "") {
  clearInterval(live.timer);
  live.busy = null;
  $("#progress").textContent = text;
}

// The latest perceived world, drawn on the map; the panels hear it as a "seen" event.
function refreshWorld() {
  quiet(api("GET", "/api/snapshot").then((s) => {
    live.snapshot = s;
    drawSeen(s);
    for (const handler of live.handlers) handler({ kind: "seen", world: s.world });
  }));
}

// The server tracks the execution; each of its events carries where it stands now.
function track(event) {
  if (event.execution && live.snapshot) live.snapshot.execution = event.execution;
  const ex = event.execution;
  switch (event.kind) {
    case "progress":
      if (event.data.state === "started") startProgress(event.text);
      else stopProgress(`${event.text}: ${event.data.note || `done in ${event.data.elapsed_s.toFixed(2)} s`}`);
      break;
    case "execution_started":
      $("#stop").hidden = false;
      break;
    case "step_started":
      if (ex) $("#progress").textContent = `Executing: step ${ex.current} of ${ex.steps.length}`;
      break;
    case "execution_done":
    case "stopped":
      $("#stop").hidden = !(ex && ex.running);
      $("#progress").textContent = event.text;
      break;
    case "world":
      refreshWorld();
      break;
    default:
  }
}
