// The problems of a domain: create one, open or delete it.

import { $, act, api, el } from "./util.js";

function problemRow(p, load) {
  return el("li", {},
    el("a", { class: "sig", href: `/problems/${p.id}` }, p.name),
    el("span", { class: "small" }, p.goals.length ? `goal: ${p.goals.map((g) => g.text).join("; ")}` : "no goal yet"),
    el("button", { type: "button", class: "danger", "aria-label": `Delete ${p.name}`, onclick: (e) => {
      if (!confirm(`Delete the problem ${p.name}?`)) return;
      act(e.target, async () => { await api("DELETE", `/api/problems/${p.id}`); await load(); });
    } }, "Delete"));
}

export default async function problemsPage() {
  const domainId = Number(document.body.dataset.domainId);
  async function load() {
    const problems = await api("GET", `/api/domains/${domainId}/problems`);
    $("#no-problems").hidden = problems.length > 0;
    $("#problems").replaceChildren(...problems.map((p) => problemRow(p, load)));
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
