// Small helpers every page uses: DOM building, the JSON API, the message line, buttons.

export const $ = (sel, root = document) => root.querySelector(sel);
// What the user calls the served robot (its scenario's robot.name, on the body), and
// the same at the start of a sentence.
export const ROBOT = document.body?.dataset.robot || "the robot";
export const Robot = ROBOT.charAt(0).toUpperCase() + ROBOT.slice(1);
export const $$ = (sel, root = document) => [...root.querySelectorAll(sel)];

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (k === "text") node.textContent = v;
    else node.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c);
  return node;
}

export async function api(method, url, data) {
  const options = { method, headers: {} };
  if (data !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(data);
  }
  const response = await fetch(url, options);
  const text = await response.text();
  let json = null;
  try { json = text ? JSON.parse(text) : null; } catch { json = { detail: text }; }
  if (!response.ok) {
    const error = new Error((json && json.detail) || `${response.status} ${response.statusText}`);
    error.status = response.status;
    error.data = json;
    throw error;
  }
  return json;
}

export function say(text, kind = "error") {
  const box = $("#message");
  box.textContent = text;
  box.className = kind === "info" ? "info" : "";
  box.hidden = !text;
}

// Run fn with the button disabled; show a failure's message (the API names the field).
export async function act(button, fn) {
  if (button) button.disabled = true;
  try {
    say("");
    return await fn();
  } catch (error) {
    say(error.message);
    throw error;
  } finally {
    if (button) button.disabled = false;
  }
}

export const quiet = (p) => p.catch(() => undefined);

// A sentence from words that start in lower case ("the claw closed…" → "The claw closed…").
export const sentence = (text) => (text ? text[0].toUpperCase() + text.slice(1) : "");

export function options(select, items, selected) {
  select.replaceChildren(...items.map(([value, label]) =>
    el("option", { value, selected: value === selected }, label)));
}

// "A, B and C"
export function listWords(words) {
  if (words.length < 2) return words.join("");
  return `${words.slice(0, -1).join(", ")} and ${words.at(-1)}`;
}
