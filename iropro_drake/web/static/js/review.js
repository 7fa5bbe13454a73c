// Review: what the planner says about the domain against a problem, and each action in words.

import { $, act, api, el, options } from "./util.js";

function hintRows(review, problems) {
  if (!review.hints.length) {
    return [el("li", {}, problems.length ? "No problems found: the planner can work with this domain." : "Create a problem to check the domain against.")];
  }
  return review.hints.map((h) => el("li", { class: "hint-row" },
    h.message, " ", h.link ? el("a", { href: h.link }, h.action ? `Change ${h.action}` : "Change it") : ""));
}

function summary(review) {
  if (!review.actions.length) return [el("p", { class: "empty" }, "No actions yet: teach one in Actions → New action.")];
  return review.actions.map((a) => el("div", {},
    el("h3", {}, el("a", { href: `/actions/${a.id}` }, a.signature)), ...a.text.map((t) => el("p", {}, t))));
}

export default async function reviewPage() {
  const domainId = Number(document.body.dataset.domainId);
  const problems = await api("GET", `/api/domains/${domainId}/problems`);
  const select = $("#review-problem");
  const wanted = new URLSearchParams(location.search).get("problem_id");
  options(select, problems.map((p) => [String(p.id), p.name]), wanted || String((problems.at(-1) || {}).id));
  async function load() {
    const q = select.value ? `?problem_id=${select.value}` : "";
    const review = await api("GET", `/api/domains/${domainId}/review${q}`);
    $("#hints").replaceChildren(...hintRows(review, problems));
    $("#summary").replaceChildren(...summary(review));
  }
  select.addEventListener("change", () => act(null, load));
  await load();
}
