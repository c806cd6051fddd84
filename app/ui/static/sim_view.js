// The simulation's answer on the page, outcome first: satisfied (green), satisfied with
// warnings (amber, each warning in words), violated (red: the first failure, which
// verdict, when and where) or undetermined (amber: the numerics cannot decide, and what to
// do). The convergence check follows ("converged", or "not converged" and what moved, or
// "unchecked"), then the verdict table, which agrees with the outcome, the peaks (up to the
// failure, for a failed run), and the plots, each opening full size (PNG, or its SVG).

import { call } from "./api.js";
import { html, setHtml } from "./html.js";
import { renderRobots } from "./robots_view.js";
import { runSettings, settingsLine } from "./settings.js";

const VERDICT_NAMES = {
  initial: "starts inside its region (Definition 1)",
  funnel_s: "pose error inside its funnel",
  funnel_v: "velocity error inside its funnel",
  tube: "object within l0 of the desired position",
  containment: "B(p_O, L̂) inside the two regions of each move",
  arrival: "arrives in each region on time",
  obstacles: "no obstacle touched",
  input_limits: "inputs within their limits",
  completed: "every transition completed",
};

function fmtMargin(v) {
  if (v.margin === null || v.margin === undefined) return "—";
  const m = Number(v.margin);
  const text = Math.abs(m) >= 0.01 || m === 0 ? m.toFixed(3) : m.toExponential(2);
  return `${text}${v.unit && v.unit !== "1" ? " " + v.unit : ""}`;
}

const fmtAt = (t) => (t === null || t === undefined ? "—" : `${Number(t).toFixed(2)} s`);

/** The verdict a warning is about ("funnel_s: ..." -> funnel_s; "peak input: ..." -> peak input). */
function warnedName(text) {
  const k = text.indexOf(":");
  return k > 0 ? text.slice(0, k) : "";
}

/** The outcome as its states; returns [state, markup]. */
function outcomeView(outcome, warnings) {
  if (outcome.verdict === "undetermined") {
    const when = outcome.time === null || outcome.time === undefined ? "" : ` (from t = ${Number(outcome.time).toFixed(3)} s)`;
    return ["undetermined", html`<div class="outcome warn" id="outcome" data-state="undetermined"><p class="status-line"><span class="badge warn">undetermined</span> the numerics cannot decide${when}: neither violated nor satisfied</p><p id="outcome-cause">${outcome.cause || ""}</p>${outcome.advice ? html`<p id="outcome-advice">What to do: ${outcome.advice}</p>` : ""}</div>`];
  }
  if (outcome.verdict === "violated") {
    const when = outcome.time === null || outcome.time === undefined ? "" : ` at t = ${Number(outcome.time).toFixed(3)} s`;
    return ["violated", html`<div class="outcome bad" id="outcome" data-state="violated"><p class="status-line"><span class="badge bad">violated</span> first failure: <strong id="outcome-verdict">${outcome.failed_verdict}</strong>${when}</p><p id="outcome-cause">${outcome.cause || ""}</p></div>`];
  }
  if (outcome.verdict === "satisfied" && warnings.length) {
    return ["warnings", html`<div class="outcome warn" id="outcome" data-state="warnings"><p class="status-line"><span class="badge warn">satisfied with warnings</span> every verdict holds, but:</p><ul class="warnings" id="sim-warnings">${warnings.map((w) => html`<li>${w}</li>`)}</ul></div>`];
  }
  if (outcome.verdict === "satisfied") {
    return ["satisfied", html`<div class="outcome good" id="outcome" data-state="satisfied"><p class="status-line"><span class="badge good">satisfied</span> every verdict holds, with no warning</p></div>`];
  }
  return ["other", html`<div class="outcome" id="outcome" data-state="${outcome.verdict}"><p class="status-line"><span class="badge warn">${outcome.verdict}</span> ${outcome.cause || ""}</p></div>`];
}

/** The convergence check (settings.numerics) in one line, with what moved. */
function numericsView(check) {
  if (!check) return "";
  const badge = check.status === "converged" ? "good" : check.status === "not converged" ? "bad" : "warn";
  const runs = check.refined ? ` (${check.run.label}, checked at ${check.refined.label})` : check.mode === "fast" ? " (numerics: fast, one run)" : "";
  const moved = (check.moved || []).length ? html`<ul id="numerics-moved">${check.moved.map((m) => html`<li>${m}</li>`)}</ul>` : "";
  return html`<div id="numerics" data-status="${check.status}"><p>Convergence check: <span class="badge ${badge}">${check.status}</span>${runs}</p>${moved}</div>`;
}

/** Seconds as a person reads them: 1.021499999999943 -> "1.0215", 50.000000000056716 -> "50". */
export function seconds(t) {
  const v = Number(t);
  if (!Number.isFinite(v)) return "—";
  return String(Number(v.toPrecision(v >= 1 ? 6 : 4)));
}

/** "1 -> 8": the transition by its regions, as the verdicts name it. */
function transitionName(execution, index) {
  const tr = (execution.transitions || []).find((x) => x.index === index);
  return tr ? `${tr.from} -> ${tr.to}` : `#${index}`;
}

export function renderSimulation(node, result, job, body = null) {
  const e = result.execution, s = e.summary;
  const outcome = result.outcome || { verdict: s.ok ? "satisfied" : "violated" };
  const warnings = result.warnings || s.warnings || [];
  const warned = new Set(warnings.map(warnedName));
  const [, head] = outcomeView(outcome, warnings);
  const rows = s.verdicts.map((v) => {
    // the table agrees with the outcome: the verdict it names as failed is shown failing
    const open = v.status === "undetermined";
    const fails = !open && (!v.holds || (outcome.verdict === "violated" && outcome.failed_verdict === v.name));
    const cls = open ? "warned" : fails ? "fails" : warned.has(v.name) ? "warned" : "holds";
    const badge = open ? html`<span class="badge warn">undetermined</span>`
      : fails ? html`<span class="badge bad">fails</span>`
      : warned.has(v.name) ? html`<span class="badge warn">holds, barely</span>` : html`<span class="badge good">holds</span>`;
    const first = v.first_failure !== null && v.first_failure !== undefined ? `first fails at ${Number(v.first_failure).toFixed(2)} s; ` : "";
    return html`<tr class="${cls}" data-verdict="${v.name}"><td>${v.name}</td><td>${VERDICT_NAMES[v.name] || ""}</td><td>${badge}</td><td class="num">${fmtMargin(v)}</td><td class="num">${fmtAt(v.at)}</td><td>${first}${v.detail}</td></tr>`;
  });
  const mitl = s.mitl;
  const mitlBadge = mitl.verdict === "satisfied" ? "good" : mitl.verdict === "violated" ? "bad" : "warn";
  const parts = [
    html`<h3>Simulation</h3>`, head, numericsView(s.numerics),
    body ? html`<p class="settings-line" id="settings-line">${settingsLine(body)}</p>` : "",
    html`<p>MITL on the executed word: <span class="badge ${mitlBadge}" id="mitl-verdict">${mitl.verdict}</span>${mitl.failed ? html` <span id="mitl-failed">${mitl.failed}</span>` : ""}${mitl.reason ? html` — ${mitl.reason}` : ""}</p>`,
    html`<p class="hint" id="sim-times">${seconds(s.simulated_time)} s simulated${e.failure && result.simulated_time ? ` of the ${seconds(result.simulated_time)} s planned` : ""} in ${s.wall_time.toFixed(1)} s${s.real_time_factor ? ` (${s.real_time_factor.toFixed(1)}× real time)` : ""} · job ${job.id}</p>`,
    html`<table id="verdicts"><thead><tr><th>verdict</th><th>what</th><th></th><th>margin</th><th>worst at</th><th>detail</th></tr></thead><tbody>${rows}</tbody></table>`,
  ];
  if (e.failure) {
    const f = e.failure;
    parts.push(html`<h3>Failure</h3><div class="explanation" id="failure">At t = ${seconds(f.time)} s, transition ${transitionName(e, f.transition)} (${f.cause}${f.dof ? ", " + f.dof : ""}): ${f.message}</div>`);
  }
  const peaks = s.peak_inputs.map((p) => html`<tr><td>${p.name}</td><td class="num">${p.force_norm.toFixed(1)} N</td><td class="num">${fmtAt(p.force_at)}</td><td class="num">${p.torque_norm.toFixed(1)} N m</td></tr>`);
  const until = s.peaks_until === null || s.peaks_until === undefined ? "" : `, up to the failure at t = ${seconds(s.peaks_until)} s`;
  parts.push(html`<h3 id="peaks-title">Peak inputs (at the solver's steps${until})</h3><table id="peaks"><thead><tr><th>agent</th><th>force</th><th>at</th><th>torque</th></tr></thead><tbody>${peaks}</tbody></table>`);
  if (s.joint_space) parts.push(renderRobots(result));
  if (body) parts.push(runSettings(body));
  setHtml(node, html`${parts}`);
  node.hidden = false;
}

// ---- the plots ----------------------------------------------------------------------------

const blobs = new Map(); // plot path -> object URL

async function blobUrl(path) {
  if (!blobs.has(path)) blobs.set(path, URL.createObjectURL(await call("GET", path, undefined, { blob: true })));
  return blobs.get(path);
}

export function clearPlots(box) {
  box.replaceChildren();
  for (const url of blobs.values()) URL.revokeObjectURL(url);
  blobs.clear();
  closeViewer();
}

const SVGNS = "http://www.w3.org/2000/svg";
let plotCursors = []; // [{line, left, right, t0, t1}]

/** A cursor line over each time axes of a plot picture (axes: [left, top, right, bottom,
 * t_from, t_to] fractions of the picture, from result.plot_axes). */
function cursorOverlay(axes) {
  const svg = document.createElementNS(SVGNS, "svg");
  svg.setAttribute("viewBox", "0 0 1000 1000");
  svg.setAttribute("preserveAspectRatio", "none");
  svg.setAttribute("class", "plot-cursors");
  svg.setAttribute("aria-hidden", "true");
  for (const [left, top, right, bottom, t0, t1] of axes) {
    const line = document.createElementNS(SVGNS, "line");
    line.setAttribute("y1", String(1000 * top));
    line.setAttribute("y2", String(1000 * bottom));
    line.setAttribute("class", "cursor");
    line.setAttribute("vector-effect", "non-scaling-stroke");
    svg.appendChild(line);
    plotCursors.push({ line, left, right, t0, t1 });
  }
  return svg;
}

/** Every plot's cursor at time t (s); hidden outside an axes' time range. */
export function setPlotCursor(t) {
  for (const c of plotCursors) {
    const inside = c.t1 > c.t0 && t >= c.t0 && t <= c.t1;
    const x = inside ? 1000 * (c.left + (c.right - c.left) * (t - c.t0) / (c.t1 - c.t0)) : -10;
    c.line.setAttribute("x1", x.toFixed(1));
    c.line.setAttribute("x2", x.toFixed(1));
    c.line.dataset.t = String(t);
  }
}

export async function loadPlots(box, job, onError, plotAxes = {}) {
  clearPlots(box);
  plotCursors = [];
  const all = job.links.plots || [];
  for (const path of all.filter((p) => p.endsWith(".png"))) {
    const name = path.split("/").pop().replace(/\.png$/, "");
    const svg = path.replace(/\.png$/, ".svg");
    const fig = document.createElement("figure");
    const button = document.createElement("button");
    button.type = "button";
    button.className = "plot-open";
    button.title = "Open full size";
    const img = document.createElement("img");
    img.alt = name + " plot";
    img.dataset.plot = name;
    button.appendChild(img);
    if (plotAxes && plotAxes[name]) button.appendChild(cursorOverlay(plotAxes[name]));
    const cap = document.createElement("figcaption");
    cap.textContent = name + " · click to enlarge";
    fig.append(button, cap);
    box.appendChild(fig);
    button.addEventListener("click", () => openViewer(name, path, all.includes(svg) ? svg : null, onError));
    try {
      img.src = await blobUrl(path);
    } catch (err) {
      cap.textContent = `${name}: ${err.message}`;
    }
  }
}

// settings.plant "mujoco": the robots' stills (scene_00.png ...), top view, close-up of the
// grasps and animation (animation.webp),
// after the plots, each opening full size like them; nothing when the job has none.
export async function loadPictures(box, job, onError) {
  for (const path of job.links.pictures || []) {
    const name = path.split("/").pop();
    const fig = document.createElement("figure");
    const button = document.createElement("button");
    button.type = "button";
    button.className = "plot-open";
    button.title = "Open full size";
    const img = document.createElement("img");
    img.alt = "robots: " + name;
    img.dataset.picture = name;
    button.appendChild(img);
    const cap = document.createElement("figcaption");
    cap.textContent = "robots (MuJoCo) · " + name;
    fig.append(button, cap);
    box.appendChild(fig);
    button.addEventListener("click", () => openViewer(name, path, null, onError));
    try {
      img.src = await blobUrl(path);
    } catch (err) {
      cap.textContent = `${name}: ${err.message}`;
    }
  }
}

function closeViewer() {
  const v = document.getElementById("viewer");
  if (v) v.hidden = true;
}

async function openViewer(name, png, svg, onError) {
  const v = document.getElementById("viewer");
  const img = document.getElementById("viewer-img");
  const link = document.getElementById("viewer-svg");
  document.getElementById("viewer-title").textContent = name;
  try {
    img.src = await blobUrl(png);
    img.dataset.plot = name;
    link.hidden = !svg;
    if (svg) {
      link.href = await blobUrl(svg);
      link.download = `${name}.svg`;
    }
    v.hidden = false;
  } catch (err) {
    onError(err);
  }
}

export function setupViewer() {
  const v = document.getElementById("viewer");
  document.getElementById("viewer-close").addEventListener("click", closeViewer);
  v.addEventListener("click", (event) => { if (event.target === v) closeViewer(); });
  document.addEventListener("keydown", (event) => { if (event.key === "Escape") closeViewer(); });
}
