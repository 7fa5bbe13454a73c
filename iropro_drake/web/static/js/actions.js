// The actions of a domain: each with edit, copy and delete.

import { $, act, api, el } from "./util.js";

function actionRow(a, actions, load) {
  return el("li", {},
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
    } }, "Delete"));
}

export default async function actionsPage() {
  const domainId = Number(document.body.dataset.domainId);
  async function load() {
    const actions = await api("GET", `/api/domains/${domainId}/actions`);
    $("#no-actions").hidden = actions.length > 0;
    $("#actions").replaceChildren(...actions.map((a) => actionRow(a, actions, load)));
  }
  await load();
}
