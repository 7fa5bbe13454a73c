// Show it again: on an action's page, a second (third, ...) demonstration refines the
// action; what it changed is listed in plain words, with undo (it is one new version)
// and the questions about hand edits it contradicts. Each demonstration's motion can be
// chosen. The demonstration itself runs on the new-action page (?refine=ACTION_ID),
// whose "Finish" this module turns into "compare with the action".

import { $, act, api, el, quiet, ROBOT, Robot, say } from "./util.js";

// A click's failure is on the message line already (act says it).
const run = (button, fn) => quiet(act(button, fn));

const body = document.body;
const STORE_KEY = (id) => `iropro-refinement-${id}`;

// ------------------------------------------------------------------ the action's page
async function actionPage() {
  const id = Number(body.dataset.actionId);
  const box = $("#show-again");
  const action = await api("GET", `/api/actions/${id}`);
  const shown = await api("GET", `/api/actions/${id}/demonstrations`);
  const again = el("a", { class: "button", id: "show-it-again", href: `/domains/${body.dataset.domainId}/actions/new?refine=${id}` }, "Show it again");
  const rows = shown.map((d) => el("li", {},
    el("span", { class: "text" }, `${d.index + 1}. ${d.text}`, d.chosen ? " — the motion it replays" : ""),
    d.chosen || !d.has_motion ? null : el("button", { type: "button", class: "secondary", "aria-label": `Use the motion of demonstration ${d.index + 1}`,
      onclick: (e) => run(e.target, async () => { await api("POST", `/api/actions/${id}/demonstrations/${d.index}/choose`); location.reload(); }) }, "Use this motion")));
  box.replaceChildren(
    el("h3", {}, "Demonstrations"),
    el("p", { class: "small" }, `Show ${action.name} again in another situation (another block, another place) and ${ROBOT} works out what it may now do.`),
    el("ol", { class: "rows", id: "demonstrations", "aria-label": "Demonstrations" }, rows),
    el("div", { class: "row" }, again),
    el("div", { id: "refinement" }));
  const saved = sessionStorage.getItem(STORE_KEY(id));
  if (saved) {
    sessionStorage.removeItem(STORE_KEY(id));
    showRefinement(id, JSON.parse(saved));
  }
}

function showRefinement(id, out) {
  const undo = el("button", { type: "button", id: "undo-refinement", onclick: (e) => run(e.target, async () => {
    await api("POST", `/api/actions/${id}/undo`);
    location.reload();
  }) }, "↶ Undo this demonstration");
  const questions = out.questions.map((q) => el("li", {}, el("span", { class: "text" }, q.text),
    el("button", { type: "button", class: "secondary", onclick: (e) => run(e.target, async () => {
      await api("POST", `/api/actions/${id}/edits`, q.edit);
      location.reload();
    }) }, "Yes, change it")));
  $("#refinement").replaceChildren(
    el("h3", {}, "What the new demonstration changed"),
    el("ul", { class: "rows", id: "changes", "aria-label": "What changed" }, out.changes.map((c) => el("li", {}, c))),
    questions.length ? el("h3", {}, `${Robot} asks`) : null,
    questions.length ? el("ul", { class: "rows", id: "questions", "aria-label": "Questions" }, questions) : null,
    el("div", { class: "row" }, undo));
}

// ------------------------------------------------------------------ the demonstration
async function showAgainPage(id) {
  const action = await api("GET", `/api/actions/${id}`);
  $("#s2").textContent = `2 Show ${action.name} again`;
  for (const radio of document.querySelectorAll("input[name=arm]")) {
    radio.checked = radio.value === action.arm;
    radio.disabled = radio.value !== action.arm;
  }
  const name = $("#action-name");
  name.value = action.name;
  name.readOnly = true;
  $("#finish-demo button[type=submit]").textContent = `Compare with ${action.name}`;
  // Runs before the page's own "Finish" (capture phase): refine instead of a new action.
  document.addEventListener("submit", (e) => {
    if (e.target.id !== "finish-demo") return;
    e.preventDefault();
    e.stopImmediatePropagation();
    run(e.submitter || e.target, async () => {
      try {
        const out = await api("POST", `/api/actions/${id}/refine`);
        sessionStorage.setItem(STORE_KEY(id), JSON.stringify(out));
        location.href = `/actions/${id}`;
      } finally {
        $("#demo-controls").hidden = true;  // the demonstration ended either way
      }
    });
  }, true);
}

const refineId = Number(new URLSearchParams(location.search).get("refine"));
if (body.dataset.page === "action") actionPage().catch((error) => say(error.message));
else if (body.dataset.page === "new_action" && refineId) showAgainPage(refineId).catch((error) => say(error.message));
