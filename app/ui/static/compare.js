// Two runs side by side: the one kept for comparison and the one just simulated, their
// outcomes, verdict margins (task space and joint space) and peak forces in one table; their
// paths overlaid on the workspace (grid.js draws the kept one dashed).

import { html, setHtml } from "./html.js";
import { settingsLine } from "./settings.js";

function num(v, unit = "") {
  if (v === null || v === undefined) return "—";
  const m = Number(v);
  const text = Math.abs(m) >= 0.01 || m === 0 ? m.toFixed(3) : m.toExponential(2);
  return text + (unit && unit !== "1" ? " " + unit : "");
}

function verdicts(result) {
  const s = result.execution.summary;
  const out = new Map();
  for (const v of s.verdicts || []) out.set(v.name, v);
  for (const v of (s.joint_space && s.joint_space.verdicts) || []) out.set(v.name, v);
  return out;
}

/** The comparison table (a node) of runs `a` and `b`, each {result, body}. */
export function comparison(a, b) {
  const va = verdicts(a.result), vb = verdicts(b.result);
  const names = [...new Set([...va.keys(), ...vb.keys()])];
  const cell = (v, other, larger) => {
    if (!v) return html`<td class="num">—</td>`;
    const apart = other && v.margin !== null && other.margin !== null &&
      Math.abs(v.margin - other.margin) > 1e-9 + 1e-6 * Math.abs(other.margin);
    const better = apart ? (v.margin > other.margin) === larger : null;
    return html`<td class="num ${better === null ? "" : better ? "better" : "worse"}">${v.holds ? "" : "fails · "}${num(v.margin, v.unit)}</td>`;
  };
  const rows = names.map((n) => html`<tr data-verdict="${n}"><td>${n}</td>${cell(va.get(n), vb.get(n), true)}${cell(vb.get(n), va.get(n), true)}</tr>`);
  const oa = a.result.outcome || {}, ob = b.result.outcome || {};
  const pa = a.result.execution.summary.peak_inputs || [], pb = b.result.execution.summary.peak_inputs || [];
  const peaks = pa.map((p, i) => html`<tr data-peak="${p.name}"><td>peak force, ${p.name}</td><td class="num">${num(p.force_norm, "N")}</td><td class="num">${pb[i] ? num(pb[i].force_norm, "N") : "—"}</td></tr>`);
  const node = document.createElement("div");
  node.id = "compare-box";
  setHtml(node, html`<h3>Compared with the kept run</h3>
<table id="compare"><thead><tr><th></th><th>kept: ${settingsLine(a.body)}</th><th>this run: ${settingsLine(b.body)}</th></tr></thead>
<tbody><tr data-row="outcome"><td>outcome</td><td>${oa.verdict || "—"}${oa.failed_verdict ? ` (${oa.failed_verdict})` : ""}</td><td>${ob.verdict || "—"}${ob.failed_verdict ? ` (${ob.failed_verdict})` : ""}</td></tr>
<tr data-row="time"><td>simulated</td><td class="num">${num(a.result.execution.summary.simulated_time, "s")}</td><td class="num">${num(b.result.execution.summary.simulated_time, "s")}</td></tr>
${rows}${peaks}</tbody></table>
<p class="hint">Margins: the larger is green. On the workspace the kept run's path is dashed grey.</p>`);
  return node;
}
