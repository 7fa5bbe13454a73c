// iRoPro GUI: plain ES modules, no packages, no bundler. Each page's skeleton comes from
// the server; its module (js/<page>.js) fills it from the JSON API, and js/live.js keeps
// it live with Server-Sent Events.

import { connect } from "./js/live.js";
import { $, act, api, say } from "./js/util.js";
import { attachView, trackHeader } from "./js/view3d.js";

const PAGES = {
  home: () => import("./js/home.js"),
  actions: () => import("./js/actions.js"),
  action: () => import("./js/editor.js").then((m) => ({ default: m.actionPage })),
  new_action: () => import("./js/new_action.js"),
  problems: () => import("./js/problems.js"),
  problem: () => import("./js/problem.js"),
  review: () => import("./js/review.js"),
};

const body = document.body;
connect();
$("#stop").addEventListener("click", (e) => act(e.target, () => api("POST", "/api/stop")));
attachView();
trackHeader();
const load = PAGES[body.dataset.page];
(load ? load().then((m) => m.default()) : Promise.resolve())
  .then(() => { body.dataset.ready = "1"; })
  .catch((error) => say(error.message));
