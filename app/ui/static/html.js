// Markup from templates whose every interpolation is escaped: `html` returns a Safe string;
// a Safe value (or a list of them) is inserted as it is, anything else as text. The page
// sets innerHTML only from Safe strings, and never writes a style attribute: colours are
// set through the CSSOM from the fixed palette (the page's Content-Security-Policy has no
// 'unsafe-inline' for scripts or styles).

export class Safe {
  constructor(text) { this.text = text; }
  toString() { return this.text; }
}

export function escapeHtml(text) {
  return String(text).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
}

function piece(v) {
  if (v instanceof Safe) return v.text;
  if (Array.isArray(v)) return v.map(piece).join("");
  if (v === null || v === undefined || v === false) return "";
  return escapeHtml(v);
}

/** html`<p>${text}</p>`: the template with each value escaped (Safe values kept). */
export function html(strings, ...values) {
  let out = strings[0];
  values.forEach((v, i) => { out += piece(v) + strings[i + 1]; });
  return new Safe(out);
}

/** Put Safe markup into a node (anything else is refused). */
export function setHtml(node, markup) {
  if (!(markup instanceof Safe)) throw new TypeError("setHtml takes markup built by html``");
  node.innerHTML = markup.text;
}
