// iRoPro GUI: plain ES module, no packages. Each page's skeleton comes from the server;
// this fills it from the JSON API and keeps it live with Server-Sent Events.

const $ = (sel, root = document) => root.querySelector(sel);
const $$ = (sel, root = document) => [...root.querySelectorAll(sel)];
const body = document.body;
const page = body.dataset.page;
const domainId = Number(body.dataset.domainId) || null;

// ------------------------------------------------------------------ helpers

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (k === "text") node.textContent = v;
    else node.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c);
  return node;
}

export async function api(method, url, data) {
  const options = { method, headers: {} };
  if (data !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(data);
  }
  const response = await fetch(url, options);
  const text = await response.text();
  let json = null;
  try { json = text ? JSON.parse(text) : null; } catch { json = { detail: text }; }
  if (!response.ok) {
    const error = new Error((json && json.detail) || `${response.status} ${response.statusText}`);
    error.status = response.status;
    error.data = json;
    throw error;
  }
  return json;
}

function say(text, kind = "error") {
  const box = $("#message");
  box.textContent = text;
  box.className = kind === "info" ? "info" : "";
  box.hidden = !text;
}

// Run fn with the button disabled; show a failure's message (the API names the field).
async function act(button, fn) {
  if (button) button.disabled = true;
  try {
    say("");
    return await fn();
  } catch (error) {
    say(error.message);
    throw error;
  } finally {
    if (button) button.disabled = false;
  }
}
const quiet = (p) => p.catch(() => undefined);

function options(select, items, selected) {
  select.replaceChildren(...items.map(([value, label]) =>
    el("option", { value, selected: value === selected }, label)));
}

// ------------------------------------------------------------------ live events, progress

const live = { snapshot: null, handlers: [], events: [], busy: null, timer: null };
window.iropro = live; // read by the browser tests and the benchmark

function connect() {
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

function applySnapshot(snapshot) {
  live.snapshot = snapshot;
  if (snapshot.world) drawMap(snapshot.world);
  const ex = snapshot.execution;
  $("#stop").hidden = !(ex && ex.running);
  if (snapshot.busy) startProgress(snapshot.busy.what, snapshot.busy.started * 1000);
  else stopProgress();
  for (const handler of live.handlers) handler({ kind: "snapshot", snapshot });
}

function startProgress(what, since = Date.now()) {
  live.busy = { what, since };
  clearInterval(live.timer);
  const show = () => {
    const seconds = ((Date.now() - live.busy.since) / 1000).toFixed(1);
    $("#progress").textContent = `${live.busy.what}… ${seconds} s`;
  };
  show();
  live.timer = setInterval(show, 200);
}

function stopProgress(text = "") {
  clearInterval(live.timer);
  live.busy = null;
  $("#progress").textContent = text;
}

// The server tracks the execution; each of its events carries where it stands now.
function track(event) {
  if (event.execution && live.snapshot) live.snapshot.execution = event.execution;
  const ex = event.execution;
  switch (event.kind) {
    case "progress":
      if (event.data.state === "started") startProgress(event.text);
      else stopProgress(`${event.text}: done in ${event.data.elapsed_s.toFixed(2)} s`);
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
      quiet(api("GET", "/api/snapshot").then((s) => { live.snapshot = s; if (s.world) drawMap(s.world); }));
      break;
    default:
  }
}

$("#stop").addEventListener("click", (e) => act(e.target, () => api("POST", "/api/stop")));

// ------------------------------------------------------------------ the table map

const COLOURS = { position: "#9e9e9e", cube: "#1e88e5", base: "#43a047", roof: "#e53935" };

function labelOf(lm) {
  if (lm.label) return lm.label;
  const m = /^pos([a-z])$/.exec(lm.name);
  return m ? `position ${m[1].toUpperCase()}` : `${lm.type.toUpperCase()} ${lm.name}`;
}

// Top view: the robot at the bottom, +x away from it (up), +y to its left (left).
function drawMap(world) {
  const map = $("#map");
  if (!map || !world || !world.landmarks) return;
  const lms = world.landmarks.map((lm) => ({
    ...lm,
    xyz: lm.xyz || lm.pose.xyz,
    colour: lm.colour || COLOURS[lm.type] || "#757575",
    label: labelOf(lm),
  }));
  const S = 400, x0 = 1.0, y0 = 0.5; // metres shown: x 0.4..1.0, y -0.5..0.5
  const sx = (y) => (y0 - y) * S, sy = (x) => (x0 - x) * S;
  const svg = `http://www.w3.org/2000/svg`;
  const root = document.createElementNS(svg, "svg");
  root.setAttribute("viewBox", `0 0 ${S} ${0.6 * S}`);
  root.setAttribute("role", "img");
  root.setAttribute("aria-label", "Top view of the table: " + lms.map((l) => l.label).join(", "));
  const add = (tag, attrs, text) => {
    const n = document.createElementNS(svg, tag);
    for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, v);
    if (text) n.textContent = text;
    root.append(n);
    return n;
  };
  add("text", { x: S / 2, y: 0.6 * S - 6, "text-anchor": "middle", "font-size": 11, fill: "#555" }, "Baxter ↓");
  const sorted = [...lms].sort((a, b) => a.xyz[2] - b.xyz[2]);
  const seen = {};
  for (const lm of sorted) {
    const [x, y] = lm.xyz;
    const w = Math.max(lm.dims[1], 0.02) * S, h = Math.max(lm.dims[0], 0.02) * S;
    const isPos = lm.type === "position";
    add("rect", {
      x: sx(y) - w / 2, y: sy(x) - h / 2, width: w, height: h, rx: 2,
      fill: isPos ? "none" : lm.colour, "fill-opacity": 0.75,
      stroke: lm.colour, "stroke-width": isPos ? 2 : 1, "stroke-dasharray": isPos ? "4 2" : "",
    });
    const key = `${Math.round(x * 50)},${Math.round(y * 50)}`;
    const level = (seen[key] = (seen[key] || 0) + 1) - 1;
    add("text", {
      x: sx(y), y: sy(x) + (isPos ? h / 2 + 12 : -h / 2 - 4 - 12 * level), "text-anchor": "middle",
      "font-size": 12, fill: "#111", "font-weight": isPos ? 400 : 700,
    }, isPos ? lm.label.replace("position ", "") : lm.name);
  }
  const types = [...new Set(lms.map((l) => l.type))];
  const legend = el("ul", { class: "legend", "aria-label": "Legend" },
    types.map((t) => el("li", {}, el("span", { class: "swatch", style: `background:${(lms.find((l) => l.type === t) || {}).colour}` }),
      t === "position" ? "POSITION (dashed square)" : t.toUpperCase())));
  map.replaceChildren(root, legend);
}

function landmarkList(list, world) {
  const holds = (name) => (world.atoms || []).filter((a) => a.pddl.startsWith(`(on ${name} `)).map((a) => a.text);
  list.replaceChildren(...world.landmarks.filter((l) => l.type !== "position").map((lm) =>
    el("li", {}, el("span", { class: "swatch", style: `background:${lm.colour}` }),
      el("strong", {}, lm.label), holds(lm.name).length ? ` — ${holds(lm.name).join("; ")}` : "")),
  ...world.landmarks.filter((l) => l.type === "position").map((lm) => el("li", {}, lm.label)));
}

async function sceneControls(onWorld) {
  const select = $("#scene");
  if (!select) return;
  const scenes = await api("GET", "/api/scenes");
  const snap = live.snapshot || (await api("GET", "/api/snapshot"));
  const current = (snap.scene || "").replace(/^.*\//, "").replace(/\.yaml$/, "");
  options(select, scenes.map((s) => [s, s]), current);
  $("#reset-scene").addEventListener("click", (e) => act(e.target, async () => {
    const world = await api("POST", "/api/scene/reset", { scene: select.value });
    drawMap(world);
    if (onWorld) onWorld(world, "reset");
  }));
}

// ------------------------------------------------------------------ Home

async function homePage() {
  const tbody = $("#domains tbody");
  async function load() {
    const domains = await api("GET", "/api/domains");
    $("#no-domains").hidden = domains.length > 0;
    $("#domains").hidden = domains.length === 0;
    tbody.replaceChildren(...domains.map((d) => {
      const title = el("td", {}, el("a", { href: `/domains/${d.id}/actions` }, d.title));
      const rename = el("button", { type: "button", class: "secondary", "aria-label": `Rename ${d.title}`, onclick: () => {
        const input = el("input", { value: d.title, maxlength: 80, "aria-label": "New title", required: true });
        const form = el("form", { class: "row" }, input, el("button", { type: "submit" }, "Save"),
          el("button", { type: "button", class: "secondary", onclick: load }, "Cancel"));
        form.addEventListener("submit", (e) => { e.preventDefault(); act(e.submitter, async () => { await api("PATCH", `/api/domains/${d.id}`, { title: input.value }); await load(); }); });
        title.replaceChildren(form);
        input.focus();
      } }, "Rename");
      const copy = el("button", { type: "button", class: "secondary", "aria-label": `Copy ${d.title}`, onclick: (e) => act(e.target, async () => {
        let name = `${d.title} (copy)`;
        for (let i = 2; domains.some((x) => x.title.toLowerCase() === name.toLowerCase()); i++) name = `${d.title} (copy ${i})`;
        await api("POST", `/api/domains/${d.id}/copy`, { title: name.slice(0, 80) });
        await load();
      }) }, "Copy");
      const exp = el("a", { class: "button secondary", href: `/api/domains/${d.id}/export.zip`, download: true, "aria-label": `Export ${d.title}` }, "Export");
      const del = el("button", { type: "button", class: "danger", "aria-label": `Delete ${d.title}`, onclick: (e) => {
        if (!confirm(`Delete the domain "${d.title}" with its ${d.action_count} action(s) and its problems? This cannot be undone.`)) return;
        act(e.target, async () => { await api("DELETE", `/api/domains/${d.id}`); await load(); });
      } }, "Delete");
      return el("tr", {}, title, el("td", {}, String(d.action_count)), el("td", { class: "row" }, rename, copy, exp, del));
    }));
  }
  $("#create-domain").addEventListener("submit", (e) => {
    e.preventDefault();
    act(e.submitter, async () => {
      const d = await api("POST", "/api/domains", { title: $("#domain-title").value });
      location.href = `/domains/${d.id}/actions`;
    });
  });
  $("#import-domain").addEventListener("submit", (e) => {
    e.preventDefault();
    act(e.submitter, async () => {
      const chosen = [...$("#import-files").files];
      if (!chosen.length) throw new Error("files: choose the exported files first");
      const payload = { files: {} };
      for (const f of chosen) {
        if (f.name.endsWith(".zip")) {
          const bytes = new Uint8Array(await f.arrayBuffer());
          let bin = "";
          for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
          payload.zip_base64 = btoa(bin);
        } else if (f.name === "domain.pddl" || f.name === "actions.json") payload.files[f.name] = await f.text();
        else payload.files[`problems/${f.name}`] = await f.text();
      }
      await api("POST", "/api/domains/import", payload);
      say("Imported.", "info");
      await load();
    });
  });
  await load();
}

// ------------------------------------------------------------------ Actions list

async function actionsPage() {
  async function load() {
    const actions = await api("GET", `/api/domains/${domainId}/actions`);
    $("#no-actions").hidden = actions.length > 0;
    $("#actions").replaceChildren(...actions.map((a) => el("li", {},
      el("span", { class: "sig" }, a.signature),
      el("span", { class: "small" }, `${a.arm} arm (${a.gripper})${a.executable ? "" : ", no taught motion"}`),
      el("a", { class: "button", href: `/actions/${a.id}`, "aria-label": `Edit ${a.name}` }, "Edit"),
      el("button", { type: "button", class: "secondary", "aria-label": `Copy ${a.name}`, onclick: (e) => act(e.target, async () => {
        let name = `${a.name}_copy`;
        for (let i = 2; actions.some((x) => x.name === name); i++) name = `${a.name}_copy${i}`;
        await api("POST", `/api/actions/${a.id}/copy`, { name });
        await load();
      }) }, "Copy"),
      el("button", { type: "button", class: "danger", "aria-label": `Delete ${a.name}`, onclick: (e) => {
        if (!confirm(`Delete the action ${a.signature}?`)) return;
        act(e.target, async () => { await api("DELETE", `/api/actions/${a.id}`); await load(); });
      } }, "Delete"))));
  }
  await load();
}

// ------------------------------------------------------------------ the action editor

async function renderEditor(box, action) {
  const vocab = await api("GET", `/api/domains/${action.domain_id}/vocabulary`);
  const edit = (data) => async (e) => act(e && e.target, async () => {
    const next = await api("POST", `/api/actions/${action.id}/edits`, data);
    await renderEditor(box, next);
    say("Saved.", "info");
  });
  const typeLabel = Object.fromEntries(vocab.types.map((t) => [t.name, t.label]));
  const params = action.parameters.map((p) => p.name);

  const nameForm = el("form", { class: "row", "aria-label": "Name" },
    el("label", { for: "rename" }, "Name"),
    el("input", { id: "rename", value: action.name, pattern: "[a-z][a-z0-9_\\-]*", maxlength: 64, required: true }),
    el("button", { type: "submit", class: "secondary" }, "Rename"),
    el("span", { class: "sig", id: "signature" }, action.signature));
  nameForm.addEventListener("submit", (e) => { e.preventDefault(); edit({ op: "rename", name: $("#rename", box).value })(e); });

  const undo = el("button", { type: "button", id: "undo", disabled: action.version <= 1, onclick: (e) => act(e.target, async () => {
    await renderEditor(box, await api("POST", `/api/actions/${action.id}/undo`));
  }) }, "↶ Undo");
  const redo = el("button", { type: "button", id: "redo", disabled: action.version >= action.versions, onclick: (e) => act(e.target, async () => {
    await renderEditor(box, await api("POST", `/api/actions/${action.id}/redo`));
  }) }, "↷ Redo");
  const last = action.history.find((h) => h.version === action.version);

  const paramRows = action.parameters.map((p) => {
    const select = el("select", { id: `type-${p.name.slice(1)}`, "aria-label": `Type of ${p.name.slice(1)}` });
    options(select, vocab.types.map((t) => [t.name, `${t.label}${t.parent !== "ANYTHING" ? ` (a kind of ${t.parent})` : ""}`]), p.type);
    select.addEventListener("change", () => edit({ op: "set_type", parameter: p.name, type: select.value })());
    return el("li", {}, el("label", { class: "text", for: select.id }, el("strong", {}, p.name.slice(1)), ` is a ${typeLabel[p.type] || p.label}`), select);
  });

  const condRow = (c, kind) => el("li", {},
    el("span", { class: c.positive ? "text" : "text neg-row" }, c.text),
    el("code", { class: "small" }, c.pddl),
    kind === "pre" ? el("button", { type: "button", class: "secondary", "aria-label": `Negate: ${c.text}`, onclick: edit({ op: "negate_precondition", literal: c.pddl }) }, "Negate") : null,
    el("button", { type: "button", class: "danger", "aria-label": `Remove: ${c.text}`,
      onclick: kind === "pre" ? edit({ op: "remove_precondition", literal: c.pddl })
        : edit({ op: "remove_effect", literal: c.pddl.replace(/^\(not (.*)\)$/, "$1"), positive: c.positive }) }, "Remove"));

  const adder = (id, label, onAdd) => {
    const pred = el("select", { id: `${id}-pred`, "aria-label": `${label}: what` });
    options(pred, vocab.predicates.map((p) => [p.name, p.name]), "on");
    const args = el("span", { class: "row" });
    const neg = el("input", { type: "checkbox", id: `${id}-neg` });
    const redraw = () => {
      const p = vocab.predicates.find((x) => x.name === pred.value);
      args.replaceChildren(...Array.from({ length: p.arity }, (_, i) => {
        const s = el("select", { "aria-label": `${label}: argument ${i + 1}`, "data-arg": i });
        options(s, params.map((n) => [n, `${typeLabel[action.parameters.find((q) => q.name === n).type]} (${n.slice(1)})`]), params[i] || params[0]);
        return s;
      }));
    };
    pred.addEventListener("change", redraw);
    redraw();
    const form = el("form", { class: "row", id, "aria-label": label }, pred, args,
      el("label", {}, neg, " not"), el("button", { type: "submit" }, label));
    form.addEventListener("submit", (e) => {
      e.preventDefault();
      const atom = `(${[pred.value, ...$$("select[data-arg]", args).map((s) => s.value)].join(" ")})`;
      onAdd(atom, !neg.checked)(e);
    });
    return form;
  };

  const c = action.conditions;
  const steps = action.steps.map((s, i) => {
    const up = el("button", { type: "button", class: "secondary", "aria-label": `Move step ${i + 1} up`, disabled: i === 0,
      onclick: (e) => programEdit(e, { op: "move", index: i, to: i - 1 }) }, "↑");
    const down = el("button", { type: "button", class: "secondary", "aria-label": `Move step ${i + 1} down`, disabled: i === action.steps.length - 1,
      onclick: (e) => programEdit(e, { op: "move", index: i, to: i + 1 }) }, "↓");
    const del = el("button", { type: "button", class: "danger", "aria-label": `Delete step ${i + 1}`, onclick: (e) => programEdit(e, { op: "delete", index: i }) }, "Delete");
    let anchor = null;
    if (s.kind === "keyframe") {
      anchor = el("select", { "aria-label": `Step ${i + 1} is relative to` });
      options(anchor, action.anchors.map((a) => [a.value, a.label]), s.anchor);
      anchor.addEventListener("change", (e) => programEdit(e, { op: "reanchor", index: i, anchor: anchor.value }));
    }
    return el("li", {}, el("span", { class: "text" }, s.kind === "keyframe" ? "Move, relative to " : "Gripper: ",
      s.kind === "keyframe" ? "" : s.text.replace("gripper ", "")), anchor, up, down, del);
  });
  async function programEdit(e, data) {
    await act(e.target, async () => renderEditor(box, await api("POST", `/api/actions/${action.id}/program`, data)));
  }
  const tryIt = el("button", { type: "button", id: "try-it", disabled: !action.executable, onclick: (e) => act(e.target, async () => {
    const out = await api("POST", `/api/actions/${action.id}/try`, {});
    say(out.ok ? "Baxter did it." : `It did not work: ${out.reason}`, out.ok ? "info" : "error");
  }) }, "▶ Try it");

  box.replaceChildren(
    nameForm,
    el("div", { class: "row" }, undo, redo, el("span", { class: "small", id: "version" }, `version ${action.version} of ${action.versions}${last && last.note ? ` — ${last.note}` : ""}`)),
    el("h3", { id: "parameters" }, "The things it works on"),
    el("ul", { class: "rows" }, paramRows),
    el("h3", { id: "conditions" }, "Baxter can do it when"),
    el("ul", { class: "rows", id: "preconditions", "aria-label": "Conditions before" }, c.preconditions.map((x) => condRow(x, "pre"))),
    adder("add-condition", "Add condition", (atom, positive) => edit({ op: "add_precondition", literal: positive ? atom : `(not ${atom})` })),
    el("h3", {}, "Afterwards"),
    el("ul", { class: "rows", id: "effects", "aria-label": "Effects" }, [...c.add_effects, ...c.del_effects].map((x) => condRow(x, "eff"))),
    adder("add-effect", "Add effect", (atom, positive) => edit({ op: "add_effect", literal: atom, positive })),
    el("h3", {}, `Motion (${action.arm} arm, ${action.gripper})`),
    action.steps.length ? el("ol", { class: "rows", id: "program" }, steps) : el("p", { class: "small" }, "No taught motion."),
    el("div", { class: "row" }, tryIt));
}

async function actionPage() {
  const id = Number(body.dataset.actionId);
  await renderEditor($("#editor"), await api("GET", `/api/actions/${id}`));
}

// ------------------------------------------------------------------ New action

async function newActionPage() {
  const nav = (n) => $$(".steps-nav li").forEach((li, i) => li.toggleAttribute("aria-current", i + 1 === n) || (i + 1 === n && li.setAttribute("aria-current", "step")));
  const showWorld = (world) => { drawMap(world); landmarkList($("#landmarks"), world); };
  await sceneControls(showWorld);
  $("#detect").addEventListener("click", (e) => act(e.target, async () => {
    showWorld(await api("POST", "/api/scene/detect"));
    nav(2);
  }));
  let seen = [];
  const drawSteps = async () => {
    const steps = await api("GET", "/api/demo/steps");
    const edit = (data) => (e) => act(e.target, async () => { await api("POST", "/api/demo/steps", data); await drawSteps(); });
    $("#demo-steps").replaceChildren(...steps.map((s, i) => {
      let what;
      if (s.kind === "keyframe") {
        const anchor = el("select", { "aria-label": `Pose ${i + 1} is relative to`, "data-anchor": i });
        const names = new Set([s.anchor, "torso", ...seen.map((l) => l.name)]);
        const words = (n) => (n === "torso" ? "Baxter's torso" : seen.find((l) => l.name === n)?.label || n);
        options(anchor, [...names].map((n) => [n, words(n)]), s.anchor);
        anchor.addEventListener("change", (e) => edit({ op: "reanchor", index: i, anchor: anchor.value })(e));
        what = el("span", { class: "text" }, `Pose ${i + 1}, relative to ${words(s.anchor)} `, anchor);
      } else {
        what = el("span", { class: "text" }, s.action === "on" ? "Suction on" : s.action === "off" ? "Suction off" : s.action === "close" ? "Close the claw" : "Open the claw");
      }
      return el("li", {}, what,
        el("button", { type: "button", class: "secondary", "aria-label": `Move step ${i + 1} up`, disabled: i === 0, onclick: edit({ op: "move", index: i, to: i - 1 }) }, "↑"),
        el("button", { type: "button", class: "secondary", "aria-label": `Move step ${i + 1} down`, disabled: i === steps.length - 1, onclick: edit({ op: "move", index: i, to: i + 1 }) }, "↓"),
        el("button", { type: "button", class: "danger", "aria-label": `Delete step ${i + 1}`, onclick: edit({ op: "delete", index: i }) }, "Delete"));
    }));
  };
  const arm = () => $("input[name=arm]:checked").value;
  const grips = () => (arm() === "left" ? [["close", "Close the claw"], ["open", "Open the claw"]] : [["on", "Suction on"], ["off", "Suction off"]]);
  $("#start-demo").addEventListener("click", (e) => act(e.target, async () => {
    const world = await api("POST", "/api/demo/start", { arm: arm() });
    showWorld(world);
    showRelaxed(world.relaxed);
    seen = world.landmarks;
    await drawSteps();
    $("#demo-controls").hidden = false;
    options($("#above"), world.landmarks.map((l) => [l.name, l.label]), (world.landmarks.find((l) => l.type !== "position") || {}).name);
    $("#grip-buttons").replaceChildren(...grips().map(([action, label]) => el("button", { type: "button", "data-grip": action, onclick: (ev) => act(ev.target, async () => {
      await api("POST", "/api/demo/gripper", { action });
      await drawSteps();
    }) }, label)));
    nav(2);
  }));
  const showRelaxed = (relaxed) => {
    const b = $("#relax");
    b.setAttribute("aria-pressed", String(relaxed));
    b.textContent = relaxed ? "The arm is relaxed: ctrl-drag it in the 3D view. Hold it still" : "Relax the arm (then ctrl-drag it in the 3D view)";
  };
  $("#relax").addEventListener("click", (e) => act(e.target, async () => {
    const relaxed = e.target.getAttribute("aria-pressed") !== "true";
    await api("POST", "/api/demo/relax", { relaxed });
    showRelaxed(relaxed);
  }));
  const showTool = (pose) => {
    showRelaxed(pose.relaxed);
    $("#tool").textContent = `Gripper at x ${pose.xyz[0].toFixed(3)} m, y ${pose.xyz[1].toFixed(3)} m, z ${pose.xyz[2].toFixed(3)} m`;
  };
  $("#go-above").addEventListener("click", (e) => act(e.target, async () => {
    showTool(await api("POST", "/api/demo/move_above", { landmark: $("#above").value, height: 0.1 }));
  }));
  for (const b of $$("[data-jog]")) {
    b.addEventListener("click", (e) => act(e.target, async () => {
      const axis = b.dataset.jog;
      const size = axis === "yaw" ? Math.PI / 12 : Number($("#step-size").value);
      showTool(await api("POST", "/api/demo/jog", { axis, step: size * Number(b.dataset.sign) }));
    }));
  }
  $("#save-pose").addEventListener("click", (e) => act(e.target, async () => {
    await api("POST", "/api/demo/save_pose");
    await drawSteps();
  }));
  $("#cancel-demo").addEventListener("click", (e) => act(e.target, async () => {
    await api("POST", "/api/demo/cancel");
    $("#demo-controls").hidden = true;
  }));
  $("#finish-demo").addEventListener("submit", (e) => {
    e.preventDefault();
    act(e.submitter, async () => {
      const action = await api("POST", "/api/demo/finish", { domain_id: domainId, name: $("#action-name").value });
      $("#demo-controls").hidden = true;
      $("#no-model").hidden = true;
      nav(3);
      await renderEditor($("#editor"), action);
      history.replaceState(null, "", `/actions/${action.id}`);
      $("#step-3").scrollIntoView();
    });
  });
}

// ------------------------------------------------------------------ Problems

async function problemsPage() {
  async function load() {
    const problems = await api("GET", `/api/domains/${domainId}/problems`);
    $("#no-problems").hidden = problems.length > 0;
    $("#problems").replaceChildren(...problems.map((p) => el("li", {},
      el("a", { class: "sig", href: `/problems/${p.id}` }, p.name),
      el("span", { class: "small" }, p.goals.length ? `goal: ${p.goals.map((g) => g.text).join("; ")}` : "no goal yet"),
      el("button", { type: "button", class: "danger", "aria-label": `Delete ${p.name}`, onclick: (e) => {
        if (!confirm(`Delete the problem ${p.name}?`)) return;
        act(e.target, async () => { await api("DELETE", `/api/problems/${p.id}`); await load(); });
      } }, "Delete"))));
  }
  $("#create-problem").addEventListener("submit", (e) => {
    e.preventDefault();
    act(e.submitter, async () => {
      const p = await api("POST", `/api/domains/${domainId}/problems`, { name: $("#problem-name").value, goals: [] });
      location.href = `/problems/${p.id}`;
    });
  });
  await load();
}

function atomForm(form, vocab, objects, label, onAdd, allowNot) {
  const pred = el("select", { "aria-label": `${label}: what` });
  options(pred, vocab.predicates.map((p) => [p.name, p.name]), "on");
  const args = el("span", { class: "row" });
  const neg = el("input", { type: "checkbox" });
  const redraw = () => {
    const p = vocab.predicates.find((x) => x.name === pred.value);
    args.replaceChildren(...Array.from({ length: p.arity }, (_, i) => {
      const s = el("select", { "aria-label": `${label}: ${i === 0 ? "which" : "onto what"}`, "data-arg": i });
      options(s, objects.map((o) => [o.name, o.label]), (objects[i] || objects[0] || {}).name);
      return s;
    }));
  };
  pred.addEventListener("change", redraw);
  redraw();
  form.replaceChildren(pred, args, allowNot ? el("label", {}, neg, " not") : "", el("button", { type: "submit" }, label));
  form.onsubmit = (e) => {
    e.preventDefault();
    const atom = `(${[pred.value, ...$$("select[data-arg]", args).map((s) => s.value)].join(" ")})`;
    onAdd(neg.checked ? `(not ${atom})` : atom, e);
  };
}

async function problemPage() {
  const id = Number(body.dataset.problemId);
  const vocab = await api("GET", `/api/domains/${domainId}/vocabulary`);
  let problem = await api("GET", `/api/problems/${id}`);
  const patch = (data, e) => act(e && e.submitter, async () => { problem = await api("PATCH", `/api/problems/${id}`, data); render(); });

  function render() {
    const world = problem.world;
    if (world.landmarks.length) drawMap(world);
    const atoms = world.atoms.map((a) => a.pddl);
    $("#init").replaceChildren(...(world.atoms.length ? world.atoms.map((a) => el("li", {},
      el("span", { class: "text" }, a.text),
      el("button", { type: "button", class: "danger", "aria-label": `Remove fact: ${a.text}`, onclick: (e) => patch({ atoms: atoms.filter((x) => x !== a.pddl) }, { submitter: e.target }) }, "Remove")))
      : [el("li", { class: "empty" }, "Press Detect to read the table.")]));
    const objects = world.landmarks.map((l) => ({ name: l.name, label: l.label }));
    atomForm($("#add-atom"), vocab, objects, "Add fact", (atom, e) => patch({ atoms: [...atoms, atom] }, e), false);
    const goals = problem.goals.map((g) => g.pddl);
    $("#goals").replaceChildren(...(problem.goals.length ? problem.goals.map((g) => el("li", {},
      el("span", { class: "text" }, g.text),
      el("button", { type: "button", class: "danger", "aria-label": `Remove goal: ${g.text}`, onclick: (e) => patch({ goals: goals.filter((x) => x !== g.pddl) }, { submitter: e.target }) }, "Remove")))
      : [el("li", { class: "empty" }, "No goal yet: say what the table should look like.")]));
    atomForm($("#add-goal"), vocab, objects, "Add goal", (atom, e) => patch({ goals: [...goals, atom] }, e), true);
    renderPlan(problem.plan);
  }

  function renderPlan(plan, failure) {
    const out = $("#plan-out");
    if (!plan) { out.replaceChildren(); return; }
    if (!plan.ok) {
      out.replaceChildren(el("p", { class: "goal-bad", id: "no-plan" }, `Baxter found no plan: ${plan.reason || (failure && failure.detail) || ""}`),
        el("ul", { class: "hints" }, plan.hints.map((h) => el("li", {}, h.message, " ", h.link ? el("a", { href: h.link }, "Change it") : ""))),
        el("p", {}, el("a", { href: `/domains/${domainId}/review?problem_id=${id}` }, "Review the domain")));
      return;
    }
    const list = el("ol", { id: "plan-steps" }, plan.steps.map((s, i) => el("li", { "data-step": i + 1 }, s.text, " ", el("span", { class: "small status", "data-status": i + 1 }))));
    const execute = el("button", { type: "button", id: "execute", onclick: (e) => act(e.target, async () => {
      $("#execution").replaceChildren(el("p", { id: "exec-state" }, "Starting…"));
      await api("POST", `/api/plans/${plan.id}/execute`);
    }) }, "▶ Execute");
    const warnings = plan.hints.length ? el("div", { id: "plan-hints" }, el("p", { class: "goal-bad" }, "This plan may be wrong:"),
      el("ul", { class: "hints" }, plan.hints.map((h) => el("li", {}, h.message, " ", h.link ? el("a", { href: h.link }, "Change it") : "")))) : "";
    out.replaceChildren(el("p", {}, "Baxter found this plan:"), list, warnings,
      el("p", { class: "small", id: "plan-time" }, `Planning took ${plan.seconds.toFixed(2)} s.`), execute,
      el("p", { class: "small" }, el("a", { href: `/domains/${domainId}/review?problem_id=${id}` }, "Not what you wanted? Review the domain")));
  }

  function onEvent(event) {
    const state = $("#exec-state");
    const mark = (n, text, cls) => {
      const s = $(`[data-status="${n}"]`);
      if (s) { s.textContent = text; s.className = `small status ${cls}`; }
    };
    switch (event.kind) {
      case "snapshot": { // a page (re)connecting while a plan executes: show where it is
        const ex = event.snapshot.execution;
        if (!ex || !ex.running || !$("#plan-steps")) break;
        if (!$("#exec-state")) $("#execution").replaceChildren(el("p", { id: "exec-state" }, ex.text || ""));
        const words = { running: ["running…", ""], done: ["done", "status-done"], verified: ["✓ verified", "status-verified"], failed: ["✗ failed", "status-failed"] };
        for (const [n, status] of Object.entries(ex.status || {})) mark(n, ...(words[status] || [status, "status-not"]));
        const li = $(`#plan-steps li[data-step="${ex.current}"]`);
        if (li) li.setAttribute("aria-current", "step");
        $("#exec-state").textContent = `Step ${ex.current} of ${ex.steps.length}: running`;
        break;
      }
      case "execution_started":
        if (state) state.textContent = event.text;
        break;
      case "step_started":
        $$("#plan-steps li").forEach((li) => li.removeAttribute("aria-current"));
        { const li = $(`#plan-steps li[data-step="${event.step}"]`); if (li) li.setAttribute("aria-current", "step"); }
        mark(event.step, "running…", "");
        if (state) state.textContent = `Step ${event.step} of ${$$("#plan-steps li").length}: running`;
        break;
      case "step_done": mark(event.step, "done", "status-done"); break;
      case "step_verified": mark(event.step, event.data.ok === false ? "✗ not as expected" : "✓ verified", event.data.ok === false ? "status-not" : "status-verified"); break;
      case "step_failed": mark(event.step, `✗ ${event.text}`, "status-failed"); break;
      case "replanned":
        $("#execution").append(el("p", { class: "small replan" }, `Replanned: ${event.text}`));
        if (event.data.steps) renderPlan({ ...problem.plan, steps: event.data.steps.map((s) => ({ pddl: s, text: s })) });
        break;
      case "execution_done":
      case "stopped":
        $$("#plan-steps li").forEach((li) => li.removeAttribute("aria-current"));
        if (state) state.textContent = event.text;
        if (event.kind === "execution_done") quiet(check());
        break;
      default:
    }
  }
  live.handlers.push(onEvent);

  async function check() {
    const out = await api("POST", `/api/problems/${id}/check`);
    drawMap(out.world);
    $("#execution").append(el("div", { id: "check" },
      el("p", { class: out.reached ? "goal-ok" : "goal-bad", id: "goal-result" }, out.reached ? "✓ The goal is reached: Baxter sees" : "✗ The goal is not reached: Baxter sees"),
      el("ul", {}, out.goals.map((g) => el("li", { class: g.reached ? "goal-ok" : "goal-bad" }, `${g.reached ? "✓" : "✗"} ${g.text}`))),
      el("button", { type: "button", class: "secondary", onclick: (e) => act(e.target, async () => { $("#check").remove(); await check(); }) }, "Detect again")));
  }

  await sceneControls();
  $("#detect").addEventListener("click", (e) => act(e.target, async () => {
    problem = await api("POST", `/api/problems/${id}/detect`);
    render();
  }));
  $("#plan").addEventListener("click", async (e) => {
    try {
      await act(e.target, async () => {
        $("#execution").replaceChildren();
        $("#plan-out").replaceChildren(el("p", { class: "small" }, "Baxter is planning…"));
        problem = await api("POST", `/api/problems/${id}/plan`);
        renderPlan(problem.plan);
      });
    } catch (error) {
      if (error.data && error.data.problem) { problem = error.data.problem; renderPlan(problem.plan, error.data); }
    }
  });
  render();
  if (live.snapshot) onEvent({ kind: "snapshot", snapshot: live.snapshot });
}

// ------------------------------------------------------------------ Review

async function reviewPage() {
  const problems = await api("GET", `/api/domains/${domainId}/problems`);
  const select = $("#review-problem");
  const wanted = new URLSearchParams(location.search).get("problem_id");
  options(select, problems.map((p) => [String(p.id), p.name]), wanted || String((problems.at(-1) || {}).id));
  async function load() {
    const q = select.value ? `?problem_id=${select.value}` : "";
    const review = await api("GET", `/api/domains/${domainId}/review${q}`);
    $("#hints").replaceChildren(...(review.hints.length ? review.hints.map((h) => el("li", { class: "hint-row" },
      h.message, " ", h.link ? el("a", { href: h.link }, h.action ? `Change ${h.action}` : "Change it") : ""))
      : [el("li", {}, problems.length ? "No problems found: the planner can work with this domain." : "Create a problem to check the domain against.")]));
    $("#summary").replaceChildren(...(review.actions.length ? review.actions.map((a) => el("div", {},
      el("h3", {}, el("a", { href: `/actions/${a.id}` }, a.signature)), ...a.text.map((t) => el("p", {}, t))))
      : [el("p", { class: "empty" }, "No actions yet: teach one in Actions → New action.")]));
  }
  select.addEventListener("change", () => act(null, load));
  await load();
}

// ------------------------------------------------------------------ start

const PAGES = { home: homePage, actions: actionsPage, action: actionPage, new_action: newActionPage, problems: problemsPage, problem: problemPage, review: reviewPage };
connect();
(PAGES[page] || (async () => {}))().then(() => { body.dataset.ready = "1"; }).catch((error) => say(error.message));
