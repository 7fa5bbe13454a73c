// The table seen from above: one label per stack, leader lines where labels crowd.
// Colours come with each landmark from the server (the models' colours: the 3D view's).

import { $, el } from "./util.js";

const SVG = "http://www.w3.org/2000/svg";
const S = 400, X0 = 1.0, Y0 = 0.5; // metres shown: x 0.4..1.0, y -0.5..0.5
const sx = (y) => (Y0 - y) * S, sy = (x) => (X0 - x) * S;
const LINE = 14, CHAR_W = 7.4;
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
  add("text", { x: S / 2, y: 0.6 * S - 6, "text-anchor": "middle", "font-size": 11, fill: "#555" }, "Baxter ↓");
  const sorted = [...world.landmarks].sort((a, b) => xyzOf(a)[2] - xyzOf(b)[2]);
  for (const lm of sorted) drawBox(add, lm);
  placeLabels(add, stacks);
  const parts = [root, legend(world.landmarks)];
  if (note) parts.push(el("p", { class: "small map-note", id: "map-note" }, note));
  map.replaceChildren(...parts);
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

function boxAt(cx, baseline, text) {
  const w = text.length * CHAR_W;
  const x = Math.min(Math.max(cx, w / 2 + 2), S - w / 2 - 2);
  return { x, baseline, x0: x - w / 2, x1: x + w / 2, y0: baseline - 11, y1: baseline + 3 };
}

// Each label where it is clear of the others: above (blocks) or below (positions) its
// stack first, then further out; a label moved off its stack gets a line to it.
function placeLabels(add, stacks) {
  const placed = [];
  const order = [...stacks.filter((s) => s.position), ...stacks.filter((s) => !s.position)];
  for (const s of order) {
    const cx = sx(s.y), cy = sy(s.x);
    const dir = s.position ? 1 : -1;
    const first = s.position ? cy + s.half + 12 : cy - s.half - 4;
    let box = boxAt(cx, first, s.label);
    for (let i = 1; i <= 8 && placed.some((p) => overlaps(p, box)); i++) {
      box = boxAt(cx + (i % 2 ? 1 : -1) * Math.ceil(i / 2) * 10, first + dir * i * LINE, s.label);
    }
    placed.push(box);
    if (box.baseline !== first) {
      add("line", { x1: box.x, y1: dir < 0 ? box.y1 : box.y0, x2: cx, y2: cy, stroke: "#333", "stroke-width": 1, class: "leader" });
    }
    add("text", {
      x: box.x, y: box.baseline, "text-anchor": "middle", "font-size": 12, fill: "#111",
      "font-weight": s.position ? 400 : 700, "data-stack": s.name,
    }, s.label);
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
