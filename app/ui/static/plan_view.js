// The plan's answer on the page: its objective and run, or, for an infeasible task, the
// diagnosis as tables (each goal's earliest reach, each relaxation with its formula and
// objective and an Apply button), the planner's own explanation folded away below.

import { fmtTime } from "./grid.js";
import { html, setHtml } from "./html.js";

const CAUSES = {
  completion: "a run satisfies the task, but none completes it",
  waiting: "the task needs the robots to wait in a region (stay loops)",
  deadline: "a deadline is too tight: without the deadlines the task is feasible",
  invariants: "the invariants (G …) alone cannot be kept",
  conjunct: "one part of the task cannot be met together with the invariants",
  conflict: "each part is feasible alone, not all together",
  unknown: "the diagnosis ran out of its budget before it found the cause",
};

function fmtReach(time, exact) {
  return time === null || time === undefined ? "never" : fmtTime(exact, time);
}

function diagnosisView(d) {
  const parts = [html`<p class="lead" id="diagnosis-cause"><strong>Why:</strong> ${CAUSES[d.cause] || d.cause}.</p>`];
  if (d.reach && d.reach.length) {
    const rows = d.reach.map((r) => html`<tr><td><code>${r.proposition}</code></td><td class="num">${fmtReach(r.time, r.time_exact)}</td><td class="num">${r.region ?? "—"}</td><td class="num">${fmtReach(r.time_ignoring_invariants, null)}</td></tr>`);
    parts.push(html`<h3>Earliest reach of each goal</h3><table id="reach"><thead><tr><th>goal</th><th>earliest</th><th>region</th><th>ignoring the invariants</th></tr></thead><tbody>${rows}</tbody></table>`);
  }
  if (d.relaxations && d.relaxations.length) {
    const rows = d.relaxations.map((r, i) => {
      const what = r.kind === "factor" ? `every deadline × ${r.value_exact}`
        : r.kind === "increase" ? `every deadline + ${r.value_exact} s`
          : `deadline ${r.deadline} raised to ${r.value_exact} s`;
      return html`<tr data-index="${i}"><td>${what}</td><td><code>${r.formula}</code></td><td class="num">${fmtTime(r.objective.value_exact, r.objective.value)}</td><td><button type="button" class="apply" data-formula="${r.formula}">Apply</button></td></tr>`;
    });
    parts.push(html`<h3>Relaxations that have a plan</h3><table id="relaxations"><thead><tr><th>relaxation</th><th>formula</th><th>objective</th><th></th></tr></thead><tbody>${rows}</tbody></table>`);
  } else if (d.waiting) {
    parts.push(html`<p>With stay loops of ${d.waiting.stay_exact} s in every region the task has a plan (objective ${fmtTime(d.waiting.objective.value_exact, d.waiting.objective.value)}): set <code>transitions.stay</code>.</p>`);
  } else {
    parts.push(html`<p class="hint">No relaxation of the deadlines has a plan.</p>`);
  }
  const failing = (d.conjuncts || []).filter((c) => c.feasible_with_invariants === false);
  if (failing.length) {
    parts.push(html`<p>Infeasible with the invariants: ${failing.map((c, i) => html`${i ? ", " : ""}<code>${c.conjunct}</code>`)}.</p>`);
  }
  if (!d.search.complete) parts.push(html`<p class="hint">The diagnosis stopped early: ${d.search.stopped || "its caps ran out"}.</p>`);
  return parts;
}

/** The plan response in the plan-summary node. */
export function renderPlan(node, p) {
  node.hidden = false;
  const parts = [];
  if (p.status === "feasible") {
    const o = p.objective;
    parts.push(html`<p class="status-line"><span class="badge good">feasible</span> <span id="objective">${o.kind === "completion" ? "completion time" : "weighted cost"}: <strong>${fmtTime(o.value_exact, o.value)}</strong></span></p>`);
    parts.push(html`<p class="hint">${o.description}; prefix ${o.prefix_cost} s, cycle ${o.cycle_cost} s${o.alpha !== null && o.alpha !== undefined ? `, α = ${o.alpha}` : ""}.</p>`);
  } else {
    parts.push(html`<p class="status-line"><span class="badge bad">infeasible</span> no run satisfies the task on this workspace</p>`);
  }
  parts.push(html`<p>Task: <code>${p.formula}</code> · from region ${p.initial_region} · shape ${p.shape}${p.obstacles && p.obstacles.length ? html` · obstacles (what G ! forbids): <span id="plan-obstacles">${p.obstacles.join(", ")}</span>` : ""}</p>`);
  if (p.diagnosis) parts.push(...diagnosisView(p.diagnosis));
  if (p.explanation) {
    parts.push(html`<details class="explanation-box"${p.diagnosis ? "" : html` open`}><summary>The planner's explanation</summary><div class="explanation" id="explanation">${p.explanation}</div></details>`);
  }
  if (p.warnings && p.warnings.length) {
    parts.push(html`<h3>Warnings</h3><ul class="warnings" id="warnings">${p.warnings.map((w) => html`<li>${w}</li>`)}</ul>`);
  }
  if (p.run) {
    const rows = [];
    const add = (v, part) => rows.push(html`<tr class="${part}"><td>${part}</td><td class="num">${v.region}</td><td class="num">${fmtTime(v.time_exact, v.time)}</td><td>${v.labels.join(", ")}</td></tr>`);
    p.run.prefix.forEach((v) => add(v, "prefix"));
    p.run.cycle.forEach((v) => add(v, "cycle"));
    parts.push(html`<h3>Run</h3><p class="hint">The prefix, then the cycle repeated every ${fmtTime(p.run.period_exact, p.run.period)}.</p><table id="visits"><thead><tr><th>part</th><th>region</th><th>arrival</th><th>labels</th></tr></thead><tbody>${rows}</tbody></table>`);
  }
  if (p.certificate) parts.push(html`<p class="hint">Certificate: ${p.certificate.verdict} (${p.certificate.checked_by}).</p>`);
  const s = p.statistics;
  parts.push(html`<p class="hint">${s.product_states} product states, ${s.product_edges} edges, ${s.clocks} clocks; ${s.seconds.toFixed(3)} s.</p>`);
  setHtml(node, html`${parts}`);
}
