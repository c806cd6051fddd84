// What the page holds between events, shared by its modules, and a shorthand for its nodes.

export const $ = (id) => document.getElementById(id);

export const state = {
  body: null, // the POST /v1/plans body being edited
  // the POST /v1/simulations body but its task: {cycles, settings, max_duration_s}, shown by
  // the controls and the settings' JSON
  simSettings: { cycles: 1, settings: {} },
  runBody: null, // the body of the simulation shown
  kept: null, // {result, body}: a run kept to compare the next ones with
  workspaceKey: "", preview: null, view: null,
  plan: null, job: null, result: null, model: null,
  fixedRun: null, // a run simulated as given (the paper's printed run), not planned
  abort: null, timer: null, playing: false,
};
