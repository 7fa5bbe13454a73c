// The table seen from above: one label per stack, leader lines where labels crowd.
// Colours come with each landmark from the server (the models' colours: the 3D view's).

import { $, el, Robot } from "./util.js";

const SVG = "http://www.w3.org/2000/svg";
const S = 400, X0 = 1.0, Y0 = 0.5; // metres shown: x 0.4..1.0, y -0.5..0.5
const sx = (y) => (Y0 - y) * S, sy = (x) => (X0 - x) * S;
const LINE = 14;
let shown = null; // what the map draws now: { world, note }

export const xyzOf = (lm) => lm.xyz || lm.pose.xyz;
const blockWords = (lm) => lm.name.toUpperCase();

export function drawMap(world, note = "") {
  if (!world || !world.landmarks) return;
  shown = { world, note };
  const map = $("#map");
  if (!map) return;
  const root = document.createElementNS(SVG, "svg");
  root.setAttribute("viewBox", `0 0 ${S} ${0.6 * S}`);
  root.setAttribute("role", "img");
  const stacks = stacksOf(world.landmarks);
  root.setAttribute("aria-label", "Top view of the table: " + stacks.map((s) => s.label).join(", "));
  const add = svgAdder(root);
  add("text", { x: S / 2, y: 0.6 * S - 6, "text-anchor": "middle", "font-size": 11, fill: "#555" }, `${Robot} ↓`);
  const sorted = [...world.landmarks].sort((a, b) => xyzOf(a)[2] - xyzOf(b)[2]);
  for (const lm of sorted) drawBox(add, lm);
  const parts = [root, legend(world.landmarks)];
  if (note) parts.push(el("p", { class: "small map-note", id: "map-note" }, note));
  map.replaceChildren(...parts);
  placeLabels(add, stacks);
}

export function mapShown() { return shown; }

// Show a landmark somewhere else (a block the gripper carries), with a note why.
export function moveOnMap(name, xyz, note) {
  if (!shown) return;
  const landmarks = shown.world.landmarks.map((l) => (l.name === name ? { ...l, xyz } : l));
  drawMap({ ...shown.world, landmarks }, note);
}

function svgAdder(root) {
  return (tag, attrs, text) => {
    const n = document.createElementNS(SVG, tag);
    for (const [k, v] of Object.entries(attrs)) n.setAttribute(k, v);
    if (text) n.textContent = text;
    root.append(n);
    return n;
  };
}

function drawBox(add, lm) {
  const [x, y] = xyzOf(lm);
  const w = Math.max(lm.dims[1], 0.02) * S, h = Math.max(lm.dims[0], 0.02) * S;
  const isPos = lm.type === "position";
  add("rect", {
    x: sx(y) - w / 2, y: sy(x) - h / 2, width: w, height: h, rx: 2,
    fill: isPos ? "none" : lm.colour, "fill-opacity": 0.75, "data-name": lm.name,
    stroke: lm.colour, "stroke-width": isPos ? 2 : 1, "stroke-dasharray": isPos ? "4 2" : "",
  });
}

// Positions (each alone) and stacks of blocks (those one above the other, bottom first).
export function stacksOf(landmarks) {
  const stacks = [];
  for (const lm of landmarks) {
    const [x, y] = xyzOf(lm);
    const near = lm.type !== "position" && stacks.find((s) => !s.position && Math.hypot(s.x - x, s.y - y) < 0.03);
    if (near) near.items.push(lm);
    else stacks.push({ x, y, items: [lm], position: lm.type === "position" });
  }
  for (const s of stacks) {
    s.items.sort((a, b) => xyzOf(a)[2] - xyzOf(b)[2]);
    const top = s.items.at(-1);
    s.half = Math.max(...s.items.map((l) => Math.max(l.dims[0], 0.02) * S / 2));
    s.label = s.position ? top.label.replace("position ", "")
      : [...s.items].reverse().map(blockWords).join(" on ");
    s.name = top.name;
  }
  return stacks;
}

const overlaps = (a, b) => a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
const PAD = 2;

function boxOf(node) {
  const b = node.getBBox();
  return { x0: b.x - PAD, x1: b.x + b.width + PAD, y0: b.y - PAD, y1: b.y + b.height + PAD };
}

// A label's text: a block stack reads top first, one line per block ("ROOF2", "on BASE1").
function labelText(add, s) {
  const lines = s.position ? [s.label] : [...s.items].reverse().map((l, i) => (i ? "on " : "") + blockWords(l));
  const text = add("text", { "text-anchor": "middle", "font-size": 12, fill: "#111", "font-weight": s.position ? 400 : 700, "data-stack": s.name });
  text.setAttribute("aria-label", s.label);
  lines.forEach((line, i) => {
    const span = document.createElementNS(SVG, "tspan");
    span.setAttribute("dy", i ? LINE - 1 : 0);
    span.textContent = line;
    text.append(span);
  });
  return { text, lines: lines.length };
}

// Where a label may go around its stack, nearest first: above, right, left, below, then
// further out (with a line back to the stack).
function candidates(s, cx, cy, height) {
  if (s.position) return [[cx, cy + s.half + 12], [cx + s.half + 10, cy + 4], [cx - s.half - 10, cy + 4]];
  const above = cy - s.half - 4 - (height - LINE);
  const out = [[cx, above], [cx + s.half + 40, cy], [cx - s.half - 40, cy], [cx, cy + s.half + 26]];
  for (let i = 1; i <= 6; i++) out.push([cx + (i % 2 ? 24 : -24) * Math.ceil(i / 2), above - i * LINE]);
  return out;
}

function moveText(t, x, y, inside = true) {
  t.setAttribute("x", x);
  t.setAttribute("y", y);
  for (const span of t.children) span.setAttribute("x", x);
  if (!inside) return;
  const b = boxOf(t); // keep the label inside the map
  const dx = b.x0 < 0 ? -b.x0 : b.x1 > S ? S - b.x1 : 0;
  if (dx) moveText(t, x + dx, y, false);
}

// Each label where it is clear of the other labels and boxes; a label put away from its
// stack gets a leader line to it. Labels are measured as drawn (the SVG is in the page).
function placeLabels(add, stacks) {
  const taken = stacks.map((s) => ({ s, x0: sx(s.y) - s.half, x1: sx(s.y) + s.half, y0: sy(s.x) - s.half, y1: sy(s.x) + s.half }));
  const order = [...stacks.filter((s) => s.position), ...stacks.filter((s) => !s.position)];
  for (const s of order) {
    const cx = sx(s.y), cy = sy(s.x);
    const { text, lines } = labelText(add, s);
    const others = taken.filter((b) => !b.s || (b.s !== s && Math.hypot(sx(b.s.y) - cx, sy(b.s.x) - cy) > 4));
    const spots = candidates(s, cx, cy, lines * LINE);
    let chosen = 0;
    for (; chosen < spots.length; chosen++) {
      moveText(text, ...spots[chosen]);
      const box = boxOf(text);
      if (!others.some((b) => overlaps(b, box))) break;
    }
    if (chosen === spots.length) moveText(text, ...spots[(chosen = spots.length - 1)]);
    const box = boxOf(text);
    taken.push({ s: null, ...box });
    if (chosen > 0 && !s.position) {
      const x = Math.min(Math.max(cx, box.x0), box.x1); // the label's point nearest the stack
      const y = Math.min(Math.max(cy, box.y0), box.y1);
      add("line", { x1: x, y1: y, x2: cx, y2: cy, stroke: "#333", "stroke-width": 1, class: "leader" });
    }
  }
}

function legend(landmarks) {
  const types = [...new Set(landmarks.map((l) => l.type))];
  const colour = (t) => landmarks.find((l) => l.type === t).colour;
  return el("ul", { class: "legend", "aria-label": "Legend" },
    types.map((t) => el("li", { "data-type": t }, el("span", { class: "swatch", style: `background:${colour(t)}` }),
      t === "position" ? "POSITION (dashed square)" : t.toUpperCase())));
}

// What is on the table, as a list: each block with the facts about it, then the positions.
export function landmarkList(list, world) {
  const holds = (name) => (world.atoms || []).filter((a) => a.pddl.startsWith(`(on ${name} `)).map((a) => a.text);
  list.replaceChildren(...world.landmarks.filter((l) => l.type !== "position").map((lm) =>
    el("li", {}, el("span", { class: "swatch", style: `background:${lm.colour}` }),
      el("strong", {}, lm.label), holds(lm.name).length ? ` — ${holds(lm.name).join("; ")}` : "")),
  ...world.landmarks.filter((l) => l.type === "position").map((lm) => el("li", {}, lm.label)));
}
