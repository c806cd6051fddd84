// The page: load or paste a task, edit its formula, plan, simulate, and look at the answers.

import { apiKey, call, curl, followEvents, setApiKey } from "./api.js";
import { drawExecuted, drawRun, drawWorkspace, legend } from "./grid.js";
import { html, setHtml } from "./html.js";
import { caretBlock, clearMessage, report, showMessage } from "./messages.js";
import { setupPlayer, showCloseup, showInstant, stopPlaying, togglePlay } from "./player.js";
import { $, state } from "./state.js";
import { givenRun, initialRegion, layerChoices, obstacles } from "./view.js";
import { renderPlan } from "./plan_view.js";
import { clearPlots, loadPictures, loadPlots, renderSimulation, setupViewer } from "./sim_view.js";
import { applyControl, buildControls, settingsLine, showControls } from "./settings.js";
import { comparison } from "./compare.js";
import { drawJointPlots } from "./robots_view.js";
import { clearReplay, setupReplay, setupReplayControls } from "./replay_view.js";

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

/** JSON indented by objects, each array of numbers or strings on one line. */
function pretty(data) {
  return JSON.stringify(data, null, 2).replace(/\[\s*\n([^\[\]{}]*?)\n\s*\]/g,
    (m, inner) => "[" + inner.split(/,\s*\n\s*/).map((x) => x.trim()).join(", ") + "]");
}

function setBody(body, { simSettings = null } = {}) {
  state.body = body;
  if (simSettings) state.simSettings = simSettings;
  $("body").value = pretty(body);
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
    let data, pasted = false;
    try {
      data = readBody();
    } catch (err) {
      if (err.message === "empty") { bodyStatus("", true); return; }
      bodyStatus("Not valid JSON: " + err.message, false);
      return;
    }
    if (data.plan && typeof data.plan === "object") {
      // a POST /v1/simulations body: keep its settings, edit its plan
      state.simSettings = simPart(data);
      applySimSettings();
      pasted = true;
      data = data.plan;
      $("body").value = pretty(data);
    }
    state.body = data;
    if (document.activeElement !== $("formula")) $("formula").value = data.formula || "";
    bodyChanged();
    if (pasted) bodyStatus("A simulation body: its plan is above, its settings are in the controls below and go with Simulate.", true);
  }, 350);
}

/** The settings part of a POST /v1/simulations body: all but the task (plan, or run...). */
function simPart(data) {
  const out = {};
  for (const [k, v] of Object.entries(data)) {
    if (!["plan", "run", "workspace", "initial", "formula"].includes(k) && v !== undefined) out[k] = v;
  }
  if (!out.settings || typeof out.settings !== "object" || Array.isArray(out.settings)) out.settings = {};
  return out;
}

/** The controls and the settings' JSON from state.simSettings. */
function applySimSettings() {
  showControls(state.simSettings);
  writeSimBody();
}

function writeSimBody() {
  if (document.activeElement !== $("sim-body")) $("sim-body").value = pretty(state.simSettings);
  simBodyStatus("", true);
}

function simBodyStatus(text, ok) {
  const node = $("sim-body-status");
  node.textContent = text;
  node.className = "body-status " + (ok ? "ok" : "error");
  $("sim-body").classList.toggle("invalid", !ok);
}

function onControl(entry, node) {
  if (applyControl(state.simSettings, entry, node)) writeSimBody();
}

/** The paper's robots: plant mujoco, robots paper, feedforward on (which they need). */
function paperRobots() {
  const s = state.simSettings.settings;
  s.plant = "mujoco";
  delete s.robots;
  s.options = { ...(s.options || {}), feedforward: true };
  applySimSettings();
}

let simBodyTimer = null;
function onSimBodyInput() {
  clearTimeout(simBodyTimer);
  simBodyTimer = setTimeout(() => {
    let data;
    try {
      data = JSON.parse($("sim-body").value.trim() || "{}");
      if (data === null || typeof data !== "object" || Array.isArray(data)) throw new SyntaxError("the settings must be a JSON object");
    } catch (err) {
      simBodyStatus("Not valid JSON (the controls keep the last valid settings): " + err.message, false);
      return;
    }
    state.simSettings = simPart(data);
    showControls(state.simSettings);
    simBodyStatus("JSON ok: the controls show it", true);
  }, 350);
}

/** Whatever was planned or simulated from another input: gone once the input changes. */
function clearResults() {
  state.plan = null;
  state.fixedRun = null;
  state.result = null;
  state.job = null;
  $("plan-summary").hidden = true;
  $("plan-summary").replaceChildren();
  $("sim-summary").hidden = true;
  $("sim-summary").replaceChildren();
  clearPlots($("plots"));
  $("player").hidden = true;
  $("progress-box").hidden = true;
  $("sim-status").textContent = "";
  delete $("sim-status").dataset.status;
  $("curl-box").hidden = true;
  $("curl-text").textContent = "";
  $("keep-btn").hidden = true;
  stopPlaying();
  showCloseup(false);
  clearReplay();
  setSimulateEnabled(true);
}

function setSimulateEnabled(on, why = "") {
  $("simulate-btn").disabled = !on;
  $("simulate-btn").title = why;
  $("simulate-hint").textContent = why;
  $("simulate-hint").hidden = !why;
}

/** Keep this run to compare the next ones with: its path stays on the grid, dashed. */
function keepRun() {
  if (!state.result || !state.runBody) return;
  state.kept = { result: state.result, body: state.runBody, job: state.job && state.job.id };
  $("kept-note").textContent = `Kept for comparison: ${settingsLine(state.runBody)}. The next simulation is shown beside it.`;
  $("kept-note").hidden = false;
  $("keep-btn").hidden = true;
  redraw();
}

function bodyChanged() {
  if (state.plan || state.result || state.job || state.fixedRun) clearResults();
  bodyStatus(state.body ? "JSON ok" : "", true);
  checkFormula();
  const key = JSON.stringify(state.body && state.body.workspace);
  if (key !== state.workspaceKey) {
    state.workspaceKey = key;
    // another workspace: a kept run no longer compares
    state.kept = null;
    $("kept-note").hidden = true;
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
  $("body").value = pretty(state.body);
  if (state.plan || state.result || state.job || state.fixedRun) { clearResults(); redraw(); }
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
    const props = out.facts.propositions;
    const known = state.preview ? new Set(state.preview.regions.flatMap((r) => r.labels)) : null;
    const unknown = known ? props.filter((q) => !known.has(q)) : [];
    node.className = "formula-status " + (unknown.length ? "warn" : "ok");
    setHtml(node, html`✓ parses: <code>${out.text.unicode}</code> — propositions: ${props.join(", ") || "none"}${unknown.length ? html`<div class="unknown" id="unknown-props">No region carries ${unknown.map((q, i) => html`${i ? ", " : ""}<code>${q}</code>`)} (the workspace's labels: ${[...known].sort().join(", ") || "none"}): a typo? As written, ${unknown.length > 1 ? "they are" : "it is"} false everywhere.</div>` : ""}`);
    $("formula").classList.remove("invalid");
  } catch (err) {
    if (seq !== parseSeq) return;
    node.className = "formula-status error";
    $("formula").classList.add("invalid");
    const p = err.problem;
    if (p && p.line) {
      setHtml(node, html`<span class="where">Line ${p.line}, column ${p.column}:</span> ${String(p.detail).replace(/^formula: /, "")}${caretBlock(p)}`);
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
    checkFormula(); // the labels it warns about are known now
  } catch (err) {
    report(err);
  }
}

function redraw() {
  if (!state.preview) return;
  $("grid-hint").hidden = true;
  const init = (state.body && state.body.initial) || {};
  layerChoices(state.preview);
  const layer = $("layer").value === "all" || $("layer").value === "" ? null : Number($("layer").value);
  state.view = drawWorkspace($("grid"), state.preview, {
    obstacles: obstacles(), initialRegion: initialRegion(), initialPosition: init.position || null, layer,
  });
  drawRun(state.view, state.plan ? state.plan.run : givenRun());
  const samples = state.result && state.result.execution.samples;
  drawExecuted(state.view, samples, state.kept && state.kept.result.execution.samples);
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
  clearResults();
  redraw();
  $("plan-btn").disabled = true;
  $("plan-summary").hidden = false;
  setHtml($("plan-summary"), html`<p>Planning…</p>`);
  try {
    state.plan = await call("POST", "/v1/plans", body);
    showPlan(state.plan);
    redraw();
  } catch (err) {
    $("plan-summary").hidden = true;
    report(err);
  } finally {
    $("plan-btn").disabled = false;
  }
}

function showPlan(p) {
  renderPlan($("plan-summary"), p);
  if (p.status !== "feasible") {
    setSimulateEnabled(false, "Nothing to simulate: the plan is infeasible (apply a relaxation, or change the task).");
  } else {
    setSimulateEnabled(true);
  }
}

/** Apply a relaxation: its formula in place of the task's, then plan it. */
function applyRelaxation(event) {
  const button = event.target.closest("button.apply");
  if (!button) return;
  $("formula").value = button.dataset.formula;
  clearTimeout(formulaTimer);
  formulaTimer = null;
  applyFormula();
  plan();
}

// ---- simulation ------------------------------------------------------------------------

function simulationBody() {
  const planBody = currentPlanBody();
  const { settings: base, ...rest } = state.simSettings;
  // the page draws the executed path and animates it: it needs the sampled traces
  const settings = { ...base, include_samples: true };
  // each plot opens full size on the page, as PNG and as SVG
  if (settings.plots !== false && !base.plot_formats) settings.plot_formats = ["png", "svg"];
  const task = state.fixedRun
    ? { run: state.fixedRun, workspace: planBody.workspace, initial: planBody.initial, formula: planBody.formula }
    : { plan: planBody };
  const body = { ...task, ...rest, settings };
  if (body.run && body.initial === undefined) delete body.initial;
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
  state.result = null;
  redraw();
  $("simulate-btn").disabled = true;
  $("progress-box").hidden = false;
  $("progress").value = 0;
  $("sim-status").textContent = "submitting…";
  $("sim-summary").hidden = true;
  $("player").hidden = true;
  showCloseup(false);
  clearPlots($("plots"));
  try {
    const job = await call("POST", "/v1/simulations", body);
    state.job = job;
    state.runBody = body;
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
        showPlan(state.plan);
      }
      renderSimulation($("sim-summary"), state.result, final, body);
      if (state.kept) $("sim-summary").appendChild(comparison(state.kept, { result: state.result, body }));
      $("keep-btn").hidden = false;
      drawJointPlots($("joint-plots"), state.result);
      setupReplay(state.result);
      setupPlayer(state.result.execution.samples);
      loadPlots($("plots"), final, report, state.result.plot_axes)
        .then(() => { loadPictures($("plots"), final, report); showInstant(Number($("time-slider").value)); });
      redraw();
    } else if (final && final.status === "failed") {
      showMessage("The simulation failed: " + (final.error || "no reason was given") + ".");
    } else if (final && final.status === "cancelled") {
      showMessage("The simulation was cancelled.", { kind: "info" });
    }
  } catch (err) {
    report(err);
  } finally {
    if (!state.plan || state.plan.status === "feasible") $("simulate-btn").disabled = false;
    $("cancel-btn").hidden = true;
    state.abort = null;
  }
}

function showJob(job) {
  if (!job) return;
  $("progress").value = job.progress || 0;
  const pct = Math.round((job.progress || 0) * 100);
  // a failure's reason is said once, in the message above, not here too
  $("sim-status").textContent = job.status === "failed" ? "failed" : `${job.status}, ${pct} %`;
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
    clearResults();
    const sim = ex.simulation || {};
    setBody(ex.plan, { simSettings: simPart(sim) });
    applySimSettings();
    showMessage(ex.notes.join(" "), { kind: "info" });
  } catch (err) {
    report(err);
  }
}

async function loadPrinted() {
  clearMessage();
  try {
    const ex = await call("GET", "/v1/examples/paper");
    const sim = ex.printed_run;
    clearResults();
    const { run, cycles, settings, ...task } = sim;
    setBody({ ...task, transitions: ex.plan.transitions }, { simSettings: simPart({ cycles, settings }) });
    applySimSettings();
    state.fixedRun = run;
    redraw();
    showMessage("The paper's printed run (green at 35 s, blue at 50 s), drawn as given: Simulate executes " +
      "it as it is; Plan finds the optimal run instead (40 s).", { kind: "info" });
  } catch (err) {
    report(err);
  }
}

function start() {
  $("api-key").value = apiKey();
  $("key-form").addEventListener("submit", (event) => event.preventDefault());
  $("api-key").addEventListener("input", () => setApiKey($("api-key").value.trim()));
  $("load-paper").addEventListener("click", loadPaper);
  $("load-printed").addEventListener("click", loadPrinted);
  $("layer").addEventListener("change", redraw);
  $("body").addEventListener("input", onBodyInput);
  $("formula").addEventListener("input", onFormulaInput);
  $("plan-btn").addEventListener("click", plan);
  $("simulate-btn").addEventListener("click", simulate);
  $("cancel-btn").addEventListener("click", cancel);
  $("curl-plan-btn").addEventListener("click", () => copyCurl("plan"));
  $("curl-sim-btn").addEventListener("click", () => copyCurl("simulation"));
  $("time-slider").addEventListener("input", () => { stopPlaying(); showInstant(Number($("time-slider").value)); });
  $("play-btn").addEventListener("click", togglePlay);
  buildControls($("sim-controls"), onControl);
  applySimSettings();
  $("sim-body").addEventListener("input", onSimBodyInput);
  $("robots-btn").addEventListener("click", paperRobots);
  $("keep-btn").addEventListener("click", keepRun);
  setupReplayControls();
  $("plan-summary").addEventListener("click", applyRelaxation);
  setupViewer();
  fetch("/ui/model.json").then((r) => (r.ok ? r.json() : null)).then((m) => { state.model = m; }, () => {});
  showMessage("Load the paper's example, or paste a POST /v1/plans body, then Plan and Simulate.", { kind: "info" });
  document.body.dataset.ready = "true";
}

start();
