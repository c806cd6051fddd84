// The simulation's settings as controls: one list (SETTINGS) says each setting's place in
// the POST /v1/simulations body, its control, the paper's default and a one-line hint; the
// table of controls, the settings' JSON beside it and the run's settings after a simulation
// are all drawn from it. A control changed writes its one path into the settings body (and
// takes it out again when it is back at its default); the JSON edited sets every control.

import { html } from "./html.js";

const MUJOCO = (s) => (s.settings && s.settings.plant) === "mujoco";

/**
 * Each setting: `id` of its control, `path` in the body (below "cycles", "settings"...),
 * `label`, `kind` (select, bool, int, number, perdof: one number or six, optional: a number
 * or empty for none), `def` (the wire default, the paper's where the paper has one), `hint`,
 * and `only` (a test on the settings body: when false the control is greyed, with `why`).
 */
export const SETTINGS = [
  { group: "Plant" },
  { id: "sim-plant", path: "settings.plant", label: "plant", kind: "select", options: ["lumped", "mujoco"], def: "lumped",
    hint: "lumped: the paper's agents as task-space bodies (fast); mujoco: the robots in the MuJoCo engine, with joint-space verdicts and pictures" },
  { id: "sim-robots", path: "settings.robots", label: "robots", kind: "select", options: ["paper", "arm6"], def: "paper",
    hint: "paper: the paper's mobile manipulators (platform x, y, yaw and two joints); arm6: a 6-joint arm on a holonomic base",
    only: MUJOCO, why: "with plant mujoco" },
  { id: "sim-timestep", path: "settings.timestep", label: "timestep (s)", kind: "number", def: 0.00025, min: 1e-5, max: 0.01, step: "any",
    hint: "MuJoCo's fixed step, at most half the weld's time constant; the funnel is checked at every step; 0.25 ms is where the paper's robots with feedforward converge",
    only: MUJOCO, why: "with plant mujoco" },
  { id: "sim-weld_timeconst", path: "settings.weld_timeconst", label: "weld time constant (s)", kind: "number", def: 0.001, min: 1e-6, step: "any",
    hint: "the grasp welds' stiffness as a physical time constant, the same at every step (not a multiple of it)",
    only: MUJOCO, why: "with plant mujoco" },
  { id: "sim-feedforward", path: "settings.options.feedforward", label: "feedforward", kind: "bool", def: false,
    hint: "not in the paper: the desired velocity fed forward; the MuJoCo robots need it to stay in the velocity funnel" },
  { group: "Run" },
  { id: "sim-cycles", path: "cycles", label: "cycles", kind: "int", def: 1, min: 1, max: 100, step: 1,
    hint: "copies of the plan's cycle executed after its prefix" },
  { id: "sim-profile", path: "settings.profile", label: "timing law", kind: "select", options: ["quintic", "cubic", "linear"], def: "quintic",
    hint: "how the desired position moves along each transition" },
  { id: "sim-seed", path: "settings.seed", label: "seed", kind: "int", def: 0, min: 0, step: 1,
    hint: "seed of the bounded disturbances" },
  { group: "Gains (the paper's)", closed: true },
  { id: "sim-g_s", path: "settings.gains.g_s", label: "g_s (1/s)", kind: "perdof", def: 0.1,
    hint: "pose gain; one number, or six (x, y, z, roll, pitch, yaw)" },
  { id: "sim-g_v", path: "settings.gains.g_v", label: "g_v", kind: "number", def: 2.5, min: 0, step: "any",
    hint: "velocity gain, > 0" },
  { id: "sim-l_s", path: "settings.gains.l_s", label: "l_s (1/s)", kind: "perdof", def: 1.0,
    hint: "decay rate of the pose funnel" },
  { id: "sim-l_v", path: "settings.gains.l_v", label: "l_v (1/s)", kind: "perdof", def: 1.0,
    hint: "decay rate of the velocity funnel" },
  { id: "sim-rho_s_inf", path: "settings.gains.rho_s_inf", label: "rho_s,inf", kind: "perdof", def: 0.01,
    hint: "the pose funnel's final width (m, rad)" },
  { id: "sim-rho_v_inf", path: "settings.gains.rho_v_inf", label: "rho_v,inf", kind: "perdof", def: 0.01,
    hint: "the velocity funnel's final width" },
  { id: "sim-rho_s0_position", path: "settings.gains.rho_s0_position", label: "rho_s0 position (m)", kind: "optional", def: null,
    placeholder: "l0", hint: "the pose funnel's start on positions; empty: the paper's rho_s0 = l0" },
  { id: "sim-rho_s0_orientation", path: "settings.gains.rho_s0_orientation", label: "rho_s0 orientation (rad)", kind: "number", def: 0.5, min: 0, step: "any",
    hint: "the pose funnel's start on orientations" },
  { group: "Output" },
  { id: "sim-rate", path: "settings.sample_rate", label: "samples/s", kind: "number", def: 20, min: 1, max: 1000, step: "any",
    hint: "rows per second of the traces drawn and played here" },
  { id: "sim-plots", path: "settings.plots", label: "plots", kind: "bool", def: true,
    hint: "render the plots (and, with mujoco, the robots' pictures)" },
  { group: "Numerics and limits" },
  { id: "sim-numerics", path: "settings.numerics", label: "numerics", kind: "select", options: ["checked", "fast"], def: "checked",
    hint: "checked: the run is repeated at a refined resolution (rtol/10, or MuJoCo's dt/2) and its verdicts must agree; fast: one run, unchecked" },
  { id: "sim-limit-force", path: "settings.limits.force", label: "force limit (N)", kind: "optional", def: null, min: 0, step: "any",
    placeholder: "none", hint: "a bound on every agent's ||f_i||: a run over it fails the verdict input_limits (the paper gives none)" },
  { id: "sim-limit-torque", path: "settings.limits.torque", label: "torque limit (N m)", kind: "optional", def: null, min: 0, step: "any",
    placeholder: "none", hint: "a bound on every agent's ||tau_i||, judged by input_limits like the force" },
];

const ENTRIES = SETTINGS.filter((s) => s.id);

function lookup(obj, path) {
  let v = obj;
  for (const key of path.split(".")) {
    if (v === null || typeof v !== "object" || !(key in v)) return undefined;
    v = v[key];
  }
  return v;
}

function assign(obj, path, value) {
  const keys = path.split(".");
  const chain = [obj];
  let v = obj;
  for (const key of keys.slice(0, -1)) {
    if (v[key] === null || typeof v[key] !== "object" || Array.isArray(v[key])) v[key] = {};
    v = v[key];
    chain.push(v);
  }
  const last = keys[keys.length - 1];
  if (value === undefined) {
    delete v[last];
    // an object left empty goes too ({"options": {}} says nothing)
    for (let k = keys.length - 2; k >= 0; k -= 1) {
      if (Object.keys(chain[k + 1]).length) break;
      delete chain[k][keys[k]];
    }
  } else {
    v[last] = value;
  }
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

/** A value as its control shows it. */
function shown(entry, value) {
  if (value === undefined || value === null) return entry.kind === "optional" ? "" : shown(entry, entry.def);
  if (Array.isArray(value)) return value.join(", ");
  return String(value);
}

/** What a control holds, as the body's value: [ok, value or why not]. */
function readControl(entry, node) {
  if (entry.kind === "bool") return [true, node.checked];
  if (entry.kind === "select") return [true, node.value];
  const text = node.value.trim();
  if (entry.kind === "optional" && text === "") return [true, null];
  const parts = entry.kind === "perdof" ? text.split(/[\s,]+/).filter(Boolean) : [text];
  const numbers = parts.map(Number);
  if (!parts.length || numbers.some((x) => !Number.isFinite(x))) {
    return [false, entry.kind === "perdof" ? "one number, or six separated by commas" : "a number"];
  }
  if (entry.kind === "perdof" && numbers.length !== 1 && numbers.length !== 6) return [false, "one number, or six"];
  if (entry.kind === "int" && !Number.isInteger(numbers[0])) return [false, "a whole number"];
  if (entry.min !== undefined && numbers.some((x) => x < entry.min)) return [false, `at least ${entry.min}`];
  if (entry.max !== undefined && numbers.some((x) => x > entry.max)) return [false, `at most ${entry.max}`];
  return [true, numbers.length === 1 ? numbers[0] : numbers];
}

/** The table of controls, built once into `table`. */
export function buildControls(table, onChange) {
  const body = document.createElement("tbody");
  let group = "";
  for (const s of SETTINGS) {
    const tr = document.createElement("tr");
    if (s.group) {
      group = s.group;
      const th = document.createElement("th");
      th.colSpan = 2;
      th.className = "group";
      const toggle = document.createElement("button");
      toggle.type = "button";
      toggle.className = "group-toggle";
      toggle.dataset.group = group;
      toggle.setAttribute("aria-expanded", s.closed ? "false" : "true");
      toggle.textContent = group;
      toggle.addEventListener("click", () => openGroup(table, toggle.dataset.group, toggle.getAttribute("aria-expanded") !== "true"));
      th.appendChild(toggle);
      tr.appendChild(th);
      body.appendChild(tr);
      continue;
    }
    tr.dataset.setting = s.path;
    tr.dataset.group = group;
    if (SETTINGS.find((g) => g.group === group).closed) tr.classList.add("closed");
    const name = document.createElement("td");
    const label = document.createElement("label");
    label.htmlFor = s.id;
    label.textContent = s.label;
    name.appendChild(label);
    const cell = document.createElement("td");
    let input;
    if (s.kind === "select") {
      input = document.createElement("select");
      for (const o of s.options) {
        const opt = document.createElement("option");
        opt.value = o;
        opt.textContent = o;
        input.appendChild(opt);
      }
    } else {
      input = document.createElement("input");
      if (s.kind === "bool") input.type = "checkbox";
      else if (s.kind === "int") { input.type = "number"; input.step = "1"; }
      else { input.type = "text"; input.inputMode = "decimal"; input.spellcheck = false; }
      if (s.kind === "int") {
        if (s.min !== undefined) input.min = String(s.min);
        if (s.max !== undefined) input.max = String(s.max);
      }
      if (s.placeholder) input.placeholder = s.placeholder;
    }
    input.id = s.id;
    input.dataset.path = s.path;
    input.title = s.hint;
    input.addEventListener(s.kind === "bool" || s.kind === "select" ? "change" : "input", () => onChange(s, input));
    cell.appendChild(input);
    const why = document.createElement("span");
    why.className = "control-error";
    why.id = s.id + "-error";
    cell.appendChild(why);
    const def = document.createElement("span");
    def.className = "default";
    def.textContent = `default ${s.def === null ? s.placeholder : shown(s, s.def)}`;
    const hint = document.createElement("div");
    hint.className = "hint";
    hint.id = s.id + "-hint";
    hint.textContent = s.hint + (s.why ? ` (${s.why})` : "");
    cell.append(def, hint);
    tr.append(name, cell);
    body.appendChild(tr);
  }
  table.replaceChildren(body);
}

/** Show (or fold) the rows of a group of settings. */
function openGroup(table, group, open) {
  for (const b of table.querySelectorAll("button.group-toggle")) {
    if (b.dataset.group === group) b.setAttribute("aria-expanded", open ? "true" : "false");
  }
  for (const tr of table.querySelectorAll("tr[data-group]")) {
    if (tr.dataset.group === group) tr.classList.toggle("closed", !open);
  }
}

/** Every control from the settings body `sim` ({cycles, settings, max_duration_s}). */
export function showControls(sim) {
  for (const s of ENTRIES) {
    const node = document.getElementById(s.id);
    const value = lookup(sim, s.path);
    if (s.kind === "bool") {
      node.checked = value === undefined ? s.def : Boolean(value);
    } else if (s.kind === "select") {
      const want = value === undefined ? s.def : String(value);
      // a value the list does not have (pasted): kept and shown as it is; the server judges it
      if (![...node.options].some((o) => o.value === want)) {
        const opt = document.createElement("option");
        opt.value = want;
        opt.textContent = want;
        opt.dataset.pasted = "true";
        node.appendChild(opt);
      }
      node.value = want;
    } else if (document.activeElement !== node) {
      node.value = shown(s, value);
    }
    node.classList.remove("invalid");
    document.getElementById(s.id + "-error").textContent = "";
    // a setting away from its default is never folded away
    const row = node.closest("tr");
    if (value !== undefined && !same(value, s.def) && row.classList.contains("closed")) {
      openGroup(node.closest("table"), row.dataset.group, true);
    }
  }
  refreshOnly(sim);
}

/** Grey the controls that do not apply to these settings (robots without mujoco...). */
export function refreshOnly(sim) {
  for (const s of ENTRIES) {
    const node = document.getElementById(s.id);
    const off = s.only ? !s.only(sim) : false;
    node.closest("tr").classList.toggle("inactive", off);
  }
}

/** A control changed: its value into `sim` (out when at its default); false when invalid. */
export function applyControl(sim, entry, node) {
  const [ok, value] = readControl(entry, node);
  node.classList.toggle("invalid", !ok);
  document.getElementById(entry.id + "-error").textContent = ok ? "" : value;
  if (!ok) return false;
  assign(sim, entry.path, same(value, entry.def) ? undefined : value);
  refreshOnly(sim);
  return true;
}

/** The settings a run used: each setting's value in `body` (a POST /v1/simulations body),
 * those away from the default marked. */
export function runSettings(body) {
  const rows = ENTRIES.map((s) => {
    const v = lookup(body, s.path);
    const value = v === undefined ? s.def : v;
    const changed = v !== undefined && !same(v, s.def);
    const off = s.only && !s.only(body);
    return html`<tr class="${changed ? "changed" : ""}${off ? " inactive" : ""}" data-setting="${s.path}"><td>${s.label}</td><td class="num">${value === null ? s.placeholder : shown(s, value)}</td><td class="hint">${changed ? "changed" : off ? "not used" : "default"}</td></tr>`;
  });
  return html`<details id="run-settings-box"><summary>Settings of this run</summary><table id="run-settings"><tbody>${rows}</tbody></table></details>`;
}

/** One line of the settings that matter most, for the summary's head. */
export function settingsLine(body) {
  const s = body.settings || {};
  const plant = s.plant || "lumped";
  const parts = [plant === "mujoco" ? `MuJoCo, robots ${s.robots || "paper"}, dt = ${s.timestep || 0.00025} s` : "lumped plant"];
  parts.push((s.options && s.options.feedforward) ? "feedforward on" : "no feedforward");
  const g = s.gains || {};
  const changed = ENTRIES.filter((e) => e.path.startsWith("settings.gains.") && g[e.path.split(".").pop()] !== undefined);
  parts.push(changed.length ? "gains: " + changed.map((e) => `${e.label.split(" ")[0]} = ${shown(e, g[e.path.split(".").pop()])}`).join(", ") : "the paper's gains");
  return parts.join(" · ");
}
