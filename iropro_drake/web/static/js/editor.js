// The action editor (its own page and step 3 of a new action): name, undo/redo, the
// parameters' types, conditions and effects, the taught motion, Try it.

import { $, $$, act, api, el, options, Robot, say } from "./util.js";

function nameForm(action, edit, box) {
  const form = el("form", { class: "row", "aria-label": "Name" },
    el("label", { for: "rename" }, "Name"),
    el("input", { id: "rename", value: action.name, pattern: "[a-z][a-z0-9_\\-]*", maxlength: 64, required: true }),
    el("button", { type: "submit", class: "secondary" }, "Rename"),
    el("span", { class: "sig", id: "signature" }, action.signature));
  form.addEventListener("submit", (e) => { e.preventDefault(); edit({ op: "rename", name: $("#rename", box).value })(e); });
  return form;
}

function historyRow(box, action) {
  const step = (id, url, disabled, text) => el("button", { type: "button", id, disabled, onclick: (e) => act(e.target, async () => {
    await renderEditor(box, await api("POST", url));
  }) }, text);
  const last = action.history.find((h) => h.version === action.version);
  return el("div", { class: "row" },
    step("undo", `/api/actions/${action.id}/undo`, action.version <= 1, "↶ Undo"),
    step("redo", `/api/actions/${action.id}/redo`, action.version >= action.versions, "↷ Redo"),
    el("span", { class: "small", id: "version" }, `version ${action.version} of ${action.versions}${last && last.note ? ` — ${last.note}` : ""}`));
}

function paramRows(action, vocab, typeLabel, edit) {
  return action.parameters.map((p) => {
    const select = el("select", { id: `type-${p.name.slice(1)}`, "aria-label": `Type of ${p.name.slice(1)}` });
    options(select, vocab.types.map((t) => [t.name, `${t.label}${t.parent !== "ANYTHING" ? ` (a kind of ${t.parent})` : ""}`]), p.type);
    select.addEventListener("change", () => edit({ op: "set_type", parameter: p.name, type: select.value })());
    return el("li", {}, el("label", { class: "text", for: select.id }, el("strong", {}, p.name.slice(1)), ` is a ${typeLabel[p.type] || p.label}`), select);
  });
}

function condRow(c, kind, edit) {
  const remove = kind === "pre" ? edit({ op: "remove_precondition", literal: c.pddl })
    : edit({ op: "remove_effect", literal: c.pddl.replace(/^\(not (.*)\)$/, "$1"), positive: c.positive });
  return el("li", {},
    el("span", { class: c.positive ? "text" : "text neg-row" }, c.text),
    el("code", { class: "small" }, c.pddl),
    kind === "pre" ? el("button", { type: "button", class: "secondary", "aria-label": `Negate: ${c.text}`, onclick: edit({ op: "negate_precondition", literal: c.pddl }) }, "Negate") : null,
    el("button", { type: "button", class: "danger", "aria-label": `Remove: ${c.text}`, onclick: remove }, "Remove"));
}

// A form to add a literal over the action's parameters: predicate, arguments, "not".
function adder(id, label, ctx, onAdd) {
  const { vocab, action, typeLabel } = ctx;
  const params = action.parameters.map((p) => p.name);
  const pred = el("select", { id: `${id}-pred`, "aria-label": `${label}: what` });
  options(pred, vocab.predicates.map((p) => [p.name, p.name]), "on");
  const args = el("span", { class: "row" });
  const neg = el("input", { type: "checkbox", id: `${id}-neg` });
  const words = (n) => `${typeLabel[action.parameters.find((q) => q.name === n).type]} (${n.slice(1)})`;
  const redraw = () => {
    const p = vocab.predicates.find((x) => x.name === pred.value);
    args.replaceChildren(...Array.from({ length: p.arity }, (_, i) => {
      const s = el("select", { "aria-label": `${label}: argument ${i + 1}`, "data-arg": i });
      options(s, params.map((n) => [n, words(n)]), params[i] || params[0]);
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
}

function motionRows(box, action) {
  const programEdit = (e, data) => act(e.target, async () => renderEditor(box, await api("POST", `/api/actions/${action.id}/program`, data)));
  return action.steps.map((s, i) => {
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
}

function tryButton(action) {
  return el("button", { type: "button", id: "try-it", disabled: !action.executable, onclick: (e) => act(e.target, async () => {
    const out = await api("POST", `/api/actions/${action.id}/try`, {});
    say(out.ok ? `${Robot} did it.` : `It did not work: ${out.reason}`, out.ok ? "info" : "error");
  }) }, "▶ Try it");
}

export async function renderEditor(box, action) {
  const vocab = await api("GET", `/api/domains/${action.domain_id}/vocabulary`);
  const edit = (data) => async (e) => act(e && e.target, async () => {
    const next = await api("POST", `/api/actions/${action.id}/edits`, data);
    await renderEditor(box, next);
    say("Saved.", "info");
  });
  const typeLabel = Object.fromEntries(vocab.types.map((t) => [t.name, t.label]));
  const ctx = { vocab, action, typeLabel };
  const c = action.conditions;
  box.replaceChildren(
    nameForm(action, edit, box),
    historyRow(box, action),
    el("h3", { id: "parameters" }, "The things it works on"),
    el("ul", { class: "rows" }, paramRows(action, vocab, typeLabel, edit)),
    el("h3", { id: "conditions" }, `${Robot} can do it when`),
    el("ul", { class: "rows", id: "preconditions", "aria-label": "Conditions before" }, c.preconditions.map((x) => condRow(x, "pre", edit))),
    adder("add-condition", "Add condition", ctx, (atom, positive) => edit({ op: "add_precondition", literal: positive ? atom : `(not ${atom})` })),
    el("h3", {}, "Afterwards"),
    el("ul", { class: "rows", id: "effects", "aria-label": "Effects" }, [...c.add_effects, ...c.del_effects].map((x) => condRow(x, "eff", edit))),
    adder("add-effect", "Add effect", ctx, (atom, positive) => edit({ op: "add_effect", literal: atom, positive })),
    el("h3", {}, `Motion (${action.arm} arm, ${action.gripper})`),
    action.steps.length ? el("ol", { class: "rows", id: "program" }, motionRows(box, action)) : el("p", { class: "small" }, "No taught motion."),
    el("div", { class: "row" }, tryButton(action)));
}

export async function actionPage() {
  const id = Number(document.body.dataset.actionId);
  await renderEditor($("#editor"), await api("GET", `/api/actions/${id}`));
}
