// Small page helpers shared by the "show more" modules (refine.js: Show it again;
// goal.js: Show the goal): an element builder, the message line, a guarded click.

export const $ = (sel) => document.querySelector(sel);

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v === true ? "" : v);
  }
  node.append(...children.flat().filter((c) => c !== null && c !== undefined));
  return node;
}

export function say(text, kind = "error") {
  const box = $("#message");
  box.textContent = text;
  box.className = kind === "info" ? "info" : "";
  box.hidden = !text;
}

// Run fn with the button disabled; a failure's words go to the message line.
export async function run(button, fn) {
  button.disabled = true;
  try { say(""); await fn(); } catch (error) { say(error.message); } finally { button.disabled = false; }
}
