// The page: load or paste a task, edit its formula, plan, simulate, and look at the answers.

import { ApiError, apiKey, call, curl, followEvents, setApiKey } from "./api.js";
import { drawExecuted, drawInstant, drawRun, drawWorkspace, escapeHtml, fmtTime, legend } from "./grid.js";

const $ = (id) => document.getElementById(id);
const state = {
  body: null, // the POST /v1/plans body being edited
  simSettings: null, // settings of a pasted POST /v1/simulations body
  workspaceKey: "", preview: null, view: null,
  plan: null, job: null, result: null, model: null,
  abort: null, timer: null, playing: false,
};

// ---- messages -------------------------------------------------------------------------

function showMessage(text, { kind = "error", status = null, extra = "" } = {}) {
  const box = $("message");
  box.className = "message" + (kind === "info" ? " info" : "");
  const code = status ? `<span class="status">(HTTP ${status})</span>` : "";
  box.innerHTML = `<span class="text">${escapeHtml(text)}</span>${code}${extra}`;
  box.hidden = false;
}

function clearMessage() {
  $("message").hidden = true;
}

function caretBlock(problem) {
  if (!problem || !problem.excerpt) return "";
  return `<pre class="caret">${escapeHtml(problem.excerpt)}</pre>`;
}

function report(err) {
  if (err instanceof ApiError) {
    showMessage(err.message, { status: err.status || null, extra: caretBlock(err.problem) });
  } else {
    showMessage("Something went wrong in the page: " + err.message);
    console.error(err);
  }
}

// ---- the body and the formula --------------------------------------------------------------

function readBody() {
  const text = $("body").value.trim();
  if (!text) throw new Error("empty");
  const data = JSON.parse(text);
  if (data === null || typeof data !== "object" || Array.isArray(data)) {
    throw new SyntaxError("the body must be a JSON object");
  }
  return data;
}

function setBody(body, { simSettings = null } = {}) {
  state.body = body;
  state.simSettings = simSettings;
  $("body").value = JSON.stringify(body, null, 2);
  if (document.activeElement !== $("formula")) $("formula").value = body.formula || "";
  bodyChanged();
}

function bodyStatus(text, ok) {
  const node = $("body-status");
  node.textContent = text;
  node.className = "body-status " + (ok ? "ok" : "error");
  $("body").classList.toggle("invalid", !ok);
}

let bodyTimer = null;
function onBodyInput() {
  clearTimeout(bodyTimer);
  bodyTimer = setTimeout(() => {
    let data;
    try {
      data = readBody();
    } catch (err) {
      if (err.message === "empty") { bodyStatus("", true); return; }
      bodyStatus("Not valid JSON: " + err.message, false);
      return;
    }
    if (data.plan && typeof data.plan === "object") {
      // a POST /v1/simulations body: keep its settings, edit its plan
      state.simSettings = { cycles: data.cycles, settings: data.settings, max_duration_s: data.max_duration_s, pasted: true };
      applySimSettings();
      data = data.plan;
      $("body").value = JSON.stringify(data, null, 2);
    }
    state.body = data;
    if (document.activeElement !== $("formula")) $("formula").value = data.formula || "";
    bodyChanged();
    if (state.simSettings && state.simSettings.pasted) {
      bodyStatus("A simulation body: its plan is above, its settings go with Simulate.", true);
      state.simSettings.pasted = false;
    }
  }, 350);
}

function applySimSettings() {
  const s = state.simSettings || {};
  if (s.cycles) $("sim-cycles").value = s.cycles;
  if (s.settings && s.settings.sample_rate) $("sim-rate").value = s.settings.sample_rate;
  if (s.settings && typeof s.settings.plots === "boolean") $("sim-plots").checked = s.settings.plots;
}

function bodyChanged() {
  bodyStatus(state.body ? "JSON ok" : "", true);
  checkFormula();
  const key = JSON.stringify(state.body && state.body.workspace);
  if (key !== state.workspaceKey) {
    state.workspaceKey = key;
    refreshWorkspace();
  } else if (state.preview) {
    redraw();
  }
}

let formulaTimer = null;
function onFormulaInput() {
  clearTimeout(formulaTimer);
  formulaTimer = setTimeout(() => { formulaTimer = null; applyFormula(); }, 300);
}

function applyFormula() {
  const formula = $("formula").value;
  let body = null;
  try {
    body = readBody();
  } catch (err) {
    if (err.message !== "empty") {
      // never overwrite a body being edited: say why the formula was not copied into it
      bodyStatus("Not valid JSON, so the formula above is not copied into it: " + err.message, false);
      checkFormula();
      return;
    }
  }
  state.body = { ...(body || {}), formula };
  $("body").value = JSON.stringify(state.body, null, 2);
  checkFormula();
}

/** A formula typed less than the debounce ago goes into the body before it is sent. */
function flushFormula() {
  if (formulaTimer !== null) {
    clearTimeout(formulaTimer);
    formulaTimer = null;
    applyFormula();
  }
}

let parseSeq = 0;
async function checkFormula() {
  const formula = $("formula").value;
  const node = $("formula-status");
  if (!formula.trim()) { node.textContent = ""; return; }
  const seq = ++parseSeq;
  try {
    const out = await call("POST", "/v1/formulas/parse", { formula });
    if (seq !== parseSeq) return;
    node.className = "formula-status ok";
    node.innerHTML = `✓ parses: <code>${escapeHtml(out.text.unicode)}</code> — propositions: ` +
      escapeHtml(out.facts.propositions.join(", ") || "none");
    $("formula").classList.remove("invalid");
  } catch (err) {
    if (seq !== parseSeq) return;
    node.className = "formula-status error";
    $("formula").classList.add("invalid");
    const p = err.problem;
    if (p && p.line) {
      node.innerHTML = `<span class="where">Line ${p.line}, column ${p.column}:</span> ` +
        `${escapeHtml(String(p.detail).replace(/^formula: /, ""))}${caretBlock(p)}`;
    } else {
      node.textContent = err.message;
    }
  }
}

// ---- the workspace ---------------------------------------------------------------------

async function refreshWorkspace() {
  const ws = state.body && state.body.workspace;
  if (!ws) return;
  try {
    state.preview = await call("POST", "/v1/workspaces/preview", { workspace: ws, picture: "none" });
    redraw();
  } catch (err) {
    report(err);
  }
}

function obstacles() {
  const s = state.simSettings && state.simSettings.settings;
  return (s && s.obstacles) || ["obs"];
}

function initialRegion() {
  if (state.plan) return state.plan.initial_region;
  const init = (state.body && state.body.initial) || {};
  if (init.region) return init.region;
  if (init.position && state.preview) {
    const [x, y] = init.position.map(Number);
    const r = state.preview.regions.find((q) => q.lower[0] <= x && x < q.upper[0] && q.lower[1] <= y && y < q.upper[1]);
    return r ? r.id : 1;
  }
  return 1;
}

function redraw() {
  if (!state.preview) return;
  $("grid-hint").hidden = true;
  const init = (state.body && state.body.initial) || {};
  state.view = drawWorkspace($("grid"), state.preview, {
    obstacles: obstacles(), initialRegion: initialRegion(), initialPosition: init.position || null,
  });
  drawRun(state.view, state.plan && state.plan.run);
  const samples = state.result && state.result.execution.samples;
  drawExecuted(state.view, samples);
  legend($("legend"), state.view, { executed: Boolean(samples) });
  if (samples) showInstant(Number($("time-slider").value));
}

// ---- planning ------------------------------------------------------------------------

function currentPlanBody() {
  try {
    return readBody();
  } catch (err) {
    if (err.message === "empty") throw new Error("There is no task yet: load the paper's example or paste a plan request body.");
    throw new Error("The plan request body is not valid JSON: " + err.message);
  }
}

async function plan() {
  flushFormula();
  let body;
  try {
    body = currentPlanBody();
  } catch (err) {
    showMessage(err.message);
    return;
  }
  clearMessage();
  $("plan-btn").disabled = true;
  $("plan-summary").hidden = false;
  $("plan-summary").innerHTML = "<p>Planning…</p>";
  try {
    state.plan = await call("POST", "/v1/plans", body);
    state.result = null;
    $("sim-summary").hidden = true;
    $("plots").replaceChildren();
    $("player").hidden = true;
    showCloseup(false);
    renderPlan(state.plan);
    redraw();
  } catch (err) {
    $("plan-summary").hidden = true;
    report(err);
  } finally {
    $("plan-btn").disabled = false;
  }
}

function renderPlan(p) {
  const node = $("plan-summary");
  node.hidden = false;
  const parts = [];
  if (p.status === "feasible") {
    const o = p.objective;
    parts.push(`<p class="status-line"><span class="badge good">feasible</span> ` +
      `<span id="objective">${o.kind === "completion" ? "completion time" : "weighted cost"}: ` +
      `<strong>${escapeHtml(fmtTime(o.value_exact, o.value))}</strong></span></p>`);
    parts.push(`<p class="hint">${escapeHtml(o.description)}; prefix ${o.prefix_cost} s, cycle ${o.cycle_cost} s` +
      (o.alpha !== null && o.alpha !== undefined ? `, α = ${o.alpha}` : "") + `.</p>`);
  } else {
    parts.push('<p class="status-line"><span class="badge bad">infeasible</span> no run satisfies the task on this workspace</p>');
  }
  parts.push(`<p>Task: <code>${escapeHtml(p.formula)}</code> · from region ${p.initial_region} · shape ${escapeHtml(p.shape)}</p>`);
  if (p.explanation) parts.push(`<h3>Why</h3><div class="explanation" id="explanation">${escapeHtml(p.explanation)}</div>`);
  if (p.warnings && p.warnings.length) {
    parts.push('<h3>Warnings</h3><ul class="warnings" id="warnings">' + p.warnings.map((w) => `<li>${escapeHtml(w)}</li>`).join("") + "</ul>");
  }
  if (p.run) {
    const rows = [];
    const add = (v, part) => rows.push(`<tr class="${part}"><td>${part}</td><td class="num">${v.region}</td>` +
      `<td class="num">${escapeHtml(fmtTime(v.time_exact, v.time))}</td><td>${escapeHtml(v.labels.join(", "))}</td></tr>`);
    p.run.prefix.forEach((v) => add(v, "prefix"));
    p.run.cycle.forEach((v) => add(v, "cycle"));
    parts.push(`<h3>Run</h3><p class="hint">The prefix, then the cycle repeated every ` +
      `${escapeHtml(fmtTime(p.run.period_exact, p.run.period))}.</p>` +
      `<table id="visits"><thead><tr><th>part</th><th>region</th><th>arrival</th><th>labels</th></tr></thead>` +
      `<tbody>${rows.join("")}</tbody></table>`);
  }
  if (p.certificate) parts.push(`<p class="hint">Certificate: ${escapeHtml(p.certificate.verdict)} (${escapeHtml(p.certificate.checked_by)}).</p>`);
  const s = p.statistics;
  parts.push(`<p class="hint">${s.product_states} product states, ${s.product_edges} edges, ${s.clocks} clocks; ${s.seconds.toFixed(3)} s.</p>`);
  node.innerHTML = parts.join("");
}

// ---- simulation ------------------------------------------------------------------------

function simulationBody() {
  const planBody = currentPlanBody();
  const base = (state.simSettings && state.simSettings.settings) || { seed: 0 };
  // the page draws the executed path and animates it: it needs the sampled traces
  const settings = { ...base, sample_rate: Number($("sim-rate").value) || 20, plots: $("sim-plots").checked,
                     include_samples: true };
  const body = { plan: planBody, cycles: Number($("sim-cycles").value) || 1, settings };
  if (state.simSettings && state.simSettings.max_duration_s) body.max_duration_s = state.simSettings.max_duration_s;
  return body;
}

async function simulate() {
  flushFormula();
  let body;
  try {
    body = simulationBody();
  } catch (err) {
    showMessage(err.message);
    return;
  }
  clearMessage();
  stopPlaying();
  $("simulate-btn").disabled = true;
  $("progress-box").hidden = false;
  $("progress").value = 0;
  $("sim-status").textContent = "submitting…";
  $("sim-summary").hidden = true;
  $("plots").replaceChildren();
  try {
    const job = await call("POST", "/v1/simulations", body);
    state.job = job;
    $("cancel-btn").hidden = false;
    showJob(job);
    state.abort = new AbortController();
    const last = await followEvents(job.links.events, (name, data) => showJob(data), state.abort.signal);
    const final = last && last.status !== "deleted" ? await call("GET", job.links.self) : last;
    showJob(final || job);
    if (final && final.status === "succeeded") {
      state.result = await call("GET", job.links.result);
      if (state.result.plan) {
        state.plan = state.result.plan;
        renderPlan(state.plan);
      }
      renderSimulation(state.result, final);
      redraw();
    } else if (final && final.status === "failed") {
      showMessage("The simulation failed: " + (final.error || "no reason was given") + ".");
    } else if (final && final.status === "cancelled") {
      showMessage("The simulation was cancelled.", { kind: "info" });
    }
  } catch (err) {
    report(err);
  } finally {
    $("simulate-btn").disabled = false;
    $("cancel-btn").hidden = true;
    state.abort = null;
  }
}

function showJob(job) {
  if (!job) return;
  $("progress").value = job.progress || 0;
  const pct = Math.round((job.progress || 0) * 100);
  const extra = job.error ? ` — ${job.error}` : "";
  $("sim-status").textContent = `${job.status}, ${pct} %${extra}`;
  $("sim-status").dataset.status = job.status;
}

async function cancel() {
  if (!state.job) return;
  try {
    await call("POST", state.job.links.cancel);
  } catch (err) {
    report(err);
  }
}

function fmtMargin(v) {
  if (v.margin === null || v.margin === undefined) return "—";
  const m = Number(v.margin);
  const text = Math.abs(m) >= 0.01 || m === 0 ? m.toFixed(3) : m.toExponential(2);
  return `${text}${v.unit && v.unit !== "1" ? " " + v.unit : ""}`;
}

const VERDICT_NAMES = {
  initial: "starts inside its region (Definition 1)",
  funnel_s: "pose error inside its funnel",
  funnel_v: "velocity error inside its funnel",
  tube: "object within l0 of the desired position",
  containment: "B(p_O, L̂) inside the two regions of each move",
  arrival: "arrives in each region on time",
  obstacles: "no obstacle touched",
  completed: "every transition completed",
};

function renderSimulation(result, job) {
  const e = result.execution, s = e.summary;
  const rows = s.verdicts.map((v) => `<tr class="${v.holds ? "holds" : "fails"}"><td>${escapeHtml(v.name)}</td>` +
    `<td>${escapeHtml(VERDICT_NAMES[v.name] || "")}</td>` +
    `<td><span class="badge ${v.holds ? "good" : "bad"}">${v.holds ? "holds" : "fails"}</span></td>` +
    `<td class="num">${escapeHtml(fmtMargin(v))}</td><td class="num">${v.at === null ? "—" : v.at.toFixed(2) + " s"}</td>` +
    `<td>${escapeHtml(v.detail)}</td></tr>`);
  const mitl = s.mitl;
  const mitlBadge = mitl.verdict === "satisfied" ? "good" : mitl.verdict === "violated" ? "bad" : "warn";
  const parts = [
    `<h3>Simulation</h3><p class="status-line"><span class="badge ${s.ok ? "good" : "bad"}" id="sim-ok">${s.ok ? "every verdict holds" : "a verdict fails"}</span> ` +
      `MITL on the executed word: <span class="badge ${mitlBadge}" id="mitl-verdict">${escapeHtml(mitl.verdict)}</span></p>`,
    `<p class="hint">${s.simulated_time} s simulated in ${s.wall_time.toFixed(1)} s` +
      (s.real_time_factor ? ` (${s.real_time_factor.toFixed(1)}× real time)` : "") + ` · job ${escapeHtml(job.id)}</p>`,
    `<table id="verdicts"><thead><tr><th>verdict</th><th>what</th><th></th><th>margin</th><th>worst at</th><th>detail</th></tr></thead><tbody>${rows.join("")}</tbody></table>`,
  ];
  if (mitl.reason) parts.push(`<p>MITL: ${escapeHtml(mitl.reason)}</p>`);
  if (e.failure) {
    const f = e.failure;
    parts.push(`<h3>Failure</h3><div class="explanation" id="failure">At t = ${f.time.toFixed(3)} s, transition ${f.transition} ` +
      `(${escapeHtml(f.cause)}${f.dof ? ", " + escapeHtml(f.dof) : ""}): ${escapeHtml(f.message)}</div>`);
  }
  const peaks = s.peak_inputs.map((p) => `<tr><td>${escapeHtml(p.name)}</td><td class="num">${p.force_norm.toFixed(1)} N</td>` +
    `<td class="num">${p.torque_norm.toFixed(1)} N m</td></tr>`);
  parts.push(`<h3>Peak inputs</h3><table><thead><tr><th>agent</th><th>force</th><th>torque</th></tr></thead><tbody>${peaks.join("")}</tbody></table>`);
  $("sim-summary").innerHTML = parts.join("");
  $("sim-summary").hidden = false;
  setupPlayer(e.samples);
  loadPlots(job).then(() => loadPictures(job));
}

async function loadPlots(job) {
  const box = $("plots");
  box.replaceChildren();
  const all = job.links.plots || [];
  const pngs = all.filter((p) => p.endsWith(".png"));
  for (const path of pngs) {
    const name = path.split("/").pop().replace(/\.png$/, "");
    const fig = document.createElement("figure");
    const img = document.createElement("img");
    img.alt = name + " plot";
    img.dataset.plot = name;
    const cap = document.createElement("figcaption");
    const svg = path.replace(/\.png$/, ".svg");
    // an SVG exists only when the simulation asked for it (settings.plot_formats)
    cap.innerHTML = all.includes(svg)
      ? `${escapeHtml(name)} · <a href="#" data-svg="${escapeHtml(svg)}">SVG</a>` : escapeHtml(name);
    fig.append(img, cap);
    box.appendChild(fig);
    try {
      const blob = await call("GET", path, undefined, { blob: true });
      img.src = URL.createObjectURL(blob);
    } catch (err) {
      cap.textContent = `${name}: ${err.message}`;
    }
  }
}

// settings.plant "mujoco": the robots' stills (scene_k.png) and animation (animation.gif),
// shown after the plots; nothing when the job has none.
async function loadPictures(job) {
  for (const path of job.links.pictures || []) {
    const name = path.split("/").pop();
    const fig = document.createElement("figure");
    const img = document.createElement("img");
    img.alt = "robots: " + name;
    img.dataset.picture = name;
    const cap = document.createElement("figcaption");
    cap.textContent = "robots (MuJoCo) · " + name;
    fig.append(img, cap);
    $("plots").appendChild(fig);
    try {
      img.src = URL.createObjectURL(await call("GET", path, undefined, { blob: true }));
    } catch (err) {
      cap.textContent = `${name}: ${err.message}`;
    }
  }
}

async function openSvg(event) {
  const link = event.target.closest("a[data-svg]");
  if (!link) return;
  event.preventDefault();
  try {
    const blob = await call("GET", link.dataset.svg, undefined, { blob: true });
    window.open(URL.createObjectURL(blob), "_blank");
  } catch (err) {
    report(err);
  }
}

// ---- the time slider -------------------------------------------------------------------

function setupPlayer(samples) {
  if (!samples || !samples.t.length) {
    $("player").hidden = true;
    showCloseup(false);
    return;
  }
  const slider = $("time-slider");
  slider.max = String(samples.t.length - 1);
  slider.value = "0";
  $("player").hidden = false;
  showCloseup(true);
}

function showCloseup(on) {
  $("closeup").toggleAttribute("hidden", !on); // an SVG element has no .hidden property
}

function showInstant(i) {
  const samples = state.result && state.result.execution.samples;
  if (!samples || !state.view) return;
  const grasps = (state.model && state.model.grasps) || [[0, 0, 0]];
  const l0 = Number(state.result.execution.settings.workspace.l0);
  drawInstant(state.view, $("closeup"), samples, i, grasps, l0);
  $("time-label").textContent = `t = ${samples.t[i].toFixed(2)} s`;
}

function stopPlaying() {
  state.playing = false;
  clearInterval(state.timer);
  $("play-btn").textContent = "▶ Play";
}

function togglePlay() {
  const samples = state.result && state.result.execution.samples;
  if (!samples) return;
  if (state.playing) { stopPlaying(); return; }
  const slider = $("time-slider");
  if (Number(slider.value) >= samples.t.length - 1) slider.value = "0";
  state.playing = true;
  $("play-btn").textContent = "❚❚ Pause";
  const stride = Math.max(1, Math.round(samples.t.length / 400));
  state.timer = setInterval(() => {
    const next = Math.min(samples.t.length - 1, Number(slider.value) + stride);
    slider.value = String(next);
    showInstant(next);
    if (next >= samples.t.length - 1) stopPlaying();
  }, 40);
}

// ---- copy as curl ----------------------------------------------------------------------

async function copyCurl(which) {
  flushFormula();
  let command;
  try {
    command = which === "plan" ? curl("POST", "/v1/plans", currentPlanBody()) : curl("POST", "/v1/simulations", simulationBody());
  } catch (err) {
    showMessage(err.message);
    return;
  }
  $("curl-box").hidden = false;
  $("curl-text").textContent = command;
  $("curl-text").dataset.which = which;
  let note = "The request as a curl command";
  try {
    await navigator.clipboard.writeText(command);
    note += " (copied to the clipboard)";
  } catch (err) {
    note += " (select it to copy: this browser did not allow the clipboard)";
  }
  $("curl-note").textContent = note + (apiKey() ? "; it contains your API key." : ".");
}

// ---- start -----------------------------------------------------------------------------

async function loadPaper() {
  clearMessage();
  try {
    const ex = await call("GET", "/v1/examples/paper");
    state.plan = null;
    state.result = null;
    $("plan-summary").hidden = true;
    $("sim-summary").hidden = true;
    $("plots").replaceChildren();
    $("player").hidden = true;
    showCloseup(false);
    const sim = ex.simulation || {};
    setBody(ex.plan, { simSettings: { cycles: sim.cycles, settings: sim.settings, max_duration_s: sim.max_duration_s } });
    applySimSettings();
    showMessage(ex.notes.join(" "), { kind: "info" });
  } catch (err) {
    report(err);
  }
}

function start() {
  $("api-key").value = apiKey();
  $("key-form").addEventListener("submit", (event) => event.preventDefault());
  $("api-key").addEventListener("input", () => setApiKey($("api-key").value.trim()));
  $("load-paper").addEventListener("click", loadPaper);
  $("body").addEventListener("input", onBodyInput);
  $("formula").addEventListener("input", onFormulaInput);
  $("plan-btn").addEventListener("click", plan);
  $("simulate-btn").addEventListener("click", simulate);
  $("cancel-btn").addEventListener("click", cancel);
  $("curl-plan-btn").addEventListener("click", () => copyCurl("plan"));
  $("curl-sim-btn").addEventListener("click", () => copyCurl("simulation"));
  $("time-slider").addEventListener("input", () => { stopPlaying(); showInstant(Number($("time-slider").value)); });
  $("play-btn").addEventListener("click", togglePlay);
  $("plots").addEventListener("click", openSvg);
  fetch("/ui/model.json").then((r) => (r.ok ? r.json() : null)).then((m) => { state.model = m; }, () => {});
  showMessage("Load the paper's example, or paste a POST /v1/plans body, then Plan and Simulate.", { kind: "info" });
  document.body.dataset.ready = "true";
}

start();
