// One time cursor for everything: the 3-D replay of the robots (replay.js), the timeline of
// the run's events (each switch, each verdict's first failure, the robot that failed first,
// where the run stopped) and the joint plots follow the page's time slider; a click on the
// timeline moves the slider there.

import { makeReplay } from "./replay.js";
import { setJointCursor } from "./robots_view.js";
import { setPlotCursor } from "./sim_view.js";
import { $ } from "./state.js";

const SVG = "http://www.w3.org/2000/svg";
let replay = null;
let timeline = null; // {svg, cursor, X, t0, t1}

function el(name, attrs = {}, text = null) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== null) node.textContent = text;
  return node;
}

/** The run's events: [{t, kind, text}] (kind: switch, fail, stop). */
export function events(result) {
  const e = result.execution, s = e.summary, out = [];
  // each switch labelled with the region reached there (the start's at 0, the last arrival)
  const trs = e.transitions || [];
  for (const tr of trs) out.push({ t: tr.t0, kind: "switch", region: tr.from, text: `in ${tr.from}, then ${tr.from} -> ${tr.to}` });
  const last = trs[trs.length - 1];
  if (last && last.completed) out.push({ t: last.t1, kind: "switch", region: last.to, text: `in ${last.to}` });
  for (const v of s.verdicts || []) {
    if (v.first_failure !== null && v.first_failure !== undefined) out.push({ t: v.first_failure, kind: "fail", text: `${v.name} fails` });
  }
  const js = s.joint_space;
  if (js) {
    for (const v of js.verdicts || []) {
      if (v.first_failure !== null && v.first_failure !== undefined) out.push({ t: v.first_failure, kind: "fail", text: `${v.name} fails` });
    }
    if (js.first_failure) out.push({ t: js.first_failure.time, kind: "fail", text: `robot ${js.first_failure.robot} failed first` });
  }
  if (e.failure) out.push({ t: e.failure.time, kind: "stop", text: `stopped (${e.failure.cause})` });
  return out.filter((x) => x.t !== null && Number.isFinite(Number(x.t)));
}

function drawTimeline(box, result, samples) {
  box.replaceChildren();
  const W = 900, H = 46, L = 10, R = 10;
  const t0 = samples.t[0], t1 = samples.t[samples.t.length - 1] > t0 ? samples.t[samples.t.length - 1] : t0 + 1;
  const X = (t) => L + (W - L - R) * (Math.min(t1, Math.max(t0, t)) - t0) / (t1 - t0);
  const svg = el("svg", { viewBox: `0 0 ${W} ${H}`, class: "timeline-svg", role: "img", "aria-label": "The run's events over time" });
  svg.appendChild(el("line", { x1: L, x2: W - R, y1: 30, y2: 30, class: "axis-line" }));
  const list = events(result);
  list.forEach((ev) => {
    const x = X(Number(ev.t));
    const g = el("g", { class: `event ${ev.kind}`, "data-t": ev.t, "data-kind": ev.kind });
    g.appendChild(el("line", { x1: x, x2: x, y1: ev.kind === "switch" ? 24 : 14, y2: 36 }));
    const title = el("title", {}, `${Number(ev.t).toFixed(2)} s: ${ev.text}`);
    g.appendChild(title);
    if (ev.kind === "switch") g.appendChild(el("text", { x: x + 2, y: 21, class: "event-label" }, String(ev.region)));
    else g.appendChild(el("text", { x: x + 3, y: 11, class: "event-label" }, ev.text));
    svg.appendChild(g);
  });
  svg.appendChild(el("text", { x: L, y: H - 2, class: "tick" }, `${Number(t0.toFixed(2))} s`));
  svg.appendChild(el("text", { x: W - R, y: H - 2, class: "tick", "text-anchor": "end" }, `${Number(t1.toFixed(2))} s`));
  const cursor = el("line", { x1: L, x2: L, y1: 4, y2: 40, class: "cursor" });
  svg.appendChild(cursor);
  svg.addEventListener("click", (event) => {
    const r = svg.getBoundingClientRect();
    const t = t0 + ((event.clientX - r.left) / r.width * W - L) / (W - L - R) * (t1 - t0);
    let k = 0;
    while (k < samples.t.length - 1 && samples.t[k + 1] <= t) k += 1;
    $("time-slider").value = String(k);
    $("time-slider").dispatchEvent(new Event("input"));
  });
  box.appendChild(svg);
  timeline = { cursor, X };
}

/** The timeline for every run; the 3-D replay when the result has one. */
export function setupReplay(result) {
  replay = null;
  timeline = null;
  const samples = result.execution.samples;
  const box = $("replay-box"), tl = $("timeline");
  if (!samples || !samples.t.length) { $("timeline-box").hidden = true; box.hidden = true; return; }
  $("timeline-box").hidden = false;
  drawTimeline(tl, result, samples);
  const data = result.execution.robots && result.execution.robots.replay;
  if (!data) { box.hidden = true; return; }
  box.hidden = false;
  const [r, why] = makeReplay($("replay-canvas"), $("replay-labels"), data, samples);
  replay = r;
  $("replay-status").textContent = r ? "" : `No 3-D replay here: ${why}.`;
  box.dataset.ready = r ? "true" : "false";
}

export function clearReplay() {
  replay = null;
  timeline = null;
  $("replay-box").hidden = true;
  $("timeline-box").hidden = true;
}

/** Everything at time t (s). */
export function setTime(t) {
  if (replay) {
    replay.setTime(t);
    $("replay-canvas").dataset.t = String(t);
  }
  if (timeline) {
    const x = timeline.X(t);
    timeline.cursor.setAttribute("x1", x.toFixed(1));
    timeline.cursor.setAttribute("x2", x.toFixed(1));
    timeline.cursor.dataset.t = String(t);
  }
  setJointCursor(t);
  setPlotCursor(t);
}

export function setupReplayControls() {
  $("replay-follow").addEventListener("click", () => {
    if (!replay) return;
    replay.follow = !replay.follow;
    if (replay.follow) replay.distance = 2.5;
    $("replay-follow").setAttribute("aria-pressed", replay.follow ? "true" : "false");
    replay.draw();
  });
  $("replay-reset").addEventListener("click", () => {
    if (!replay) return;
    replay.reset();
    $("replay-follow").setAttribute("aria-pressed", "false");
    replay.draw();
  });
  window.addEventListener("resize", () => { if (replay) replay.draw(); });
}
