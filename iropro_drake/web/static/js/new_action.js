// New action: 1 perception, 2 demonstration (jog, move above, relax and drag, save poses,
// grip), 3 the inferred conditions (the editor). The map follows a block the gripper holds.

import { $, $$, act, api, el, options, ROBOT, say, sentence } from "./util.js";
import { drawMap, landmarkList, mapShown, moveOnMap, xyzOf } from "./map.js";
import { onDetect, sceneControls, seenLine } from "./scene.js";
import { renderEditor } from "./editor.js";

const GRIP_WORDS = { on: "Suction on", off: "Suction off", close: "Close the claw", open: "Open the claw" };
const POLL_MS = 400; // how often a relaxed arm's position is read (the server runs meanwhile)
const demo = { seen: [], tool: null, carry: null, poll: null };

function nav(n) {
  $$(".steps-nav li").forEach((li, i) => {
    if (i + 1 === n) li.setAttribute("aria-current", "step");
    else li.removeAttribute("aria-current");
  });
}

function showWorld(world) {
  drawMap(world);
  landmarkList($("#landmarks"), world);
}

function stepRow(s, i, count, edit) {
  let what;
  if (s.kind === "keyframe") {
    const anchor = el("select", { "aria-label": `Pose ${i + 1} is relative to`, "data-anchor": i });
    const names = new Set([s.anchor, "torso", ...demo.seen.map((l) => l.name)]);
    const words = (n) => (n === "torso" ? "the robot" : demo.seen.find((l) => l.name === n)?.label || n);
    options(anchor, [...names].map((n) => [n, words(n)]), s.anchor);
    anchor.addEventListener("change", (e) => edit({ op: "reanchor", index: i, anchor: anchor.value })(e));
    what = el("span", { class: "text" }, `Pose ${i + 1}, relative to ${words(s.anchor)} `, anchor);
  } else {
    what = el("span", { class: "text" }, GRIP_WORDS[s.action] || s.action);
  }
  // what went wrong at this step (a grasp on nothing, a pose inside a block), in words
  const leftOut = s.kind === "gripper" ? " (left out of the action)" : "";
  const mark = s.mark ? el("span", { class: "step-mark", role: "note" }, `⚠ ${sentence(s.mark)}${leftOut}`) : "";
  return el("li", {}, what, mark,
    el("button", { type: "button", class: "secondary", "aria-label": `Move step ${i + 1} up`, disabled: i === 0, onclick: edit({ op: "move", index: i, to: i - 1 }) }, "↑"),
    el("button", { type: "button", class: "secondary", "aria-label": `Move step ${i + 1} down`, disabled: i === count - 1, onclick: edit({ op: "move", index: i, to: i + 1 }) }, "↓"),
    el("button", { type: "button", class: "danger", "aria-label": `Delete step ${i + 1}`, onclick: edit({ op: "delete", index: i }) }, "Delete"));
}

async function drawSteps() {
  const steps = await api("GET", "/api/demo/steps");
  const edit = (data) => (e) => act(e.target, async () => { await api("POST", "/api/demo/steps", data); await drawSteps(); });
  $("#demo-steps").replaceChildren(...steps.map((s, i) => stepRow(s, i, steps.length, edit)));
}

// The relax button says what pressing it does; the line beside it says the arm's state.
function showRelaxed(relaxed) {
  const b = $("#relax");
  b.setAttribute("aria-pressed", String(relaxed));
  b.textContent = relaxed ? "Hold the arm still" : "Relax the arm";
  $("#relax-state").textContent = relaxed ? "The arm is relaxed: ctrl-drag it in the 3D view, then press Hold." : "The arm holds its pose.";
  clearInterval(demo.poll);
  demo.poll = relaxed ? setInterval(readPose, POLL_MS) : null;
}

async function readPose() {
  try {
    showTool(await api("GET", "/api/demo/pose"));
  } catch {
    clearInterval(demo.poll); // the demonstration ended
  }
}

function showTool(pose) {
  if (pose.relaxed !== ($("#relax").getAttribute("aria-pressed") === "true")) showRelaxed(pose.relaxed);
  demo.tool = pose.xyz;
  $("#tool").textContent = `Gripper at x ${pose.xyz[0].toFixed(3)} m, y ${pose.xyz[1].toFixed(3)} m, z ${pose.xyz[2].toFixed(3)} m`;
  if (demo.carry) {
    const [dx, dy, dz] = demo.carry.offset;
    moveOnMap(demo.carry.name, [pose.xyz[0] + dx, pose.xyz[1] + dy, pose.xyz[2] + dz],
      `${demo.carry.name.toUpperCase()} moves with the gripper (drawn from the arm's motion).`);
  }
}

// A grip takes the block under the tool along on the map; a release leaves it there.
function followGrip(action) {
  const shown = mapShown();
  if (!shown || !demo.tool) return;
  const [tx, ty, tz] = demo.tool;
  if (action === "on" || action === "close") {
    const held = shown.world.landmarks.find((l) => {
      const [x, y, z] = xyzOf(l);
      return l.type !== "position" && Math.hypot(x - tx, y - ty) < 0.04 && Math.abs(z + l.dims[2] / 2 - tz) < 0.04;
    });
    if (held) demo.carry = { name: held.name, offset: xyzOf(held).map((v, i) => v - demo.tool[i]) };
  } else if (demo.carry) {
    const name = demo.carry.name.toUpperCase();
    demo.carry = null;
    drawMap(shown.world, `Out of date: the arm put ${name} down here; ${ROBOT} looks again when you finish.`);
  }
}

function gripButtons(gripper) {
  const grips = gripper === "claw" ? ["close", "open"] : ["on", "off"];
  $("#grip-buttons").replaceChildren(...grips.map((action) => el("button", { type: "button", "data-grip": action, onclick: (ev) => act(ev.target, async () => {
    const done = await api("POST", "/api/demo/gripper", { action });
    if (!done.missed) followGrip(action);
    await drawSteps();
    if (done.missed) say(`${sentence(done.missed)}. Press “${GRIP_WORDS[grips[1]]}”, move the gripper onto the block and try again (the step that missed is left out of the action).`);
  }) }, GRIP_WORDS[action])));
}

function startDemo() {
  $("#start-demo").addEventListener("click", (e) => act(e.target, async () => {
    const arm = $("input[name=arm]:checked").value;
    const world = await api("POST", "/api/demo/start", { arm });
    showWorld(world);
    demo.seen = world.landmarks;
    demo.carry = null;
    showRelaxed(world.relaxed);
    await drawSteps();
    $("#demo-controls").hidden = false;
    options($("#above"), world.landmarks.map((l) => [l.name, l.label]), (world.landmarks.find((l) => l.type !== "position") || {}).name);
    gripButtons($("input[name=arm]:checked").dataset.gripper);
    nav(2);
  }));
}

function motionControls() {
  $("#relax").addEventListener("click", (e) => act(e.target, async () => {
    const relaxed = e.target.getAttribute("aria-pressed") !== "true";
    await api("POST", "/api/demo/relax", { relaxed });
    showRelaxed(relaxed);
  }));
  $("#go-above").addEventListener("click", (e) => act(e.target, async () => {
    showTool(await api("POST", "/api/demo/move_above", { landmark: $("#above").value, height: 0.1 }));
  }));
  for (const b of $$("[data-jog]")) {
    b.addEventListener("click", (e) => act(e.target, async () => {
      const axis = b.dataset.jog;
      const size = axis === "yaw" ? Math.PI / 12 : Number($("#step-size").value);
      showTool(await api("POST", "/api/demo/jog", { axis, step: size * Number(b.dataset.sign) }));
    }));
  }
  $("#save-pose").addEventListener("click", (e) => act(e.target, async () => {
    await api("POST", "/api/demo/save_pose");
    await drawSteps();
  }));
}

function endControls() {
  const close = () => { showRelaxed(false); $("#demo-controls").hidden = true; demo.carry = null; };
  $("#cancel-demo").addEventListener("click", (e) => act(e.target, async () => {
    await api("POST", "/api/demo/cancel");
    close();
  }));
  $("#finish-demo").addEventListener("submit", (e) => {
    e.preventDefault();
    act(e.submitter, async () => {
      const action = await api("POST", "/api/demo/finish", { domain_id: Number(document.body.dataset.domainId), name: $("#action-name").value });
      close();
      // step 1 lists the table as it was; what the camera saw after is on the map
      seenLine(`Before the demonstration ${ROBOT} saw what is listed here; the map shows the table now.`);
      $("#no-model").hidden = true;
      nav(3);
      await renderEditor($("#editor"), action);
      history.replaceState(null, "", `/actions/${action.id}`);
      $("#step-3").scrollIntoView();
    });
  });
}

export default async function newActionPage() {
  await sceneControls(showWorld);
  onDetect(async () => {
    const world = await api("POST", "/api/scene/detect");
    showWorld(world);
    nav(2);
    return world;
  });
  startDemo();
  motionControls();
  endControls();
}
