// What the drawing shows besides the workspace: the obstacles, the start, a given run, the
// z layers of a 3-D grid.

import { $, state } from "./state.js";

/** What the task forbids: the simulation's own list, else the plan's (its invariants' G !p). */
export function obstacles() {
  const run = state.result && state.result.execution.settings.obstacles;
  if (run) return run;
  const s = state.simSettings && state.simSettings.settings;
  if (s && s.obstacles) return s.obstacles;
  if (state.plan && state.plan.obstacles) return state.plan.obstacles;
  return ["obs"];
}

export function initialRegion() {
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

/** The given run with each visit's centre and labels from the workspace (as a plan has them). */
export function givenRun() {
  const run = state.fixedRun;
  if (!run || !state.preview) return null;
  const regions = new Map(state.preview.regions.map((r) => [r.id, r]));
  const visit = (v) => {
    const r = regions.get(v.region);
    return { ...v, center: r ? r.center : [0, 0, 0], labels: r ? r.labels : [] };
  };
  return { ...run, prefix: run.prefix.map(visit), cycle: run.cycle.map(visit) };
}

/** The z layers of a 3-D workspace in the layer chooser (hidden for a planar one). */
export function layerChoices(preview) {
  const box = $("layer-box"), select = $("layer");
  if (preview.planar) { box.hidden = true; return; }
  const layers = [...new Set(preview.regions.map((r) => r.index[2]))].sort((a, b) => a - b);
  const want = ["all", ...layers.map(String)];
  if ([...select.options].map((o) => o.value).join() !== want.join()) {
    const keep = select.value;
    select.replaceChildren(...want.map((v) => {
      const o = document.createElement("option");
      o.value = v;
      o.textContent = v === "all" ? "all, side by side" : `layer ${v}`;
      return o;
    }));
    select.value = want.includes(keep) ? keep : layers.length > 3 ? String(layers[0]) : "all";
  }
  box.hidden = false;
}
