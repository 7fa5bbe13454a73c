// Show the goal: on a problem's page, the user sets the blocks as they should end (by
// hand, not by the robot: pick a block, then where to put it, in the lists or on the
// top-view map), presses "Use this as the goal"; the proposed goal rows (the "on"
// relations that changed, or all) become the problem's goal, editable as typed ones, and
// the table goes back to the start.

import { $, act, api, el, quiet, say } from "./util.js";

// A click's failure is on the message line already (act says it).
const run = (button, fn) => quiet(act(button, fn));

const body = document.body;
const problemId = Number(body.dataset.problemId);
const url = (what) => `/api/problems/${problemId}/show_goal/${what}`;
const NOTE_KEY = `iropro-shown-goal-${problemId}`;

function choices(select, landmarks, selected) {
  select.replaceChildren(...landmarks.map((l) => el("option", { value: l.name, selected: l.name === selected }, l.label)));
}

function showing(box, world) {
  const blocks = world.landmarks.filter((l) => l.type !== "position");
  const block = el("select", { id: "goal-block", "aria-label": "Block to put" });
  const onto = el("select", { id: "goal-onto", "aria-label": "Put it on" });
  const redraw = (w) => {
    const kept = [block.value, onto.value];
    choices(block, w.landmarks.filter((l) => l.type !== "position"), kept[0] || (blocks[0] || {}).name);
    choices(onto, w.landmarks.filter((l) => l.name !== block.value), kept[1]);
  };
  block.addEventListener("change", () => redraw(world));
  const all = el("input", { type: "checkbox", id: "goal-all" });
  const put = el("button", { type: "button", id: "goal-put", onclick: (e) => run(e.target, async () => {
    world = await api("POST", url("put"), { block: block.value, on: onto.value });
    redraw(world);
    say(`${block.selectedOptions[0].textContent} is now on ${onto.selectedOptions[0].textContent}.`, "info");
  }) }, "Put it there");
  const use = el("button", { type: "button", id: "goal-use", onclick: (e) => run(e.target, async () => {
    const shown = await api("POST", url("use"), { all_on: all.checked });
    sessionStorage.setItem(NOTE_KEY, shown.goals.map((g) => g.text).join("; "));
    location.reload();
  }) }, "Use this as the goal");
  const cancel = el("button", { type: "button", class: "secondary", id: "goal-cancel", onclick: (e) => run(e.target, async () => {
    await api("POST", url("cancel"));
    idle(box);
  }) }, "Cancel");
  // A click on the map picks the block, then the next click where it goes.
  let picked = false;
  $("#map").onclick = (e) => {
    const hit = e.target.closest("[data-name]");  // a block's or a position's box
    const named = hit && world.landmarks.find((l) => l.name === hit.getAttribute("data-name"));
    if (!named) return;
    if (!picked && named.type !== "position") {
      block.value = named.name;
      redraw(world);
      picked = true;
    } else {
      onto.value = named.name;
      picked = false;
    }
  };
  redraw(world);
  box.replaceChildren(
    el("p", { class: "small" }, "Set the blocks as they should end: choose a block and where to put it (or click them on the map), then use it as the goal. The table goes back to the start afterwards."),
    el("div", { class: "row" }, block, el("span", {}, " on "), onto, put),
    el("div", { class: "row" }, el("label", {}, all, " every \u201con\u201d relation, not only what changed"), use, cancel));
}

function idle(box) {
  $("#map").onclick = null;
  const start = el("button", { type: "button", id: "show-goal-start", onclick: (e) => run(e.target, async () => {
    showing(box, await api("POST", url("start")));
  }) }, "Show the goal");
  box.replaceChildren(el("div", { class: "row" }, start, el("span", { class: "small" }, "…instead of typing it: set the table as it should end.")));
}

if (body.dataset.page === "problem") {
  const box = $("#show-goal");
  idle(box);
  const note = sessionStorage.getItem(NOTE_KEY);
  if (note) {
    sessionStorage.removeItem(NOTE_KEY);
    box.prepend(el("p", { id: "goal-proposed", class: "small", role: "status" }, `Goal rows from what you showed: ${note}. The table is back at the start; edit the rows below if need be, then plan.`));
  }
}
