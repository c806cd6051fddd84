// The time slider: the object, its desired position and the grasp points at one instant,
// on the grid and in the close-up; Play runs through the samples.

import { drawInstant } from "./grid.js";
import { setTime } from "./replay_view.js";
import { $, state } from "./state.js";

export function setupPlayer(samples) {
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

export function showCloseup(on) {
  $("closeup").toggleAttribute("hidden", !on); // an SVG element has no .hidden property
}

export function showInstant(i) {
  const samples = state.result && state.result.execution.samples;
  if (!samples || !state.view) return;
  const grasps = (state.model && state.model.grasps) || [[0, 0, 0]];
  const l0 = Number(state.result.execution.settings.workspace.l0);
  drawInstant(state.view, $("closeup"), samples, i, grasps, l0);
  $("time-label").textContent = `t = ${samples.t[i].toFixed(2)} s`;
  setTime(samples.t[i]);
}

export function stopPlaying() {
  state.playing = false;
  clearInterval(state.timer);
  $("play-btn").textContent = "▶ Play";
  $("play-btn").dataset.playing = "false";
}

export function togglePlay() {
  const samples = state.result && state.result.execution.samples;
  if (!samples) return;
  if (state.playing) { stopPlaying(); return; }
  const slider = $("time-slider");
  if (Number(slider.value) >= samples.t.length - 1) slider.value = "0";
  state.playing = true;
  $("play-btn").textContent = "❚❚ Pause";
  $("play-btn").dataset.playing = "true";
  const stride = Math.max(1, Math.round(samples.t.length / 400));
  state.timer = setInterval(() => {
    const next = Math.min(samples.t.length - 1, Number(slider.value) + stride);
    slider.value = String(next);
    showInstant(next);
    if (next >= samples.t.length - 1) stopPlaying();
  }, 40);
}
