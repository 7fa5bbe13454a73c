// One problem: 1 the initial state (detected, rows editable), 2 the goal rows, 3 the plan,
// its execution step by step and what the robot sees afterwards.

import { $, $$, act, api, el, options, quiet, ROBOT, Robot, sentence } from "./util.js";
import { drawMap } from "./map.js";
import { live } from "./live.js";
import { onDetect, sceneControls } from "./scene.js";

const P = { id: 0, domainId: 0, vocab: null, problem: null };
const STATUS_WORDS = { running: ["running…", ""], done: ["done", "status-done"], verified: ["✓ verified", "status-verified"], failed: ["✗ failed", "status-failed"] };
const patch = (data, e) => act(e && e.submitter, async () => { P.problem = await api("PATCH", `/api/problems/${P.id}`, data); render(); });
const reviewLink = (text) => el("a", { href: `/domains/${P.domainId}/review?problem_id=${P.id}` }, text);

function atomForm(form, objects, label, onAdd, allowNot) {
  const pred = el("select", { "aria-label": `${label}: what` });
  options(pred, P.vocab.predicates.map((p) => [p.name, p.name]), "on");
  const args = el("span", { class: "row" });
  const neg = el("input", { type: "checkbox" });
  const redraw = () => {
    const p = P.vocab.predicates.find((x) => x.name === pred.value);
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

function rows(list, items, empty, removeLabel, remove) {
  list.replaceChildren(...(items.length ? items.map((a) => el("li", {},
    el("span", { class: "text" }, a.text),
    el("button", { type: "button", class: "danger", "aria-label": `${removeLabel}: ${a.text}`, onclick: (e) => remove(a, e) }, "Remove")))
    : [el("li", { class: "empty" }, empty)]));
}

// The initial state is what was detected; once the robot has seen the table change, say so.
function staleNote() {
  const seen = live.snapshot && live.snapshot.world;
  const world = P.problem.world;
  const key = (w) => JSON.stringify((w.atoms || []).map((a) => a.pddl).sort());
  const stale = Boolean(seen && world.landmarks.length && seen.landmarks && key(seen) !== key(world));
  $("#init-stale").hidden = !stale;
}

function render() {
  const { world, goals } = P.problem;
  // the map shows what the robot saw last (the live snapshot's); this problem's rows may be older
  if (world.landmarks.length && !(live.snapshot && live.snapshot.world)) drawMap(world);
  const atoms = world.atoms.map((a) => a.pddl);
  const removeFact = (a, e) => patch({ atoms: atoms.filter((x) => x !== a.pddl) }, { submitter: e.target });
  // Where each thing stands first; the many facts the robot derives from it folded away.
  const where = world.atoms.filter((a) => a.pddl.startsWith("(on "));
  const derived = world.atoms.filter((a) => !a.pddl.startsWith("(on "));
  rows($("#init"), where, "Press Detect to read the table.", "Remove fact", removeFact);
  if (derived.length) {
    const more = el("ul", { class: "rows" });
    rows(more, derived, "", "Remove fact", removeFact);
    $("#init").append(el("li", { class: "more" }, el("details", { id: "init-more" },
      el("summary", {}, `${derived.length} more facts ${ROBOT} works out from this (what is clear, flat, can be stacked, can be gripped)`), more)));
  }
  const objects = world.landmarks.map((l) => ({ name: l.name, label: l.label }));
  atomForm($("#add-atom"), objects, "Add fact", (atom, e) => patch({ atoms: [...atoms, atom] }, e), false);
  const pddl = goals.map((g) => g.pddl);
  rows($("#goals"), goals, "No goal yet: say what the table should look like.", "Remove goal",
    (g, e) => patch({ goals: pddl.filter((x) => x !== g.pddl) }, { submitter: e.target }));
  atomForm($("#add-goal"), objects, "Add goal", (atom, e) => patch({ goals: [...pddl, atom] }, e), true);
  renderPlan(P.problem.plan);
  staleNote();
}

const hintList = (hints) => el("ul", { class: "hints" }, hints.map((h) => el("li", {}, h.message, " ", h.link ? el("a", { href: h.link }, "Change it") : "")));

function renderPlan(plan) {
  const out = $("#plan-out");
  if (!plan) { out.replaceChildren(); return; }
  if (!plan.ok) {
    const reason = plan.reason || "the goal cannot be reached";
    const others = plan.hints.filter((h) => h.message !== reason && !reason.includes(h.message));
    out.replaceChildren(el("p", { class: "goal-bad", id: "no-plan" }, `${Robot} found no plan: ${reason}`),
      others.length ? hintList(others) : "", el("p", {}, reviewLink("Review the domain")));
    return;
  }
  const list = el("ol", { id: "plan-steps" }, plan.steps.map((s, i) => el("li", { "data-step": i + 1 }, s.text, " ", el("span", { class: "small status", "data-status": i + 1 }))));
  const execute = el("button", { type: "button", id: "execute", onclick: (e) => act(e.target, async () => {
    $("#execution").replaceChildren(el("p", { id: "exec-state" }, "Starting…"));
    await api("POST", `/api/plans/${plan.id}/execute`);
  }) }, "▶ Execute");
  const warnings = plan.hints.length ? el("div", { id: "plan-hints" }, el("p", { class: "goal-bad" }, "This plan may be wrong:"), hintList(plan.hints)) : "";
  out.replaceChildren(el("p", {}, plan.steps.length ? `${Robot} found this plan:` : "The goal holds already: nothing to do."), list, warnings,
    el("p", { class: "small", id: "plan-time" }, `Planning took ${plan.seconds.toFixed(2)} s.`), plan.steps.length ? execute : "",
    el("p", { class: "small" }, reviewLink("Not what you wanted? Review the domain")));
}

function mark(n, text, cls) {
  const s = $(`[data-status="${n}"]`);
  if (s) { s.textContent = text; s.className = `small status ${cls}`; }
}

function current(step) {
  $$("#plan-steps li").forEach((li) => li.removeAttribute("aria-current"));
  const li = $(`#plan-steps li[data-step="${step}"]`);
  if (li) li.setAttribute("aria-current", "step");
}

// A page (re)connecting while a plan executes: show where it is.
function resume(ex) {
  if (!ex || !ex.running || !$("#plan-steps")) return;
  if (!$("#exec-state")) $("#execution").replaceChildren(el("p", { id: "exec-state" }, ex.text || ""));
  for (const [n, status] of Object.entries(ex.status || {})) mark(n, ...(STATUS_WORDS[status] || [status, "status-not"]));
  current(ex.current);
  $("#exec-state").textContent = `Step ${ex.current} of ${ex.steps.length}: running`;
}

// What happened on the way, in the order it happened, above the line that says where the
// execution stands now (that line is rewritten in place; the log grows above it).
function logLine(text) {
  const line = el("p", { class: "small replan" }, sentence(text));
  const state = $("#exec-state");
  if (state) state.before(line);
  else $("#execution").append(line);
}

function onEvent(event) {
  const state = $("#exec-state");
  switch (event.kind) {
    case "snapshot": resume(event.snapshot.execution); staleNote(); break;
    case "seen": staleNote(); break;
    case "execution_started": if (state) state.textContent = sentence(event.text); break;
    case "step_started":
      current(event.step);
      mark(event.step, "running…", "");
      if (state) state.textContent = `Step ${event.step} of ${$$("#plan-steps li").length}: running`;
      break;
    case "step_done": mark(event.step, "done", "status-done"); break;
    case "step_verified": mark(event.step, event.data.ok === false ? "✗ not as expected" : "✓ verified", event.data.ok === false ? "status-not" : "status-verified"); break;
    // the reason is said once, on the line that ends the execution (the same event's)
    case "step_failed": mark(event.step, "✗ failed", "status-failed"); break;
    case "grasp_missed": mark(event.step, "✗ held nothing", "status-not"); // and say why:
    case "collateral": logLine(event.text); break;
    case "replanned":
      logLine(event.text);
      if (event.data.steps) renderPlan({ ...P.problem.plan, steps: event.data.steps.map((s, i) => ({ pddl: s, text: event.data.step_texts[i] })) });
      break;
    case "execution_done":
    case "stopped":
      current(null);
      if (state) state.textContent = sentence(event.text);
      if (event.kind === "execution_done") quiet(check());
      break;
    default:
  }
}

async function detect() {
  P.problem = await api("POST", `/api/problems/${P.id}/detect`);
  render();
  return P.problem.world;
}

async function check() {
  const out = await api("POST", `/api/problems/${P.id}/check`);
  drawMap(out.world);
  const again = el("button", { type: "button", class: "secondary", id: "detect-again", onclick: (e) => act(e.target, async () => {
    $("#check").remove();
    await detect(); // what the robot sees now is the new initial state
    await check();
  }) }, "Detect again");
  $("#execution").append(el("div", { id: "check" },
    el("p", { class: out.reached ? "goal-ok" : "goal-bad", id: "goal-result" }, out.reached ? `✓ The goal is reached: ${ROBOT} sees` : `✗ The goal is not reached: ${ROBOT} sees`),
    el("ul", {}, out.goals.map((g) => el("li", { class: g.reached ? "goal-ok" : "goal-bad" }, `${g.reached ? "✓" : "✗"} ${g.text}`))),
    again));
}

function planButton() {
  $("#plan").addEventListener("click", (e) => act(e.target, async () => {
    $("#execution").replaceChildren();
    $("#plan-out").replaceChildren(el("p", { class: "small" }, `${Robot} is planning…`));
    P.problem = await api("POST", `/api/problems/${P.id}/plan`);
    renderPlan(P.problem.plan);
  }));
}

export default async function problemPage() {
  P.id = Number(document.body.dataset.problemId);
  P.domainId = Number(document.body.dataset.domainId);
  P.vocab = await api("GET", `/api/domains/${P.domainId}/vocabulary`);
  P.problem = await api("GET", `/api/problems/${P.id}`);
  // awaited: Detect waits until this problem is reloaded (a late reload once put the old
  // plan and its message back over a newer detection)
  await sceneControls(async () => {
    $("#execution").replaceChildren();
    P.problem = await api("GET", `/api/problems/${P.id}`);
    render();
  });
  onDetect(detect);
  planButton();
  live.handlers.push(onEvent);
  render();
  if (live.snapshot) onEvent({ kind: "snapshot", snapshot: live.snapshot });
}
