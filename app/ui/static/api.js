// Talking to the service: the API key, requests, problem details in plain words, curl,
// and server-sent events read through fetch (EventSource cannot send the API key).

const KEY = "mitl-planner.api-key";

export function apiKey() {
  return sessionStorage.getItem(KEY) || "";
}

export function setApiKey(value) {
  if (value) sessionStorage.setItem(KEY, value);
  else sessionStorage.removeItem(KEY);
}

function headers(json) {
  const h = {};
  if (json) h["Content-Type"] = "application/json";
  const key = apiKey();
  if (key) h["Authorization"] = "Bearer " + key;
  return h;
}

/** A failed request: `status`, the problem body (or null) and a plain-words `text`. */
export class ApiError extends Error {
  constructor(status, problem, text, retryAfter) {
    super(text);
    this.status = status;
    this.problem = problem;
    this.retryAfter = retryAfter;
  }
}

/** Send a request; resolve to the parsed JSON (or a Blob), reject with an ApiError. */
export async function call(method, path, body, { blob = false } = {}) {
  let response;
  try {
    response = await fetch(path, {
      method,
      headers: headers(body !== undefined),
      body: body === undefined ? undefined : JSON.stringify(body),
    });
  } catch (err) {
    throw new ApiError(0, null, "The server did not answer: is it still running? (" + err.message + ")");
  }
  if (response.ok) {
    if (blob) return response.blob();
    if (response.status === 204) return null;
    return response.json();
  }
  let problem = null;
  try {
    problem = await response.json();
  } catch (err) {
    problem = null;
  }
  const retry = response.headers.get("Retry-After");
  throw new ApiError(response.status, problem, inWords(response.status, problem, retry), retry);
}

function kindOf(problem) {
  const t = (problem && problem.type) || "";
  return t.startsWith("urn:mitl-planner:problem:") ? t.slice("urn:mitl-planner:problem:".length) : "";
}

function stripField(detail) {
  // "formula: unexpected ..." -> "unexpected ..."
  return String(detail || "").replace(/^[A-Za-z_.]+: /, "");
}

/** A problem+json answer as a sentence a person reads. */
export function inWords(status, problem, retryAfter) {
  const kind = kindOf(problem);
  const detail = problem && problem.detail ? String(problem.detail) : "";
  const later = retryAfter ? ` Try again in ${retryAfter} s.` : " Try again shortly.";
  switch (kind) {
    case "unauthorized":
      return apiKey()
        ? "The server refused the API key: check the key in the “API key” field at the top."
        : "This server needs an API key: type it in the “API key” field at the top " +
          "(it is sent as “Authorization: Bearer <key>” and kept in this tab only).";
    case "validation": {
      const errors = (problem && problem.errors) || [];
      if (errors.length && errors[0].type === "json_invalid") return "The request body is not valid JSON: " + detail;
      const items = errors.slice(0, 6).map((e) => {
        const where = (e.loc || []).filter((x) => x !== "body").join(".") || "the body";
        return `${where}: ${e.msg}`;
      });
      const more = errors.length > 6 ? ` (and ${errors.length - 6} more)` : "";
      return "The request is not what the server expects — " + (items.join("; ") || detail) + more + ".";
    }
    case "formula-syntax":
      return `The formula does not parse at line ${problem.line}, column ${problem.column}: ${stripField(detail)}.`;
    case "formula-invalid":
      return `The formula is not valid MITL (line ${problem.line}, column ${problem.column}): ${stripField(detail)}.`;
    case "formula-too-long":
      return "The formula is longer than this server accepts: " + stripField(detail) + ".";
    case "formula-too-deep":
      return "The formula nests deeper than this server accepts: " + stripField(detail) + ".";
    case "workspace-invalid":
      return "The workspace is not valid: " + detail;
    case "initial-pose":
      return "The initial position is not inside its region (Definition 1): " + detail;
    case "word-invalid":
      return "The timed word is not valid: " + detail;
    case "budget-exceeded":
      return "Planning stopped at its budget: " + detail + ". A smaller grid or a simpler formula needs less.";
    case "planner-error":
      return "The planner could not answer: " + detail;
    case "busy":
      return "Every planner is busy right now." + later;
    case "queue-full":
      return "Too many simulations are waiting already." + later;
    case "payload-too-large":
      return "The request is larger than this server accepts: " + detail + ".";
    case "simulation-too-long":
      return "The simulation would run too long: " + detail + ".";
    case "idempotency-conflict":
      return "That Idempotency-Key was used before with another body: " + detail;
    case "job-state":
      return "The job cannot do that now: " + detail + (problem.job_error ? ` (${problem.job_error})` : "");
    case "not-found":
      return "Not found: " + detail + (detail.includes("job") ? " (the job may have expired or been deleted)." : "");
    case "jobs-unavailable":
      return "The job system is not available: " + detail + "." + later;
    case "method-not-allowed":
      return "The server does not allow this request: " + detail;
    case "internal":
      return "The server failed unexpectedly (" + detail + "). The error is in the server's log.";
    default:
      if (problem && (problem.title || problem.detail)) {
        return [problem.title, problem.detail].filter(Boolean).join(": ");
      }
      return `The server answered HTTP ${status} without an explanation.`;
  }
}

function shellQuote(text) {
  return "'" + String(text).replace(/'/g, "'\\''") + "'";
}

/** The request as a curl command (with the API key when one is set). */
export function curl(method, path, body) {
  const url = new URL(path, window.location.href).href;
  const parts = ["curl -sS"];
  if (method !== "GET") parts.push("-X " + method);
  parts.push(shellQuote(url));
  const key = apiKey();
  if (key) parts.push("-H " + shellQuote("Authorization: Bearer " + key));
  if (body !== undefined) {
    parts.push("-H 'Content-Type: application/json'");
    parts.push("--data-binary " + shellQuote(JSON.stringify(body)));
  }
  return parts.join(" \\\n  ");
}

/**
 * Follow a job's server-sent events; call onEvent(name, data) for each; resolve with the
 * last event's data when the stream ends. `signal` aborts it.
 */
export async function followEvents(path, onEvent, signal) {
  let response;
  try {
    response = await fetch(path, { headers: { ...headers(false), Accept: "text/event-stream" }, signal });
  } catch (err) {
    if (err.name === "AbortError") return null;
    throw new ApiError(0, null, "The event stream broke off: " + err.message);
  }
  if (!response.ok) {
    let problem = null;
    try { problem = await response.json(); } catch (err) { problem = null; }
    throw new ApiError(response.status, problem, inWords(response.status, problem, null));
  }
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffer = "";
  let last = null;
  for (;;) {
    let chunk;
    try {
      chunk = await reader.read();
    } catch (err) {
      if (err.name === "AbortError") return last;
      throw new ApiError(0, null, "The event stream broke off: " + err.message);
    }
    if (chunk.done) break;
    buffer += decoder.decode(chunk.value, { stream: true });
    let cut;
    while ((cut = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, cut);
      buffer = buffer.slice(cut + 2);
      let name = "message";
      const data = [];
      for (const line of block.split("\n")) {
        if (line.startsWith("event:")) name = line.slice(6).trim();
        else if (line.startsWith("data:")) data.push(line.slice(5).trimStart());
      }
      if (!data.length) continue;
      last = JSON.parse(data.join("\n"));
      onEvent(name, last);
    }
  }
  return last;
}
