// Home: the domains (create, rename, copy, export, delete) and importing one.

import { $, act, api, el, say } from "./util.js";

function renameButton(d, title, load) {
  return el("button", { type: "button", class: "secondary", "aria-label": `Rename ${d.title}`, onclick: () => {
    const input = el("input", { value: d.title, maxlength: 80, "aria-label": "New title", required: true });
    const form = el("form", { class: "row" }, input, el("button", { type: "submit" }, "Save"),
      el("button", { type: "button", class: "secondary", onclick: load }, "Cancel"));
    form.addEventListener("submit", (e) => { e.preventDefault(); act(e.submitter, async () => { await api("PATCH", `/api/domains/${d.id}`, { title: input.value }); await load(); }); });
    title.replaceChildren(form);
    input.focus();
  } }, "Rename");
}

function domainRow(d, domains, load) {
  const title = el("td", {}, el("a", { href: `/domains/${d.id}/actions` }, d.title));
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
  return el("tr", {}, title, el("td", {}, String(d.action_count)), el("td", { class: "row" }, renameButton(d, title, load), copy, exp, del));
}

async function importPayload(chosen) {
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
  return payload;
}

export default async function homePage() {
  const tbody = $("#domains tbody");
  async function load() {
    const domains = await api("GET", "/api/domains");
    $("#no-domains").hidden = domains.length > 0;
    $("#domains").hidden = domains.length === 0;
    tbody.replaceChildren(...domains.map((d) => domainRow(d, domains, load)));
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
      await api("POST", "/api/domains/import", await importPayload(chosen));
      say("Imported.", "info");
      await load();
    });
  });
  await load();
}
