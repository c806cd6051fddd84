// The robots (settings.plant "mujoco") on the page: the joint-space verdicts with their
// margins and first failures, which robot failed first, and the joint plots (each robot's
// angles against their ranges, and its joint torques J_i^T u_i), drawn here as SVG with a
// cursor line at the time slider's instant.

import { html } from "./html.js";

const SVG = "http://www.w3.org/2000/svg";

const JOINT_VERDICTS = {
  joint_limits: "every arm joint inside its range",
  manipulability: "each robot away from a singularity (smallest singular value of J_i)",
  robot_collisions: "no two robots' bodies meet",
  obstacle_collisions: "no robot body in an obstacle cell",
  within_L_hat: "every body within L̂ of the object (the partition's assumption)",
};

function num(v, unit) {
  if (v === null || v === undefined) return "—";
  const m = Number(v);
  const text = Math.abs(m) >= 0.01 || m === 0 ? m.toFixed(3) : m.toExponential(2);
  return `${text}${unit && unit !== "1" ? " " + unit : ""}`;
}

const at = (t) => (t === null || t === undefined ? "—" : `${Number(t).toFixed(2)} s`);

/** The joint-space section of the summary (a Safe string). */
export function renderRobots(result) {
  const js = result.execution.summary.joint_space;
  const robots = result.execution.robots || {};
  const first = js.first_failure;
  const head = first
    ? html`<div class="outcome bad" id="robots-outcome" data-state="violated"><p class="status-line"><span class="badge bad">robot ${first.robot} failed first</span> <strong>${first.verdict}</strong> at t = ${Number(first.time).toFixed(3)} s: ${first.why}</p></div>`
    : html`<div class="outcome good" id="robots-outcome" data-state="satisfied"><p class="status-line"><span class="badge good">every joint-space verdict holds</span> no robot failed</p></div>`;
  const rows = js.verdicts.map((v) => {
    const badge = v.holds ? html`<span class="badge good">holds</span>` : html`<span class="badge bad">fails</span>`;
    const ff = v.first_failure !== null && v.first_failure !== undefined ? html`<strong>first fails at ${Number(v.first_failure).toFixed(2)} s</strong>; ` : "";
    return html`<tr class="${v.holds ? "holds" : "fails"}" data-verdict="${v.name}"><td>${v.name}</td><td>${JOINT_VERDICTS[v.name] || ""}</td><td>${badge}</td><td class="num">${num(v.margin, v.unit)}</td><td class="num">${at(v.at)}</td><td>${ff}${v.detail}</td></tr>`;
  });
  const lost = (js.unrealised_wrench || []).map((w) => `robot ${w.robot}: ${num(w.force, "N")}, ${num(w.moment, "N m")}`).join("; ");
  const model = robots.model ? html` — robots <code>${robots.model}</code>, ${robots.dof} joints each (${(robots.joint_names || []).join(", ")})` : "";
  return html`<h3 id="robots-title">Robots (MuJoCo)${model}</h3>${head}
<table id="joint-verdicts"><thead><tr><th>verdict</th><th>what</th><th></th><th>margin</th><th>worst at</th><th>detail</th></tr></thead><tbody>${rows}</tbody></table>
<p class="hint" id="robots-figures">smallest singular value ${num(js.min_singular_value, "")} · largest weld error ${num(js.max_weld_error, "m")} · wrench no joint torque produces: ${lost || "—"}</p>
<p class="hint">Each robot's platform yaw and arm joints: angles with the arm joints' ranges dashed (the platform's yaw has none), and torques (the models carry no torque limit); the cursor is the time slider's instant.</p>
<div id="joint-plots" class="joint-plots"></div>`;
}

// ---- the joint plots -----------------------------------------------------------------------

const W = 380, H = 150, PAD = { l: 46, r: 8, t: 18, b: 22 };
let cursors = []; // [{line, t0, t1}]

function el(name, attrs = {}, text = null) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== null) node.textContent = text;
  return node;
}

function finite(values) {
  return values.filter((v) => v !== null && Number.isFinite(Number(v))).map(Number);
}

/** One panel: `series` [{name, y, cls}] over `t`, with `bands` [{lo, hi, cls}]. */
function panel(title, t, series, bands, unit) {
  const svg = el("svg", { viewBox: `0 0 ${W} ${H}`, width: W, height: H, class: "joint-plot", role: "img", "aria-label": title });
  const t0 = t[0], t1 = t[t.length - 1] > t0 ? t[t.length - 1] : t0 + 1;
  let ys = series.flatMap((s) => finite(s.y));
  for (const b of bands) ys = ys.concat([b.lo, b.hi]);
  let lo = Math.min(...ys), hi = Math.max(...ys);
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) { lo = -1; hi = 1; }
  if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
  const padY = 0.06 * (hi - lo);
  lo -= padY; hi += padY;
  const X = (v) => PAD.l + (W - PAD.l - PAD.r) * (v - t0) / (t1 - t0);
  const Y = (v) => PAD.t + (H - PAD.t - PAD.b) * (1 - (v - lo) / (hi - lo));
  svg.appendChild(el("rect", { x: PAD.l, y: PAD.t, width: W - PAD.l - PAD.r, height: H - PAD.t - PAD.b, class: "plot-frame" }));
  for (const v of [lo + padY, (lo + hi) / 2, hi - padY]) {
    svg.appendChild(el("text", { x: PAD.l - 4, y: Y(v) + 3, class: "tick", "text-anchor": "end" }, Number(v.toPrecision(3)).toString()));
  }
  svg.appendChild(el("text", { x: PAD.l, y: H - 6, class: "tick" }, `${Number(t0.toFixed(2))} s`));
  svg.appendChild(el("text", { x: W - PAD.r, y: H - 6, class: "tick", "text-anchor": "end" }, `${Number(t1.toFixed(2))} s`));
  svg.appendChild(el("text", { x: PAD.l, y: 12, class: "plot-title" }, title + (unit ? ` (${unit})` : "")));
  for (const b of bands) {
    for (const v of [b.lo, b.hi]) {
      svg.appendChild(el("line", { x1: PAD.l, x2: W - PAD.r, y1: Y(v), y2: Y(v), class: `limit ${b.cls}` }));
    }
  }
  // at most ~600 points a curve: the plot is 330 px wide
  const stride = Math.max(1, Math.floor(t.length / 600));
  series.forEach((s) => {
    const pts = [];
    for (let k = 0; k < t.length; k += stride) {
      if (s.y[k] !== null && Number.isFinite(Number(s.y[k]))) pts.push(`${X(t[k]).toFixed(1)},${Y(Number(s.y[k])).toFixed(1)}`);
    }
    svg.appendChild(el("polyline", { points: pts.join(" "), class: `curve ${s.cls}`, "data-joint": s.name }));
  });
  let lx = W - PAD.r - 4;
  for (const s of [...series].reverse()) {
    const label = el("text", { x: lx, y: 12, class: `key ${s.cls}`, "text-anchor": "end" }, s.name);
    svg.appendChild(label);
    lx -= 8 + 6.5 * s.name.length;
  }
  const line = el("line", { x1: PAD.l, x2: PAD.l, y1: PAD.t, y2: H - PAD.b, class: "cursor" });
  svg.appendChild(line);
  cursors.push({ line, X, t0, t1 });
  return svg;
}

/** Each robot's arm angles against their ranges and its joint torques, in `box`. */
export function drawJointPlots(box, result) {
  cursors = [];
  if (!box) return;
  const r = result.execution.robots;
  box.replaceChildren();
  if (!r || !r.t || r.t.length < 2) {
    box.textContent = "No joint trajectories were recorded.";
    return;
  }
  const names = r.joint_names || [];
  const limits = r.limits || [];
  const joints = names.map((n, k) => k).filter((k) => k >= 2); // yaw and the arm: angles (rad)
  r.q.forEach((q, i) => {
    const row = document.createElement("div");
    row.className = "joint-row";
    row.dataset.robot = String(i + 1);
    const angles = joints.map((k, n) => ({ name: names[k], y: q[k], cls: `j${n % 6}` }));
    const bands = joints.filter((k) => limits[k]).map((k) => ({ lo: limits[k][0], hi: limits[k][1], cls: `j${joints.indexOf(k) % 6}` }));
    row.appendChild(panel(`robot ${i + 1}: angles`, r.t, angles, bands, "rad"));
    if (r.tau && r.tau[i]) {
      const torques = joints.map((k, n) => ({ name: names[k], y: r.tau[i][k], cls: `j${n % 6}` }));
      row.appendChild(panel(`robot ${i + 1}: torques J^T u`, r.t, torques, [], "N m"));
    }
    box.appendChild(row);
  });
}

/** The cursor line of every joint plot at time `t` (s). */
export function setJointCursor(t) {
  for (const c of cursors) {
    const x = c.X(Math.min(c.t1, Math.max(c.t0, t)));
    c.line.setAttribute("x1", x.toFixed(1));
    c.line.setAttribute("x2", x.toFixed(1));
    c.line.dataset.t = String(t);
  }
}
