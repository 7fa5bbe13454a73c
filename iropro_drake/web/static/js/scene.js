// The scene controls on the perception panels: choose and load a scene, detect the table.

import { $, act, api, listWords, options, Robot } from "./util.js";
import { drawMap } from "./map.js";
import { live } from "./live.js";

export async function sceneControls(onWorld) {
  const select = $("#scene");
  if (!select) return;
  const scenes = await api("GET", "/api/scenes");
  const snap = live.snapshot || (await api("GET", "/api/snapshot"));
  const current = (snap.scene || "").replace(/^.*\//, "").replace(/\.yaml$/, "");
  options(select, scenes.map((s) => [s, s]), current);
  $("#reset-scene").addEventListener("click", (e) => act(e.target, async () => {
    const world = await api("POST", "/api/scene/reset", { scene: select.value });
    drawMap(world);
    seenLine(seenWords(world));
    if (onWorld) await onWorld(world, "reset");
  }));
}

// What a detection found, in one line next to the Detect button.
export function seenLine(text) {
  const line = $("#detect-result");
  if (line) line.textContent = text;
}

export function seenWords(world) {
  const blocks = world.landmarks.filter((l) => l.type !== "position").map((l) => l.name.toUpperCase());
  const places = world.landmarks.length - blocks.length;
  const what = blocks.length ? listWords(blocks) : "no blocks";
  return `${Robot} sees ${what} (and ${places} marked position${places === 1 ? "" : "s"}).`;
}

// Detect with feedback: the button says what it does while the camera looks.
export function onDetect(run) {
  const button = $("#detect");
  button.addEventListener("click", (e) => act(e.target, async () => {
    const label = button.textContent;
    button.textContent = "Detecting…";
    seenLine("");
    try {
      const world = await run();
      seenLine(seenWords(world));
    } finally {
      button.textContent = label;
    }
  }));
}
