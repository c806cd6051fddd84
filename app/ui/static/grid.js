// The workspace drawn to scale in SVG (x to the right, y up, metres), the planned run, the
// executed path, and the object with its grasp points at one instant.

const NS = "http://www.w3.org/2000/svg";
// The fixed palette, shared with sim/figures/plots.py (workspace.png): a label named after one of
// these colours gets it, the others take OTHERS in the order of their sorted names. A label's
// name never becomes a colour itself (a name like "var(--a)" would pass CSS.supports).
export const NAMED = { green: "#2ca02c", blue: "#1f77b4", red: "#d62728", orange: "#ff7f0e", purple: "#9467bd", yellow: "#e5c700" };
export const OTHERS = ["#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"];
export const OBSTACLE = "#5d6670";

export function el(name, attrs = {}, parent = null, text = null) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== null) node.textContent = text;
  if (parent) parent.appendChild(node);
  return node;
}

/** Each label's colour from the fixed palette (names sorted; obstacles excluded). */
export function labelColours(names, obstacles) {
  const out = new Map();
  let k = 0;
  for (const n of [...names].sort()) {
    if (obstacles.has(n)) { out.set(n, OBSTACLE); continue; }
    out.set(n, Object.prototype.hasOwnProperty.call(NAMED, n) ? NAMED[n] : OTHERS[k++ % OTHERS.length]);
  }
  return out;
}

export function fmtTime(exact, approx) {
  if (exact !== undefined && exact !== null && /^-?\d+(\.\d+)?$/.test(String(exact))) return `${exact} s`;
  const t = Number(approx);
  return `${Number.isInteger(t) ? t : t.toFixed(2)} s`;
}

/**
 * Draw the regions of a /v1/workspaces/preview answer. Returns the view: the mapping from
 * metres to pixels, used by the other drawing functions.
 */
export function drawWorkspace(svg, preview, { obstacles = ["obs"], initialRegion = null, initialPosition = null, layer = null } = {}) {
  svg.replaceChildren();
  // a 3-D grid: its z layers side by side, or the one layer asked for
  const all = preview.planar ? [0] : [...new Set(preview.regions.map((r) => r.index[2]))].sort((a, b) => a - b);
  const layers = layer === null || preview.planar || !all.includes(layer) ? all : [layer];
  const regions = preview.planar ? preview.regions : preview.regions.filter((r) => layers.includes(r.index[2]));
  const x0 = Math.min(...regions.map((r) => r.lower[0]));
  const x1 = Math.max(...regions.map((r) => r.upper[0]));
  const y0 = Math.min(...regions.map((r) => r.lower[1]));
  const y1 = Math.max(...regions.map((r) => r.upper[1]));
  const w = x1 - x0, h = y1 - y0;
  const pad = 34, gap = 30;
  const width = 600;
  const k = (width - 2 * pad - gap * (layers.length - 1)) / (w * layers.length);
  const height = Math.round(h * k + 2 * pad + 6);
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  const layerOf = new Map(regions.map((r) => [r.id, preview.planar ? 0 : layers.indexOf(r.index[2])]));
  const view = {
    svg, preview, k, pad, height, layerOf, regions: new Map(regions.map((r) => [r.id, r])),
    px(x, layer = 0) { return pad + layer * (w * k + gap) + (x - x0) * k; },
    py(y) { return pad + (y1 - y) * k; },
    /** Pixels of the point p (m) in region's layer; null when that layer is not shown. */
    at(p, region) {
      if (region && !layerOf.has(region)) return preview.planar || layers.length === all.length ? [this.px(p[0], 0), this.py(p[1])] : null;
      const k = region ? layerOf.get(region) || 0 : 0;
      return [this.px(p[0], k), this.py(p[1])];
    },
  };
  const defs = el("defs", {}, svg);
  const hatch = el("pattern", { id: "hatch", width: 8, height: 8, patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" }, defs);
  el("rect", { width: 8, height: 8, fill: "#5d6670" }, hatch);
  el("line", { x1: 0, y1: 0, x2: 0, y2: 8, stroke: "#2e353c", "stroke-width": 3 }, hatch);
  for (const [id, colour] of [["arrow-prefix", "#1f6fd1"], ["arrow-cycle", "#e07b00"]]) {
    const m = el("marker", { id, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 5, markerHeight: 5, orient: "auto-start-reverse" }, defs);
    el("path", { d: "M0,0 L10,5 L0,10 z", fill: colour }, m);
  }
  const names = [...new Set(regions.flatMap((r) => r.labels))].sort();
  const obstacleSet = new Set(obstacles);
  const colours = labelColours(names, obstacleSet);
  const cells = el("g", { class: "cells" }, svg);
  for (const r of regions) {
    const layer = layerOf.get(r.id);
    const obstacle = r.labels.some((l) => obstacleSet.has(l));
    const free = r.labels.filter((l) => !obstacleSet.has(l));
    const fill = obstacle ? "url(#hatch)" : free.length ? colours.get(free[0]) : "#ffffff";
    const cls = ["cell", obstacle ? "obstacle" : "", r.id === initialRegion ? "initial" : ""].join(" ").trim();
    el("rect", {
      class: cls, x: view.px(r.lower[0], layer), y: view.py(r.upper[1]),
      width: (r.upper[0] - r.lower[0]) * k, height: (r.upper[1] - r.lower[1]) * k,
      fill, "fill-opacity": obstacle ? 1 : 0.45, "data-region": r.id,
    }, cells);
    const tx = view.px(r.lower[0], layer) + 5, ty = view.py(r.upper[1]) + 14;
    const cellPx = (r.upper[0] - r.lower[0]) * k;
    if (cellPx < 18) continue; // too small to write in: the colours still tell
    el("text", { class: obstacle ? "rid dark" : "rid", x: tx, y: ty, "data-region": r.id }, cells, String(r.id));
    if (r.labels.length && cellPx >= 40) {
      el("text", { class: obstacle ? "rlabel dark" : "rlabel", x: view.px(r.upper[0], layer) - 5, y: ty, "text-anchor": "end" }, cells, r.labels.join(", "));
    }
    if (r.id === initialRegion) {
      el("text", { class: "rlabel", x: tx, y: view.py(r.lower[1]) - 6, "font-weight": 700 }, cells, "start");
    }
  }
  // axes in metres and layer captions
  const axes = el("g", { class: "axes" }, svg);
  const step = niceStep(w);
  for (const layer of layers.map((_, i) => i)) {
    for (let x = Math.ceil(x0 / step) * step; x <= x1 + 1e-9; x += step) {
      el("text", { class: "axis", x: view.px(x, layer), y: view.py(y0) + 14, "text-anchor": "middle" }, axes, fmtNum(x));
    }
    if (!preview.planar) {
      el("text", { class: "axis", x: view.px(x0, layer), y: pad - 8 }, axes, `z layer ${layers[layer]}`);
    }
  }
  for (let y = Math.ceil(y0 / step) * step; y <= y1 + 1e-9; y += step) {
    el("text", { class: "axis", x: pad - 5, y: view.py(y) + 3, "text-anchor": "end" }, axes, fmtNum(y));
  }
  el("text", { class: "axis", x: view.px(x1, layers.length - 1), y: view.py(y0) + 26, "text-anchor": "end" }, axes, "x (m) →");
  el("text", { class: "axis", x: 4, y: pad - 8 }, axes, "y (m)");
  if (initialPosition) {
    const reg = initialRegion;
    const xy = view.at(initialPosition.map(Number), reg);
    if (xy) el("circle", { cx: xy[0], cy: xy[1], r: 4, fill: "#111", class: "initial-position" }, svg);
  }
  view.layers = { run: el("g", { class: "run" }, svg), exec: el("g", { class: "exec" }, svg), marker: el("g", { class: "marker" }, svg) };
  view.colours = colours;
  view.obstacles = obstacleSet;
  return view;
}

function niceStep(w) {
  for (const s of [0.5, 1, 2, 4, 5, 10, 20, 50, 100, 200, 500, 1000]) if (w / s <= 8) return s;
  return Math.pow(10, Math.ceil(Math.log10(w / 8)));
}

function fmtNum(v) {
  return Number.isInteger(v) ? String(v) : v.toFixed(1);
}

/** The planned run: the prefix solid blue, the cycle dashed orange, arrival times. */
export function drawRun(view, run) {
  const g = view.layers.run;
  g.replaceChildren();
  if (!run) return;
  const pt = (v) => view.at(v.center, v.region);
  const line = (a, b, cls, marker, shift) => {
    if (!pt(a) || !pt(b)) return; // a move to or from a layer not shown
    let [xa, ya] = pt(a), [xb, yb] = pt(b);
    const dx = xb - xa, dy = yb - ya, len = Math.hypot(dx, dy) || 1;
    const nx = (-dy / len) * shift, ny = (dx / len) * shift;
    const trim = Math.min(14, len / 3);
    el("line", {
      class: cls, x1: xa + nx + (dx / len) * trim, y1: ya + ny + (dy / len) * trim,
      x2: xb + nx - (dx / len) * trim, y2: yb + ny - (dy / len) * trim, "marker-end": `url(#${marker})`,
    }, g);
  };
  for (let i = 0; i + 1 < run.prefix.length; i++) line(run.prefix[i], run.prefix[i + 1], "run-prefix", "arrow-prefix", 0);
  const last = run.prefix[run.prefix.length - 1];
  const cyc = [last, ...run.cycle];
  for (let i = 0; i + 1 < cyc.length; i++) line(cyc[i], cyc[i + 1], "run-cycle", "arrow-cycle", 5);
  if (run.cycle.length > 1 && run.cycle[run.cycle.length - 1].region !== run.cycle[0].region) {
    line(run.cycle[run.cycle.length - 1], run.cycle[0], "run-cycle", "arrow-cycle", 5);
  }
  // arrival times, stacked per region
  const stacks = new Map();
  const visits = [...run.prefix.map((v) => [v, "prefix"]), ...run.cycle.map((v) => [v, "cycle"])];
  visits.forEach(([v, part], i) => {
    if (!pt(v)) return;
    const n = stacks.get(v.region) || 0;
    stacks.set(v.region, n + 1);
    const [x, y] = pt(v);
    el("circle", { cx: x, cy: y, r: 3.5, fill: part === "prefix" ? "#1f6fd1" : "#e07b00" }, g);
    // the prefix's times to the right of the point, the cycle's (↻) to its left: a region
    // reached in both (the cycle's end) shows both apart
    el("text", {
      class: `run-time run-visit ${part}`, x: part === "cycle" ? x - 7 : x + 7, y: y + 15 + 13 * n,
      "text-anchor": part === "cycle" ? "end" : "start",
      "data-region": v.region, "data-time": v.time_exact ?? v.time, "data-part": part, "data-index": i,
    }, g, (part === "cycle" ? "↻ " : "") + fmtTime(v.time_exact, v.time));
  });
}

/** The object's executed path (samples.p_O), over the planned run. */
export function drawExecuted(view, samples, kept = null) {
  const g = view.layers.exec;
  g.replaceChildren();
  // the run kept for comparison first, dashed, under this one
  for (const [s, cls] of [[kept, "exec-path kept"], [samples, "exec-path"]]) {
    if (!s || !s.p_O.length) continue;
    // one polyline per stretch drawn (a 3-D path leaves the layer shown, then comes back)
    const runs = [[]];
    s.p_O.forEach((p, i) => {
      const xy = p[0] === null || p[1] === null ? null : view.at(p, s.region[i] || null);
      if (!xy) { if (runs[runs.length - 1].length) runs.push([]); return; }
      runs[runs.length - 1].push(`${xy[0].toFixed(1)},${xy[1].toFixed(1)}`);
    });
    for (const pts of runs) if (pts.length > 1) el("polyline", { class: cls, points: pts.join(" ") }, g);
  }
}

function rotate(eta, r) {
  const [f, t, p] = eta.map((v) => Number(v) || 0);
  const cf = Math.cos(f), sf = Math.sin(f), ct = Math.cos(t), st = Math.sin(t), cp = Math.cos(p), sp = Math.sin(p);
  const R = [
    [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
    [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
    [-st, ct * sf, ct * cf],
  ];
  return R.map((row) => row[0] * r[0] + row[1] * r[1] + row[2] * r[2]);
}

/** The grasp points p_O + R(eta_O) r_i at sample i (world frame, m). */
export function graspPoints(samples, i, grasps) {
  const p = samples.p_O[i], eta = samples.eta_O[i];
  return grasps.map((r) => {
    const d = rotate(eta, r);
    return [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
  });
}

const AGENT_COLOURS = ["#8e24aa", "#00897b", "#f4511e", "#3949ab", "#6d4c41"];

/** The object, its desired position and the grasp points at sample i, on the grid and in the close-up. */
export function drawInstant(view, closeup, samples, i, grasps, l0) {
  const g = view.layers.marker;
  g.replaceChildren();
  const p = samples.p_O[i], pd = samples.p_d[i], reg = samples.region[i] || null;
  if (!p || p[0] === null) return;
  const pts = graspPoints(samples, i, grasps);
  if (!view.at(pd, reg)) { closeup.replaceChildren(); return; }
  const [dx, dy] = view.at(pd, reg);
  el("circle", { cx: dx, cy: dy, r: l0 * view.k, fill: "none", stroke: "#c0262d", "stroke-dasharray": "3 3", "stroke-width": 1 }, g);
  const [ox, oy] = view.at(p, reg);
  const ends = pts.map((q) => view.at(q, reg));
  el("polyline", { points: ends.map((e) => e.join(",")).join(" "), stroke: "#222", "stroke-width": 3 }, g);
  el("circle", { cx: ox, cy: oy, r: 5, fill: "#c0262d", stroke: "#fff", "stroke-width": 1.5, class: "object" }, g);
  ends.forEach(([x, y], a) => el("circle", { cx: x, cy: y, r: 2.6, fill: AGENT_COLOURS[a % AGENT_COLOURS.length], class: "grasp" }, g));
  // the close-up: 1.2 m around the object
  closeup.replaceChildren();
  // wide enough that the l0 circle stays clear of the captions at the top and the bottom
  const size = 220, span = Math.max(1.2, 3.4 * l0), s = size / span;
  const cx = (x) => size / 2 + (x - p[0]) * s, cy = (y) => size / 2 - (y - p[1]) * s;
  el("circle", { cx: cx(pd[0]), cy: cy(pd[1]), r: l0 * s, fill: "#fdf0f0", stroke: "#c0262d", "stroke-dasharray": "4 3" }, closeup);
  el("line", { x1: cx(pd[0]) - 6, y1: cy(pd[1]), x2: cx(pd[0]) + 6, y2: cy(pd[1]), stroke: "#c0262d" }, closeup);
  el("line", { x1: cx(pd[0]), y1: cy(pd[1]) - 6, x2: cx(pd[0]), y2: cy(pd[1]) + 6, stroke: "#c0262d" }, closeup);
  const order = [...pts.keys()].sort((a, b) => pts[a][0] - pts[b][0] || pts[a][1] - pts[b][1]);
  el("polyline", { points: order.map((a) => `${cx(pts[a][0])},${cy(pts[a][1])}`).join(" "), stroke: "#333", "stroke-width": 6, "stroke-linecap": "round", fill: "none" }, closeup);
  el("circle", { cx: cx(p[0]), cy: cy(p[1]), r: 4, fill: "#c0262d" }, closeup);
  pts.forEach((q, a) => {
    el("circle", { cx: cx(q[0]), cy: cy(q[1]), r: 6, fill: AGENT_COLOURS[a % AGENT_COLOURS.length], stroke: "#fff", "stroke-width": 1.5 }, closeup);
    el("text", { x: cx(q[0]), y: cy(q[1]) - 10, "font-size": 11, "text-anchor": "middle", fill: AGENT_COLOURS[a % AGENT_COLOURS.length] }, closeup, `E${a + 1}`);
  });
  const err = Math.hypot(p[0] - pd[0], p[1] - pd[1]);
  const caption = { "font-size": 11, "paint-order": "stroke", stroke: "#fbfcfd", "stroke-width": 3 };
  el("text", { ...caption, x: 6, y: 14, fill: "#333" }, closeup, `t = ${samples.t[i].toFixed(2)} s, region ${samples.region[i]}`);
  el("text", { ...caption, x: 6, y: size - 20, fill: "#333" }, closeup, `‖p_O − p_d‖ = ${err.toFixed(3)} m (l0 = ${l0} m)`);
  el("text", { ...caption, x: 6, y: size - 6, fill: "#555" }, closeup, `yaw ${(Number(samples.eta_O[i][2]) * 180 / Math.PI).toFixed(1)}°, close-up ${span.toFixed(1)} m wide`);
}

function swatch(row, cls, colour = null) {
  const sw = document.createElement("span");
  sw.className = "sw " + cls;
  if (colour) sw.style.background = colour; // CSSOM, from the palette: not a style attribute
  row.prepend(sw);
}

/** The legend of the drawing (built as nodes: label names are text, never markup). */
export function legend(node, view, { executed = false } = {}) {
  node.replaceChildren();
  const item = (text, cls, colour = null) => {
    const row = document.createElement("div");
    row.textContent = text;
    swatch(row, cls, colour);
    node.appendChild(row);
    return row;
  };
  for (const [name, colour] of view.colours) {
    if (view.obstacles.has(name)) continue;
    item(name, "sw-label", colour).dataset.label = name;
  }
  const present = [...view.obstacles].filter((n) => view.colours.has(n));
  if (present.length) item(`obstacle (${present.join(", ")})`, "sw-obstacle").id = "legend-obstacles";
  item("initial region", "sw-initial");
  item("run: prefix", "sw-prefix");
  item("run: cycle (↻, repeated)", "sw-cycle");
  if (executed) {
    item("object's path (simulated)", "sw-exec");
    item("l0 around p_d", "sw-l0");
  }
}

export { escapeHtml } from "./html.js";
