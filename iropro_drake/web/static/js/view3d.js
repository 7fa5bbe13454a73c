// The 3D view (Meshcat in an iframe): attached afresh on every page, also when the browser
// restores a page from its cache; the simulation is asked to draw the robot as it is now.

import { $, api, quiet } from "./util.js";

export function attachView() {
  const frame = $("#meshcat");
  if (!frame) return;
  const attach = () => {
    frame.src = frame.dataset.src;
    quiet(api("POST", "/api/view/wake"));
  };
  attach();
  window.addEventListener("pageshow", (e) => { if (e.persisted) attach(); });
}

// The sticky column sits below the top bar, whatever height the bar wraps to.
export function trackHeader() {
  const bar = $(".topbar");
  if (!bar) return;
  const set = () => document.documentElement.style.setProperty("--header-h", `${bar.offsetHeight}px`);
  set();
  new ResizeObserver(set).observe(bar);
}
