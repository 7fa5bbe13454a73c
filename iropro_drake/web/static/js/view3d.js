// The 3D view (Meshcat in an iframe): each page's frame loads Meshcat as the page loads
// (its src is in the HTML: it connects while the scripts load, and Meshcat sends a new
// client the whole scene); a page the browser restores from its cache attaches afresh.
// The simulation is asked to draw the robot as it is now.

import { $, api, quiet } from "./util.js";

export function attachView() {
  const frame = $("#meshcat");
  if (!frame) return;
  quiet(api("POST", "/api/view/wake"));
  window.addEventListener("pageshow", (e) => {
    if (!e.persisted) return;
    frame.src = frame.dataset.src;
    quiet(api("POST", "/api/view/wake"));
  });
}

// The sticky column sits below the top bar, whatever height the bar wraps to.
export function trackHeader() {
  const bar = $(".topbar");
  if (!bar) return;
  const set = () => document.documentElement.style.setProperty("--header-h", `${bar.offsetHeight}px`);
  set();
  new ResizeObserver(set).observe(bar);
}
