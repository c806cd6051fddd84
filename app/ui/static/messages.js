// The message banner: errors in plain words (with the caret of a formula error), and notes.

import { ApiError } from "./api.js";
import { html, setHtml } from "./html.js";
import { $ } from "./state.js";

export function showMessage(text, { kind = "error", status = null, extra = "" } = {}) {
  const box = $("message");
  box.className = "message" + (kind === "info" ? " info" : "");
  const code = status ? html`<span class="status">(HTTP ${status})</span>` : "";
  // a space between the words and the status: "needs less. (HTTP 422)", not "less.(HTTP 422)"
  setHtml(box, html`<span class="text">${text}</span>${code ? " " : ""}${code}${extra}`);
  box.hidden = false;
  // an error is read where it is shown: bring it into view (the page may be scrolled down)
  if (kind !== "info") box.scrollIntoView({ block: "nearest" });
}

export function clearMessage() {
  $("message").hidden = true;
}

export function caretBlock(problem) {
  if (!problem || !problem.excerpt) return "";
  return html`<pre class="caret">${problem.excerpt}</pre>`;
}

export function report(err) {
  if (err instanceof ApiError) {
    showMessage(err.message, { status: err.status || null, extra: caretBlock(err.problem) });
  } else {
    showMessage("Something went wrong in the page: " + err.message);
    console.error(err);
  }
}
