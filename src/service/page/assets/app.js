// filament's browser page: a client of the JSON API under /v1, nothing
// more. The server sends the same HTML for /, /sweeps/{id} and /jobs/{id};
// this script reads the path and draws that page. Live progress comes from
// the server-sent event streams, read with fetch (EventSource cannot send
// the bearer header). The token, when the server asks for one (the shell's
// <meta name="filament-token">), is asked for before the first request and
// kept in sessionStorage: for this tab, gone when it closes.
//
// A normal session makes no request that fails (Chromium logs every non-2xx
// answer as a console error): the token is asked for up front, and the form
// is checked with the API's dry run (200 with the refusal) before it posts.
"use strict";

const TOKEN_KEY = "filament-token";
// Event streams the list page keeps open at once: browsers allow six
// HTTP/1.1 connections per host, and the page still needs some for fetches.
const MAX_STREAMS = 4;
const TERMINAL = ["succeeded", "failed", "cancelled"];
// Rows a list shows at first, and how many more "Show more" adds.
const LIST_PAGE = 50;
// The API's largest page.
const MAX_PAGE = 1000;
const SVG_NS = "http://www.w3.org/2000/svg";
// The drag ratio a spec without one runs (src/sim/model.rs).
const DEFAULT_DRAG_RATIO = 1.5;

// ---------------------------------------------------------------------------
// The API.

class ApiError extends Error {
  constructor(status, body) {
    const e = (body && body.error) || {};
    super(e.message || `HTTP ${status}`);
    this.status = status;
    this.code = e.code || "";
    this.field = e.field || "";
  }
}

function token() {
  return sessionStorage.getItem(TOKEN_KEY);
}

// Whether the server wants a bearer token (the shell says).
function tokenRequired() {
  const m = document.querySelector('meta[name="filament-token"]');
  return !!m && m.content === "required";
}

function authHeaders(extra) {
  const h = Object.assign({}, extra || {});
  if (token()) h.Authorization = `Bearer ${token()}`;
  return h;
}

// A request to the API; resolves to the Response when it is 2xx, rejects
// with an ApiError otherwise (and shows the token prompt on a 401).
async function request(path, options) {
  const opts = Object.assign({}, options || {});
  opts.headers = authHeaders(opts.headers);
  const r = await fetch(path, opts);
  if (r.ok) {
    // A token accepted (or none needed): the page shows again.
    if (document.getElementById("token-prompt").hidden) main().hidden = false;
    return r;
  }
  let body = null;
  try { body = await r.json(); } catch (_) { body = null; }
  const err = new ApiError(r.status, body);
  if (r.status === 401) showTokenPrompt(token() ? "That token was refused." : "");
  throw err;
}

async function getJson(path) {
  return (await request(path, { headers: { Accept: "application/json" } })).json();
}

async function postJson(path, value) {
  const r = await request(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", Accept: "application/json" },
    body: value === undefined ? undefined : JSON.stringify(value),
  });
  return r.status === 204 ? null : r.json();
}

// Reads a server-sent event stream, calling onEvent(name, data) for each
// event; resolves when the server closes it, rejects when `signal` aborts.
async function followEvents(path, onEvent, signal) {
  const r = await request(path, { headers: { Accept: "text/event-stream" }, signal });
  const reader = r.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer = (buffer + value).replace(/\r\n?/g, "\n");
    let end;
    while ((end = buffer.indexOf("\n\n")) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let name = "message";
      const data = [];
      for (const line of block.split("\n")) {
        if (line.startsWith("event:")) name = line.slice(6).trim();
        else if (line.startsWith("data:")) data.push(line.slice(5).replace(/^ /, ""));
      }
      if (data.length) onEvent(name, data.join("\n"));
    }
  }
}

// ---------------------------------------------------------------------------
// Small DOM helpers.

// el("td", {class: "num"}, "text", child...): an element; attributes set
// with setAttribute, text as text nodes (never parsed as HTML).
function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === false || v === null || v === undefined) continue;
    if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}

const main = () => document.getElementById("main");

// Set before leaving a page for one just created (a submitted sweep):
// the new page's heading takes the focus.
const FOCUS_KEY = "filament-focus-heading";

function setPage(title, ...children) {
  document.title = `${title} · filament`;
  const m = main();
  m.replaceChildren(...children);
  const h1 = m.querySelector("h1");
  if (h1 && sessionStorage.getItem(FOCUS_KEY) === location.pathname) {
    sessionStorage.removeItem(FOCUS_KEY);
    h1.tabIndex = -1;
    h1.focus();
  }
}

// A number for people: integers as integers (beads, steps, points, Sp 2),
// others to `digits` significant digits without trailing zeros, in
// exponent form when very large or small.
function fmt(x, digits) {
  if (x === null || x === undefined || x === "") return "";
  if (typeof x !== "number") return String(x);
  if (!Number.isFinite(x)) return String(x);
  if (Number.isInteger(x) && Math.abs(x) < 1e15) return String(x);
  const d = digits || 4;
  const a = Math.abs(x);
  if (a >= 1e4 || a < 1e-3) {
    const [m, e] = x.toExponential(d - 1).split("e");
    return `${m.includes(".") ? m.replace(/\.?0+$/, "") : m}e${e.replace("+", "")}`;
  }
  return String(Number(x.toPrecision(d)));
}

// A value and its unit ("-0.0038 L/cycle"); the unit left out when empty.
function withUnit(x, unit, digits) {
  const t = fmt(x, digits);
  return t && unit ? `${t} ${unit}` : t;
}

// The units of the API's fields (README "Units in one paragraph",
// docs/model.md): lengths in L, time in xi_perp L^4 / k, power in
// k^2 / (xi_perp L^5), velocities per drive cycle.
const UNITS = {
  velocity: "L/cycle", velocity_x: "L/cycle", velocity_y: "L/cycle", axis_angle: "rad",
  power: "k²/(ξ⊥L⁵)", efficiency: "", dt: "ξ⊥L⁴/k", run_time_s: "s", max_link_error: "L",
};

// An RFC 3339 UTC time as the local time with its zone
// ("2026-12-17 09:11:05 CET"), or in UTC with "Z" where the zone has no name.
function when(t) {
  if (!t) return "";
  const d = new Date(t);
  if (Number.isNaN(d.getTime())) return t;
  const p = (n) => String(n).padStart(2, "0");
  let zone = "";
  try {
    const part = new Intl.DateTimeFormat(undefined, { timeZoneName: "short" })
      .formatToParts(d).find((x) => x.type === "timeZoneName");
    zone = part ? part.value : "";
  } catch (_) { zone = ""; }
  const text = zone
    ? `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}:${p(d.getSeconds())} ${zone}`
    : `${t.slice(0, 19).replace("T", " ")}Z`;
  return el("time", { datetime: t, title: `${t} (UTC)` }, text);
}

function statusBadge(status, id) {
  return el("span", { class: `status status-${status}`, id }, status);
}

// A sweep's points that ran to an end (succeeded or failed) of its total,
// and how many were cancelled (`counts`, its points by status): a
// cancelled sweep's bar is not full.
function sweepCounts(progress, counts) {
  const done = progress.done || 0;
  const ran = counts ? counts.succeeded + counts.failed : done;
  return { ran, cancelled: counts ? counts.cancelled : 0, total: progress.total || 0 };
}

// The progress of a sweep (anything with `progress` and `counts`).
function progressCell(sweep, id) {
  const wrap = el("span", { class: "progress", id },
    el("progress", { max: 1, value: 0, "aria-label": "points finished" }),
    el("span", { class: "progress-text" }),
    el("span", { class: "progress-note" }));
  setProgress(wrap, sweep);
  return wrap;
}

function setProgress(wrap, sweep) {
  if (!wrap) return;
  const c = sweepCounts(sweep.progress, sweep.counts);
  const bar = wrap.querySelector("progress");
  bar.max = c.total || 1;
  bar.value = c.ran;
  wrap.querySelector(".progress-text").textContent = `${c.ran} / ${c.total}`;
  wrap.querySelector(".progress-note").textContent = c.cancelled ? `${c.cancelled} cancelled` : "";
}

function setStatus(span, status) {
  if (!span) return;
  span.textContent = status;
  span.className = `status status-${status}`;
}

// Cancel only while something runs, delete only once everything ended
// (the API answers 409 otherwise).
function syncButtons(status) {
  const ended = TERMINAL.includes(status);
  for (const id of ["cancel-sweep", "cancel-job"]) {
    const b = document.getElementById(id);
    if (!b) continue;
    b.disabled = ended;
    b.title = ended ? `Nothing to cancel: it has ended (${status}).` : "";
  }
  for (const id of ["delete-sweep", "delete-job"]) {
    const b = document.getElementById(id);
    if (!b) continue;
    b.disabled = !ended;
    b.title = ended ? "" : "Deleted only once it has ended: cancel it first, or wait.";
  }
}

function notice(text, bad) {
  return el("p", { class: bad ? "notice bad" : "notice", role: bad ? "alert" : "status" }, text);
}

function backLink(href, text) {
  return el("p", { class: "back" }, el("a", { href: href || "/", id: "back-link" }, text || "← All sweeps and jobs"));
}

// The error text for a failed load: a 401 is handled by the prompt.
function failure(err) {
  if (err instanceof ApiError && err.status === 401) return notice("Waiting for a token.", false);
  return notice(`Could not load: ${err.message}`, true);
}

// The varied parameters' names, with their units.
const VARIED = {
  sp: ["Sp", ""],
  amplitude: ["amplitude", ""],
  max_angle_deg: ["end angle", "°"],
  drag_ratio: ["drag ratio", ""],
  radius: ["RPY radius", ""],
};

function varied(vary) {
  return Object.keys(vary || {})[0] || "";
}

function describeVary(vary) {
  const k = varied(vary);
  const r = (vary || {})[k];
  if (!k) return "";
  const [name, unit] = VARIED[k] || [k, ""];
  if (Array.isArray(r)) {
    const shown = r.length <= 6 ? r.map((v) => fmt(v)).join(", ") : `${r.length} values`;
    return `${name}: ${shown}${unit}`;
  }
  return `${name} ${fmt(r.from)} to ${fmt(r.to)}${unit}, ${r.steps} points, ${r.scale === "log" ? "log" : "linear"}`;
}

// The lowest and highest value of a vary's range or list.
function varyBounds(r) {
  if (Array.isArray(r)) return r.length ? [Math.min(...r), Math.max(...r)] : null;
  if (!r || typeof r !== "object") return null;
  return [Math.min(r.from, r.to), Math.max(r.from, r.to)];
}

// A drive ("torque, end angle 60°"); with a sweep's `vary`, the field it
// varies as its range ("torque, end angle varied 20–80°"), not the
// base's value (which is only the range's first).
function describeDrive(d, vary) {
  if (!d) return "";
  const k = varied(vary);
  const b = k === "amplitude" || k === "max_angle_deg" ? varyBounds(vary[k]) : null;
  const span = b ? (b[0] === b[1] ? fmt(b[0]) : `${fmt(b[0])}–${fmt(b[1])}`) : "";
  const angle = k === "max_angle_deg" || (d.max_angle_deg !== undefined && d.max_angle_deg !== null);
  if (angle) return b ? `${d.kind}, end angle varied ${span}°` : `${d.kind}, end angle ${fmt(d.max_angle_deg)}°`;
  if (d.kind === "torque") return b ? `torque, B varied ${span} k/L` : `torque, B ${fmt(d.amplitude)} k/L`;
  return b ? `${d.kind}, h0 varied ${span} L` : `${d.kind}, h0 ${fmt(d.amplitude)} L`;
}

// A table whose cells carry their column's heading (data-label), so that a
// narrow screen shows each row as a stack of "heading: value" lines.
function table(id, heads, rows, empty) {
  if (!rows.length) return el("p", { class: "muted", id }, empty);
  return el("div", { class: "table-wrap" }, el("table", { id, class: "stack" },
    el("thead", {}, el("tr", {}, heads.map((h) => el("th", { scope: "col" }, h)))),
    el("tbody", {}, rows)));
}

// A row of `cells` ([content, class] or content) under `heads`.
function row(attrs, heads, cells) {
  return el("tr", attrs, cells.map((c, i) => {
    const [content, cls] = Array.isArray(c) ? c : [c, null];
    return el("td", { class: cls, "data-label": heads[i] }, content);
  }));
}

// ---------------------------------------------------------------------------
// The token prompt.

// Shows the prompt alone: the page under it (drawn from requests that were
// refused) stays hidden until a request with the new token succeeds.
function showTokenPrompt(message) {
  const box = document.getElementById("token-prompt");
  document.getElementById("token-error").textContent = message || "";
  main().hidden = true;
  if (box.hidden) {
    box.hidden = false;
    document.getElementById("token-input").focus();
  }
}

function setUpTokenPrompt() {
  document.getElementById("token-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    const value = document.getElementById("token-input").value.trim();
    if (!value) return;
    sessionStorage.setItem(TOKEN_KEY, value);
    document.getElementById("token-prompt").hidden = true;
    start();
  });
}

// ---------------------------------------------------------------------------
// The list page: the form, the sweeps, the jobs.

const FIELDS = [
  // id, label, type, default, hint
  ["drive", "Drive", "select", "heave", ""],
  ["amplitude", "Amplitude h0/L", "number", "0.1", ""],
  ["sp", "Sperm number Sp", "number", "4", ""],
  ["hydrodynamics", "Hydrodynamics", "select", "local", ""],
  ["drag_ratio", "Drag ratio ξ⊥/ξ∥", "number", "1.5", ""],
  ["radius", "RPY radius a/L", "number", "0.03", ""],
  ["vary", "Vary", "select", "sp", ""],
  ["from", "From", "number", "2", ""],
  ["to", "To", "number", "8", ""],
  ["steps", "Points", "integer", "6", ""],
  ["scale", "Scale", "select", "linear", ""],
  ["tolerance", "Tolerance (relative)", "number", "", "default 1e-4"],
];
const ADVANCED = [
  ["beads", "Beads", "integer", "", "default from Sp"],
  ["steps_per_cycle", "Steps per cycle", "integer", "", "default 200"],
  ["cycles", "Most cycles", "integer", "", "default 400"],
  ["start", "Start", "select", "straight", ""],
  ["snapshots", "Waveform snapshots", "integer", "", "none"],
  ["error_estimate", "Error estimate", "checkbox", true, ""],
];
const OPTIONS = {
  drive: [["heave", "heave"], ["torque", "torque"], ["torque_angle", "torque by end angle"]],
  hydrodynamics: [["local", "local (drag ratio)"], ["rpy", "RPY (radius)"]],
  vary: [["sp", "Sp"], ["amplitude", "amplitude or angle"], ["drag_ratio", "drag ratio"], ["radius", "RPY radius"]],
  scale: [["linear", "linear"], ["log", "log"]],
  start: [["straight", "straight"], ["linear", "linear theory shape"]],
};
// Spec fields with an input of the same id.
const SPEC_INPUTS = ["sp", "drag_ratio", "tolerance", "beads", "steps_per_cycle", "cycles", "start", "error_estimate"];

// Each drive's amplitude: its label, and a sane default and range (the
// README's spec table: heave h0/L in (0, 1]; torque B L/k in (0, 1e4];
// the end angle in degrees, (0, 120], api/'s examples at 60).
const DRIVES = {
  heave: { label: "Amplitude h0/L", vary: "amplitude h0/L", value: "0.1", range: ["0.02", "0.2"] },
  torque: { label: "Torque amplitude B L/k", vary: "torque amplitude B", value: "1", range: ["0.5", "4"] },
  torque_angle: { label: "End angle (degrees)", vary: "end angle (degrees)", value: "60", range: ["15", "90"] },
};
// The default ranges of the parameters that do not depend on the drive.
const RANGES = { sp: ["2", "8"], drag_ratio: ["1", "3"], radius: ["0.01", "0.05"] };

function field([id, label, type, value, hint]) {
  const input = type === "select"
    ? el("select", { id, name: id, "aria-describedby": `err-${id}` },
        OPTIONS[id].map(([v, t]) => el("option", { value: v, selected: v === value }, t)))
    : el("input", {
        id, name: id, type: type === "checkbox" ? "checkbox" : "text",
        inputmode: type === "number" ? "decimal" : type === "integer" ? "numeric" : null,
        value: type === "checkbox" ? null : value,
        checked: type === "checkbox" && value, placeholder: hint || null, autocomplete: "off",
        "aria-describedby": `err-${id}`,
      });
  const err = el("p", { class: "error", id: `err-${id}`, "aria-live": "polite" });
  if (type === "checkbox") {
    return el("div", { class: "field check" }, el("label", { for: id }, input, label), err);
  }
  return el("div", { class: "field" }, el("label", { for: id, id: `label-${id}` }, label), input, err);
}

// The values the range will take, as the API computes them (shown, and
// where an error about the whole list goes).
function valuesField() {
  return el("div", { class: "field wide" },
    el("span", { class: "label", id: "label-values" }, "Values"),
    el("output", { id: "values", for: "from to steps scale", tabindex: "-1", "aria-labelledby": "label-values", "aria-describedby": "err-values" }),
    el("p", { class: "error", id: "err-values", "aria-live": "polite" }));
}

function sweepForm() {
  const form = el("form", { id: "sweep-form", novalidate: true },
    el("div", { class: "fields" }, FIELDS.map(field), valuesField()),
    el("details", { id: "advanced" }, el("summary", {}, "Resolution and outputs"),
      el("div", { class: "fields" }, ADVANCED.map(field))),
    el("p", { class: "error form-error", id: "err-form", role: "alert", tabindex: "-1" }),
    el("div", { class: "actions" }, el("button", { type: "submit", id: "submit-sweep" }, "Submit sweep")));
  form.addEventListener("submit", (ev) => { ev.preventDefault(); submitSweep(form); });
  form.addEventListener("change", (ev) => {
    if (["drive", "vary", "hydrodynamics"].includes(ev.target.id)) syncForm(form, ev.target.id);
  });
  form.addEventListener("input", (ev) => {
    if (["from", "to", "steps", "scale"].includes(ev.target.id)) showValues(form);
  });
  form.addEventListener("change", (ev) => { if (ev.target.id === "scale") showValues(form); });
  setTimeout(() => syncForm(form, null), 0);
  return el("section", { class: "card", "aria-labelledby": "form-title" },
    el("h2", { id: "form-title" }, "New sweep"), form);
}

// Labels that follow the drive, the base field the range replaces, and,
// when the drive or the varied parameter changed (`changed`), that one's
// defaults: the drive's amplitude, the varied parameter's range.
function syncForm(form, changed) {
  const drive = form.querySelector("#drive").value;
  const rpy = form.querySelector("#hydrodynamics").value === "rpy";
  const varySelect = form.querySelector("#vary");
  // Each law varies its own thickness: local drag the drag ratio, RPY
  // the radius (the API refuses the other).
  const foreign = rpy ? "drag_ratio" : "radius";
  varySelect.querySelector(`option[value="${foreign}"]`).disabled = true;
  varySelect.querySelector(`option[value="${rpy ? "radius" : "drag_ratio"}"]`).disabled = false;
  if (varySelect.value === foreign) {
    varySelect.value = rpy ? "radius" : "drag_ratio";
    changed = "vary";
  }
  const vary = varySelect.value;
  const d = DRIVES[drive];
  form.querySelector("#label-amplitude").textContent = d.label;
  form.querySelector('#vary option[value="amplitude"]').textContent = d.vary;
  if (changed === "drive") form.querySelector("#amplitude").value = d.value;
  if (changed === "vary" || (changed === "drive" && vary === "amplitude")) {
    const [from, to] = vary === "amplitude" ? d.range : RANGES[vary];
    form.querySelector("#from").value = from;
    form.querySelector("#to").value = to;
  }
  for (const id of ["amplitude", "sp", "drag_ratio", "radius"]) {
    form.querySelector(`#${id}`).disabled = id === vary || id === foreign;
  }
  showValues(form);
}

// Rounds to 12 significant digits, as the API does (src/service/sweep.rs).
function roundSignificant(v) {
  return Number(v.toExponential(11));
}

// The values of the range `from`, `to`, `steps`, `scale`, or null.
function rangeValues(from, to, steps, scale) {
  if (![from, to].every(Number.isFinite) || !Number.isInteger(steps) || steps < 1) return null;
  if (scale === "log" && (from <= 0 || to <= 0)) return null;
  return Array.from({ length: steps }, (_, k) => {
    const f = steps === 1 ? 0 : k / (steps - 1);
    const v = scale === "log" ? Math.exp(Math.log(from) + f * (Math.log(to) - Math.log(from))) : from + f * (to - from);
    return roundSignificant(v);
  });
}

function showValues(form) {
  const num = (id) => {
    const t = form.querySelector(`#${id}`).value.trim();
    return t === "" ? NaN : Number(t);
  };
  const values = rangeValues(num("from"), num("to"), num("steps"), form.querySelector("#scale").value);
  const out = form.querySelector("#values");
  if (!values) out.textContent = "—";
  else if (values.length <= 12) out.textContent = values.map((v) => fmt(v)).join(", ");
  else out.textContent = `${values.slice(0, 5).map((v) => fmt(v)).join(", ")}, … , ${fmt(values[values.length - 1])} (${values.length} values)`;
}

// The input of the form that an API error's dotted field is about, or
// "form" for a field the form has no input for. The sweep's fields:
// `vary` (the varied parameter, or with too_many_points their number),
// `vary.X.from`, `.to`, `.scale`, `.steps` or `.points` (the "Points"
// input), and `vary.X` (or `vary.X.values`, `vary.X[i]`) for the values
// the range generates; `base.X` are the spec's.
function inputFor(path, code) {
  const p = path.replace(/\[\d+\]/g, "").replace(/^base\./, "").split(".");
  if (p[0] === "vary") {
    if (p.length === 1) return code === "too_many_points" ? "steps" : "vary";
    const sub = p[2];
    if (sub === "from" || sub === "to" || sub === "scale") return sub;
    if (sub === "steps" || sub === "points") return "steps";
    return "values";
  }
  if (p[0] === "drive") return p[1] === "amplitude" || p[1] === "max_angle_deg" ? "amplitude" : "drive";
  if (p[0] === "outputs") return p[1] === "waveform" ? "snapshots" : "form";
  if (p[0] === "hydrodynamics") return p[1] === "radius" ? "radius" : "hydrodynamics";
  return SPEC_INPUTS.includes(p[0]) ? p[0] : "form";
}

function clearErrors(form) {
  for (const e of form.querySelectorAll(".error")) e.textContent = "";
  for (const e of form.querySelectorAll("[aria-invalid]")) e.removeAttribute("aria-invalid");
}

// Shows `message` beside the input `id` (opening the details it is in,
// focused and scrolled to), or in the form's own error box when the form
// has no such input or it is off (a base field the range replaces).
function showError(form, id, message) {
  const input = form.querySelector(`#${id}`);
  const usable = input && form.querySelector(`#err-${id}`) && !input.disabled;
  const target = usable ? id : "form";
  form.querySelector(`#err-${target}`).textContent = message;
  const focus = usable ? input : form.querySelector("#err-form");
  const details = focus.closest("details");
  if (details && !details.open) details.open = true;
  if (usable && input.tagName !== "OUTPUT") input.setAttribute("aria-invalid", "true");
  focus.focus({ preventScroll: true });
  focus.scrollIntoView({ block: "center" });
}

// Shows an API refusal ({code, message, field}) where it belongs.
function showRefusal(form, error) {
  const id = error.field ? inputFor(error.field, error.code) : "form";
  showError(form, id, error.field ? `${error.message} (${error.field})` : error.message);
}

class FormError extends Error {
  constructor(id, message) { super(message); this.id = id; }
}

function number(form, id, required, integer) {
  const text = form.querySelector(`#${id}`).value.trim();
  if (text === "") {
    if (required) throw new FormError(id, "is required");
    return undefined;
  }
  const x = Number(text);
  if (!Number.isFinite(x)) throw new FormError(id, `not a number: ${text}`);
  if (integer && !Number.isInteger(x)) throw new FormError(id, `must be a whole number; got ${text}`);
  return x;
}

// The sweep the form describes, as POST /v1/sweeps takes it.
function sweepBody(form) {
  const drive = form.querySelector("#drive").value;
  const vary = form.querySelector("#vary").value;
  const angle = drive === "torque_angle";
  const ampKey = angle ? "max_angle_deg" : "amplitude";
  const range = {
    from: number(form, "from", true), to: number(form, "to", true),
    steps: number(form, "steps", true, true), scale: form.querySelector("#scale").value,
  };
  const base = { drive: { kind: angle ? "torque" : drive } };
  base.drive[ampKey] = vary === "amplitude" ? range.from : number(form, "amplitude", true);
  base.sp = vary === "sp" ? range.from : number(form, "sp", true);
  if (form.querySelector("#hydrodynamics").value === "rpy") {
    base.hydrodynamics = { model: "rpy", radius: vary === "radius" ? range.from : number(form, "radius", true) };
  } else {
    const gamma = vary === "drag_ratio" ? undefined : number(form, "drag_ratio", false);
    if (gamma !== undefined) base.drag_ratio = gamma;
  }
  const tolerance = number(form, "tolerance", false);
  if (tolerance !== undefined) base.tolerance = tolerance;
  for (const id of ["beads", "steps_per_cycle", "cycles"]) {
    const v = number(form, id, false, true);
    if (v !== undefined) base[id] = v;
  }
  base.start = form.querySelector("#start").value;
  const snapshots = number(form, "snapshots", false, true);
  if (snapshots !== undefined) base.outputs = { waveform: { snapshots } };
  if (!form.querySelector("#error_estimate").checked) base.error_estimate = false;
  const key = vary === "amplitude" ? ampKey : vary;
  return { base, vary: { [key]: range } };
}

// Checks the sweep with the API's dry run (a 200 either way), then posts
// it: a refused field never costs a failed request.
async function submitSweep(form) {
  clearErrors(form);
  let body;
  try {
    body = sweepBody(form);
  } catch (e) {
    if (e instanceof FormError) return showError(form, e.id, e.message);
    throw e;
  }
  const button = form.querySelector("#submit-sweep");
  button.disabled = true;
  try {
    const check = await postJson("/v1/sweeps?dry_run=true", body);
    if (!check.valid) return showRefusal(form, check.error || { message: "refused" });
    const sweep = await postJson("/v1/sweeps", body);
    const next = `/sweeps/${encodeURIComponent(sweep.id)}`;
    sessionStorage.setItem(FOCUS_KEY, next);
    location.assign(next);
  } catch (e) {
    if (!(e instanceof ApiError)) return showError(form, "form", `Could not submit: ${e.message}`);
    if (e.status !== 401) showRefusal(form, e);
  } finally {
    button.disabled = false;
  }
}

const SWEEP_HEADS = ["sweep", "status", "progress", "varied", "drive", "created"];
const JOB_HEADS = ["job", "status", "progress", "drive", "Sp", "drag ratio", "sweep", "created"];

function sweepRow(s) {
  return row({ "data-id": s.id }, SWEEP_HEADS, [
    [el("a", { href: `/sweeps/${encodeURIComponent(s.id)}`, title: s.id }, s.id), "id"],
    statusBadge(s.status),
    progressCell(s),
    describeVary(s.vary),
    describeDrive(s.base && s.base.drive, s.vary),
    [when(s.created_at), "muted"],
  ]);
}

// A job's progress, honestly: the API's fraction is cycles done out of the
// most cycles allowed (a run that converges early jumps from a few percent
// to the end), so a running job shows its cycle count under an
// indeterminate (animated) bar, and no percentage.
function jobProgress(j, id) {
  const wrap = el("span", { class: "progress job-progress", id },
    el("progress", { "aria-label": "running" }),
    el("span", { class: "progress-text" }));
  setJobProgress(wrap, j.status, j.progress);
  return wrap;
}

// `progress` is the API's ({cycles_done, ...}), or absent.
function setJobProgress(wrap, status, progress) {
  if (!wrap) return;
  const cycles = progress && progress.cycles_done ? progress.cycles_done : 0;
  const bar = wrap.querySelector("progress");
  const text = wrap.querySelector(".progress-text");
  const running = status === "running";
  bar.hidden = !running;
  if (running) text.textContent = cycles ? `running · cycle ${cycles}` : "running";
  else if (status === "queued") text.textContent = "queued";
  else text.textContent = cycles ? `${cycles} cycles` : "—";
}

// A job's drag ratio as it runs: the spec's, or the default (a spec in
// lab units derives it: the job's page shows it).
function dragRatio(spec) {
  if (!spec || spec.physical) return "";
  const h = spec.hydrodynamics;
  if (h && h.model === "rpy") return `RPY a = ${fmt(h.radius)}`;
  return fmt(spec.drag_ratio === undefined ? DEFAULT_DRAG_RATIO : spec.drag_ratio);
}

function jobRow(j) {
  return row({ "data-id": j.id }, JOB_HEADS, [
    [el("a", { href: `/jobs/${encodeURIComponent(j.id)}`, title: j.id }, j.id), "id"],
    statusBadge(j.status),
    jobProgress(j),
    describeDrive(j.spec && j.spec.drive),
    [j.spec && j.spec.sp !== undefined ? fmt(j.spec.sp) : "", "num"],
    [dragRatio(j.spec), "num"],
    j.sweep_id ? el("a", { href: `/sweeps/${encodeURIComponent(j.sweep_id)}`, title: j.sweep_id }, "its sweep") : "—",
    [when(j.created_at), "muted"],
  ]);
}

// New sweeps and jobs (a lab script's, another tab's) appear within this.
const LIST_POLL_MS = 3000;

// The list page's state: which drawing is current (a new one, after the
// token prompt, retires the old one's timer), what it shows, how many rows
// of each list are asked for, and the event streams it follows.
const listState = { generation: 0, signature: "", streams: null, want: { sweeps: LIST_PAGE, jobs: LIST_PAGE } };

async function listPage() {
  const generation = ++listState.generation;
  listState.signature = "";
  listState.want = { sweeps: LIST_PAGE, jobs: LIST_PAGE };
  const box = el("div", { id: "lists" }, el("p", { class: "muted" }, "Loading…"));
  setPage("sweeps and jobs", el("h1", {}, "Sweeps and jobs"), sweepForm(), box);
  await refreshLists(box, generation);
  const timer = setInterval(() => {
    if (generation !== listState.generation) return clearInterval(timer);
    if (document.visibilityState === "visible") refreshLists(box, generation).catch(() => {});
  }, LIST_POLL_MS);
}

// The newest `want` sweeps or jobs, following the API's pages: {items,
// more} with `more` when older ones remain.
async function newest(kind, want) {
  const items = [];
  let next = null;
  while (items.length < want) {
    const q = new URLSearchParams({ page_size: String(Math.min(MAX_PAGE, want - items.length)) });
    if (kind === "jobs") q.set("order", "newest");
    if (next) q.set("page_token", next);
    const page = await getJson(`/v1/${kind}?${q}`);
    items.push(...page[kind]);
    next = page.next_page_token;
    if (!next) return { items, more: false };
  }
  return { items, more: true };
}

// "4 sweeps", or "the newest 50 shown; older ones remain" and a button
// that shows LIST_PAGE more.
function listFooter(kind, list, box, generation) {
  const noun = kind === "sweeps" ? "sweeps" : "jobs";
  const n = list.items.length;
  if (!list.more) return el("p", { class: "muted list-count", id: `${kind}-count` }, `${n} ${n === 1 ? noun.slice(0, -1) : noun}.`);
  return el("div", { class: "list-more" },
    el("p", { class: "muted list-count", id: `${kind}-count` }, `The newest ${n} ${noun} shown; older ones remain.`),
    el("button", {
      type: "button", class: "secondary", id: `more-${kind}`,
      onclick: () => {
        listState.want[kind] += LIST_PAGE;
        refreshLists(box, generation).catch(() => {});
      },
    }, `Show ${LIST_PAGE} more`));
}

async function refreshLists(box, generation) {
  let sweeps, jobs;
  try {
    [sweeps, jobs] = await Promise.all([newest("sweeps", listState.want.sweeps), newest("jobs", listState.want.jobs)]);
  } catch (e) {
    if (!listState.signature) box.replaceChildren(failure(e));
    return;
  }
  if (generation !== listState.generation) return;
  // Redrawn only when an item came, went or changed status (the event
  // streams move the progress bars): a redraw moves the keyboard focus.
  const signature = JSON.stringify([sweeps.items.map((s) => [s.id, s.status]), sweeps.more,
    jobs.items.map((j) => [j.id, j.status]), jobs.more]);
  if (signature === listState.signature) return;
  listState.signature = signature;
  const active = document.activeElement;
  const inside = active && box.contains(active);
  const focusedHref = inside ? active.getAttribute("href") : null;
  const focusedId = inside ? active.id : null;
  const shownJobs = new Set([...box.querySelectorAll("#jobs tbody tr")].map((r) => r.dataset.id));
  box.replaceChildren(
    el("section", { class: "card", "aria-labelledby": "sweeps-title" },
      el("h2", { id: "sweeps-title" }, "Sweeps, newest first"),
      table("sweeps", SWEEP_HEADS, sweeps.items.map(sweepRow), "No sweeps yet: submit one above."),
      sweeps.items.length ? listFooter("sweeps", sweeps, box, generation) : ""),
    el("section", { class: "card", "aria-labelledby": "jobs-title" },
      el("h2", { id: "jobs-title" }, "Jobs, newest first"),
      table("jobs", JOB_HEADS, jobs.items.map(jobRow), "No jobs yet."),
      jobs.items.length ? listFooter("jobs", jobs, box, generation) : ""));
  let again = focusedHref && box.querySelector(`a[href="${CSS.escape(focusedHref)}"]`);
  if (!again && focusedId) again = document.getElementById(focusedId);
  // "Show more" gone (nothing older remains): the first row it brought.
  if (!again && focusedId === "more-jobs") {
    const fresh = [...box.querySelectorAll("#jobs tbody tr")].find((r) => !shownJobs.has(r.dataset.id));
    again = fresh && fresh.querySelector("a");
  }
  if (again) again.focus();
  followLists(box, generation, sweeps.items, jobs.items);
}

// Follows the unfinished sweeps and jobs on screen (at most MAX_STREAMS
// at once, the previous drawing's streams closed) and redraws the lists
// when one of them ends.
function followLists(box, generation, sweeps, jobs) {
  if (listState.streams) listState.streams.abort();
  const streams = new AbortController();
  listState.streams = streams;
  const open = [
    ...sweeps.filter((s) => !TERMINAL.includes(s.status)).map((s) => ["sweeps", s.id]),
    ...jobs.filter((j) => !TERMINAL.includes(j.status) && !j.sweep_id).map((j) => ["jobs", j.id]),
  ].slice(0, MAX_STREAMS);
  for (const [kind, id] of open) {
    const tr = box.querySelector(`#${kind} tr[data-id="${CSS.escape(id)}"]`);
    if (!tr) continue;
    followEvents(`/v1/${kind}/${encodeURIComponent(id)}/events`, (name, data) => {
      const v = JSON.parse(data);
      if (kind === "sweeps") {
        setStatus(tr.querySelector(".status"), v.status);
        setProgress(tr.querySelector(".progress"), v);
      } else if (name === "progress") {
        setStatus(tr.querySelector(".status"), "running");
        setJobProgress(tr.querySelector(".job-progress"), "running", v);
      }
      if (name === "end") refreshLists(box, generation).catch(() => {});
    }, streams.signal).catch(() => {});
  }
}

// ---------------------------------------------------------------------------
// A sweep's page.

// The theory is drawn only over a sweep in Sp (plots.rs), so only such a
// sweep's caption names it.
function plotFigure(y, overSp) {
  return el("figure", { id: `plot-${y}` },
    el("p", { class: "plot-title" }),
    el("div", { class: "plot-body", role: "img", "aria-label": `${y} against the varied parameter` },
      el("p", { class: "muted" }, "Plot appears as points finish.")),
    el("figcaption", {},
      `${y === "velocity" ? "Velocity (filament lengths per cycle)" : "Efficiency (dimensionless)"}, with error bars${overSp ? "; the linear theory dashed" : ""}.`));
}

// The service's sweep plots are drawn 800 wide, the legend in a right
// margin and the title on top, so that shrunk to a column or a phone their
// text is tiny. On the page the title becomes the figure's own (HTML)
// title, the legend moves under the axes, and the text is kept at least
// READABLE_PX CSS pixels high whatever the width (redone when it changes).
const READABLE_PX = 11.5;

function fitPlot(svg, figure) {
  const clip = svg.querySelector("clipPath rect");
  const vb = svg.viewBox.baseVal;
  if (!clip || !vb || !vb.width) return;
  const num = (e, a) => Number(e.getAttribute(a));
  const [x0, y0, pw] = [num(clip, "x"), num(clip, "y"), num(clip, "width")];
  const right = x0 + pw;
  const H = vb.height;
  const title = [...svg.children].find((e) => e.tagName === "text" && num(e, "y") < y0 && !e.classList.length);
  if (title) {
    figure.querySelector(".plot-title").textContent = title.textContent;
    title.remove();
  }
  const legend = [...svg.children].filter((e) => (e.tagName === "g" || e.tagName === "text")
    && !e.classList.contains("series") && e.getBBox().x >= right);
  const g = document.createElementNS(SVG_NS, "g");
  g.setAttribute("class", "legend-below");
  g.setAttribute("font-size", "12");
  for (const e of legend) g.append(e);
  svg.append(g);
  const lb = g.getBBox();
  const ticksY = [...svg.querySelectorAll("text.tick-y")];
  const ticksX = [...svg.querySelectorAll("text.tick-x")];
  const labelX = svg.querySelector("text.label-x");
  const labelY = svg.querySelector("text.label-y");
  const base = 12;
  let lastWidth = 0;
  const layout = () => {
    const cw = figure.querySelector(".plot-body").clientWidth;
    if (!cw || cw === lastWidth) return;
    lastWidth = cw;
    // The width of the view box, nearly independent of the font: from a
    // little left of 0 to a little right of the plot area.
    const scale = cw / (right + 40);
    const font = Math.min(2.2 * base, Math.max(base, READABLE_PX / scale));
    const f = font / base;
    svg.style.fontSize = `${font}px`;
    let left = -10;
    if (labelY) {
      const widest = Math.max(0, ...ticksY.map((t) => t.getComputedTextLength()));
      const tickX = ticksY.length ? num(ticksY[0], "x") : x0 - 6;
      const x = Math.min(16, tickX - widest - 0.7 * font);
      const y = labelY.getAttribute("y");
      labelY.setAttribute("x", x);
      labelY.setAttribute("transform", `rotate(-90 ${x} ${y})`);
      left = Math.min(left, x - font);
    }
    const tickY = ticksX.length ? num(ticksX[0], "y") : y0 + (H - y0) - 40;
    let bottom = tickY + 0.4 * font;
    if (labelX) {
      labelX.setAttribute("y", tickY + 1.7 * font);
      bottom = tickY + 2.1 * font;
    }
    if (lb.width) {
      const ly = bottom + 0.5 * font;
      g.setAttribute("transform", `translate(${x0 - lb.x * f} ${ly - lb.y * f}) scale(${f})`);
      bottom = ly + lb.height * f;
    }
    const top = y0 - 0.9 * font;
    svg.setAttribute("viewBox", `${left} ${top} ${right + 30 - left} ${bottom + 8 - top}`);
  };
  layout();
  new ResizeObserver(layout).observe(figure.querySelector(".plot-body"));
}

// The plot as the service draws it (points reported raw hollow, with
// their key; error bars over the markers), fitted to the page.
async function drawPlot(id, y) {
  const r = await request(`/v1/sweeps/${encodeURIComponent(id)}/plot.svg?y=${y}`);
  // Two plots share the page: keep their clip-path ids apart.
  const text = (await r.text()).replaceAll("plot-area", `plot-area-${y}`);
  const svg = new DOMParser().parseFromString(text, "image/svg+xml").documentElement;
  if (svg.nodeName !== "svg") throw new Error("the plot is not SVG");
  svg.removeAttribute("width");
  svg.removeAttribute("height");
  const figure = document.getElementById(`plot-${y}`);
  const shown = document.importNode(svg, true);
  figure.querySelector(".plot-body").replaceChildren(shown);
  fitPlot(shown, figure);
}

// The points table's headings: the varied parameter and the observables
// with their units.
function pointHeads(key, drive) {
  const [name, fixed] = VARIED[key] || [key, ""];
  // An amplitude's unit is its drive's: h0 in L, B in k/L.
  const unit = key === "amplitude" ? (drive && drive.kind === "torque" ? "k/L" : "L") : fixed;
  return ["#", "job", "status", unit ? `${name} (${unit})` : name, `velocity (${UNITS.velocity})`, "efficiency", "reported", "error"];
}

function valueCell(value, error) {
  if (value === undefined) return "";
  return error !== undefined ? `${fmt(value)} ± ${fmt(error, 2)}` : fmt(value);
}

function reportedCell(r) {
  if (r.reported === "raw") {
    return el("span", { class: "raw-mark", title: "the main run's own value: the error estimate's extrapolation was not trusted (the job's page says why)" }, "raw †");
  }
  return r.reported || "";
}

function pointRows(view) {
  const key = varied(view.vary);
  const heads = pointHeads(key, view.base && view.base.drive);
  return view.rows.map((r) => row({ "data-job": r.job_id, class: r.reported === "raw" ? "raw" : null }, heads, [
    [r.index, "num"],
    [el("a", { href: `/jobs/${encodeURIComponent(r.job_id)}`, title: r.job_id }, r.job_id), "id"],
    statusBadge(r.status),
    [fmt(r[key]), "num"],
    [valueCell(r.velocity, r.velocity_error), "num"],
    [valueCell(r.efficiency, r.efficiency_error), "num"],
    reportedCell(r),
    [r.error || "", "wrap"],
  ]));
}

function pointsLegend(view) {
  const raw = view.rows.filter((r) => r.reported === "raw").length;
  return raw
    ? `† raw: ${raw === 1 ? "this point's" : `these ${raw} points'`} velocity and efficiency are the main run's own, not the error estimate's extrapolation (it was not trusted; the job's page says why), and the ± is the raw value's estimated error. Others: extrapolated.`
    : "";
}

// The CSV as a link: without a token the browser fetches it; with one it
// is fetched with the bearer header and saved from a blob (a link cannot
// send the header). Either way it is a link: focusable, Enter follows it.
function csvLink(id) {
  const href = `/v1/sweeps/${encodeURIComponent(id)}?format=csv`;
  const a = el("a", { id: "download-csv", class: "button secondary", href, download: `${id}.csv`, type: "text/csv" }, "Download CSV");
  a.addEventListener("click", async (ev) => {
    if (!token()) return;
    ev.preventDefault();
    try {
      const r = await request(href, { headers: { Accept: "text/csv" } });
      const url = URL.createObjectURL(await r.blob());
      const tmp = el("a", { href: url, download: `${id}.csv` });
      document.body.append(tmp);
      tmp.click();
      tmp.remove();
      setTimeout(() => URL.revokeObjectURL(url), 10000);
    } catch (e) {
      showActionError(e);
    }
  });
  return a;
}

function actionButton(id, label, cls, act) {
  const b = el("button", { type: "button", id, class: cls });
  b.textContent = label;
  b.addEventListener("click", async () => {
    b.disabled = true;
    try {
      await act();
    } catch (e) {
      showActionError(e);
    } finally {
      b.disabled = false;
      const status = document.querySelector("#sweep-status, #job-status");
      if (status) syncButtons(status.textContent);
    }
  });
  return b;
}

async function sweepPage(id) {
  let view;
  try {
    view = await getJson(`/v1/sweeps/${encodeURIComponent(id)}`);
  } catch (e) {
    return setPage("sweep", backLink(), el("h1", {}, `Sweep ${id}`), failure(e));
  }
  const key = varied(view.vary);
  const rowsBody = el("tbody", {}, pointRows(view));
  const legend = el("p", { class: "muted legend", id: "points-legend" }, pointsLegend(view));
  setPage(`sweep ${id}`,
    backLink(),
    el("h1", {}, `Sweep ${id}`),
    el("section", { class: "card" },
      el("dl", { class: "facts" },
        el("dt", {}, "status"), el("dd", {}, statusBadge(view.status, "sweep-status")),
        el("dt", {}, "points finished"), el("dd", {}, progressCell(view, "sweep-progress")),
        el("dt", {}, "varied"), el("dd", {}, describeVary(view.vary)),
        el("dt", {}, "drive"), el("dd", { id: "sweep-drive" }, describeDrive(view.base.drive, view.vary)),
        el("dt", {}, "created"), el("dd", { id: "sweep-created" }, when(view.created_at))),
      el("div", { class: "actions" },
        csvLink(id),
        actionButton("cancel-sweep", "Cancel", "secondary", async () => {
          if (!confirm(`Cancel the unfinished points of sweep ${id}?`)) return;
          await postJson(`/v1/sweeps/${encodeURIComponent(id)}/cancel`);
        }),
        actionButton("delete-sweep", "Delete", "danger", async () => {
          if (!confirm(`Delete sweep ${id} and its ${view.rows.length} points?`)) return;
          await request(`/v1/sweeps/${encodeURIComponent(id)}`, { method: "DELETE" });
          location.assign("/");
        })),
      el("p", { class: "error", id: "action-error", role: "alert" })),
    el("section", { class: "card plots" }, plotFigure("velocity", varied(view.vary) === "sp"),
      plotFigure("efficiency", varied(view.vary) === "sp")),
    el("section", { class: "card", "aria-labelledby": "points-title" },
      el("h2", { id: "points-title" }, "Points"),
      el("div", { class: "table-wrap" }, el("table", { id: "points", class: "stack" },
        el("thead", {}, el("tr", {}, pointHeads(key, view.base.drive).map((h) => el("th", { scope: "col" }, h)))), rowsBody)),
      legend));
  syncButtons(view.status);
  let shown = -1;
  const redraw = async (done) => {
    if (done === shown) return;
    shown = done;
    const fresh = await getJson(`/v1/sweeps/${encodeURIComponent(id)}`);
    rowsBody.replaceChildren(...pointRows(fresh));
    legend.textContent = pointsLegend(fresh);
    setProgress(document.getElementById("sweep-progress"), fresh);
    if (fresh.rows.some((r) => r.status === "succeeded")) {
      await Promise.all([drawPlot(id, "velocity"), drawPlot(id, "efficiency")]);
    } else if (TERMINAL.includes(fresh.status)) {
      for (const body of document.querySelectorAll(".plots .plot-body")) {
        body.replaceChildren(el("p", { class: "muted" }, "No point succeeded: nothing to plot."));
      }
    }
  };
  await redraw(view.progress.done);
  if (TERMINAL.includes(view.status)) return;
  followEvents(`/v1/sweeps/${encodeURIComponent(id)}/events`, (name, data) => {
    const v = JSON.parse(data);
    setStatus(document.getElementById("sweep-status"), v.status);
    setProgress(document.getElementById("sweep-progress"), v);
    syncButtons(v.status);
    redraw(v.progress.done).catch(showActionError);
  }).catch(showActionError);
}

function showActionError(e) {
  if (e instanceof ApiError && e.status === 401) return;
  const box = document.getElementById("action-error");
  if (box) box.textContent = e.message;
}

// ---------------------------------------------------------------------------
// A job's page.

// A list of facts: [key, unit, label] of `obj` that are plain values.
function factsOf(obj, keys, id) {
  return el("dl", { class: "facts", id }, keys
    .filter(([k]) => obj && obj[k] !== undefined && obj[k] !== null && typeof obj[k] !== "object")
    .flatMap(([k, unit, label]) => [el("dt", {}, label || k), el("dd", { class: "num" }, withUnit(obj[k], unit, 6))]));
}

function resultSection(job) {
  if (job.error) {
    return el("section", { class: "card", id: "job-result" }, el("h2", {}, "Error"),
      notice(`${job.error.code}: ${job.error.message}`, true));
  }
  if (!job.result) return el("section", { class: "card", id: "job-result" }, el("h2", {}, "Result"),
    el("p", { class: "muted" }, "No result yet."));
  const r = job.result;
  const est = r.error_estimate;
  const u = (k) => [k, UNITS[k] || ""];
  return el("section", { class: "card", id: "job-result" },
    el("h2", {}, "Result"),
    // One grid for both lists, so that the drive's rows and the averages'
    // share their columns.
    el("div", { class: "facts-group" },
      driveFacts(r.drive),
      factsOf(r.cycle_averages, ["velocity", "velocity_x", "velocity_y", "axis_angle", "power", "efficiency", "cycles_run", "converged"].map(u), "job-averages")),
    el("h2", { class: "sub" }, "Error estimate"),
    est ? el("div", { id: "job-estimate" },
      est.reported === "raw"
        ? notice(`raw: the values above are the main run's own, not extrapolated${est.reason ? ` (${est.reason})` : ""}.`, false)
        : "",
      factsOf(est, [["reported", ""], ["reason", ""],
        ...["velocity", "power", "efficiency"].map((k) => [k, UNITS[k], `${k} ±`])]),
      est.raw ? el("p", { class: "muted" }, `the main run's own: velocity ${withUnit(est.raw.velocity, UNITS.velocity, 6)}, power ${withUnit(est.raw.power, UNITS.power, 6)}, efficiency ${fmt(est.raw.efficiency, 6)}`) : "")
      : el("p", { class: "muted", id: "job-estimate" }, "Not computed (error_estimate: false)."),
    el("h2", { class: "sub" }, "Numerics"),
    factsOf(r.numerics, ["integrator", "beads", "steps_per_cycle", "dt", "steps", "run_time_s", "max_link_error"].map(u), "job-numerics"),
    el("details", {}, el("summary", {}, "The whole result (JSON)"), el("pre", {}, JSON.stringify(r, null, 2))));
}

// The drive as run (result.drive): the amplitude used (for a torque given
// by its end angle, the one the search found), the end angle measured
// over the last cycle, and the search's corrections and outcome.
function driveFacts(d) {
  if (!d) return "";
  const torque = d.kind === "torque";
  const facts = [
    ["drive", d.kind],
    [torque ? "torque amplitude B L/k" : "amplitude h0/L", withUnit(d.amplitude, torque ? "k/L" : "L", 6)],
    ["end angle measured", d.max_angle_deg === undefined ? "" : `${fmt(d.max_angle_deg, 4)}°`],
  ];
  if (d.angle_matched !== undefined) facts.push(["end angle matched", d.angle_matched ? "yes" : "no"]);
  if (d.angle_iterations !== undefined) facts.push(["amplitude corrections", fmt(d.angle_iterations)]);
  return el("dl", { class: "facts drive-facts", id: "job-drive" }, facts
    .filter(([, v]) => v !== "")
    .flatMap(([k, v]) => [el("dt", {}, k), el("dd", { class: "num" }, v)]));
}

async function drawWaveform(id) {
  const r = await request(`/v1/jobs/${encodeURIComponent(id)}/waveform.svg`);
  const svg = new DOMParser().parseFromString(await r.text(), "image/svg+xml").documentElement;
  if (svg.nodeName !== "svg") throw new Error("the waveform is not SVG");
  svg.removeAttribute("width");
  svg.removeAttribute("height");
  document.querySelector("#waveform .plot-body").replaceChildren(document.importNode(svg, true));
}

async function jobPage(id) {
  let job;
  try {
    job = await getJson(`/v1/jobs/${encodeURIComponent(id)}`);
  } catch (e) {
    return setPage("job", backLink(), el("h1", {}, `Job ${id}`), failure(e));
  }
  const bar = jobProgress(job, "job-progress");
  const wantsWaveform = !!(job.spec.outputs && job.spec.outputs.waveform);
  setPage(`job ${id}`,
    job.sweep_id ? backLink(`/sweeps/${encodeURIComponent(job.sweep_id)}`, "← Its sweep") : backLink(),
    el("h1", {}, `Job ${id}`),
    el("section", { class: "card" },
      el("dl", { class: "facts" },
        el("dt", {}, "status"), el("dd", {}, statusBadge(job.status, "job-status")),
        el("dt", {}, "progress"), el("dd", {}, bar),
        el("dt", {}, "drive"), el("dd", {}, describeDrive(job.spec.drive)),
        el("dt", {}, "created"), el("dd", { id: "job-created" }, when(job.created_at)),
        job.started_at ? [el("dt", {}, "started"), el("dd", {}, when(job.started_at))] : "",
        job.finished_at ? [el("dt", {}, "finished"), el("dd", {}, when(job.finished_at))] : ""),
      el("div", { class: "actions" },
        actionButton("cancel-job", "Cancel", "secondary", async () => {
          if (!confirm(`Cancel job ${id}?`)) return;
          await postJson(`/v1/jobs/${encodeURIComponent(id)}/cancel`);
        }),
        job.sweep_id ? "" : actionButton("delete-job", "Delete", "danger", async () => {
          if (!confirm(`Delete job ${id}?`)) return;
          await request(`/v1/jobs/${encodeURIComponent(id)}`, { method: "DELETE" });
          location.assign("/");
        })),
      el("p", { class: "error", id: "action-error", role: "alert" })),
    el("section", { class: "card" }, el("h2", {}, "Spec"), el("pre", { id: "job-spec" }, JSON.stringify(job.spec, null, 2))),
    resultSection(job),
    wantsWaveform ? el("section", { class: "card" }, el("figure", { id: "waveform" },
      el("div", { class: "plot-body", role: "img", "aria-label": "stroboscopic waveform over the last cycle" },
        el("p", { class: "muted" }, "The waveform appears when the job has succeeded.")),
      el("figcaption", {}, "Stroboscopic snapshots over the last cycle, coloured by phase."))) : "");
  syncButtons(job.status);
  if (job.status === "succeeded" && wantsWaveform) await drawWaveform(id).catch(showActionError);
  if (TERMINAL.includes(job.status)) return;
  followEvents(`/v1/jobs/${encodeURIComponent(id)}/events`, (name, data) => {
    const v = JSON.parse(data);
    if (name === "progress") {
      setStatus(document.getElementById("job-status"), "running");
      setJobProgress(bar, "running", v);
    } else if (name === "end") {
      jobPage(id);
    }
  }).catch(showActionError);
}

// ---------------------------------------------------------------------------

async function route() {
  if (tokenRequired() && !token()) {
    // Asked for before any request: no refused one in the console.
    setPage("token", notice("This server needs a token: enter it above.", false));
    showTokenPrompt("");
    return;
  }
  const path = location.pathname;
  let m;
  if ((m = path.match(/^\/sweeps\/([^/]+)$/))) return sweepPage(decodeURIComponent(m[1]));
  if ((m = path.match(/^\/jobs\/([^/]+)$/))) return jobPage(decodeURIComponent(m[1]));
  return listPage();
}

// Draws the page; an error nothing else showed goes under it.
function start() {
  route().catch((e) => {
    if (!(e instanceof ApiError && e.status === 401)) main().append(notice(`Error: ${e.message}`, true));
  });
}

document.addEventListener("DOMContentLoaded", () => {
  setUpTokenPrompt();
  start();
});
